"""What a learned DOF asks of its learner: SONQL, or an agent outside missionkit.

:class:`~missionkit.behaviors.learned.LearnedDof` holds one learner per DOF and calls it
once a step (``observe`` the closed transition, ``learn``, then ``act_info`` for the next
action). :class:`~missionkit.learning.sonql.SONQL` is the papers' learner; the gymnasium
environment (:mod:`missionkit.envs`) puts an outside agent (a Stable-Baselines3 DQN, say)
in its place behind the same calls, so the mission, the loop and the measures stay the same.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

from numpy.typing import ArrayLike

if TYPE_CHECKING:
    from collections.abc import Callable

    from missionkit.learning.sonql import SONQLSettings


class Learner(Protocol):
    """The calls a learned DOF makes of its learner (SONQL's own, structurally)."""

    settings: SONQLSettings
    #: samples observed so far
    iterations: int
    diverged: bool
    divergence_reason: str
    #: after how many learning iterations the DOF met the papers' convergence measure (the
    #: summary's ``iterations_to_converge``), in this run or the run its checkpoint comes
    #: from (None: not yet); kept in the checkpoint
    converged_at: int | None
    background_error: BaseException | None

    def act_info(self, state: ArrayLike, greedy: bool = False) -> tuple[float, bool]:
        """The action for ``state`` and whether it was an exploratory one."""
        ...

    def observe(self, s: ArrayLike, a: float, r: float, s_next: ArrayLike) -> int:
        """The sample ``(s_t, a_t, r_{t+1}, s_{t+1})``, ``a`` the executed action."""
        ...

    def learn(self, updates: int | None = None) -> int:
        """This step's learning (SONQL: its database sweeps); how many it ran."""
        ...

    @property
    def background_running(self) -> bool: ...

    def start_background(
        self,
        idle_sleep: float = 0.002,
        pause: float = 0.0,
        gate: Callable[[], bool] | None = None,
    ) -> None: ...

    def stop_background(self, timeout: float | None = 10.0) -> None: ...

    def save(self, path: str | os.PathLike[str]) -> Path | None:
        """Its checkpoint at ``path`` (atomic), or None for a learner that keeps none."""
        ...
