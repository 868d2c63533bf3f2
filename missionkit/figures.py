"""Figures of a run, drawn as the papers draw theirs, from the run directory alone
(``telemetry.csv``, ``events.jsonl``, ``mission.yaml``, ``weights/``): a run on disk,
finished, interrupted or still going, can be drawn at any time, and drawing it again gives
the same figures.

- ``trajectory``: the vehicle's and the target's paths seen from above, in the tank (001
  Fig. 13);
- ``learning_<dof>``: a learned DOF's states, actions and rewards over the run (000 Figs.
  11-14 and 18-19, 002 Figs. 12-13), the behavior's action beside the coordinated action it
  learns from, and the behaviors' activations (000 Fig. 20);
- ``policy_<dof>``: the greedy action over the state at the end, from the checkpoint, with
  the database's samples (001 Fig. 11, 002 Figs. 9-10);
- ``convergence_<dof>``: the mean of the last 20 rewards over the learning iterations, of
  one run or of several and their average (001 Fig. 12, 000 Fig. 17: six trials).

matplotlib is imported by the functions that draw, so that the other commands start
without it.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from io import BytesIO
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from missionkit.atomic import write_atomic
from missionkit.mission.base import did_you_mean
from missionkit.mission.models import CONVERGENCE_THRESHOLD
from missionkit.mission.profile import TARGET_VARIABLES
from missionkit.telemetry import (
    dof_spec,
    lookup,
    read_json_lines,
    read_mission_data,
    read_telemetry,
    read_text,
    state_names,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    from missionkit.learning.sonql import SONQL

FloatArray = np.ndarray[Any, np.dtype[np.float64]]
IntArray = np.ndarray[Any, np.dtype[np.intp]]

#: Rewards the papers' convergence figures average over (001 Fig. 12: "the averaged
#: rewards over the last 20 iterations").
CURVE_WINDOW = 20

#: How much a run's depth must change for the trajectory to show it (m): URIS holds its
#: depth within centimetres, ODIN learning Z moves by metres.
DEPTH_VIEW = 0.25

#: Points per axis of the policy map's state grid.
POLICY_GRID = 81

_REWARD_COLORS = {1.0: "tab:green", 0.0: "gold"}  # other rewards: grey

#: What each format would stamp a file with that changes between two drawings.
_NO_DATES: dict[str, dict[str, None]] = {
    "png": {"Software": None},
    "svg": {"Date": None},
    "pdf": {"CreationDate": None},
}


#: The columns every figure reads; a learned DOF's too are :func:`_dof_columns`.
RUN_COLUMNS = ("t", "task", "x", "y", "z", "target_x", "target_y", "target_z")


class NotARun(ValueError):
    """A directory that holds no run of ``missionkit run`` to draw."""


class UnknownTask(ValueError):
    """A task to draw that the run did not run (a typo would draw empty axes)."""


class NothingToDraw(ValueError):
    """Runs that hold nothing the figures asked for can draw: said, rather than an empty
    directory and exit 0."""


class TaskSpan(NamedTuple):
    """A task's rows in the telemetry, ``start`` to ``stop`` (exclusive)."""

    name: str
    start: int
    stop: int


@dataclass
class RunData:
    """What the figures read from one run directory."""

    path: Path
    columns: dict[str, list[str]]
    mission: dict[str, Any]
    events: list[dict[str, Any]]
    seed: int | None
    #: the learned DOFs (``behavior.dof``), in the telemetry's order
    learned: list[str] = field(default_factory=list)

    @classmethod
    def read(cls, path: str | Path) -> RunData:
        """Read ``path``; NotARun if it has no telemetry (a sweep keeps summaries only)."""
        path = Path(path)
        csv_path = path / "telemetry.csv"
        if not csv_path.is_file():
            if (path / "report.json").exists() or (path / "summaries.jsonl").exists():
                raise NotARun(
                    f"{path}: a sweep that kept its runs' summaries only (`sweep --keep-runs` "
                    "keeps each run; the command its report gives replays one)"
                )
            what = "does not exist" if not path.exists() else "no telemetry.csv: not a run"
            raise NotARun(f"{path}: {what}")
        try:
            columns = read_telemetry(csv_path)
        except (OSError, UnicodeDecodeError, StopIteration) as e:
            raise NotARun(f"{csv_path}: cannot read: {e}") from None
        learned = [c.removesuffix(".mode") for c in columns if c.endswith(".mode")]
        needed = [*RUN_COLUMNS, *(c for ref in learned for c in _dof_columns(ref))]
        if missing := [c for c in needed if c not in columns]:
            raise NotARun(
                f"{csv_path}: not the telemetry of a run of missionkit (missing "
                f"{'column' if len(missing) == 1 else 'columns'}: {', '.join(missing)})"
            )
        return cls(
            path,
            columns,
            read_mission_data(path / "mission.yaml"),
            _events(path / "events.jsonl"),
            _seed(path / "summary.json"),
            learned,
        )

    def __len__(self) -> int:
        return len(self.columns["t"])

    def floats(self, name: str) -> FloatArray:
        """A numeric column; an empty cell (no value that step) is NaN."""
        return np.array([float(v) if v else math.nan for v in self.columns[name]])

    def series(self, name: str, rows: IntArray) -> FloatArray:
        """Column ``name`` at ``rows``, a NaN between two rows that do not follow each other
        (a task's passes, another task in between), so that a line breaks there."""
        return np.insert(self.floats(name)[rows], np.flatnonzero(np.diff(rows) != 1) + 1, np.nan)

    def behaviors(self) -> list[str]:
        """The behaviors whose responses the telemetry holds, highest priority first: the
        mission's ``priority`` (without it, every responder but the coordination nodes and
        the coordinated action)."""
        priority = self.mission.get("priority")
        if isinstance(priority, list):
            return [str(b) for b in priority if f"{b}.activation" in self.columns]
        responders = [
            c.removesuffix(".activation") for c in self.columns if c.endswith(".activation")
        ]
        return [r for r in responders if not r.startswith("hhcn.") and r != "coordinated"]

    def tasks(self) -> list[TaskSpan]:
        """The telemetry's runs of one task, in order (a retry or a restart is another)."""
        spans: list[TaskSpan] = []
        names = self.columns["task"]
        start = 0
        for i in range(1, len(names) + 1):
            if i == len(names) or names[i] != names[start]:
                spans.append(TaskSpan(names[start], start, i))
                start = i
        return spans

    def rows_of(self, task: str | None) -> IntArray:
        """Indices of the rows of ``task`` (all its attempts), or of every row."""
        names = self.columns["task"]
        return np.array(
            [i for i, n in enumerate(names) if task is None or n == task], dtype=np.intp
        )

    def state_names(self, ref: str) -> list[str]:
        """The names of ``ref``'s state variables, from the mission (``s0``, ... if not)."""
        size = sum(
            1 for c in self.columns if c.startswith(f"{ref}.s") and c[len(ref) + 2 :].isdigit()
        )
        return state_names(self.mission, ref, size)

    def reward_regions(self, ref: str) -> list[tuple[str, float, float, float]]:
        """``ref``'s interval regions as (variable, low, high, reward); circles are left out."""
        reward = dof_spec(self.mission, ref).get("reward")
        regions = reward.get("regions") if isinstance(reward, dict) else None
        out = []
        for r in regions if isinstance(regions, list) else []:
            try:
                lo, hi = (float(v) for v in r["interval"])
                out.append((str(r["variable"]), lo, hi, float(r["reward"])))
            except (KeyError, TypeError, ValueError):
                continue
        return out

    def label(self) -> str:
        return self.path.name if self.seed is None else f"seed {self.seed}"


def _dof_columns(ref: str) -> list[str]:
    """The columns the figures read of learned DOF ``ref`` (its first state variable at
    least; the others are counted)."""
    behavior, _, dof = ref.rpartition(".")
    return [
        f"{ref}.s0",
        *(f"{ref}.{k}" for k in ("reward", "explore", "mean20", "mode")),
        f"{behavior}.{dof}",
        f"coordinated.{dof}",
    ]


def sweep_runs(path: Path) -> list[Path] | None:
    """The run directories a sweep kept (``sweep --keep-runs``), in seed order; None if
    ``path`` is not such a sweep."""
    runs = path / "runs"
    if not (path / "summaries.jsonl").is_file() or not runs.is_dir():
        return None
    kept = [d for d in runs.iterdir() if d.name.startswith("seed-") and d.name[5:].isdigit()]
    return sorted(kept, key=lambda d: int(d.name[5:]))


def learning_curve(run: RunData, ref: str) -> FloatArray:
    """The mean of the last :data:`CURVE_WINDOW` rewards at each learning iteration of
    ``ref`` (a step it learned in and took a sample in, as the summary counts them), from
    its last start (a relearn starts a new learner, and the summary counts from there).
    Before the window is full the mean is of the rewards so far."""
    starts = [e["t"] for e in run.events if e.get("event") == "relearn" and e.get("dof") == ref]
    after = max(starts, default=-math.inf)
    t = run.floats("t")
    modes, rewards = run.columns[f"{ref}.mode"], run.columns[f"{ref}.reward"]
    picked = np.array(
        [
            float(r)
            for ti, m, r in zip(t, modes, rewards, strict=True)
            if m == "learning" and r and ti > after
        ]
    )
    if picked.size == 0:
        return picked
    sums = np.cumsum(picked)
    lagged = np.concatenate([np.zeros(CURVE_WINDOW), sums[:-CURVE_WINDOW]])[: sums.size]
    counts = np.minimum(np.arange(1, sums.size + 1), CURVE_WINDOW)
    result: FloatArray = (sums - lagged) / counts
    return result


def converged_at(curve: FloatArray) -> int | None:
    """The iteration (from 1) at which the full window first reaches the threshold, the
    papers' convergence (REFERENCE §3), or None."""
    full = curve[CURVE_WINDOW - 1 :]
    # differences of running sums round where the runner's window sums exactly
    hits = np.flatnonzero(full >= CONVERGENCE_THRESHOLD - 1e-9)
    return int(hits[0]) + CURVE_WINDOW if hits.size else None


# --------------------------------------------------------------------------- drawing


def draw_run(
    run: RunData | str | Path, out: str | Path, fmt: str = "png", task: str | None = None
) -> list[Path]:
    """Every figure of one run into ``out`` (made if missing); the files written. With
    ``task``, the trajectory and the time series show that task's rows only (UnknownTask,
    nothing drawn, if the run has none of that name). ``run`` may be its directory."""
    from missionkit.learning.sonql import SONQL

    if not isinstance(run, RunData):
        run = RunData.read(run)
    if task is not None and task not in (names := dict.fromkeys(run.columns["task"])):
        have = ", ".join(names) or "none yet"
        raise UnknownTask(
            f"the run has no task {task!r}{did_you_mean(task, names)} (it ran: {have})"
        )
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = [save_figure(trajectory_figure(run, task), out / f"trajectory.{fmt}")]
    for ref in run.learned:
        written.append(save_figure(learning_figure(run, ref, task), out / f"learning_{ref}.{fmt}"))
        checkpoint = run.path / "weights" / f"{ref}.pt"
        if checkpoint.is_file():
            fig = policy_figure(SONQL.load(checkpoint), ref, run.state_names(ref))
            written.append(save_figure(fig, out / f"policy_{ref}.{fmt}"))
        if learning_curve(run, ref).size:
            fig = convergence_figure([run], ref)
            written.append(save_figure(fig, out / f"convergence_{ref}.{fmt}"))
    return written


def draw_convergence(runs: Sequence[RunData], out: str | Path, fmt: str = "png") -> list[Path]:
    """The convergence figure of each DOF that learned in any of ``runs``, the runs side by
    side (001 Fig. 12's six trials). NothingToDraw, and no ``out`` made, if no DOF learned
    in any: that is the only figure of several runs."""
    refs = [
        ref
        for ref in dict.fromkeys(ref for run in runs for ref in run.learned)
        if any(ref in run.learned and learning_curve(run, ref).size for run in runs)
    ]
    if not refs:
        which = "its one run" if len(runs) == 1 else f"these {len(runs)} runs"  # a sweep's
        raise NothingToDraw(
            "several runs, or a sweep's, draw only the convergence of each DOF they learned, "
            f"and {which} learned none (no learning iteration); `missionkit plot RUN` draws "
            "one run's trajectory and time series"
        )
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    return [
        save_figure(convergence_figure(runs, ref), out / f"convergence_{ref}.{fmt}") for ref in refs
    ]


def trajectory_figure(run: RunData, task: str | None = None) -> Figure:
    """The paths from above, north (x) up and east (y) right as z points down; each task in
    its own color, the target dashed, the wall and where its repulsion starts. A vehicle
    that changes depth (ODIN learning Z) gets the depths over time below."""
    from matplotlib.figure import Figure

    rows = run.rows_of(task)
    z = run.floats("z")[rows]
    deep = bool(rows.size) and float(np.nanmax(z) - np.nanmin(z)) > DEPTH_VIEW
    fig = Figure(figsize=(6.4, 8.4 if deep else 6.0), layout="constrained")
    if deep:
        ax, depth_ax = fig.subplots(2, 1, height_ratios=[3, 1])
        _depth_panel(depth_ax, run, rows)
    else:
        ax = fig.add_subplot()
    _draw_tank(ax, run.mission)
    x, y = run.floats("x"), run.floats("y")
    spans = [s for s in run.tasks() if task is None or s.name == task]
    colors = {name: f"C{i % 10}" for i, name in enumerate(dict.fromkeys(s.name for s in spans))}
    named: set[str] = set()  # one legend entry a task, however many attempts
    for s in spans:
        stop = min(s.stop + 1, len(run))  # joined to the next task's first point
        label = None if s.name in named else s.name
        named.add(s.name)
        _line(ax, y[s.start : stop], x[s.start : stop], color=colors[s.name], lw=1.4, label=label)
    if rows.size:
        tx, ty = run.series("target_x", rows), run.series("target_y", rows)
        _line(ax, ty, tx, "--", color="0.35", lw=1.0, label="target")
        ax.plot(ty[0], tx[0], "*", color="0.35", ms=9, label="target start")  # a still one too
        ax.plot(y[rows[0]], x[rows[0]], "o", color="black", ms=6, label="vehicle start")
        ax.plot(y[rows[-1]], x[rows[-1]], "s", color="black", ms=6, label="vehicle end")
    hits = _collision_rows(run, rows)
    if hits.size:
        ax.plot(y[hits], x[hits], "x", color="red", ms=9, mew=2, label="collision")
    ax.set_aspect("equal")
    ax.set_xlabel("y (m, east)")
    ax.set_ylabel("x (m, north)")
    name = run.mission.get("name", run.path.name)
    ax.set_title(f"{name}, {run.label()}" + (f": {task}" if task else ""))
    _legend(ax)
    return fig


def _depth_panel(ax: Axes, run: RunData, rows: IntArray) -> None:
    """The vehicle's and the target's depth over time, down as in the water."""
    t = run.series("t", rows)
    _line(ax, t, run.series("z", rows), lw=1.2, color="black", label="vehicle")
    _line(ax, t, run.series("target_z", rows), "--", lw=1.0, color="0.35", label="target")
    depth = lookup(run.mission, "world", "tank", "depth")
    if isinstance(depth, int | float):
        ax.set_ylim(float(depth), 0.0)
    else:
        ax.invert_yaxis()
    ax.set_xlabel("time (s)")
    ax.set_ylabel("depth (m)")
    _legend(ax)


def learning_figure(run: RunData, ref: str, task: str | None = None) -> Figure:
    """``ref`` over time: its states with its reward regions, the behavior's action and the
    coordinated action (learned from; exploratory actions marked), the activation of each
    behavior (who the coordinator let act: 000 Fig. 20's repulsion stopping the tracking),
    and its rewards with the mean of the last 20; the tasks shaded behind."""
    from matplotlib.figure import Figure

    rows = run.rows_of(task)
    t = run.series("t", rows)
    fig = Figure(figsize=(9.0, 8.5), layout="constrained")
    axes = fig.subplots(4, 1, sharex=True, height_ratios=[1, 1, 0.6, 1])
    _state_panel(axes[0], run, ref, rows, t)
    _action_panel(axes[1], run, ref, rows, t)
    for name in run.behaviors():
        _line(axes[2], t, run.series(f"{name}.activation", rows), lw=1.0, label=name)
    axes[2].set_ylabel("activation")
    axes[2].set_ylim(-0.05, 1.05)
    _reward_panel(axes[3], run, ref, rows, t)
    for ax in axes:
        _legend(ax)
    _shade_tasks(axes, run, task)
    fig.suptitle(f"{ref}, {run.label()}")
    return fig


def _state_panel(ax: Axes, run: RunData, ref: str, rows: IntArray, t: FloatArray) -> None:
    """The DOF's state variables, the reward regions of the first shaded behind."""
    names = run.state_names(ref)
    shaded: set[float] = set()
    for var, lo, hi, r in run.reward_regions(ref):
        if var == names[0]:
            label = None if r in shaded else f"{var} earning {r:g}"  # one legend entry each
            ax.axhspan(lo, hi, color=_REWARD_COLORS.get(r, "0.6"), alpha=0.18, lw=0, label=label)
            shaded.add(r)
    # a state read from the camera is no state while the target is out of view: a gap
    unseen = (
        run.series("target_seen", rows) == 0
        if "target_seen" in run.columns and TARGET_VARIABLES.intersection(names)
        else np.zeros(t.size, dtype=bool)
    )
    for i, name in enumerate(names):
        values = run.series(f"{ref}.s{i}", rows)
        _line(ax, t, np.where(unseen, np.nan, values), lw=1.0, label=name)
    ax.set_ylabel("state")


def _action_panel(ax: Axes, run: RunData, ref: str, rows: IntArray, t: FloatArray) -> None:
    """The behavior's proposed action and the coordinated one, exploratory steps marked."""
    behavior, _, dof = ref.rpartition(".")
    proposed = run.series(f"{behavior}.{dof}", rows)
    _line(ax, t, proposed, lw=1.0, label=f"{behavior} action")
    coordinated = run.series(f"coordinated.{dof}", rows)
    _line(ax, t, coordinated, lw=1.0, alpha=0.8, label="coordinated action")
    explored = run.series(f"{ref}.explore", rows) == 1
    if explored.any():
        ax.plot(t[explored], proposed[explored], ".", ms=3, color="black", label="exploratory")
    ax.set_ylabel(f"{dof} action")


def _reward_panel(ax: Axes, run: RunData, ref: str, rows: IntArray, t: FloatArray) -> None:
    """Each reward, their mean over the last 20 and the convergence threshold; steps with
    no reward (the DOF took no sample) say so."""
    rewards = run.series(f"{ref}.reward", rows)
    ax.plot(t, rewards, ".", ms=2, color="0.4", label="reward")
    _line(ax, t, run.series(f"{ref}.mean20", rows), lw=1.2, label="mean of the last 20")
    ax.axhline(CONVERGENCE_THRESHOLD, ls=":", color="black", lw=0.8)
    got = rewards[np.isfinite(rewards)]
    # the papers' -1..1 at least: all 1s is not a blur, nor no reward the threshold close up
    ax.set_ylim(min(-1.05, float(got.min(initial=0.0))), max(1.05, float(got.max(initial=0.0))))
    if not got.size:
        ax.text(
            0.5,
            0.5,
            "no reward in these steps",
            transform=ax.transAxes,
            ha="center",
            va="center",
            color="0.4",
        )
    ax.set_ylabel("reward")
    ax.set_xlabel("time (s)")


def policy_figure(learner: SONQL, ref: str, names: Sequence[str]) -> Figure:
    """The greedy action over the first two state variables (the others at 0), the samples
    of the database on it: where there is no sample, the action is the network's
    extrapolation, not something it learned."""
    from matplotlib.figure import Figure

    lo_a, hi_a = learner.settings.action_range
    samples = learner.database.states
    actions = learner.actions
    dim = learner.settings.state_dim
    fig = Figure(figsize=(6.4, 5.0), layout="constrained")
    ax = fig.add_subplot()
    spans = [_span(samples[:, i]) for i in range(min(dim, 2))]
    axis0 = np.linspace(*spans[0], POLICY_GRID)
    if dim == 1:
        greedy = _greedy(learner, axis0[:, None], actions)
        ax.plot(axis0, greedy, lw=1.5)
        ax.plot(samples[:, 0], learner.database.actions, ".", color="black", label="samples")
        ax.set_ylabel("greedy action")
        ax.set_ylim(lo_a, hi_a)
    else:
        axis1 = np.linspace(*spans[1], POLICY_GRID)
        g0, g1 = np.meshgrid(axis0, axis1)
        states = np.zeros((g0.size, dim))
        states[:, 0], states[:, 1] = g0.ravel(), g1.ravel()
        greedy = _greedy(learner, states, actions).reshape(g0.shape)
        mesh = ax.pcolormesh(g0, g1, greedy, cmap="coolwarm", vmin=lo_a, vmax=hi_a, shading="auto")
        fig.colorbar(mesh, ax=ax, label="greedy action")
        ax.plot(samples[:, 0], samples[:, 1], ".", color="black", ms=4, label="samples")
        ax.set_ylabel(names[1])
    ax.set_xlabel(names[0])
    rest = f"; {', '.join(names[2:])} at 0" if dim > 2 else ""
    ax.set_title(f"{ref}: greedy action, {len(learner.database)} samples{rest}")
    ax.legend(loc="upper right", fontsize="small")
    return fig


def convergence_figure(runs: Sequence[RunData], ref: str) -> Figure:
    """The mean of the last 20 rewards over ``ref``'s learning iterations, each run and
    (with several) their average, each convergence marked. A run stops learning when its
    task ends (most often on convergence): in the average it holds its last mean from
    there to the longest run's end, or the average would stop at the fastest run, before
    it could show that every run converged (001 Fig. 12's point)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.0, 4.5), layout="constrained")
    ax = fig.add_subplot()
    curves = [(run, learning_curve(run, ref)) for run in runs if ref in run.learned]
    curves = [(run, c) for run, c in curves if c.size]
    several = len(curves) > 1
    for run, curve in curves:
        iterations = np.arange(1, curve.size + 1)
        (line,) = ax.plot(iterations, curve, lw=0.9 if several else 1.4, label=run.label())
        at = converged_at(curve)
        if at is not None:
            ax.plot(at, curve[at - 1], "o", color=line.get_color(), ms=5)
    if several:
        longest = max(c.size for _, c in curves)
        held = [np.concatenate([c, np.full(longest - c.size, c[-1])]) for _, c in curves]
        label = f"average of {len(curves)} (each held at its last mean once it stops)"
        ax.plot(
            np.arange(1, longest + 1), np.mean(held, axis=0), color="black", lw=2.0, label=label
        )
    ax.axhline(CONVERGENCE_THRESHOLD, ls=":", color="black", lw=0.8)
    ax.set_xlabel("learning iteration")
    ax.set_ylabel(f"mean of the last {CURVE_WINDOW} rewards")
    ax.set_ylim(-1.05, 1.05)
    ax.set_title(
        f"{ref}: convergence (a dot where the {CURVE_WINDOW}-reward mean reaches "
        f"{CONVERGENCE_THRESHOLD})"
    )
    if curves:
        ax.legend(loc="lower right", fontsize="small", ncols=2 if len(curves) > 6 else 1)
    return fig


# --------------------------------------------------------------------------- helpers


def save_figure(fig: Figure, path: Path) -> Path:
    """Write ``fig`` whole or not at all, in the format its suffix names; with no creation
    date nor random ids, so that a figure drawn again from the same run is the same file."""
    import matplotlib

    fmt = path.suffix.removeprefix(".")
    matplotlib.rcParams["svg.hashsalt"] = "missionkit"
    buf = BytesIO()
    fig.savefig(buf, format=fmt, dpi=150, metadata=_NO_DATES.get(fmt, {}))
    return write_atomic(path, buf.getvalue())


def _draw_tank(ax: Axes, mission: dict[str, Any]) -> None:
    """The tank's wall, and dashed where each repulsion behavior starts acting (where that
    is inside the tank: one that acts everywhere has no line; the dashes of a circle of
    radius -1e9 m had not been drawn after half an hour)."""
    from matplotlib.patches import Circle, Rectangle

    tank = lookup(mission, "world", "tank")
    if not isinstance(tank, dict):
        return
    behaviors = lookup(mission, "behaviors")
    try:
        insets = [
            float(b["influence_distance"])
            for b in (behaviors.values() if isinstance(behaviors, dict) else ())
            if isinstance(b, dict) and b.get("type") == "repulsion" and "influence_distance" in b
        ]
        if tank.get("shape") == "cylinder":
            radius = float(tank["diameter"]) / 2
            ax.add_patch(Circle((0, 0), radius, fill=False, color="black", lw=1.5))
            for d in insets:
                if d < radius:
                    ax.add_patch(Circle((0, 0), radius - d, fill=False, ls=":", color="0.5"))
            ax.set_xlim(-radius * 1.05, radius * 1.05)
            ax.set_ylim(-radius * 1.05, radius * 1.05)
        elif tank.get("shape") == "box":
            hx, hy = float(tank["length"]) / 2, float(tank["width"]) / 2  # x is up here
            ax.add_patch(Rectangle((-hy, -hx), 2 * hy, 2 * hx, fill=False, color="black", lw=1.5))
            for d in insets:
                if d < min(hx, hy):
                    inner = (-hy + d, -hx + d), 2 * (hy - d), 2 * (hx - d)
                    ax.add_patch(Rectangle(*inner, fill=False, ls=":", color="0.5"))
            ax.set_xlim(-hy * 1.05, hy * 1.05)
            ax.set_ylim(-hx * 1.05, hx * 1.05)
    except (KeyError, TypeError, ValueError):
        return


def _line(ax: Axes, x: FloatArray, y: FloatArray, fmt: str = "-", **kw: Any) -> Line2D:
    """``ax.plot`` of a line that breaks at NaN, with a dot of its color at each point it
    leaves alone between two breaks (a frame seen between unseen ones, a pass of one step),
    which a line alone would not draw."""
    (line,) = ax.plot(x, y, fmt, **kw)
    drawn = np.isfinite(x) & np.isfinite(y)
    joined = np.zeros_like(drawn)
    joined[1:] |= drawn[:-1]
    joined[:-1] |= drawn[1:]
    alone = drawn & ~joined
    if alone.any():
        size = (3.0 * line.get_linewidth()) ** 2
        ax.scatter(
            x[alone],
            y[alone],
            s=size,
            color=line.get_color(),
            alpha=line.get_alpha(),
            linewidths=0,
            zorder=line.get_zorder(),
        )
    return line


def _legend(ax: Axes) -> None:
    """A legend beside the axes, where it hides no data; none on axes that drew nothing
    named (a run stopped at its first step), which would be an empty box."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")


def _shade_tasks(axes: Sequence[Axes], run: RunData, task: str | None) -> None:
    """Each task's time in the background, alternately shaded, named above the first axes;
    with ``task``, each of its passes shaded (other tasks ran between them)."""
    t = run.floats("t")
    spans = [s for s in run.tasks() if task is None or s.name == task]
    for k, s in enumerate(spans):
        t0 = t[s.start - 1] if s.start else 0.0
        t1 = t[s.stop - 1]
        if k % 2 == 0 or task is not None:
            for ax in axes:
                ax.axvspan(t0, t1, color="0.92", lw=0, zorder=0)
        axes[0].text(
            t0,
            1.01,
            s.name,
            transform=axes[0].get_xaxis_transform(),
            ha="left",
            va="bottom",
            fontsize="x-small",
            rotation=30,
        )


def _collision_rows(run: RunData, rows: IntArray) -> IntArray:
    """The rows, among ``rows``, of the steps a collision event was logged at."""
    times = [e["t"] for e in run.events if e.get("event") == "collision"]
    if not times or not rows.size:
        return np.array([], dtype=np.intp)
    at = np.searchsorted(run.floats("t"), times).clip(0, len(run) - 1)
    return np.asarray(at[np.isin(at, rows)], dtype=np.intp)


def _span(values: FloatArray) -> tuple[float, float]:
    """[-1, 1] (the camera's coding) when the samples lie within it, else their span."""
    if values.size == 0 or (values.min() >= -1.0 and values.max() <= 1.0):
        return (-1.0, 1.0)
    lo, hi = float(values.min()), float(values.max())
    pad = 0.05 * (hi - lo or 1.0)
    return (lo - pad, hi + pad)


def _greedy(learner: SONQL, states: FloatArray, actions: FloatArray) -> FloatArray:
    """The greedy action at each of ``states``, batched (ties to the lowest action, as
    :meth:`SONQL.greedy_action`)."""
    n, m = states.shape[0], actions.size
    q = learner.q(np.repeat(states, m, axis=0), np.tile(actions, n)).reshape(n, m)
    result: FloatArray = actions[q.argmax(axis=1)]
    return result


def _events(path: Path) -> list[dict[str, Any]]:
    """The run's events ([] without the file: the figures then mark no collision)."""
    try:
        lines = read_json_lines(path)
    except (OSError, UnicodeDecodeError):
        return []
    return [e for e in lines if isinstance(e, dict) and isinstance(e.get("t"), int | float)]


def _seed(path: Path) -> int | None:
    """The run's seed from its summary (None before the summary is written)."""
    try:
        seed = json.loads(read_text(path)).get("seed")
    except (OSError, UnicodeDecodeError, ValueError, AttributeError):
        return None
    return seed if isinstance(seed, int) else None
