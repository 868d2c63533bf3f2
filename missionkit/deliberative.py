"""The deliberative layer: a task sequencer over the behavior-based layer (000 paper, Fig. 1).

Each task of a mission configures the behavior layer (which behaviors are active, in which
priority order, which learned DOFs learn) and is ended by its conditions. The sequencer is
pure bookkeeping: the runner feeds it what happened each behavior step and asks whether the
task is over and why.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal, NotRequired, TypedDict

from missionkit.behaviors.learned import RewardWindow
from missionkit.coordination import priority_for
from missionkit.mission.base import collision_text, plural
from missionkit.mission.models import (
    AllCond,
    CollisionCond,
    Condition,
    ConvergedCond,
    ConvergedSpec,
    DofMode,
    DoneCond,
    DurationCond,
    Mission,
    StepsCond,
    TargetLostCond,
    TargetMotion,
    TargetMotionEvent,
    TargetSeenCond,
    Task,
    TeleopCommand,
    TeleopEvent,
    WallDistanceCond,
    leaf_conditions,
)

TaskOutcome = Literal["success", "failure", "aborted", "interrupted"]


class Verdict(TypedDict):
    """One bar of a task's ``expect`` as a run measured it (the summary's ``tasks[i].expect``
    entries): ``measure`` names it as a sweep counts it (with the task's name added)."""

    measure: str
    bar: float
    value: float | None
    met: bool | None
    dof: NotRequired[str]  # a mean reward's DOF (a wall distance has none)


@dataclass
class StepFacts:
    """What the sequencer needs to know of one behavior step."""

    target_seen: bool
    new_collisions: int
    wall_distance: float
    rewards: dict[str, float | None]  # "behavior.dof" -> reward this step (None: no sample)
    #: of the task's ``watched`` behaviors, those that acted (activation > 0) this step
    acting: frozenset[str] = frozenset()
    #: of the task's ``finishing`` behaviors, those that are done (``Behavior.done``)
    done: frozenset[str] = frozenset()
    #: the boundary the hull touched this step, first ("wall", "floor", "surface"; a new
    #: contact or one that goes on), None if it touched none
    hit: str | None = None


def least_wall(min_wall: float, steps: int) -> float | None:
    """The least hull-to-wall distance as a summary says it (m, to the micrometre; None
    before a step; + 0.0: a hull on the wall reads 0.0, not -0.0)."""
    return round(min_wall, 6) + 0.0 if steps else None


def active_command(commands: Sequence[TeleopCommand], t: float) -> TeleopCommand | None:
    """The scripted operator command running at time ``t`` (on the commands' own clock)."""
    for cmd in commands:
        if cmd.at <= t < cmd.at + cmd.duration:
            return cmd
    return None


@dataclass
class TaskEnd:
    outcome: TaskOutcome
    reason: str


class ActiveTask:
    """One running task: its configuration and the state its end conditions look at."""

    def __init__(
        self, task: Task, mission: Mission, start_s: float, attempt: int = 1, restarts: int = 0
    ) -> None:
        self.task = task
        self.start_s = start_s
        #: 1 for the task's first run, 2 for its first retry, ...
        self.attempt = attempt
        #: how often the mission was restarted before this task began (``on_failure``)
        self.restarts = restarts
        self.steps = 0
        self.seen_streak = 0
        self.lost_streak = 0
        self.collisions = 0
        self.min_wall = math.inf  # the true hull-to-wall distance, after each step
        self.unseen_steps = 0  # steps that ended with the target out of view
        self.losses = 0  # times the target went out of view after a step that saw it
        #: Active behaviors, highest priority first (the HHCN tree of this task).
        self.priority: list[str] = priority_for(mission, task)
        self.modes: dict[str, DofMode] = {ref: task.dof_mode(ref) for ref in mission.learned_dofs()}
        #: The learned DOFs that act in this task (their behavior coordinated, not idle):
        #: those whose rewards say how the task went. A behavior stepped only for another's
        #: sake (the target following a recovery complements) earns rewards it did not act on.
        self.acting_dofs: frozenset[str] = frozenset(
            ref
            for ref, mode in self.modes.items()
            if mode != "idle" and ref.rsplit(".", 1)[0] in self.priority
        )
        self._reward_sums: dict[str, tuple[float, int]] = {}
        # id(condition) -> its full form and its own reward window (two conditions on one
        # DOF may use different windows).
        self._converged: dict[int, tuple[ConvergedSpec, RewardWindow]] = {}
        # id(condition) -> the behaviors above its DOF's in this task (unassisted ones only)
        self._above: dict[int, list[str]] = {}
        leaves = list(leaf_conditions([*task.until, *task.abort]))
        for cond in leaves:
            if isinstance(cond, ConvergedCond):
                conv = cond.spec
                self._converged[id(cond)] = (conv, RewardWindow(conv.window))
                behavior = conv.dof.split(".", 1)[0]
                if conv.unassisted and behavior in self.priority:
                    self._above[id(cond)] = self.priority[: self.priority.index(behavior)]
        #: The behaviors whose activity the end conditions look at (``StepFacts.acting``).
        self.watched: tuple[str, ...] = tuple(
            b for b in self.priority if any(b in above for above in self._above.values())
        )
        #: The behaviors whose ``done`` the end conditions look at (``StepFacts.done``).
        self.finishing: tuple[str, ...] = tuple(
            dict.fromkeys(c.done for c in leaves if isinstance(c, DoneCond))
        )
        self._teleop = [e.teleoperate for e in task.events if isinstance(e, TeleopEvent)]
        self._motions = sorted(
            ((e.at, e.target_motion) for e in task.events if isinstance(e, TargetMotionEvent)),
            key=lambda p: p[0],
        )

    @property
    def name(self) -> str:
        return self.task.name

    @property
    def label(self) -> str:
        """The name, with the mission's pass once it restarted and the attempt once the
        task can be retried."""
        notes = [f"pass {self.restarts + 1}"] if self.restarts else []
        if self.task.retries:
            notes.append(f"attempt {self.attempt} of {self.task.retries + 1}")
        return f"{self.task.name} ({', '.join(notes)})" if notes else self.task.name

    def elapsed(self, t: float) -> float:
        return t - self.start_s

    def teleop(self, t: float) -> TeleopCommand | None:
        """The scripted operator command active at sim time ``t`` (task-relative script)."""
        return active_command(self._teleop, self.elapsed(t))

    def due_motions(self, t: float) -> list[TargetMotion]:
        """Target-motion changes whose time has come (each returned once)."""
        if not self._motions:
            return []
        rel = self.elapsed(t)
        due = [m for at, m in self._motions if at <= rel]
        self._motions = [(at, m) for at, m in self._motions if at > rel]
        return due

    def record(self, facts: StepFacts) -> None:
        self.steps += 1
        self.collisions += facts.new_collisions
        self.min_wall = min(self.min_wall, facts.wall_distance)
        if facts.target_seen:
            self.seen_streak += 1
            self.lost_streak = 0
        else:
            self.unseen_steps += 1
            self.losses += self.seen_streak > 0
            self.lost_streak += 1
            self.seen_streak = 0
        for ref, r in facts.rewards.items():
            if r is None or ref not in self.acting_dofs:
                continue
            total, n = self._reward_sums.get(ref, (0.0, 0))
            self._reward_sums[ref] = (total + r, n + 1)
        for spec, window in self._converged.values():
            r = facts.rewards.get(spec.dof)
            if r is not None:
                window.push(r)

    def mean_rewards(self) -> dict[str, float]:
        """The mean reward over this task of each learned DOF that acts in it (and got one)."""
        return {ref: round(t / n, 4) for ref, (t, n) in self._reward_sums.items()}

    @property
    def least_wall(self) -> float | None:
        """The least hull-to-wall distance over the task's steps (:func:`least_wall`)."""
        return least_wall(self.min_wall, self.steps)

    def expectations(self, judged: bool = True) -> list[Verdict]:
        """Each of the task's ``expect`` bars with the value measured; ``met`` is None when
        the task was not ``judged`` (cut short by a signal or a crash: a bar over part of a
        task says nothing of it), else False when there was nothing to measure."""
        expect = self.task.expect
        if expect is None:
            return []

        means = self.mean_rewards()
        out = []
        for measure, bar, dof in expect.bars():
            value = self.least_wall if dof is None else means.get(dof)
            met = value is not None and (value > bar if dof is None else value >= bar)
            verdict = Verdict(measure=measure, bar=bar, value=value, met=met if judged else None)
            if dof is not None:
                verdict["dof"] = dof
            out.append(verdict)
        return out

    def holds(self, cond: Condition, t: float, facts: StepFacts) -> str | None:
        """Why ``cond`` holds now, or None."""
        if isinstance(cond, DurationCond):
            return f"ran {cond.duration:g} s" if self.elapsed(t) >= cond.duration - 1e-9 else None
        if isinstance(cond, StepsCond):
            return f"ran {plural(cond.steps, 'step')}" if self.steps >= cond.steps else None
        if isinstance(cond, ConvergedCond):
            spec, window = self._converged[id(cond)]
            if any(b in facts.acting for b in self._above.get(id(cond), ())):
                return None
            if window.reached(spec.threshold):
                return f"{spec.dof} converged: mean{spec.window} {window.mean:.2f}"
            return None
        if isinstance(cond, TargetSeenCond):
            return (
                f"target seen for {plural(cond.target_seen, 'step')}"
                if self.seen_streak >= cond.target_seen
                else None
            )
        if isinstance(cond, TargetLostCond):
            return (
                f"target lost for {plural(cond.target_lost, 'step')}"
                if self.lost_streak >= cond.target_lost
                else None
            )
        if isinstance(cond, DoneCond):
            return f"{cond.done} done" if cond.done in facts.done else None
        if isinstance(cond, AllCond):
            reasons = [self.holds(c, t, facts) for c in cond.all]
            return " and ".join(r for r in reasons if r) if all(reasons) else None
        if isinstance(cond, CollisionCond):
            return collision_text(facts.hit) if facts.hit is not None else None
        if isinstance(cond, WallDistanceCond):
            d = facts.wall_distance
            return (
                f"wall distance {d:.3f} m < {cond.wall_distance_below:g} m"
                if d < cond.wall_distance_below
                else None
            )
        raise TypeError(f"unknown condition {cond!r}")  # pragma: no cover - models are closed

    def check(self, t: float, facts: StepFacts) -> TaskEnd | None:
        """Abort conditions first, then success, then the timeout."""
        for cond in self.task.abort:
            why = self.holds(cond, t, facts)
            if why:
                return TaskEnd("aborted", why)
        for cond in self.task.until:
            why = self.holds(cond, t, facts)
            if why:
                return TaskEnd("success", why)
        timeout = self.task.timeout
        if timeout is not None and self.elapsed(t) >= timeout - 1e-9:
            return TaskEnd("failure", f"timeout after {timeout:g} s")
        return None

    def accepted(self, end: TaskEnd) -> TaskEnd:
        """``end``, or a failure when the task ended on its own but missed a bar its
        ``expect`` requires (a timeout or an abort is failure enough as it is)."""
        expect = self.task.expect
        if end.outcome != "success" or expect is None or not expect.required:
            return end
        missed = [v for v in self.expectations() if not v["met"]]
        if not missed:
            return end
        shown = ", ".join(
            f"{v['measure']} ({'nothing measured' if (x := v['value']) is None else f'{x:.3g}'})"
            for v in missed
        )
        return TaskEnd("failure", f"{end.reason}, but missed what it requires: {shown}")

    def retry(self, end: TaskEnd) -> bool:
        """Whether the task runs again after ending so: it failed and has retries left."""
        return end.outcome == "failure" and self.attempt <= self.task.retries

    def stops_mission(self, end: TaskEnd) -> bool:
        """Whether the mission ends with this (last) attempt's outcome."""
        return end.outcome != "success" and not (
            end.outcome == "failure" and self.task.on_failure == "continue"
        )

    def describe_end(self) -> str:
        """The task's end conditions, for display."""
        parts = [_describe(c) for c in self.task.until]
        if self.task.timeout is not None:
            parts.append(f"timeout {self.task.timeout:g} s")
        return " or ".join(parts) if parts else "-"


def _describe(cond: Condition) -> str:
    if isinstance(cond, AllCond):
        return "(" + " and ".join(_describe(c) for c in cond.all) + ")"
    if isinstance(cond, ConvergedCond):
        s = cond.spec
        return f"{s.dof} converged (mean{s.window} >= {s.threshold:g})"
    if isinstance(cond, CollisionCond):
        return "a collision"
    ((key, value),) = cond.model_dump().items()
    return f"{key} {value:g}" if isinstance(value, float) else f"{key} {value}"
