"""The mission runner: the hybrid architecture of the papers, one behavior step at a time.

In the fast mode (the default) ``run_mission`` is a pure function of (mission, seed):
every random number comes from generators seeded from it. ``realtime`` runs pace the steps
by the wall clock and learn in threads, so they are not repeatable. The loop in
:meth:`MissionRun._behavior_step` is the data path of the 000 paper's Fig. 1, top to bottom:
sensors -> behaviors -> coordinator -> low-level control -> vehicle -> world.
"""

from __future__ import annotations

import contextlib
import math
import threading
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np

from missionkit.behaviors.base import Observation, derive_seed, target_seen
from missionkit.behaviors.layer import BehaviorLayer
from missionkit.behaviors.learned import RewardWindow
from missionkit.coordination import Coordinator, Response, build_coordinator, compile_tree
from missionkit.deliberative import (
    ActiveTask,
    StepFacts,
    TaskEnd,
    active_command,
    least_wall,
)
from missionkit.learning.learner import Learner
from missionkit.mission.base import check_seed, is_real
from missionkit.mission.loader import LoadedMission, load_mission
from missionkit.mission.models import (
    CONVERGENCE_THRESHOLD,
    CONVERGENCE_WINDOW,
    AllCond,
    Condition,
    ConvergedCond,
    Mission,
    RestartFrom,
    Task,
    task_measure,
)
from missionkit.provenance import mission_code
from missionkit.sim.control import LowLevelControl
from missionkit.sim.sensors import Camera, Positioning
from missionkit.sim.target import TargetMover
from missionkit.sim.vehicle import SimulationDiverged, Vehicle
from missionkit.sim.world import TankGeometry, nearest
from missionkit.telemetry import Layout, RunDirectory

EXIT_CODES = {"success": 0, "failure": 1, "aborted": 1, "interrupted": 130}
#: Why a run that :meth:`MissionRun.request_stop` ended stopped, unless it says.
BY_A_SIGNAL = "interrupted by a signal"


@dataclass
class RunOptions:
    """How one run of a mission goes; checked here, so that a wrong value is said at once
    and not as a run that stops for no reason (paths may be given as strings)."""

    seed: int | None = None  # None: the mission's own seed
    out: str | Path | None = None  # None: no files (tests, sweeps that keep results in memory)
    realtime: bool = False
    weights: str | Path | None = None  # an earlier run directory (or its weights/ folder)
    max_sim_time: float | None = None  # a safety net for sweeps; None: the tasks decide
    #: ``out`` was made, empty, by the caller to claim its name (the CLI does: two runs
    #: started at once never share one); else the run makes it, refusing one that exists
    out_claimed: bool = False

    def __post_init__(self) -> None:
        if self.seed is not None:
            self.seed = check_seed(self.seed)
        for flag in ("realtime", "out_claimed"):  # "no" would be true
            if not isinstance(getattr(self, flag), bool | np.bool_):
                raise TypeError(f"{flag} must be True or False, got {getattr(self, flag)!r}")
        if self.out is not None:
            self.out = Path(self.out)
        if self.weights is not None:
            self.weights = Path(self.weights)
        cap = self.max_sim_time
        if cap is not None:
            if not (is_real(cap) and math.isfinite(cap) and cap >= 0):
                raise ValueError(f"max_sim_time {cap!r}: a time in seconds >= 0, or None")
            self.max_sim_time = float(cap)


@dataclass
class DofStatus:
    """What the display shows of one learned DOF."""

    mode: str
    mean_reward: float | None
    epsilon: float
    iterations: int
    converged_at: int | None


@dataclass
class RunStatus:
    """A snapshot of the run for the live display (cheap to build; built on demand)."""

    task: str
    task_end: str
    sim_time: float
    wall_time: float
    steps: int
    target_seen: bool
    wall_distance: float
    collisions: int
    dofs: dict[str, DofStatus]
    activations: dict[str, float]  # the task's behaviors, highest priority first
    action: dict[str, float]  # the coordinated action per DOF


@dataclass
class RunResult:
    summary: dict[str, Any]
    run_dir: Path | None

    @property
    def outcome(self) -> str:
        return str(self.summary["outcome"])

    @property
    def exit_code(self) -> int:
        return EXIT_CODES[self.outcome]


def default_run_dir(mission_name: str, root: Path = Path("runs")) -> Path:
    """A new, empty ``runs/<mission>-<timestamp>/`` (``-2``, ``-3``, ... after a name
    taken), made here: a name checked free and made later could be taken in between by
    another run started in the same second. OSError if ``root`` cannot be made."""
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    root.mkdir(parents=True, exist_ok=True)
    n = 1
    while True:
        path = root / (f"{mission_name}-{stamp}" + (f"-{n}" if n > 1 else ""))
        try:
            path.mkdir()  # the leaf alone: a FileExistsError is its name taken, nothing else
            return path
        except FileExistsError:
            n += 1


@dataclass
class _DofRecord:
    """Per learned DOF bookkeeping for the summary (independent of any one task).

    ``iterations`` counts SONQL iterations: learning samples assembled while the DOF
    learns (the target seen in both frames), as the papers count them, since the DOF last
    started over (a task's ``relearn``); ``adapting`` the samples of the tasks in which it
    adapts (kept apart: they are not the papers' learning period).
    """

    iterations: int = 0
    adapting: int = 0
    converged_at: int | None = None
    relearned: int = 0  # times a retry started it over (a task's ``relearn``)
    learning: RewardWindow = field(default_factory=lambda: RewardWindow(CONVERGENCE_WINDOW))
    #: the mean of its last 20 rewards when a task that stepped it ended (a later task
    #: that does not run its behavior starts its window empty)
    last_mean: float = math.nan
    background_error: str | None = None  # its learning thread's crash (realtime mode)
    #: each time its learner diverged (sim time, why): a relearn that starts it over clears
    #: the learner's own flag, and the summary must still say it happened
    divergences: list[tuple[float, str]] = field(default_factory=list)


_NOBODY: frozenset[str] = frozenset()


class WeightsError(ValueError):
    """``RunOptions.weights`` cannot start this mission's learned DOFs (missing, foreign,
    or a network that does not fit the mission's)."""


class MissionRun:
    """One run of a mission: the world, the behavior layer, the sequencer and the files."""

    def __init__(self, loaded: LoadedMission, options: RunOptions) -> None:
        self.loaded = loaded
        self.mission = m = loaded.mission
        self.profile = p = loaded.profile
        self.options = options
        self.seed = m.seed if options.seed is None else options.seed
        rng = np.random.SeedSequence(self.seed).spawn(4)
        world = m.world
        # The world and the vehicle (floor 2: the simulator knows nothing of behaviors).
        self.tank = TankGeometry(world.tank)
        self.vehicle = Vehicle(p, world.vehicle)
        self.target = TargetMover(world.target, self.tank, np.random.default_rng(rng[0]))
        self.camera: Camera | None = (
            Camera(p.sensors.camera, p.behavior_period, np.random.default_rng(rng[1]))
            if p.sensors.camera is not None
            else None
        )
        self.positioning = Positioning(p.sensors.positioning, np.random.default_rng(rng[2]))
        self.control = LowLevelControl(p, world.hold_depth)
        self.current = list(world.current)
        # The behavior-based layer (floor 3: the behaviors know nothing of the simulator).
        self.layer = BehaviorLayer(m, p, seed=int(rng[3].generate_state(1)[0]))
        self.dofs = list(p.dofs)
        self.vmax = np.array([p.max_velocity[d] for d in self.dofs])
        self.period = float(p.behavior_period)
        self.n_control = max(1, round(self.period / p.control_period))
        self.learned = self.layer.learned_dofs()  # ["behavior.dof", ...]
        self.records = {ref: _DofRecord() for ref in self.learned}
        #: DOFs whose checkpoint says they had converged, each with the learner loaded (a
        #: relearn replaces it, and with it what the checkpoint said)
        self.came_converged: dict[str, Learner] = {}
        if options.weights is not None:
            try:
                checkpoints = self.layer.load_weights(Path(options.weights))
            except (OSError, ValueError) as e:
                raise WeightsError(str(e)) from e
            for ref in checkpoints:
                learner = self.layer.unit(ref).learner
                if learner.converged_at is not None:
                    self.came_converged[ref] = learner
        #: what the checkpoints of ``--weights`` have amiss (another vehicle's), to be said
        self.weights_notes = [n for u in self.layer.units.values() if (n := u.weights_note)]
        # Run state.
        self.t = 0.0
        self.steps = 0
        self.collisions = 0
        self.last_wall = math.inf
        self.target_seen = False
        self.stop_requested = threading.Event()
        self._stop_reason = BY_A_SIGNAL
        self.wall_start = 0.0
        self.task: ActiveTask | None = None
        self.tasks_run: list[ActiveTask] = []  # every task started, the current one last
        self.coordinator: Coordinator | None = None
        self.task_results: list[dict[str, Any]] = []
        self.restarts = 0  # times a failed task sent the mission back (its on_failure)
        self.error: str | None = None  # what crashed the run ("Type: message"), if it did
        #: the summary of the run once it has ended, even if writing it failed (to be shown)
        self.final_summary: dict[str, Any] | None = None
        self._restarts: dict[int, int] = {}  # task index -> how often it did
        #: DOF -> (the task whose start relearns it, the restart that asked for it)
        self._pending_relearn: dict[str, tuple[int, int]] = {}
        self.dir: RunDirectory | None = None
        # Telemetry columns, laid out once (a row is built every step): every response
        # there is, the behaviors', every coordination node's (ids count from the root: a
        # task with fewer behaviors leaves the last ones empty; the task column says which
        # tree it was) and the coordinated one.
        spec = m.coordinator
        self.layout = Layout(
            dofs=self.dofs,
            camera=self.camera is not None,
            responders=[
                *m.priority,
                *(node.id for node in compile_tree(spec.type, m.priority, spec.k).nodes),
                "coordinated",
            ],
            learned={ref: len(self.layer.dof_state_names(ref)) for ref in self.learned},
        )
        self.columns = self.layout.columns
        self.last_action: Response | None = None  # the last coordinated response

    # ------------------------------------------------------------------ the loop

    def _observe(self) -> tuple[Observation, dict[str, float]]:
        """Sensors: camera frame and positioning, as the behaviors see them."""
        v = self.vehicle
        eta_m, nu_m = self.positioning.measure(v.eta, v.nu)
        readings: dict[str, float] = {}
        if self.camera is not None:
            readings.update(self.camera.observe(v.eta, self.target.position))
        readings.update(self.positioning.readings(eta_m, nu_m))
        # Repulsion sees the tank through the positioning system, noise and all.
        position = eta_m[:3].tolist()
        walls = self.tank.walls(position, v.hull_radius)
        readings["wall_distance"], nx, ny = nearest(walls)
        readings["surface_distance"] = float(eta_m[2]) - v.hull_radius
        readings["floor_distance"] = self.tank.depth - float(eta_m[2]) - v.hull_radius
        assert self.task is not None
        cmd = self.task.teleop(self.t) or active_command(self.mission.world.teleoperation, self.t)
        obs = Observation(
            t=self.t,
            readings=readings,
            eta=eta_m,
            nu=nu_m,
            wall_normal=np.array([nx, ny]),
            teleop=cmd.action if cmd is not None else None,
            dt=self.period,
            walls=walls,
        )
        return obs, readings

    def _behavior_step(self) -> tuple[StepFacts, list[object] | None]:
        """One behavior period: sensors -> behaviors -> coordinator -> control -> vehicle."""
        assert self.task is not None and self.coordinator is not None
        # 1. sensors
        obs, readings = self._observe()
        # 2. behaviors (learned DOFs also assemble their sample and learn here)
        responses = self.layer.step(obs)  # the task's behaviors (set at its start)
        # 3. coordinator (the HHCN tree of this task)
        final = self.last_action = self.coordinator.coordinate(responses)
        # learned DOFs learn from the executed, coordinated action (REFERENCE §3)
        self.layer.feedback(final.action)
        # 4. low-level control -> 5. vehicle -> 6. world, at the control period
        setpoint = final.action * self.vmax
        new_collisions, hit = 0, None
        dt = self.period / self.n_control
        for _ in range(self.n_control):
            eta_m, nu_m = self.positioning.measure(self.vehicle.eta, self.vehicle.nu)
            thrusts = self.control.step(setpoint, nu_m, eta_m)
            info = self.vehicle.step(thrusts, dt, self.tank, self.current)
            if info.boundary is not None:  # touching: a new contact, or one that goes on
                new_collisions += info.collisions
                hit = hit or info.boundary
            self.target.step(dt, self.vehicle.eta)
        self.t = round(self.t + self.period, 9)
        self.steps += 1
        self.collisions += new_collisions
        # The safety record uses the true position, not the measured one.
        wall = self.tank.wall_distance(self.vehicle.eta[:3], self.vehicle.hull_radius)
        self.last_wall = wall
        seen = target_seen(readings)
        self.target_seen = seen
        rewards = self._rewards(self.task)
        watched = self.task.watched  # mostly empty: no condition looks at who acted
        acting = (
            frozenset(b for b in watched if responses[b].activation > 0.0) if watched else _NOBODY
        )
        finishing = self.task.finishing
        done = frozenset(b for b in finishing if self.layer[b].done) if finishing else _NOBODY
        facts = StepFacts(seen, new_collisions, wall, rewards, acting, done, hit)
        # 7. telemetry (only for a run directory to write it to)
        row = None if self.dir is None else self._row(obs, readings, responses, final, facts)
        return facts, row

    def _rewards(self, task: ActiveTask) -> dict[str, float | None]:
        """Each learned DOF's reward this step (None: no sample), counted in its record:
        the papers' iterations while it learns, apart while it adapts."""
        rewards: dict[str, float | None] = {}
        for ref in self.learned:
            r = rewards[ref] = self.layer.dof_reward(ref)
            if r is None:
                continue
            rec = self.records[ref]
            mode = task.modes.get(ref)
            if mode == "learning":
                rec.iterations += 1
                rec.learning.push(r)
            elif mode == "adapting":
                rec.adapting += 1
        return rewards

    def _row(
        self,
        obs: Observation,
        readings: dict[str, float],
        responses: Mapping[str, Response],
        final: Response,
        facts: StepFacts,
    ) -> list[object]:
        """This step's telemetry row, in :attr:`columns` order (None: no value this step)."""
        assert self.task is not None and self.coordinator is not None
        v = self.vehicle
        at = self.layout
        row: list[object] = [None] * len(self.columns)
        row[0], row[1] = self.t, self.task.name
        eta, nu, target = at.pose
        row[eta : eta + 4] = v.eta.tolist()
        row[nu : nu + 4] = v.nu.tolist()
        row[target : target + 3] = self.target.position.tolist()
        for i, key in at.camera:
            row[i] = readings.get(key)
        i = at.wall
        row[i], row[i + 1] = facts.wall_distance, self.collisions
        n = len(self.dofs)
        nodes = self.coordinator.node_outputs()
        for name, resp in [*responses.items(), *nodes, ("coordinated", final)]:
            i = at.responses[name]
            row[i] = resp.activation
            row[i + 1 : i + 1 + n] = resp.action.tolist()
        modes = self.task.modes
        for ref, i, k in at.learned:
            st = self.layer.dof_telemetry(ref)
            row[i : i + k] = st.state.tolist()
            row[i + k : i + k + 4] = (
                facts.rewards[ref],
                st.exploratory,
                st.mean_reward,
                modes.get(ref, "greedy"),
            )
        return row

    # ------------------------------------------------------------------ tasks

    def _start_task(self, index: int, attempt: int) -> ActiveTask:
        task = ActiveTask(self.mission.tasks[index], self.mission, self.t, attempt, self.restarts)
        self.task = task
        self.tasks_run.append(task)
        self.coordinator = build_coordinator(
            self.mission.coordinator, task.priority, len(self.dofs)
        )
        self.layer.set_active(task.priority)
        self.layer.set_modes(task.modes)
        self.layer.reset_episode()
        if self.options.realtime:
            self.layer.set_background(True)
        self._event("task_start", task=task.name, attempt=attempt, end=task.describe_end())
        return task

    def _end_task(self, task: ActiveTask, end: TaskEnd) -> None:
        if self.options.realtime:
            self.layer.set_background(False)
        result: dict[str, Any] = {
            "name": task.name,
            "attempt": task.attempt,
            "outcome": end.outcome,
            "reason": end.reason,
            "start_s": round(task.start_s, 6),
            "end_s": round(self.t, 6),
            "duration_s": round(self.t - task.start_s, 6),
            "steps": task.steps,
            "collisions": task.collisions,
            "min_wall_distance_m": task.least_wall,
        }
        if self.camera is not None:  # the learned DOFs' rewards count the frames that see it
            result["target_unseen_s"] = round(task.unseen_steps * self.period, 6)
            result["target_lost"] = task.losses
        means = task.mean_rewards()
        if means:
            result["mean_reward"] = means
        # a task cut short by a signal or a crash is not judged by what it expects
        expected = task.expectations(judged=end.outcome != "interrupted" and self.error is None)
        if expected:
            result["expect"] = expected
        self.task_results.append(result)
        if self.dir is not None:  # what was learned is kept as it goes, not only at the end
            self.layer.save_weights(self.dir.weights_dir)
        for ref, rec in self.records.items():
            mean = self._acting_mean(ref, task)
            if not math.isnan(mean):
                rec.last_mean = mean
        seen = {k: result[k] for k in ("target_unseen_s", "target_lost") if k in result}
        self._event(
            "task_end",
            task=task.name,
            attempt=task.attempt,
            outcome=end.outcome,
            reason=end.reason,
            **seen,
        )

    def _relearn(self, refs: Iterable[str], tag: str, **why: int) -> None:
        """The DOFs ``refs`` start over (a retry of a task that says ``relearn``, or a
        restart), each from weights seeded by the run's seed, its name and ``tag`` (the same
        run again gives the same weights); ``why`` goes into each one's event."""
        for ref in refs:
            self.layer.unit(ref).relearn(derive_seed(self.seed, ref, tag))
            rec = self.records[ref]
            # what it learned and converged to so far was another learner's
            rec.learning = RewardWindow(rec.learning.window)
            rec.iterations, rec.converged_at = 0, None
            rec.relearned += 1
            self._event("relearn", dof=ref, **why)

    def _restart(self, index: int, end: TaskEnd) -> int | None:
        """Where the mission goes on after ``tasks[index]`` failed on every attempt, when
        its ``on_failure`` restarts from an earlier task and may still: that task's index.
        Each DOF of the tasks from there to here that say ``relearn`` starts over when the
        first of them to learn it starts (not before: a task between may still act on it).
        None otherwise."""
        spec = self.mission.tasks[index]
        back = spec.on_failure
        if (
            end.outcome != "failure"
            or not isinstance(back, RestartFrom)
            or self._restarts.get(index, 0) >= back.times
        ):
            return None
        self._restarts[index] = self._restarts.get(index, 0) + 1
        self.restarts += 1
        to = next(i for i, t in enumerate(self.mission.tasks) if t.name == back.restart_from)
        self.task_results[-1]["restart_from"] = back.restart_from
        self._event(
            "restart",
            task=spec.name,
            to=back.restart_from,
            time=self._restarts[index],
            of=back.times,
        )
        first: dict[str, int] = {}  # each DOF relearned by the first task that learns it
        for i in range(to, index + 1):
            if self.mission.tasks[i].relearn:
                for ref in self.mission.tasks[i].learn:
                    first.setdefault(ref, i)
        self._pending_relearn |= {ref: (i, self.restarts) for ref, i in first.items()}
        return to

    def _relearn_after_restart(self, index: int) -> None:
        """Before the first attempt of ``tasks[index]``: the DOFs a restart left for it to
        start over (:meth:`_restart`)."""
        due = [(ref, n) for ref, (i, n) in self._pending_relearn.items() if i == index]
        for ref, n in due:
            del self._pending_relearn[ref]
            self._relearn([ref], f"restart {n}", restart=n)

    def _event(self, kind: str, **fields: Any) -> None:
        if self.dir is not None:
            self.dir.event(self.t, kind, **fields)

    # ------------------------------------------------------------------ public

    def status(self) -> RunStatus:
        dofs: dict[str, DofStatus] = {}
        for ref in self.learned:
            st = self.layer.dof_telemetry(ref)
            mode = self.task.modes.get(ref, "greedy") if self.task else "greedy"
            rec = self.records[ref]
            dofs[ref] = DofStatus(
                mode,
                st.mean_reward,
                st.epsilon if mode == "learning" else 0.0,
                rec.iterations,
                rec.converged_at,
            )
        responses = self.layer.responses
        priority = self.task.priority if self.task else []
        activations = {b: responses[b].activation for b in priority if b in responses}
        last = self.last_action
        action = {} if last is None else dict(zip(self.dofs, last.action.tolist(), strict=True))
        return RunStatus(
            task=self.task.label if self.task else "-",
            task_end=self.task.describe_end() if self.task else "-",
            sim_time=self.t,
            wall_time=time.perf_counter() - self.wall_start,
            steps=self.steps,
            target_seen=self.target_seen,
            wall_distance=self.last_wall,
            collisions=self.collisions,
            dofs=dofs,
            activations=activations,
            action=action,
        )

    @property
    def min_wall(self) -> float:
        """The least true hull-to-wall distance so far (the tasks keep their own)."""
        return min((task.min_wall for task in self.tasks_run), default=math.inf)

    def request_stop(self, reason: str = BY_A_SIGNAL) -> None:
        """Ask the run to end after the current step, its task ``interrupted`` for
        ``reason`` (signal handlers call this; so does a gymnasium environment closed)."""
        self._stop_reason = reason
        self.stop_requested.set()

    def run(self, on_step: Callable[[MissionRun], None] | None = None) -> RunResult:
        """Run the mission's tasks to the end (or a stop request) and return the result.
        ``on_step`` is called after every step and once more as each task ends (so that a
        display shows how it ended): count steps by :attr:`steps`, not by the calls."""
        out = self.options.out
        if out is not None:
            inputs = self.loaded.run_files(self.seed)
            self.dir = RunDirectory.create(
                Path(out), self.columns, inputs, self.options.out_claimed
            )
        self.wall_start = time.perf_counter()
        outcome = "success"
        try:
            index = 0
            while index < len(self.mission.tasks):
                task, end, back = self._attempts(index, on_step)
                if back is not None:
                    index = back
                elif task.stops_mission(end):
                    outcome = end.outcome
                    break
                else:
                    index += 1
        except BaseException as e:  # a crashed run must not leave a "success" summary
            outcome = "interrupted" if isinstance(e, KeyboardInterrupt) else "failure"
            if not isinstance(e, KeyboardInterrupt):
                notes = "".join(f" ({n})" for n in getattr(e, "__notes__", ()))
                self.error = f"{type(e).__name__}: {e}{notes}"
            self._end_open_task(e)
            raise
        finally:
            self.layer.set_background(False)
            summary = self.final_summary = self.summary(outcome)
            if self.dir is not None:
                # each file is written even if one before it fails (a full disk loses the
                # weights, not the summary); the first error is the one raised
                with contextlib.ExitStack() as files:
                    files.callback(self.dir.close)
                    files.callback(self.dir.summary, summary)
                    self.layer.save_weights(self.dir.weights_dir)
        return RunResult(summary, None if out is None else Path(out))

    def _attempts(
        self, index: int, on_step: Callable[[MissionRun], None] | None
    ) -> tuple[ActiveTask, TaskEnd, int | None]:
        """``tasks[index]`` run until it does not fail or has no retries left: its last
        attempt, how that ended, and the task a restart goes back to (None: none)."""
        spec = self.mission.tasks[index]
        attempt = 0
        while True:
            attempt += 1
            if attempt == 1:
                self._relearn_after_restart(index)
            elif spec.relearn:
                # a pass after a restart draws other weights than the first's retry
                again = f"restart {self.restarts} " if self.restarts else ""
                self._relearn(spec.learn, f"{again}attempt {attempt}", attempt=attempt)
            task = self._start_task(index, attempt)
            skipped = self._skipped(task.task)
            end = (
                TaskEnd("success", skipped)
                if skipped
                else task.accepted(self._run_task(task, on_step))
            )
            self._end_task(task, end)
            retry = task.retry(end)
            back = None if retry else self._restart(index, end)
            if on_step is not None:
                on_step(self)  # the display sees how the task ended, and what comes next
            if not retry:
                return task, end, back

    def _end_open_task(self, error: BaseException) -> None:
        """The task a crash (or Ctrl-C outside the CLI's handlers) stopped midway, ended in
        the record with why, as a signal's interruption is; a crash between tasks is an
        event of its own."""
        # recording it must not hide the error itself (the events file may be what failed)
        with contextlib.suppress(Exception):
            if self.task is not None and len(self.task_results) < len(self.tasks_run):
                if isinstance(error, KeyboardInterrupt):
                    self._end_task(self.task, TaskEnd("interrupted", "interrupted"))
                else:
                    self._end_task(self.task, TaskEnd("failure", f"the run crashed: {self.error}"))
            elif not isinstance(error, KeyboardInterrupt):
                self._event("crash", error=self.error)

    def _run_task(self, task: ActiveTask, on_step: Callable[[MissionRun], None] | None) -> TaskEnd:
        for motion in task.due_motions(self.t):
            self.target.set_motion(motion)
        while True:
            if self.stop_requested.is_set():
                return TaskEnd("interrupted", self._stop_reason)
            cap = self.options.max_sim_time
            if cap is not None and self.t >= cap:
                return TaskEnd("interrupted", f"stopped at the {cap:g} s cap on its simulated time")
            seen_before = self.target_seen
            try:
                facts, row = self._behavior_step()
            except SimulationDiverged as e:
                return TaskEnd("aborted", f"the simulation diverged: {e}")
            task.record(facts)
            self._learning_events(task)
            if facts.target_seen != seen_before:
                self._event("target_found" if facts.target_seen else "target_lost")
            if facts.new_collisions:
                self._event(
                    "collision",
                    count=facts.new_collisions,
                    total=self.collisions,
                    boundary=facts.hit,
                )
            for ref in self.layer.newly_diverged():
                reason = self.layer.divergence_reason(ref) or ""
                self.records[ref].divergences.append((round(self.t, 6), reason))
                self._event("divergence", dof=ref, reason=reason)
            if self.options.realtime:
                self._learner_errors()
            if self.dir is not None and row is not None:
                self.dir.row(row)
            if on_step is not None:
                on_step(self)
            if self.options.realtime:
                self._pace()
            end = task.check(self.t, facts)
            for motion in task.due_motions(self.t):
                self.target.set_motion(motion)
            if end is not None:
                return end

    def _learning_events(self, task: ActiveTask) -> None:
        """The first time each learning DOF converges (in any task), as an event; its
        learner keeps the iteration, for a run from its checkpoint (:meth:`_skipped`)."""
        for ref in self.learned:
            rec = self.records[ref]
            if task.modes.get(ref) != "learning" or rec.converged_at is not None:
                continue
            if rec.learning.reached(CONVERGENCE_THRESHOLD):
                rec.converged_at = rec.iterations
                self.layer.unit(ref).learner.converged_at = rec.iterations  # as summarized
                self._event("converged", dof=ref, iterations=rec.iterations)

    def _skipped(self, task: Task) -> str | None:
        """Why a learning task is not run, or None: an end condition of it is the
        convergence of DOFs whose ``--weights`` checkpoint says they had converged (and no
        bar of its ``expect`` waits to be measured). Their learning has been done."""
        if not task.learn or task.expect is not None or not self.came_converged:
            return None

        def met(cond: Condition) -> list[str] | None:
            if isinstance(cond, ConvergedCond):
                ref = cond.spec.dof
                came = self.came_converged.get(ref)
                return [ref] if came is not None and came is self.layer.unit(ref).learner else None
            if isinstance(cond, AllCond):
                parts = [met(c) for c in cond.all]
                return [r for p in parts if p for r in p] if all(parts) else None
            return None

        for cond in task.until:
            refs = met(cond)
            if refs:
                said = ", ".join(
                    f"{r} (after {self.came_converged[r].converged_at} iterations)" for r in refs
                )
                return f"skipped: {said} had converged where its --weights come from"
        return None

    def _learner_errors(self) -> None:
        """A learning thread that crashed, once, as an event and in the summary: the DOF
        acts on from its last good weights, as on the vehicle, but learns no more."""
        for ref, rec in self.records.items():
            error = self.layer.unit(ref).learner.background_error
            if error is not None and rec.background_error is None:
                rec.background_error = f"{type(error).__name__}: {error}"
                self._event("learner_error", dof=ref, error=rec.background_error)

    def _pace(self) -> None:
        ahead = self.t - (time.perf_counter() - self.wall_start)
        if ahead > 0:
            time.sleep(ahead)

    def _acting_mean(self, ref: str, task: ActiveTask | None) -> float:
        """The mean of the DOF's last 20 rewards in ``task``, NaN if it did not act there
        (its behavior not run, or idle: the rewards of what others did are not its own)."""
        if task is None or task.modes.get(ref) == "idle":
            return math.nan
        return self.layer.dof_telemetry(ref).mean_reward

    def summary(self, outcome: str) -> dict[str, Any]:
        wall = time.perf_counter() - self.wall_start
        learning: dict[str, Any] = {}
        for ref in self.learned:
            rec = self.records[ref]
            final = self._acting_mean(ref, self.task)  # last 20 rewards, NaN if none
            if math.isnan(final):  # it did not act in the last task
                final = rec.last_mean
            learning[ref] = {
                "iterations_to_converge": rec.converged_at,
                "learning_iterations": rec.iterations,
                "adapting_iterations": rec.adapting,
                "relearned": rec.relearned,
                "final_mean_reward": None if math.isnan(final) else round(final, 4),
                "diverged": self.layer.divergence_reason(ref),
                "divergences": [{"t": t, "reason": why} for t, why in rec.divergences],
            }
            if rec.background_error is not None:
                learning[ref]["learner_error"] = rec.background_error
        return _summary_doc(
            self.mission,
            self.seed,
            outcome,
            self.period,
            sim_time=self.t,
            wall_time=wall,
            steps=self.steps,
            weights=self.options.weights,
            tasks=self.task_results,
            restarts=self.restarts,
            error=self.error,
            learning=learning,
            min_wall=self.min_wall,
            collisions=self.collisions,
        )


def _expects(mission: Mission) -> list[str]:
    """Every bar the mission's tasks expect, as a sweep names them: it counts them over the
    runs that reach each task, and holds a mission that declares none to 0.7 in its focus
    task."""
    return [
        task_measure(measure, t.name)
        for t in mission.tasks
        for measure, _, _ in (t.expect.bars() if t.expect else ())
    ]


def _summary_doc(
    mission: Mission,
    seed: int,
    outcome: str,
    period: float,
    *,
    sim_time: float = 0.0,
    wall_time: float = 0.0,
    steps: int = 0,
    weights: str | Path | None = None,
    tasks: list[dict[str, Any]] | None = None,
    restarts: int = 0,
    error: str | None = None,
    learning: dict[str, Any] | None = None,
    min_wall: float = math.inf,
    collisions: int = 0,
) -> dict[str, Any]:
    """A run's ``summary.json``, REFERENCE §5's fields and more, in one order for every run
    (one that ran, and one that could not be made)."""
    return {
        "mission": mission.name,
        "seed": seed,
        "outcome": outcome,
        "sim_time_s": round(sim_time, 6),
        "wall_time_s": round(wall_time, 6),
        "real_time_factor": round(sim_time / wall_time, 2) if wall_time > 0 else None,
        "steps": steps,
        "behavior_period_s": period,
        "weights": None if weights is None else str(weights),
        "tasks": [] if tasks is None else tasks,
        "expects": _expects(mission),
        "restarts": restarts,
        **({"error": error} if error is not None else {}),
        "learning": {} if learning is None else learning,
        "safety": {"min_wall_distance_m": least_wall(min_wall, steps), "collisions": collisions},
        "code": mission_code(mission.behaviors.values()),
    }


def unmade_summary(loaded: LoadedMission, seed: int, error: BaseException) -> dict[str, Any]:
    """The summary of a run that could not even be made (a behavior plug-in whose
    constructor raises, say): a failure with its error and nothing run, so that a sweep
    counts it and goes on."""
    why = f"the run could not be made: {type(error).__name__}: {error}"
    return _summary_doc(
        loaded.mission, seed, "failure", float(loaded.profile.behavior_period), error=why
    )


def load(path: str | Path, overrides: Sequence[str] = ()) -> LoadedMission:
    """The mission file as ``missionkit run`` loads it, installed behavior plug-ins
    included (:class:`~missionkit.mission.errors.MissionInvalid` if it is not valid)."""
    from missionkit.behaviors.registry import plugin_specs

    return load_mission(path, overrides, plugin_specs(strict=False))


def run_mission(loaded: LoadedMission | str | Path, options: RunOptions | None = None) -> RunResult:
    """Run a validated mission (or the mission file at a path, :func:`load`); a pure
    function of (mission, seed) but for wall times."""
    if isinstance(loaded, str | Path):
        loaded = load(loaded)
    elif not isinstance(loaded, LoadedMission):
        raise TypeError(f"a mission is a LoadedMission or a file's path, got {loaded!r}")
    if options is not None and not isinstance(options, RunOptions):
        raise TypeError(f"options must be RunOptions(...), got {type(options).__name__}")
    return MissionRun(loaded, options or RunOptions()).run()
