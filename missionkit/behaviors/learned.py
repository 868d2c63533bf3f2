"""The learned behavior (``type: sonql``): one SONQL learner per DOF (REFERENCE §3).

Learning protocol, per step and per DOF (the runner calls ``step`` then ``feedback``):

1. ``step(obs)`` reads the state ``s_{t+1}`` and the reward ``r_{t+1}`` from the readings.
   If the activation rule held both now and at the previous step (the state is
   meaningless while the target is unseen), the transition is valid: ``reward`` is set and,
   in ``learning`` and ``adapting`` modes, ``observe(s_t, a_t, r_{t+1}, s_{t+1})`` and
   ``learn()`` run, where ``a_t`` is the action executed after the previous step (fed back,
   not proposed: Q-learning is off-policy, so the DOF learns while other behaviors control).
   If the rule held at the previous step but not now (the target was lost) and the reward
   spec has a ``lost`` reward, the sample is ``(s_t, a_t, lost, s_t)``: without it, an
   action that pushes the target out of view has no consequence the learner could see.
   Then it proposes an action: epsilon-greedy (``learning``), greedy (``adapting``,
   ``greedy``) or 0 (``idle``).
2. ``feedback(executed)`` stores the executed component of each DOF as ``a_t``. Without a
   feedback (the behavior was not coordinated) the next step observes nothing.

In the deterministic mode the database is swept at the steps that add a sample, the
stand-in for the papers' learning thread (001 §3.4), which goes on using the CPU while the
target is out of view too; with ``--realtime`` a learning thread sweeps on its own clock,
the target seen or not.

Importing this module does not import torch: the learners are built on construction.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections import deque
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, get_args

import numpy as np

from missionkit.behaviors.base import (
    Behavior,
    FloatArray,
    Observation,
    derive_seed,
    rule_activation,
    target_seen,
)
from missionkit.coordination import Response
from missionkit.mission import models
from missionkit.mission.models import DofMode
from missionkit.mission.profile import VehicleProfile

if TYPE_CHECKING:
    from missionkit.learning.learner import Learner
    from missionkit.learning.sonql import SONQLSettings

__all__ = [
    "MODES",
    "REWARD_WINDOW",
    "DofMode",
    "LearnedBehavior",
    "LearnedDof",
    "RewardFunction",
    "RewardWindow",
]

#: What a learned DOF does in a task: learn from epsilon-greedy actions (``learning``), keep
#: learning from its greedy actions (``adapting``), act greedily from frozen weights
#: (``greedy``), or output nothing (``idle``).
MODES: tuple[DofMode, ...] = get_args(DofMode)
#: The modes in which a DOF observes its samples and sweeps its database.
LEARNING_MODES: frozenset[DofMode] = frozenset({"learning", "adapting"})
#: Rewards the rolling mean runs over (the papers' Fig. 17/12 measure).
REWARD_WINDOW = models.CONVERGENCE_WINDOW
#: Deterministic-mode sweeps per second of behavior period when a DOF sets none: the
#: learner's 10 a step at URIS's 0.3 s. The papers' learning thread has the CPU a period
#: leaves, so a longer period gets proportionally more (ODIN's 0.8 s: 27).
SWEEPS_PER_SECOND = 10 / 0.3


Readings = Mapping[str, float]


def _interval(region: models.IntervalRegion) -> Callable[[Readings], bool]:
    var, (lo, hi) = region.variable, region.interval
    return lambda readings: lo < readings[var] < hi


def _circle(region: models.CircleRegion) -> Callable[[Readings], bool]:
    names, center, r2 = tuple(region.variables), tuple(region.center), region.radius**2
    if len(center) != len(names):
        raise ValueError(f"circle region: {len(names)} variable(s) but a center of {len(center)}")
    pairs = tuple(zip(names, center, strict=True))
    return lambda readings: sum((readings[n] - c) ** 2 for n, c in pairs) < r2


class RewardWindow:
    """The last ``window`` rewards of a DOF and their mean, the papers' Fig. 17/12 measure:
    one piece of code for the display's mean20, adapting's bar and the convergence rule, so
    that they never disagree at a threshold."""

    __slots__ = ("_values", "mean", "window")

    def __init__(self, window: int) -> None:
        self.window = window
        self._values: deque[float] = deque(maxlen=window)
        #: NaN until a reward comes; kept up to date by :meth:`push` (a plain attribute: a
        #: learning thread reading it sees one value or the next, never a half-made one).
        self.mean = math.nan

    def push(self, r: float) -> None:
        self._values.append(r)
        # fsum: exactly rounded, the same whatever order the window is summed in
        self.mean = math.fsum(self._values) / len(self._values)

    def __len__(self) -> int:
        return len(self._values)

    @property
    def full(self) -> bool:
        return len(self._values) == self.window

    def reached(self, threshold: float) -> bool:
        """Full, and its mean at or above ``threshold``: the convergence rule."""
        return self.full and self.mean >= threshold


class RewardFunction:
    """Reward regions of a DOF: the first matching region wins, else ``default``.

    Interval: ``lo < readings[variable] < hi``. Circle: the point of ``variables`` lies
    strictly within ``radius`` of ``center`` (Euclidean).
    """

    def __init__(self, spec: models.RewardSpec) -> None:
        self._regions = [
            (
                _interval(r) if isinstance(r, models.IntervalRegion) else _circle(r),
                float(r.reward),
            )
            for r in spec.regions
        ]
        self.default = float(spec.default)

    def __call__(self, readings: Readings) -> float:
        for matches, reward in self._regions:
            if matches(readings):
                return reward
        return self.default


def sweeps_per_step(spec: models.SonqlDof, period: float) -> int:
    """The DOF's own ``sweeps_per_step``, else :data:`SWEEPS_PER_SECOND` over ``period``
    (one with per-sample updates: each is as many steps as the database has samples)."""
    if spec.sonql.sweeps_per_step is not None:
        return spec.sonql.sweeps_per_step
    if spec.sonql.update == "per_sample":
        return 1
    return max(1, round(SWEEPS_PER_SECOND * period))


def learner_settings(spec: models.SonqlDof, seed: int, period: float) -> SONQLSettings:
    """A DOF's learner settings from its spec and the vehicle's behavior period (imports
    the learner's module, and with it torch, on first use). The state's names go with
    them, so that a checkpoint says which inputs its network was trained on."""
    from missionkit.learning.sonql import SONQLSettings

    s = spec.sonql
    return SONQLSettings(
        state_dim=len(spec.state),
        state=tuple(spec.state),
        action_range=(spec.action.range[0], spec.action.range[1]),
        action_resolution=spec.action.resolution,
        alpha=s.alpha,
        gamma=s.gamma,
        epsilon=s.epsilon,
        hidden=tuple(s.hidden),
        database_size=s.database.size,
        density=s.database.density,
        seed=seed,
        sweeps_per_step=sweeps_per_step(spec, period),
        update=s.update,
    )


class LearnedDof:
    """One learned DOF: its learner, mode and the bookkeeping of the learning protocol.

    Read for telemetry after each step: ``state`` (NaN before the first step), ``reward``
    (None when the transition was not valid), ``proposed``, ``exploratory``, ``iterations``,
    ``mean_reward``, ``mode``, ``epsilon``.
    """

    def __init__(
        self,
        behavior: str,
        dof: str,
        spec: models.SonqlDof,
        seed: int,
        period: float,
        vehicle: str | None = None,
    ) -> None:
        from missionkit.learning.sonql import SONQL

        #: the vehicle it learns on (its checkpoints say so); ``weights_note``: what
        #: :meth:`load_weights` found amiss (a checkpoint of another vehicle's), or None
        self.vehicle = vehicle
        self.weights_note: str | None = None

        self.behavior = behavior
        self.dof = dof
        self.ref = f"{behavior}.{dof}"
        self.spec = spec
        self.state_vars: tuple[str, ...] = tuple(spec.state)
        # A camera frame without the target reads 0 for it (the sensors' convention): no
        # state then, whatever the activation rule says.
        self._needs_target = spec.reads_target()
        self.reward_fn = RewardFunction(spec.reward)
        self.settings = learner_settings(spec, seed, period)
        self._learner: Learner = SONQL(self.settings, vehicle=vehicle)
        self._adapt_below = spec.sonql.adapt_below
        self._lost = spec.reward.lost
        self._mode: DofMode = "greedy"
        self.reset()

    def reset(self) -> None:
        """Forget the previous sample and the reward history (not the learner)."""
        self.state: FloatArray = np.full(len(self.state_vars), math.nan)
        self.valid = False
        self.reward: float | None = None
        self.proposed = 0.0
        self.exploratory = False
        self.executed: float | None = None
        self.rewards = RewardWindow(REWARD_WINDOW)

    # ------------------------------------------------------------------ mode, learner
    @property
    def mode(self) -> DofMode:
        return self._mode

    @mode.setter
    def mode(self, mode: DofMode) -> None:
        if mode not in MODES:
            raise ValueError(f"{self.ref}: unknown mode '{mode}' (one of {', '.join(MODES)})")
        self._mode = mode

    @property
    def learner(self) -> Learner:
        """Its SONQL learner, or whatever took its place (:mod:`missionkit.envs`'s agent)."""
        return self._learner

    @learner.setter
    def learner(self, learner: Learner) -> None:
        dim = learner.settings.state_dim
        if dim != len(self.state_vars):
            raise ValueError(
                f"{self.ref}: learner has a state of {dim} variable(s), the DOF has "
                f"{len(self.state_vars)} ({', '.join(self.state_vars)})"
            )
        self._learner = learner

    def relearn(self, seed: int) -> None:
        """Start learning over: fresh weights (from ``seed``) and an empty database, the
        DOF's own settings otherwise. Not while its learner runs in the background."""
        from missionkit.learning.sonql import SONQL

        self.settings = dataclasses.replace(self.settings, seed=seed)
        self._learner = SONQL(self.settings, vehicle=self.vehicle)
        self.reset()

    def load_weights(self, path: str | os.PathLike[str]) -> None:
        """Replace the learner by a checkpoint written by ``SONQL.save``: its weights,
        samples and counters under this DOF's settings (ValueError if its network does not
        fit them)."""
        from missionkit.learning.sonql import SONQL

        try:
            learner = SONQL.load(path, self.settings)
        except ValueError as e:
            raise ValueError(f"{self.ref}: {e}") from e
        came = learner.vehicle
        if came is not None and self.vehicle is not None and came != self.vehicle:
            self.weights_note = (
                f"{self.ref}: its checkpoint was learned on vehicle '{came}', and this run's "
                f"is '{self.vehicle}' (its samples and rewards are of the other's dynamics)"
            )
        learner.vehicle = self.vehicle  # what it learns from here on, on this vehicle
        self.learner = learner

    @property
    def seed(self) -> int:
        """The learner's seed (from the layer's seed and the behavior and DOF names)."""
        return self.settings.seed

    @property
    def epsilon(self) -> float:
        """The exploration rate of the ``learning`` mode."""
        return self._learner.settings.epsilon

    @property
    def iterations(self) -> int:
        """Samples its learner has observed: learning and adapting ones, lost-target ones
        included (the runner counts the papers' iterations, learning only, apart)."""
        return self._learner.iterations

    @property
    def mean_reward(self) -> float:
        """Mean of the last :data:`REWARD_WINDOW` rewards (of fewer early on; NaN if none)."""
        return self.rewards.mean

    # ------------------------------------------------------------------ protocol
    def step(self, readings: Mapping[str, float], holds: bool) -> float:
        """Close the previous transition (reward, learning), then propose this step's action."""
        values = [readings[v] for v in self.state_vars]
        s = np.array(values, dtype=np.float64)
        holds = holds and all(map(math.isfinite, values))
        if self._needs_target and holds:
            holds = target_seen(readings)
        self.reward = None
        if holds and self.valid:
            r = self.reward_fn(readings)
            self.reward = r
            self.rewards.push(r)
            self._learn(r, s)
        elif self.valid and self._lost is not None:
            self._learn(self._lost, self.state)  # lost after a_t: as if it stayed at s_t
        self.state, self.valid, self.executed = s, holds, None
        if not holds or self._mode == "idle":
            self.proposed, self.exploratory = 0.0, False
        else:
            self.proposed, self.exploratory = self._learner.act_info(
                s, greedy=self._mode != "learning"
            )
        return self.proposed

    def _learn(self, r: float, s_next: FloatArray) -> None:
        """Observe ``(s_t, a_t, r, s_next)`` and sweep, in the modes that learn."""
        if self._mode in LEARNING_MODES and self.executed is not None:
            self._learner.observe(self.state, self.executed, r, s_next)
            learner = self._learner
            # a learning thread sweeps for it, or crashed: then it learns no more
            threaded = learner.background_running or learner.background_error is not None
            if not threaded and self._sweeps_now():
                learner.learn()

    def start_background(self) -> None:
        """Learn in the learner's thread (realtime mode) as :meth:`step` would: only in
        the modes that learn, and adapting only while the rewards are below the bar."""
        if self._mode in LEARNING_MODES:
            self._learner.start_background(gate=self._sweeps_now)

    def stop_background(self) -> None:
        self._learner.stop_background()

    def _sweeps_now(self) -> bool:
        """Learning sweeps at every step; adapting while the rewards are below the bar."""
        below = self._adapt_below
        return self._mode == "learning" or below is None or self.mean_reward < below

    def feedback(self, executed: float) -> None:
        """The executed action of this DOF: the ``a_t`` of the next learning sample."""
        self.executed = float(executed)


class LearnedBehavior(Behavior[models.SonqlBehavior]):
    """A sonql behavior: one :class:`LearnedDof` per DOF, activation from its rule.

    Each DOF's learner is seeded from the layer seed and the behavior and DOF names
    (:func:`~missionkit.behaviors.base.derive_seed`). Modes start ``greedy``.
    """

    Spec = models.SonqlBehavior

    def __init__(
        self, name: str, spec: models.SonqlBehavior, profile: VehicleProfile, seed: int = 0
    ) -> None:
        super().__init__(name, spec, profile, seed)
        missing = [d for d in spec.dofs if d not in self.index]
        if missing:
            raise ValueError(
                f"behavior '{name}': DOF(s) {', '.join(missing)} not controlled by vehicle "
                f"'{profile.name}' (it controls {', '.join(self.dofs)})"
            )
        self.units: dict[str, LearnedDof] = {
            dof: LearnedDof(
                name,
                dof,
                dof_spec,
                derive_seed(seed, name, dof),
                profile.behavior_period,
                profile.name,
            )
            for dof, dof_spec in spec.dofs.items()
        }
        self._slots = [(self.index[d], u) for d, u in self.units.items()]

    def unit(self, dof: str) -> LearnedDof:
        try:
            return self.units[dof]
        except KeyError:
            raise KeyError(
                f"behavior '{self.name}' learns no DOF '{dof}' (it learns {', '.join(self.units)})"
            ) from None

    def reset(self) -> None:
        for u in self.units.values():
            u.reset()

    def step(self, obs: Observation) -> Response:
        a = rule_activation(self.spec.activation.when, obs.readings)
        v = np.zeros(self.n_dofs)
        for i, u in self._slots:
            v[i] = u.step(obs.readings, a > 0.0)
        return Response(a, v)

    def feedback(self, executed: FloatArray) -> None:
        for i, u in self._slots:
            u.feedback(executed[i])

    def set_mode(self, dof: str, mode: DofMode) -> None:
        """``unit(dof).mode = mode``, as :meth:`BehaviorLayer.set_mode` takes it."""
        self.unit(dof).mode = mode
