"""What every behavior is: explicit inputs (an :class:`Observation`), one output (a Response).

Frames and signs: the tank frame has z down and the heading ``psi`` measured from +x toward
+y, so the body frame is x forward, y to starboard (right), z down, and a positive yaw
action turns right. A world vector ``w`` in the body frame is ``R(-psi) w``.

Lifecycle: the layer builds a behavior once per run with ``cls(name, spec, profile, seed)``
(``seed`` is the layer's: a behavior derives its own streams with :func:`derive_seed` from
it and its name, so behaviors never share one),
calls :meth:`Behavior.reset` before the first step, then :meth:`Behavior.step` once per
behavior period and :meth:`Behavior.feedback` with the executed (coordinated) action.
"""

from __future__ import annotations

import math
import zlib
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar, Generic, TypeVar

import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel

from missionkit.coordination import Response
from missionkit.mission.base import Dof, wrap_angle
from missionkit.mission.profile import VehicleProfile

__all__ = [
    "Behavior",
    "Observation",
    "derive_seed",
    "rule_activation",
    "to_body",
    "wrap_angle",
]

FloatArray = NDArray[np.float64]
#: Values per DOF name (a mission's ``Dof``-keyed dicts fit too: Mapping keys are invariant).
DofValues = Mapping[str, float] | Mapping[Dof, float]
SpecT = TypeVar("SpecT", bound=BaseModel)


@dataclass(frozen=True, slots=True)
class Observation:
    """Everything a behavior may look at in one step; the runner fills one per step.

    ``readings``: every sensor variable (f_x ... target_seen, x ... wall_distance);
    ``eta``: measured [x, y, z, psi] (tank frame); ``nu``: [u, v, w, r] (body frame);
    ``wall_normal``: unit (2,) vector from the nearest wall into the tank (tank frame);
    ``teleop``: the active operator command (DOF -> normalized action) or None;
    ``dt``: the behavior period (s);
    ``walls``: each side wall as (clearance (m), normal x, normal y), tank frame (a box's
    four: in a corner two are near; empty: only the nearest is known, ``wall_normal``).
    """

    t: float
    readings: Mapping[str, float]
    eta: FloatArray
    nu: FloatArray
    wall_normal: FloatArray
    teleop: DofValues | None = None
    dt: float = 0.3
    walls: tuple[tuple[float, float, float], ...] = ()


def target_seen(readings: Mapping[str, float]) -> bool:
    """Whether this frame sees the target; a vehicle without a camera never does (a
    missing ``target_seen`` is 0)."""
    return readings.get("target_seen", 0.0) > 0.5


def rule_activation(when: str, readings: Mapping[str, float]) -> float:
    """Activation of an ``activation.when`` rule: 1 while it holds, else 0."""
    if when == "always":
        return 1.0
    seen = target_seen(readings)
    if when == "target_seen":
        return 1.0 if seen else 0.0
    if when == "target_lost":
        return 0.0 if seen else 1.0
    raise ValueError(f"unknown activation rule '{when}'")


def to_body(psi: float, wx: float, wy: float) -> tuple[float, float]:
    """A horizontal tank-frame vector in the body frame (rotation by -psi)."""
    c, s = math.cos(psi), math.sin(psi)
    return c * wx + s * wy, -s * wx + c * wy


def derive_seed(seed: int, *keys: str) -> int:
    """A 32-bit seed for one component, stable across processes and Python versions.

    Keyed by CRC-32 of the names (not ``hash()``, which is salted per process), so adding a
    behavior does not change the random streams of the others.
    """
    key = tuple(zlib.crc32(k.encode("utf-8")) for k in keys)
    ss = np.random.SeedSequence(entropy=seed & 0xFFFFFFFFFFFFFFFF, spawn_key=key)
    return int(ss.generate_state(1, dtype=np.uint32)[0])


class Behavior(ABC, Generic[SpecT]):
    """Base class of built-in and plug-in behaviors.

    A plug-in subclass sets ``Spec`` to its pydantic spec model (with a ``type: Literal[...]``
    field) and implements :meth:`step`. ``depends_on`` names behaviors whose response of the
    same step this one reads (through :meth:`bind`); the layer computes those first.
    """

    Spec: ClassVar[type[BaseModel]]

    def __init__(self, name: str, spec: SpecT, profile: VehicleProfile, seed: int = 0) -> None:
        self.name = name
        self.spec = spec
        self.profile = profile
        self.seed = seed
        self.dofs: tuple[str, ...] = tuple(profile.dofs)
        self.n_dofs = len(self.dofs)
        self.index: dict[str, int] = {d: i for i, d in enumerate(self.dofs)}
        self._peers: Mapping[str, Response] = {}

    @property
    def type(self) -> str:
        """The YAML ``type`` of the spec."""
        return str(getattr(self.spec, "type", type(self).__name__))

    @property
    def depends_on(self) -> tuple[str, ...]:
        return ()

    @property
    def done(self) -> bool:
        """Whether it has finished what it was given, as of its last step (a task ends on
        it with ``done``; only behaviors whose spec ``finishes`` ever are)."""
        return False

    def bind(self, responses: Mapping[str, Response]) -> None:
        """Give read access to the step's responses (the layer's live mapping)."""
        self._peers = responses

    def reset(self) -> None:
        """Forget per-run state (timers, held positions, previous samples); not learned weights."""

    @abstractmethod
    def step(self, obs: Observation) -> Response:
        """This step's response."""

    def feedback(self, executed: FloatArray) -> None:
        """The coordinated action executed after this step (learned behaviors use it)."""

    def action(self, components: DofValues) -> FloatArray:
        """An action vector over the vehicle's DOFs; DOFs it does not control are dropped."""
        v = np.zeros(self.n_dofs)
        for dof, value in components.items():
            i = self.index.get(dof)
            if i is not None:
                v[i] = value
        return v

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r})"
