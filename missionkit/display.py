"""What a person sees of a run: a live panel while it runs, a summary table at the end."""

from __future__ import annotations

import time
from types import TracebackType
from typing import TYPE_CHECKING, Any

from rich import box
from rich.console import Console, Group, RenderableType
from rich.live import Live
from rich.markup import escape
from rich.panel import Panel
from rich.table import Table
from rich.text import Text

from missionkit.mission.base import collision_text
from missionkit.mission.profile import CAMERA_VARIABLES

if TYPE_CHECKING:  # `missionkit show` needs neither the simulator nor numpy
    from collections.abc import Sequence

    from missionkit.learning.sonql import SONQL
    from missionkit.runner import MissionRun, RunStatus

_OUTCOME_STYLE = {
    "success": "green",
    "failure": "red",
    "aborted": "red",
    "interrupted": "yellow",
}


def number(v: float | None, spec: str = ".2f") -> str:
    """A number, or '-' when there is none yet (None, or NaN: no reward so far)."""
    return "-" if v is None or v != v else fixed(v, spec)


def fixed(v: float, spec: str) -> str:
    """``format(v, spec)`` without a negative zero (a hull touching the wall is at
    -0.00001 m, shown as 0.000, not -0.000)."""
    text = format(v, spec)
    return text[1:] if text.startswith("-") and not text.strip("-0.,_") else text


def status_panel(s: RunStatus, mission: str) -> Panel:
    head = Table.grid(padding=(0, 2))
    head.add_column(style="bold")
    head.add_column()
    head.add_row("task", f"{s.task}  [dim](until {s.task_end})[/dim]")
    # over the first half second the factor is mostly the start-up's noise ("195x" paced)
    rtf = f"{s.sim_time / s.wall_time:,.0f}x" if s.wall_time >= 0.5 else "-"
    head.add_row("time", f"sim {s.sim_time:7.1f} s   wall {s.wall_time:6.1f} s   ({rtf})")
    seen = "[green]seen[/green]" if s.target_seen else "[yellow]lost[/yellow]"
    head.add_row("target", seen)
    coll = f"   [red]collisions {s.collisions}[/red]" if s.collisions else ""
    head.add_row("wall", f"{fixed(s.wall_distance, '.2f')} m{coll}")
    if s.activations:
        chain = " > ".join(
            f"{escape(b)} [bold]{a:.2f}[/bold]" if a > 0 else f"[dim]{escape(b)} 0[/dim]"
            for b, a in s.activations.items()
        )
        head.add_row("behaviors", chain)
    if s.action:
        head.add_row("action", "  ".join(f"{d} {v:+.2f}" for d, v in s.action.items()))
    if not s.dofs:
        return Panel(head, title=f"missionkit run {mission}", border_style="blue")
    dofs = Table(box=None, pad_edge=False, header_style="bold")
    for col in ("learned DOF", "mode", "mean20", "epsilon", "iterations", "converged at"):
        # folded, not cut to "targ…": a narrow terminal still tells the DOFs apart
        left = col in ("learned DOF", "mode")
        dofs.add_column(col, justify="left" if left else "right", overflow="fold")
    refs = list(s.dofs)
    for ref, d in s.dofs.items():
        style = {"learning": "cyan", "adapting": "green"}.get(d.mode, "")
        dofs.add_row(
            _short(ref, refs),  # "yaw": the behavior's name is the panel's other half
            Text(d.mode, style=style),
            "-" if d.mode == "idle" else number(d.mean_reward),  # others' rewards, not its own
            f"{d.epsilon:.2f}",
            str(d.iterations),
            "-" if d.converged_at is None else str(d.converged_at),
        )
    return Panel(Group(head, dofs), title=f"missionkit run {mission}", border_style="blue")


class LiveView:
    """A rich Live panel refreshed a few times a second (not every step: that would cost)."""

    def __init__(self, console: Console, run: MissionRun, interval: float = 0.25) -> None:
        self.console = console
        self.run = run
        self.interval = interval
        self._next = 0.0
        # Rendered here, in the loop's thread, at each update: an auto-refresh thread would
        # take the GIL from the loop 8 times a second (measured: up to a third of a run).
        self._live = Live(console=console, auto_refresh=False, transient=True)

    def __enter__(self) -> LiveView:
        self._live.__enter__()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self._live.__exit__(exc_type, exc, tb)

    def __call__(self, run: MissionRun) -> None:
        now = time.perf_counter()
        if now >= self._next:
            self._next = now + self.interval
            self._live.update(status_panel(run.status(), run.mission.name), refresh=True)


class TaskLog:
    """Without a terminal (CI logs, pipes): one line as each task ends, no live panel."""

    def __init__(self, console: Console) -> None:
        self.console = console
        self._done = 0

    def __enter__(self) -> TaskLog:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def __call__(self, run: MissionRun) -> None:
        for t in run.task_results[self._done :]:
            self.console.print(
                f"{t['end_s']:8.1f} s  {_task_name(t)}: {t['outcome']} ({t['reason']}){_then(t)}",
                markup=False,
            )
        self._done = len(run.task_results)


def _task_name(result: dict[str, Any]) -> str:
    """A task's name in the summary, with its attempt when it was retried."""
    attempt = result.get("attempt", 1)  # run directories of earlier versions have none
    return result["name"] if attempt == 1 else f"{result['name']} #{attempt}"


def _then(result: dict[str, Any]) -> str:
    """Where the mission went after a task that sent it back (its ``on_failure``)."""
    return f"; restarting from {result['restart_from']}" if "restart_from" in result else ""


def _short(ref: str, refs: list[str]) -> str:
    """'target_following.yaw' -> 'yaw' when the DOF name alone is unambiguous."""
    dof = ref.rsplit(".", 1)[-1]
    return dof if sum(r.rsplit(".", 1)[-1] == dof for r in refs) == 1 else ref


def _expected(task: dict[str, Any], refs: list[str]) -> list[tuple[str, str]]:
    """The task's ``expect`` bars, each marked met or not (with the value that missed), or
    not judged (the task was cut short)."""
    parts: list[tuple[str, str]] = []
    for e in task.get("expect", ()):
        what = f"{_short(e['dof'], refs)} >= {e['bar']:g}" if "dof" in e else e["measure"]
        if e["met"] is None:
            mark, style = "not judged (cut short)", "dim"
        elif e["met"]:
            mark, style = "✓", "green"
        else:
            mark, style = f"✗ {number(e['value'], '.3f')}", "red"
        parts += [("\nexpected: " if not parts else ", ", ""), (f"{what} {mark}", style)]
    return parts


def summary_table(summary: dict[str, Any]) -> Group:
    outcome = summary["outcome"]
    refs = list(summary["learning"])
    failed = sum(t["outcome"] == "failure" for t in summary["tasks"])
    title = Text.assemble(
        (f"{summary['mission']}", "bold"),
        f"  seed {summary['seed']}  ",
        (outcome, _OUTCOME_STYLE.get(outcome, "")),
        # a success with failed tasks in it: retried, restarted from, or allowed to fail
        (
            f"  ({failed} failed, retried, restarted from or allowed to fail)"
            if failed and outcome == "success"
            else "",
            "dim",
        ),
    )
    tasks = Table(title="tasks", title_justify="left", header_style="bold", box=box.SIMPLE_HEAD)
    tasks.add_column("task", no_wrap=True)
    tasks.add_column("outcome", no_wrap=True)
    tasks.add_column("start", justify="right", no_wrap=True)
    tasks.add_column("length", justify="right", no_wrap=True)
    tasks.add_column("why it ended / mean reward", overflow="fold")
    for t in summary["tasks"]:
        means = " ".join(f"{_short(k, refs)} {v:+.2f}" for k, v in t.get("mean_reward", {}).items())
        if t.get("target_unseen_s"):  # how much of the task those rewards leave out
            means += f"{'; ' if means else ''}target out of view {t['target_unseen_s']:.1f} s"
        tasks.add_row(
            _task_name(t),
            Text(t["outcome"], style=_OUTCOME_STYLE.get(t["outcome"], "")),
            f"{t['start_s']:.1f} s",
            f"{t['duration_s']:.1f} s",
            Text.assemble(
                t["reason"],
                _then(t),
                ("\n" + means if means else "", "dim"),
                *_expected(t, refs),
            ),
        )
    learn = Table(title="learning", title_justify="left", header_style="bold", box=box.SIMPLE_HEAD)
    learn.add_column("DOF", no_wrap=True)
    learn.add_column("converged after", justify="right")
    learn.add_column("learned for", justify="right")
    learn.add_column("adapted for", justify="right")
    learn.add_column("final mean20", justify="right")
    for ref, d in summary["learning"].items():
        conv = d["iterations_to_converge"]
        adapted = d["adapting_iterations"]
        if conv is not None:
            converged = f"{conv} it."
        elif d["learning_iterations"]:
            converged = "not converged"
        else:  # a greedy DOF's rewards may end a task on convergence: its learning is not here
            converged = "did not learn" + (" (from --weights)" if summary.get("weights") else "")
        learn.add_row(
            ref,
            converged
            + (f" (relearned {d['relearned']}x)" if d.get("relearned") else "")
            + "".join(f"\ndiverged at {e['t']:.1f} s" for e in d.get("divergences", ())),
            f"{d['learning_iterations']} it.",
            f"{adapted} it." if adapted else "-",
            number(d["final_mean_reward"]),
        )
    safety = summary["safety"]
    rtf = summary.get("real_time_factor")
    foot = Text(
        f"sim {summary['sim_time_s']:.1f} s in {summary['wall_time_s']:.1f} s wall "
        f"({number(rtf, ',.0f')}x real time), {summary['steps']} steps; "
        f"min wall distance {number(safety['min_wall_distance_m'], '.3f')} m, "
        f"collisions {safety['collisions']}"
    )
    parts: list[RenderableType] = [title, tasks, *([learn] if summary["learning"] else []), foot]
    if summary.get("error"):
        parts.append(Text(f"the run crashed: {summary['error']}", "red"))
    return Group(*parts)


def events_timeline(events: list[dict[str, Any]]) -> Table:
    """A run's ``events.jsonl`` as a person reads it: each task's start and end (with how
    often and how long the target was out of view in it), convergence, collisions and
    divergence as they happened; the flicker of target lost/found left out (each task's end
    counts it)."""
    table = Table(title="events", title_justify="left", header_style="bold", box=box.SIMPLE_HEAD)
    table.add_column("t", justify="right", no_wrap=True)
    table.add_column("what happened", overflow="fold")
    for e in events:
        t, kind = float(e["t"]), e["event"]
        text: Text | str | None = None
        if kind == "task_start":
            again = f" (attempt {e['attempt']})" if e.get("attempt", 1) > 1 else ""
            text = f"{e['task']}{again} starts, until {e['end']}"
        elif kind == "task_end":
            out_of_view, lost = e.get("target_unseen_s", 0.0), e.get("target_lost", 0)
            times = {0: "", 1: ", lost once"}.get(lost, f", lost {lost} times")
            seen = f"; target out of view {out_of_view:.1f} s{times}" if out_of_view else ""
            outcome = e["outcome"]
            text = Text.assemble(
                f"{e['task']} ends: ",
                (outcome, _OUTCOME_STYLE.get(outcome, "")),
                f" ({e['reason']}){seen}",
            )
        elif kind == "converged":
            text = f"{e['dof']} converged after {e['iterations']} iterations"
        elif kind == "collision":
            what = collision_text(e.get("boundary"))  # older runs' events name none
            text = Text(f"{what} ({e['total']} so far)", style="red")
        elif kind == "divergence":
            text = Text(f"{e['dof']} stopped learning: {e['reason']}", style="red")
        elif kind == "learner_error":
            text = Text(f"{e['dof']}'s learning thread failed: {e['error']}", style="red")
        elif kind == "crash":
            text = Text(f"the run crashed between tasks: {e['error']}", style="red")
        elif kind == "restart":
            times = f"{e['time']} of {e['of']}"
            text = f"{e['task']} failed: the mission restarts from {e['to']} ({times})"
        elif kind == "relearn":
            why = f"attempt {e['attempt']}" if "attempt" in e else f"restart {e.get('restart')}"
            text = f"{e['dof']} starts learning over ({why})"
        if text is not None:
            table.add_row(f"{t:.1f} s", text)
    return table


#: The values of a DOF's first state variable the policy view shows, a row each, when its
#: samples lie in [-1, 1] (the camera's coding); else as many rows across their span.
POLICY_ROWS = tuple(i / 4 for i in range(-4, 5))


def policy_rows(values: Sequence[float], name: str = "f_x") -> tuple[float, ...]:
    """Where the policy view reads a DOF whose samples have these first state values: a
    camera code's whole range [-1, 1] when they lie in it, else (a wall distance, say,
    never negative) the samples' span, around the one value if there is only one."""
    lo, hi = min(values, default=-1.0), max(values, default=1.0)
    if name in CAMERA_VARIABLES and lo >= -1.0 and hi <= 1.0:
        return POLICY_ROWS
    if hi - lo < 1e-9:  # one value: nine rows of it would say nothing
        lo, hi = lo - 1.0, hi + 1.0
    step = (hi - lo) / (len(POLICY_ROWS) - 1)
    return tuple(lo + i * step for i in range(len(POLICY_ROWS)))


def policy_table(ref: str, learner: SONQL, names: Sequence[str]) -> Table:
    """What a learned DOF does after its run: the greedy action and its Q over the first
    state variable (the others at 0), beside how many of its samples lie nearest each row.
    An action where it holds no sample is the network's extrapolation, not something it
    learned (URIS's X reversing with the target far, README "What still fails")."""
    db = learner.database
    states = db.states.tolist()
    rows = policy_rows([s[0] for s in states], names[0])
    near = [0] * len(rows)
    for s in states:
        near[min(range(len(rows)), key=lambda i: abs(rows[i] - s[0]))] += 1
    spans = ", ".join(
        f"{name} {min(col):+.2f}..{max(col):+.2f}"
        for name, col in zip(names, zip(*states, strict=True), strict=False)
    )
    caption = f"{len(db)}/{db.capacity} samples" + (f": {spans}" if states else "")
    if len(names) > 1:
        caption += f"; {', '.join(names[1:])} at 0"
    table = Table(
        title=ref,
        title_justify="left",
        caption=caption,
        caption_justify="left",
        header_style="bold",
        box=box.SIMPLE_HEAD,
    )
    for col in (names[0], "greedy action", "Q", "samples"):
        table.add_column(col, justify="right")
    for v, n in zip(rows, near, strict=True):
        state = [v] + [0.0] * (len(names) - 1)
        q = float(learner.q_values(state).max())
        table.add_row(
            f"{v:+.2f}",
            f"{learner.greedy_action(state):+.1f}",
            f"{q:.2f}",
            str(n) if n else Text("0", style="dim"),
        )
    return table
