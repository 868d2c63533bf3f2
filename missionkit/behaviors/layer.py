"""The behavior layer of a mission: its behaviors, built once, stepped in dependency order.

Per behavior step the runner calls :meth:`BehaviorLayer.step` (every active behavior's
response, by name), coordinates them, then :meth:`BehaviorLayer.feedback` with the executed
action so learned DOFs learn from what the vehicle actually did (REFERENCE §3).
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
from pydantic import BaseModel

from missionkit.behaviors.base import Behavior, FloatArray, Observation
from missionkit.behaviors.learned import DofMode, LearnedBehavior, LearnedDof
from missionkit.behaviors.registry import create
from missionkit.coordination import Response
from missionkit.mission import models
from missionkit.mission.base import did_you_mean
from missionkit.mission.profile import VehicleProfile

__all__ = ["BehaviorLayer", "dependency_order"]


def dependency_order(deps: Mapping[str, tuple[str, ...]]) -> tuple[str, ...]:
    """Names with each after the ones it depends on, else in the given order.

    ValueError for a dependency on an unknown name or a cycle.
    """
    for name, needs in deps.items():
        for d in needs:
            if d not in deps:
                raise ValueError(
                    f"behavior '{name}' depends on undeclared behavior '{d}'"
                    f"{did_you_mean(d, list(deps))}"
                )
    order: list[str] = []
    done: set[str] = set()

    def visit(name: str, path: tuple[str, ...]) -> None:
        if name in done:
            return
        if name in path:
            cycle = " -> ".join((*path[path.index(name) :], name))
            raise ValueError(f"behaviors depend on each other in a cycle: {cycle}")
        for d in deps[name]:
            visit(d, (*path, name))
        done.add(name)
        order.append(name)

    for name in deps:
        visit(name, ())
    return tuple(order)


def weights_dir(path: str | os.PathLike[str]) -> Path:
    """Where the checkpoints of a run directory (or of its ``weights/`` folder) are."""
    p = Path(path)
    return p / "weights" if (p / "weights").is_dir() else p


def checkpoint_refs(path: str | os.PathLike[str]) -> set[str]:
    """The learned DOFs (``behavior.dof``) that :meth:`BehaviorLayer.load_weights` of
    ``path`` can start from a checkpoint."""
    return {f.stem for f in weights_dir(path).glob("*.pt") if f.is_file()}


class BehaviorLayer:
    """Every behavior of a mission for one vehicle, plus the learned DOFs' controls.

    ``seed`` seeds every random stream (learners, stroll); the same seed gives the same
    run. Learned DOFs are addressed as ``"behavior.dof"`` (the tasks' DofRef); their
    checkpoints are ``<behavior>.<dof>.pt`` files in a weights folder.
    """

    def __init__(
        self,
        specs: Mapping[str, BaseModel] | models.Mission,
        profile: VehicleProfile,
        seed: int = 0,
    ) -> None:
        if isinstance(specs, models.Mission):
            specs = specs.behaviors
        self.profile = profile
        self.seed = seed
        self.n_dofs = len(profile.dofs)
        self.behaviors: dict[str, Behavior[Any]] = {
            name: create(name, spec, profile, seed) for name, spec in specs.items()
        }
        self.order = dependency_order({n: b.depends_on for n, b in self.behaviors.items()})
        self._responses: dict[str, Response] = {}
        self._view = MappingProxyType(self._responses)
        for b in self.behaviors.values():
            b.bind(self._view)
        self.units: dict[str, LearnedDof] = {
            u.ref: u
            for b in self.behaviors.values()
            if isinstance(b, LearnedBehavior)
            for u in b.units.values()
        }
        #: the learner whose divergence each DOF reported: a relearn's new one reports its own
        self._reported_divergence: dict[str, object] = {}
        self._run: tuple[Behavior[Any], ...] = ()
        self._active_key: tuple[str, ...] | None = None
        self.set_active(None)

    @classmethod
    def from_mission(
        cls, mission: models.Mission, profile: VehicleProfile, seed: int | None = None
    ) -> BehaviorLayer:
        """The layer of ``mission`` (seed: the mission's unless given)."""
        return cls(mission.behaviors, profile, mission.seed if seed is None else seed)

    # ------------------------------------------------------------------ access
    def __getitem__(self, name: str) -> Behavior[Any]:
        try:
            return self.behaviors[name]
        except KeyError:
            raise KeyError(
                f"no behavior '{name}'{did_you_mean(name, list(self.behaviors))}"
            ) from None

    def __iter__(self) -> Iterator[str]:
        return iter(self.behaviors)

    def __len__(self) -> int:
        return len(self.behaviors)

    @property
    def responses(self) -> Mapping[str, Response]:
        """The last step's responses by name (read-only, updated in place each step)."""
        return self._view

    def learned_dofs(self) -> list[str]:
        """Every learned DOF as ``"behavior.dof"``, in declaration order."""
        return list(self.units)

    def unit(self, ref: str) -> LearnedDof:
        """The learned DOF ``"behavior.dof"``: its learner, mode and telemetry."""
        try:
            return self.units[ref]
        except KeyError:
            raise KeyError(
                f"no learned DOF '{ref}'{did_you_mean(ref, list(self.units))}"
                f" (learned DOFs: {', '.join(self.units) or 'none'})"
            ) from None

    #: Telemetry of a learned DOF after a step: ``state``, ``reward``, ``exploratory``,
    #: ``mean_reward``, ``iterations``, ``mode``, ``epsilon`` (the live object).
    dof_telemetry = unit

    def dof_state_names(self, ref: str) -> tuple[str, ...]:
        return self.unit(ref).state_vars

    def dof_reward(self, ref: str) -> float | None:
        """The reward of the last step's transition (None: no valid sample this step)."""
        return self.unit(ref).reward

    def divergence_reason(self, ref: str) -> str | None:
        """Why the learner of ``ref`` stopped learning, None while it is fine."""
        learner = self.unit(ref).learner
        return learner.divergence_reason if learner.diverged else None

    def newly_diverged(self) -> list[str]:
        """Learned DOFs whose learner diverged since the last call (each learner reported
        once: one started over by a relearn is another)."""
        out = [
            ref
            for ref, u in self.units.items()
            if u.learner.diverged and self._reported_divergence.get(ref) is not u.learner
        ]
        self._reported_divergence |= {ref: self.units[ref].learner for ref in out}
        return out

    # ------------------------------------------------------------------ configuration
    def set_active(self, names: Iterable[str] | None) -> None:
        """Step only these behaviors (None: all) and those they depend on.

        A dependency outside the set is stepped for its response (a recovery reads its
        complement's activation) but is not meant to be coordinated.
        """
        key = None if names is None else tuple(names)
        if key is None:
            wanted = set(self.behaviors)
        else:
            wanted = set()
            stack = [self[n].name for n in key]
            while stack:
                n = stack.pop()
                if n not in wanted:
                    wanted.add(n)
                    stack.extend(self.behaviors[n].depends_on)
        self._active_key = key
        self._run = tuple(self.behaviors[n] for n in self.order if n in wanted)

    def set_mode(self, ref: str, mode: DofMode) -> None:
        """``learning`` / ``greedy`` / ``idle`` for the learned DOF ``ref``."""
        self.unit(ref).mode = mode

    def set_modes(self, modes: Mapping[str, DofMode]) -> None:
        for ref, mode in modes.items():
            self.set_mode(ref, mode)

    def set_background(self, on: bool, refs: Iterable[str] | None = None) -> None:
        """Start (or stop) the learning thread of each learned DOF that learns in its
        mode, for the realtime mode; ``step`` then leaves the sweeps to the threads.
        Idempotent."""
        for ref in self.units if refs is None else refs:
            unit = self.unit(ref)
            if on:
                unit.start_background()
            else:
                unit.stop_background()

    # ------------------------------------------------------------------ checkpoints
    def save_weights(self, directory: str | os.PathLike[str]) -> dict[str, Path]:
        """Checkpoint every learned DOF into ``directory`` (atomic writes); those written
        (an outside agent in a DOF's place keeps its own)."""
        d = Path(directory)
        saved = {ref: u.learner.save(d / f"{ref}.pt") for ref, u in self.units.items()}
        return {ref: path for ref, path in saved.items() if path is not None}

    def load_weights(self, path: str | os.PathLike[str]) -> list[str]:
        """Load the checkpoints of a run directory (or its ``weights/`` folder) into the
        learned DOFs that have one; return those. FileNotFoundError when none has one."""
        d = weights_dir(path)
        loaded = []
        for ref, u in self.units.items():
            f = d / f"{ref}.pt"
            if f.is_file():
                u.load_weights(f)
                loaded.append(ref)
        if self.units and not loaded:
            wanted = ", ".join(f"{ref}.pt" for ref in self.units)
            raise FileNotFoundError(f"{d}: no checkpoint of a learned DOF ({wanted})")
        return loaded

    # ------------------------------------------------------------------ the step
    def reset_episode(self) -> None:
        """Start over (a new run or task): every behavior resets, so no learning sample
        spans the boundary; learned weights and modes are kept."""
        self._responses.clear()
        for b in self.behaviors.values():
            b.reset()

    def step(self, obs: Observation, active: Iterable[str] | None = None) -> Mapping[str, Response]:
        """Every active behavior's response to ``obs``, computed in dependency order.

        ``active``: the behaviors to step (a task's priority; cached, so passing the same
        list each step costs nothing); None keeps the set of :meth:`set_active`.
        """
        if active is not None:
            key = tuple(active)
            if key != self._active_key:
                self.set_active(key)
        self._responses.clear()
        for b in self._run:
            try:
                self._responses[b.name] = b.step(obs)
            except Exception as e:  # a plug-in's bug, say: which behavior it was
                e.add_note(f"in the step of behavior '{b.name}' (type {b.type})")
                raise
        return self._view

    def feedback(self, executed: FloatArray) -> None:
        """The executed (coordinated) action of this step, to every behavior stepped."""
        v = np.asarray(executed, dtype=np.float64)
        if v.shape != (self.n_dofs,):
            raise ValueError(f"executed action must have {self.n_dofs} element(s), got {v.shape}")
        for b in self._run:
            b.feedback(v)
