"""Shared building blocks of the mission language: strict base model, number types, problems."""

from __future__ import annotations

import difflib
import math
import numbers
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Annotated, Literal, TypeGuard

from annotated_types import Len
from pydantic import BaseModel, ConfigDict, Field

#: Degrees of freedom a behavior can command: surge, sway, heave (body velocities) and yaw rate.
Dof = Literal["x", "y", "z", "yaw"]
DOFS: tuple[Dof, ...] = ("x", "y", "z", "yaw")
#: What each DOF is called in messages (the order of a generalized force [X, Y, Z, N]).
DOF_NAMES = {"x": "surge", "y": "sway", "z": "heave", "yaw": "yaw"}

FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]
PosFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegFloat = Annotated[float, Field(ge=0, allow_inf_nan=False)]
PosInt = Annotated[int, Field(ge=1)]
#: A target's speed: a person moving it by hand, or a vehicle's pace; capped so that a
#: slip of the keyboard (1e17) is an error, not a run that never ends.
Speed = Annotated[float, Field(gt=0, le=10, allow_inf_nan=False)]
Vec2 = Annotated[list[FiniteFloat], Len(2, 2)]
Vec3 = Annotated[list[FiniteFloat], Len(3, 3)]
#: A tank's size (m), up to 10 km: past ~1e154 m its geometry's squares overflow a float.
Extent = Annotated[float, Field(gt=0, le=10_000, allow_inf_nan=False)]
#: A water current (m/s, per axis), up to 10 m/s, twice the fastest tidal streams.
Current = Annotated[list[Annotated[float, Field(ge=-10, le=10, allow_inf_nan=False)]], Len(3, 3)]
NAME_PATTERN = r"^[A-Za-z_][A-Za-z0-9_]*$"


def wrap_angle(a: float) -> float:
    """``a`` wrapped to [-pi, pi) (the behaviors' bearings, the vehicle's heading)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


Name = Annotated[str, Field(min_length=1, pattern=NAME_PATTERN)]


class StrictModel(BaseModel):
    """No unknown keys, no coercion ("fast" is not a number), no NaN or infinity."""

    model_config = ConfigDict(
        extra="forbid", strict=True, allow_inf_nan=False, frozen=True, validate_default=True
    )


#: Entry-point group through which other packages add behavior types (spec + class).
BEHAVIOR_ENTRY_POINTS = "missionkit.behaviors"

Path = tuple[str | int, ...]


@dataclass(frozen=True)
class Problem:
    """One thing wrong with a mission, at a dotted path into the document; a ``warning`` is
    legal but most likely not what was meant (the mission still runs)."""

    path: Path
    message: str
    warning: bool = False


def is_integer(value: object) -> TypeGuard[int]:
    """An integer, numpy's included (which act as ints); not a bool (True is no count)."""
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def is_real(value: object) -> TypeGuard[float]:
    """A real number, numpy's included (which act as floats); not a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def check_seed(seed: object) -> int:
    """``seed`` as an int, or ValueError: a run's seed is an integer >= 0 (numpy's too)."""
    if not is_integer(seed) or seed < 0:
        raise ValueError(f"seed {seed!r}: a seed is an integer >= 0")
    return int(seed)


def collision_text(boundary: str | None) -> str:
    """How a collision reads in a task's reason and on the display: the tank's surface, say,
    tells a vehicle too buoyant to dive from one that ran into the wall."""
    return f"collision with the tank's {boundary}" if boundary else "collision with the tank"


def plural(n: int, noun: str) -> str:
    """``n`` and ``noun``, an -s added unless ``n`` is 1: "1 seed", "2 seeds"."""
    return f"{n} {noun}{'s' * (n != 1)}"


def closest(name: str, candidates: Iterable[str]) -> str | None:
    """The candidate ``name`` is most likely a misspelling of, if any is close."""
    close = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.6)
    return close[0] if close else None


def did_you_mean(name: str, candidates: Iterable[str]) -> str:
    """A " (did you mean 'x'?)" suffix for a misspelt name, or ''."""
    close = closest(name, candidates)
    return f" (did you mean '{close}'?)" if close else ""
