"""``missionkit run``: the run directory, outcomes and exit codes, signals, bad input."""

from __future__ import annotations

import contextlib
import copy
import itertools
import json
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch
import yaml
from conftest import BASE_MISSION
from typer.testing import CliRunner

from missionkit.cli import app
from missionkit.learning import SONQL
from missionkit.mission.loader import load_mission
from missionkit.telemetry import read_telemetry

ROOT = Path(__file__).resolve().parent.parent
LEARNED = ["target_following.x", "target_following.yaw"]
BEHAVIORS = ["wall_avoidance", "teleoperation", "target_following", "target_recovery"]
DOFS = ["x", "z", "yaw"]  # URIS
PERIOD = 0.3  # URIS behavior period (s)
OUTCOMES = {"success", "failure", "aborted", "interrupted"}
RUN_FILES = {"mission.yaml", "telemetry.csv", "events.jsonl", "summary.json", "weights"}
TEXT_COLUMNS = {"task"} | {f"{ref}.mode" for ref in LEARNED}

cli = CliRunner()


def invoke(*args: str | Path) -> tuple[int, str]:
    """Exit code and stdout + stderr of ``missionkit ARGS``, run in this process."""
    result = cli.invoke(app, [str(a) for a in args])
    # Anything but the SystemExit of typer.Exit would be a traceback for the user.
    assert result.exception is None or isinstance(result.exception, SystemExit), repr(
        result.exception
    )
    output = result.stdout + result.stderr
    assert "Traceback" not in output
    return result.exit_code, output


def events(run_dir: Path) -> list[dict[str, Any]]:
    lines = (run_dir / "events.jsonl").read_text(encoding="utf-8").splitlines()
    return [json.loads(line) for line in lines]


def summary(run_dir: Path) -> dict[str, Any]:
    data: dict[str, Any] = json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))
    return data


def is_num(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def check_summary_contract(s: dict[str, Any], rewarded: bool = True) -> None:
    """REFERENCE §5: every field of summary.json, with its type. ``rewarded``: the learned
    DOFs got rewards (a run too short for any has a ``final_mean_reward`` of null)."""
    assert isinstance(s["mission"], str)
    assert isinstance(s["seed"], int) and not isinstance(s["seed"], bool)
    assert s["outcome"] in OUTCOMES
    assert is_num(s["sim_time_s"]) and s["sim_time_s"] >= 0
    assert is_num(s["wall_time_s"]) and s["wall_time_s"] >= 0
    assert isinstance(s["steps"], int) and not isinstance(s["steps"], bool)
    assert s["real_time_factor"] is None or is_num(s["real_time_factor"])
    assert isinstance(s["tasks"], list) and s["tasks"]
    for t in s["tasks"]:
        assert isinstance(t["name"], str)
        assert t["outcome"] in OUTCOMES
        assert is_num(t["start_s"]) and is_num(t["end_s"])
        assert t["start_s"] <= t["end_s"]
    assert isinstance(s["learning"], dict)
    for ref, d in s["learning"].items():
        behavior, dof = ref.split(".")
        assert behavior and dof
        conv = d["iterations_to_converge"]
        assert conv is None or (isinstance(conv, int) and not isinstance(conv, bool))
        final = d["final_mean_reward"]
        if rewarded or final is not None:
            assert is_num(final)
            assert -1.0 <= final <= 1.0
    assert is_num(s["safety"]["min_wall_distance_m"])
    assert isinstance(s["safety"]["collisions"], int)


# --------------------------------------------------------------------------- one good run

#: Applied to the mission of :func:`finished`; the run directory's mission.yaml has them
#: (a string that reads as a number unquoted too).
OVERRIDES = [
    "tasks.1.until.0.duration=2.1",
    "behaviors.target_following.dofs.yaw.sonql.alpha=0.2",
    'description="1e3"',
]


@pytest.fixture(scope="module")
def finished(tmp_path_factory: pytest.TempPathFactory, make_mission: Any) -> dict[str, Any]:
    root = tmp_path_factory.mktemp("finished")
    path = make_mission(root)
    out = root / "run"
    sets = [a for o in OVERRIDES for a in ("--set", o)]
    code, output = invoke("run", path, "--seed", "3", "--out", out, "--quiet", *sets)
    return {"path": path, "dir": out, "code": code, "output": output}


def test_successful_run_exits_0_and_writes_the_run_directory(finished: dict[str, Any]) -> None:
    assert finished["code"] == 0, finished["output"]
    assert finished["output"] == ""  # --quiet
    assert {p.name for p in finished["dir"].iterdir()} >= RUN_FILES


def test_summary_has_every_contract_field(finished: dict[str, Any]) -> None:
    s = summary(finished["dir"])
    check_summary_contract(s)
    assert s["mission"] == "tiny"
    assert s["seed"] == 3
    assert s["outcome"] == "success"
    assert [t["name"] for t in s["tasks"]] == ["learn_yaw", "hold"]
    assert all(t["outcome"] == "success" for t in s["tasks"])
    assert set(s["learning"]) == set(LEARNED)
    # The tasks tile the run: each starts where the one before ended.
    assert s["tasks"][0]["start_s"] == 0.0
    assert s["tasks"][0]["end_s"] == pytest.approx(4.5)
    assert s["tasks"][1]["start_s"] == s["tasks"][0]["end_s"]
    assert s["tasks"][1]["end_s"] == pytest.approx(4.5 + 2.1)  # the --set duration
    assert s["sim_time_s"] == pytest.approx(s["tasks"][-1]["end_s"])
    assert s["sim_time_s"] == pytest.approx(s["steps"] * PERIOD)
    assert s["safety"]["collisions"] == 0
    assert 0.0 < s["safety"]["min_wall_distance_m"] < 4.5 / 2


def test_telemetry_has_one_row_per_step_every_period(finished: dict[str, Any]) -> None:
    cols = read_telemetry(finished["dir"] / "telemetry.csv")
    header = (finished["dir"] / "telemetry.csv").read_text().splitlines()[0].split(",")
    assert header[0] == "t"
    steps = summary(finished["dir"])["steps"]
    assert len(cols["t"]) == steps
    t = [float(v) for v in cols["t"]]
    assert t[0] == pytest.approx(PERIOD)
    for a, b in itertools.pairwise(t):
        assert b - a == pytest.approx(PERIOD, abs=1e-6)
    assert t[-1] == pytest.approx(summary(finished["dir"])["sim_time_s"])
    assert cols["task"][0] == "learn_yaw" and cols["task"][-1] == "hold"


def test_telemetry_columns_cover_behaviors_coordination_and_learning(
    finished: dict[str, Any],
) -> None:
    cols = read_telemetry(finished["dir"] / "telemetry.csv")
    wanted = [f"{b}.activation" for b in BEHAVIORS]
    wanted += [f"coordinated.{d}" for d in DOFS] + ["coordinated.activation"]
    for ref in LEARNED:
        wanted += [f"{ref}.s0", f"{ref}.s1", f"{ref}.reward", f"{ref}.explore"]
    missing = [c for c in wanted if c not in cols]
    assert not missing
    # Every cell is a number (or empty: no value that step), but the text columns.
    for name, values in cols.items():
        if name in TEXT_COLUMNS:
            continue
        for v in values:
            assert v == "" or math.isfinite(float(v)), (name, v)
    assert set(cols[f"{LEARNED[1]}.mode"]) <= {"learning", "greedy", "idle"}
    assert cols[f"{LEARNED[1]}.mode"][0] == "learning"
    assert cols[f"{LEARNED[0]}.mode"][0] == "idle"
    for d in DOFS:
        assert all(-1.0 - 1e-9 <= float(v) <= 1.0 + 1e-9 for v in cols[f"coordinated.{d}"])
    # The camera sees the target straight ahead: yaw state and rewards were recorded.
    assert any(v != "" for v in cols[f"{LEARNED[1]}.reward"])
    assert any(v != "" for v in cols[f"{LEARNED[1]}.s0"])


def test_run_directory_mission_is_the_resolved_mission(finished: dict[str, Any]) -> None:
    saved = finished["dir"] / "mission.yaml"
    code, output = invoke("validate", saved)
    assert code == 0, output
    resolved = load_mission(finished["path"], [*OVERRIDES, "seed=3"])  # the run's --seed
    again = load_mission(saved)
    assert again.mission == resolved.mission
    assert again.data == resolved.data
    assert again.mission.tasks[1].until[0].duration == 2.1  # type: ignore[union-attr]
    yaw = yaml.safe_load(saved.read_text())["behaviors"]["target_following"]["dofs"]["yaw"]
    assert yaw["sonql"]["alpha"] == 0.2
    assert again.mission.description == "1e3"


def test_events_have_task_start_and_end_of_each_task_in_order(finished: dict[str, Any]) -> None:
    evs = events(finished["dir"])
    assert all(isinstance(e["t"], int | float) and isinstance(e["event"], str) for e in evs)
    times = [e["t"] for e in evs]
    assert times == sorted(times)
    tasks = [(e["event"], e["task"]) for e in evs if e["event"] in ("task_start", "task_end")]
    assert tasks == [
        ("task_start", "learn_yaw"),
        ("task_end", "learn_yaw"),
        ("task_start", "hold"),
        ("task_end", "hold"),
    ]
    ends = [e for e in evs if e["event"] == "task_end"]
    s = summary(finished["dir"])
    assert [e["outcome"] for e in ends] == [t["outcome"] for t in s["tasks"]]
    assert [e["t"] for e in ends] == [t["end_s"] for t in s["tasks"]]


def test_weights_hold_one_loadable_checkpoint_per_learned_dof(finished: dict[str, Any]) -> None:
    files = sorted(p.name for p in (finished["dir"] / "weights").iterdir())
    assert files == sorted(f"{ref}.pt" for ref in LEARNED)
    for ref in LEARNED:
        agent = SONQL.load(finished["dir"] / "weights" / f"{ref}.pt")
        assert agent.q([[0.0, 0.0]], [0.0]).shape == (1,)
    yaw = SONQL.load(finished["dir"] / "weights" / f"{LEARNED[1]}.pt")
    assert yaw.settings.alpha == 0.2  # the --set value
    assert len(yaw.database) > 0  # it learned


def test_without_quiet_the_summary_is_shown(write_mission: Any, tmp_path: Path) -> None:
    out = tmp_path / "run"
    code, output = invoke("run", write_mission(), "--out", out)
    assert code == 0, output
    assert "learn_yaw" in output and "hold" in output
    assert "success" in output
    assert f"run directory: {out}" in output


def test_show_prints_an_earlier_runs_summary_as_run_did(write_mission: Any, tmp_path: Path) -> None:
    out = tmp_path / "run"
    result = cli.invoke(app, ["run", str(write_mission()), "--out", str(out)])
    assert result.exit_code == 0, result.output
    at_end = result.stdout[result.stdout.index("tiny  seed") :]  # after the task log
    for target in (out, out / "summary.json"):
        code, shown = invoke("show", target)
        assert code == 0, shown
        assert shown == at_end


def test_show_events_tells_the_run_as_a_timeline(write_mission: Any, tmp_path: Path) -> None:
    world = copy.deepcopy(BASE_MISSION["world"])
    world["vehicle"]["yaw_deg"] = 180.0  # facing away: the target is out of view at first
    spin = {"teleoperate": {"at": 0.0, "duration": 60.0, "action": {"yaw": 0.5}}}
    tasks = [
        {"name": "find", "behaviors": ["teleoperation"], "events": [spin]},
        {"name": "hold", "until": [{"duration": 1.5}]},
    ]
    tasks[0]["until"] = [{"target_seen": 2}]
    out = tmp_path / "run"
    code, _ = invoke("run", write_mission(tasks, world=world), "--out", out, "--quiet")
    assert code == 0
    code, shown = invoke("show", out, "--events")
    assert code == 0
    lines = [" ".join(line.split()) for line in shown.splitlines()]
    starts = [i for i, line in enumerate(lines) if " starts, until " in line]
    ends = [i for i, line in enumerate(lines) if " ends: " in line]
    assert len(starts) == len(ends) == 2 and starts[0] < ends[0] < starts[1] < ends[1]
    assert "0.0 s find starts, until target_seen 2" in lines[starts[0]]
    ended = " ".join(lines[ends[0] : starts[1]])
    # out of view until its last 2 steps, never lost (it had not been seen)
    find = json.loads((out / "summary.json").read_text())["tasks"][0]
    period = json.loads((out / "summary.json").read_text())["behavior_period_s"]
    assert find["target_unseen_s"] == pytest.approx(find["duration_s"] - 2 * period)
    assert find["target_unseen_s"] > 0 and find["target_lost"] == 0
    unseen = f"target out of view {find['target_unseen_s']:.1f} s"
    assert f"find ends: success (target seen for 2 steps); {unseen}" in ended
    assert "lost" not in ended
    # the summary table says it too, beside the task's rewards (none here: no DOF acted)
    table = shown[shown.index("tiny  seed 0") :]
    find_row = " ".join(table[table.index(" find ") :].split("\n")[:2])
    assert unseen in " ".join(find_row.split())
    assert "tiny  seed 0  success" in shown  # then the summary, as show gives it
    # a line cut short by a crash ends the timeline; no events file is no run directory
    events = out / "events.jsonl"
    events.write_text(events.read_text() + '{"t": 9.9, "event": "task_')
    assert invoke("show", out, "--events")[0] == 0
    events.write_text('{"event": "task_start"}\n')  # not a run's: it is named, not the summary
    code, output = invoke("show", out, "--events")
    assert code == 2 and f"{events}: not the events of a run of missionkit" in output
    events.unlink()
    code, output = invoke("show", out, "--events")
    assert code == 2 and "no events" in output


def test_the_policy_rows_span_what_the_state_variable_takes() -> None:
    """A camera code reads over its whole [-1, 1]; a wall distance (never negative) over its
    samples' span; a single sample gave nine rows of the same state."""
    from missionkit.display import POLICY_ROWS, policy_rows

    assert policy_rows([-0.3, 0.6], "f_x") == POLICY_ROWS
    rows = policy_rows([0.2, 0.6], "wall_distance")
    assert rows[0] == pytest.approx(0.2) and rows[-1] == pytest.approx(0.6)
    single = policy_rows([1.58], "f_x")
    assert len(set(single)) == len(POLICY_ROWS) and min(single) < 1.58 < max(single)


def test_show_policy_tells_what_each_learned_dof_does(write_mission: Any, tmp_path: Path) -> None:
    from missionkit.display import POLICY_ROWS
    from missionkit.learning import SONQL

    out = tmp_path / "run"
    assert invoke("run", write_mission(), "--out", out, "--quiet")[0] == 0
    code, shown = invoke("show", out, "--policy")
    assert code == 0, shown
    yaw = SONQL.load(out / "weights" / "target_following.yaw.pt")
    table = shown[shown.index("target_following.yaw") :]
    rows = {}
    for line in table.splitlines():
        cells = line.split()
        if len(cells) == 4 and cells[0] in {f"{v:+.2f}" for v in POLICY_ROWS}:
            rows.setdefault(cells[0], cells[1:])
    assert len(rows) == len(POLICY_ROWS)
    states = yaw.database.states
    for v in POLICY_ROWS:
        greedy, q, samples = rows[f"{v:+.2f}"]
        assert greedy == f"{yaw.greedy_action([v, 0.0]):+.1f}"
        assert float(q) == pytest.approx(float(yaw.q_values([v, 0.0]).max()), abs=0.006)
        assert int(samples) == int(np.sum(np.abs(states[:, 0] - v) < 0.125))  # nearest row
    assert sum(int(r[2]) for r in rows.values()) == len(yaw.database) > 0
    # the state's names come from the run's mission, and where its samples are
    lo, hi = states[:, 0].min(), states[:, 0].max()
    caption = f"{len(yaw.database)}/{yaw.settings.database_size} samples: f_y {lo:+.2f}..{hi:+.2f}"
    assert caption in " ".join(table.split())
    # nothing to show: no checkpoints, or a file that is none
    (out / "weights" / "target_following.x.pt").write_text("not a checkpoint")
    code, output = invoke("show", out, "--policy")
    assert code == 2 and "target_following.x.pt: not a SONQL checkpoint" in output
    for f in (out / "weights").glob("*.pt"):
        f.unlink()
    code, output = invoke("show", out, "--policy")  # said, and the summary follows
    assert code == 0 and "no checkpoints: the run learned nothing" in output
    assert invoke("show", out)[1] in output


@pytest.mark.parametrize(
    ("name", "command"),
    [
        ("summary.json", ["show"]),
        ("events.jsonl", ["show", "--events"]),
        ("telemetry.csv", ["plot"]),
        ("mission.yaml", ["plot"]),  # optional: the figures go without the tank's outline
    ],
)
def test_a_run_file_that_is_a_device_is_never_read(
    write_mission: Any, tmp_path: Path, name: str, command: list[str]
) -> None:
    """A link to /dev/zero would be read without end: said and refused instead."""
    out = tmp_path / "run"
    assert invoke("run", write_mission(), "--out", out, "--quiet")[0] == 0
    (out / name).unlink()
    (out / name).symlink_to("/dev/zero")
    args = [sys.executable, "-m", "missionkit", command[0], str(out), *command[1:]]
    done = subprocess.run(args, capture_output=True, timeout=60)
    stderr = done.stderr.decode()
    assert "Traceback" not in stderr
    if name == "mission.yaml":
        assert done.returncode == 0, stderr
    else:
        assert done.returncode == 2, stderr
        assert "not a regular file" in stderr or "no telemetry.csv: not a run" in stderr


def test_ctrl_c_while_the_cli_is_imported_exits_130(monkeypatch: pytest.MonkeyPatch) -> None:
    """The command's first tenths of a second are imports (typer, rich, pydantic): a Ctrl-C
    there is an interruption as any other, not a traceback."""
    import importlib.abc

    from missionkit.__main__ import main

    class Interrupting(importlib.abc.MetaPathFinder):
        def find_spec(self, name: str, path: object, target: object = None) -> None:
            if name == "missionkit.cli":
                raise KeyboardInterrupt

    monkeypatch.delitem(sys.modules, "missionkit.cli")
    monkeypatch.setattr(sys, "meta_path", [Interrupting(), *sys.meta_path])
    with pytest.raises(SystemExit) as e:
        main()
    assert e.value.code == 130


@pytest.fixture
def own_signals() -> Any:
    """The test's SIGINT and SIGTERM handlers are put back after it."""
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    yield
    for s, handler in before.items():
        signal.signal(s, handler)


def test_signals_after_the_last_block_of_the_program_are_ignored(
    own_signals: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Restored after run's or sweep's last block, Python's handler would raise a
    KeyboardInterrupt anywhere on the program's way out: a third Ctrl-C as a sweep reported
    ended it in a traceback, killed by SIGINT (fresh-check, twenty-sixth session)."""
    from missionkit import cli

    def noop(signum: int, frame: object) -> None:
        pass

    signal.signal(signal.SIGINT, signal.default_int_handler)
    with cli._on_signals(noop, last=True):
        assert signal.getsignal(signal.SIGINT) is noop
    # called as a library (a test's CliRunner), the handlers are the caller's again
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    monkeypatch.setattr(cli._program, "running", True)
    with cli._on_signals(noop, last=True):
        pass
    assert signal.getsignal(signal.SIGINT) == signal.getsignal(signal.SIGTERM) == signal.SIG_IGN
    signal.signal(signal.SIGINT, signal.default_int_handler)
    with cli._on_signals(noop):  # not the last block: restored
        pass
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_a_press_while_the_program_stops_taking_signals_is_ignored_too(
    own_signals: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A signal that reaches Python's handler while the handlers are being swapped raises
    there: it is one more press to ignore, not a traceback."""
    from missionkit import cli

    real, presses = signal.signal, [2]

    def pressed_meanwhile(signum: int, handler: Any) -> Any:
        if presses[0]:
            presses[0] -= 1
            real(signum, handler)
            raise KeyboardInterrupt  # as Python's handler does on the way back
        return real(signum, handler)

    monkeypatch.setattr(signal, "signal", pressed_meanwhile)
    cli._ignore_signals()
    monkeypatch.undo()
    assert presses == [0]
    assert signal.getsignal(signal.SIGINT) == signal.getsignal(signal.SIGTERM) == signal.SIG_IGN


def test_a_command_with_its_output_closed_does_its_work(tmp_path: Path) -> None:
    """``missionkit tree ... >&-``: no stream to write to is no traceback (Python gives
    such a process no sys.stdout at all)."""
    mission = Path(__file__).parent.parent / "missions" / "uris_follow.yaml"
    args = [sys.executable, "-m", "missionkit", "tree", str(mission), "--format", "dot"]
    done = subprocess.run(args, stderr=subprocess.PIPE, preexec_fn=lambda: os.close(1))
    assert done.returncode == 0 and b"Traceback" not in done.stderr, done.stderr.decode()


def test_a_run_whose_reader_goes_away_runs_on_to_its_end(
    write_mission: Any, tmp_path: Path
) -> None:
    """``missionkit run ... | head -1``: once the pipe is gone its output is dropped, and the
    run, whose files are what it is for, ends as it would have (rich's own console exits 1
    at the first write, which was a crash of the run)."""
    hold = {"idle": ["target_following.yaw", "target_following.x"]}
    path = write_mission(
        [
            {"name": "first", **hold, "until": [{"duration": 0.6}]},
            {"name": "second", **hold, "until": [{"duration": 1.2}]},  # ends after the close
        ]
    )
    out = tmp_path / "run"
    args = [sys.executable, "-m", "missionkit", "run", str(path), "--out", str(out), "--realtime"]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout is not None and proc.stderr is not None
    assert b"first: success" in proc.stdout.readline()
    proc.stdout.close()  # as head does once it has its line
    stderr = proc.stderr.read()
    assert proc.wait(timeout=60) == 0, stderr.decode()
    assert b"Traceback" not in stderr and b"Exception ignored" not in stderr
    s = summary(out)
    assert s["outcome"] == "success" and [t["name"] for t in s["tasks"]] == ["first", "second"]


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs Linux's /dev/full")
def test_a_run_whose_output_cannot_be_written_runs_to_its_end_and_says_so(
    write_mission: Any, tmp_path: Path
) -> None:
    """``missionkit run ... > /dev/full``: the display's writes fail from the first, but the
    run's files are fine: the run ends as it would have (it was a crash of the run, "writing
    the run's files failed"), and what was lost is said once, with exit 1."""
    hold = {"idle": ["target_following.yaw", "target_following.x"]}
    path = write_mission([{"name": "first", **hold, "until": [{"duration": 3}]}])
    out = tmp_path / "run"
    with open("/dev/full", "w") as full:
        done = subprocess.run(
            [sys.executable, "-m", "missionkit", "run", str(path), "--out", str(out)],
            stdout=full,
            stderr=subprocess.PIPE,
        )
    stderr = done.stderr.decode()
    assert done.returncode == 1, stderr
    assert stderr == "missionkit: cannot write its output: No space left on device\n"
    s = summary(out)
    assert s["outcome"] == "success" and s["tasks"][0]["outcome"] == "success"


def test_the_policy_view_reads_a_state_outside_the_cameras_coding_across_its_samples() -> None:
    """A state of positions (m), not [-1, 1]: the rows span where the samples are, and every
    sample is counted in its nearest row."""
    from rich.console import Console

    from missionkit.display import policy_table
    from missionkit.learning import SONQL

    learner = SONQL.from_settings(state_dim=2, seed=1)
    xs = [2.0 + k / 10 for k in range(11)]
    for k, x in enumerate(xs):
        learner.observe([x, 0.0], (-1) ** k * 0.5, 0.0, [x, 0.0])
    console = Console(record=True, width=120)
    console.print(policy_table("nav.x", learner, ["x", "u"]))
    rows = [line.split() for line in console.export_text().splitlines()]
    rows = [r for r in rows if len(r) == 4 and re.fullmatch(r"[+-]\d+\.\d\d", r[0])]
    assert [r[0] for r in rows] == [f"{2.0 + i / 8:+.2f}" for i in range(9)]
    assert sum(int(r[3]) for r in rows) == len(learner.database) == len(xs)


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (None, "no summary.json: not a run directory"),
        ("{not json", "cannot read: not JSON"),
        ('{"tasks": 3}', "not a summary written by missionkit run"),
    ],
)
def test_show_of_something_else_exits_2(tmp_path: Path, content: str | None, message: str) -> None:
    if content is not None:
        (tmp_path / "summary.json").write_text(content)
    code, output = invoke("show", tmp_path)
    assert code == 2
    assert message in output


@pytest.mark.parametrize(
    ("make", "message"),
    [
        ("nothing", "{p}: does not exist"),
        ("telemetry", "{p}: not a run or sweep directory, nor a summary or report"),
        ("partial sweep", "{p}: a sweep with no report.json yet (running, or stopped before"),
        ("partial run", "{p}: a run with no summary.json yet (running, or killed before"),
    ],
)
def test_show_says_what_a_path_is_instead_of_a_run(tmp_path: Path, make: str, message: str) -> None:
    path = tmp_path / "p"
    if make == "telemetry":
        path = tmp_path / "telemetry.csv"
        path.write_text("t\n0.0\n")
    elif make == "partial sweep":  # killed before its report
        path.mkdir()
        (path / "summaries.jsonl").write_text("")
    elif make == "partial run":  # killed (kill -9) before its summary
        path.mkdir()
        (path / "telemetry.csv").write_text("t\n0.0\n")
    code, output = invoke("show", path)
    assert code == 2 and "Traceback" not in output
    assert " ".join(output.split()).startswith(message.format(p=path)), output


def test_a_divergence_stays_in_the_summary_after_a_relearn(
    write_mission: Any, tmp_path: Path
) -> None:
    """The learner that diverged is replaced by a fresh one, whose flag is down: the summary
    still says when and why each divergence happened, and the end table shows it; the fresh
    learner's own divergence is told too (it was not: the DOF had told one already)."""
    yaw = "behaviors.target_following.dofs.yaw.sonql"
    unstable = ("alpha=1", "gamma=0.99", "sweeps_per_step=1000", "update=per_sample")
    sets = [a for v in unstable for a in ("--set", f"{yaw}.{v}")]
    task = {
        "name": "learn_yaw",
        "learn": ["target_following.yaw"],
        "idle": ["target_following.x"],
        "until": [{"converged": "target_following.yaw"}],
        "timeout": 20,  # long enough for the second learner to diverge too
        "retries": 1,
        "relearn": True,
    }
    out = tmp_path / "run"
    code, shown = invoke("run", write_mission([task]), "--out", out, *sets)
    assert code == 1, shown
    d = summary(out)["learning"]["target_following.yaw"]
    logged = [e for e in events(out) if e["event"] == "divergence"]
    assert d["relearned"] == 1 and len(logged) == 2, logged  # each learner its own (was 1)
    assert d["divergences"] == [{"t": e["t"], "reason": e["reason"]} for e in logged]
    assert all(e["reason"] for e in logged)
    flat = " ".join(shown.split())
    assert all(f"diverged at {e['t']:.1f} s" in flat for e in logged)


def test_the_summary_table_says_how_long_each_dof_learned_and_adapted() -> None:
    from rich.console import Console

    from missionkit.display import summary_table

    def dof(conv: int | None, learned: int, adapted: int) -> dict[str, Any]:
        return {
            "iterations_to_converge": conv,
            "learning_iterations": learned,
            "adapting_iterations": adapted,
            "final_mean_reward": 0.9,
            "diverged": None,
        }

    s = {
        "mission": "m", "seed": 1, "outcome": "success", "sim_time_s": 9.0,
        "wall_time_s": 0.1, "real_time_factor": 90.0, "steps": 30, "tasks": [],
        "learning": {"b.x": dof(12, 40, 0), "b.yaw": dof(None, 70, 123)},
        "safety": {"min_wall_distance_m": 0.5, "collisions": 0},
    }  # fmt: skip
    console = Console(record=True, width=120)
    console.print(summary_table(s))
    lines = console.export_text().splitlines()
    head = next(line for line in lines if "adapted for" in line)
    assert head.index("learned for") < head.index("adapted for") < head.index("final mean20")
    x = next(line for line in lines if line.strip().startswith("b.x"))
    yaw = next(line for line in lines if line.strip().startswith("b.yaw"))
    assert x.split()[1:] == ["12", "it.", "40", "it.", "-", "0.90"]
    assert yaw.split()[1:] == ["not", "converged", "70", "it.", "123", "it.", "0.90"]
    # a DOF that acted from its weights only: its learning happened elsewhere
    s["learning"]["b.yaw"] = dof(None, 0, 0)
    for weights, said in ((None, "did not learn"), ("runs/a", "did not learn (from --weights)")):
        console = Console(record=True, width=120)
        console.print(summary_table(s | {"weights": weights}))
        yaw = next(line for line in console.export_text().splitlines() if "b.yaw" in line)
        assert " ".join(yaw.split()[1:]) == f"{said} 0 it. - 0.90"
    console = Console(record=True, width=120)  # a mission that learns nothing: no table
    console.print(summary_table(s | {"learning": {}}))
    shown = console.export_text()
    assert "learning" not in shown and "min wall distance" in shown


def test_default_run_directory_is_under_runs(
    write_mission: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = write_mission([{"name": "short", "until": [{"duration": 0.6}]}])
    monkeypatch.chdir(tmp_path)
    code, output = invoke("run", path, "--quiet")
    assert code == 0, output
    (made,) = (tmp_path / "runs").iterdir()
    assert made.name.startswith("tiny-")
    assert summary(made)["steps"] == 2


def test_runs_started_in_the_same_second_take_two_directories(
    write_mission: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The default directory is made as its name is chosen: a name found free and made
    later was once taken in between by a run started in the same second, and the second
    run failed writing its files (exit 1)."""
    from datetime import datetime

    import missionkit.runner as runner_module
    from missionkit.runner import MissionRun

    class FrozenClock(datetime):
        @classmethod
        def now(cls, tz: Any = None) -> FrozenClock:
            return cls(2024, 5, 6, 7, 8, 9)

    monkeypatch.setattr(runner_module, "datetime", FrozenClock)
    build = MissionRun.__init__

    def another_run_starts(self: MissionRun, *args: Any) -> None:
        runner_module.default_run_dir("tiny").mkdir(exist_ok=True)  # and makes its directory
        build(self, *args)

    monkeypatch.setattr(MissionRun, "__init__", another_run_starts)
    path = write_mission([{"name": "short", "until": [{"duration": 0.6}]}])
    monkeypatch.chdir(tmp_path)
    code, output = invoke("run", path, "--quiet")
    assert code == 0, output
    assert summary(tmp_path / "runs" / "tiny-20240506-070809")["steps"] == 2
    assert not any((tmp_path / "runs" / "tiny-20240506-070809-2").iterdir())  # the other's


@pytest.mark.parametrize(("least", "met"), [(-1.0, True), (0.99, False)])
def test_strict_fails_a_run_that_misses_a_bar(
    write_mission: Any, tmp_path: Path, least: float, met: bool
) -> None:
    """A bar is a measure: only with --strict does missing it make the exit code 1."""
    learn = {
        "name": "learn_yaw",
        "learn": ["target_following.yaw"],
        "idle": ["target_following.x"],
        "until": [{"duration": 3.0}],
        "expect": {"mean_reward": {"target_following": {"yaw": least}}},
    }
    path = write_mission([learn])
    assert invoke("run", path, "--out", tmp_path / "a", "--quiet")[0] == 0
    code, output = invoke("run", path, "--out", tmp_path / "b", "--quiet", "--strict")
    mean = summary(tmp_path / "b")["tasks"][0]["mean_reward"]["target_following.yaw"]
    assert (mean >= least) is met  # 3 s into learning from scratch: far from 0.99
    assert code == (0 if met else 1), output
    bar = f"target_following.yaw: mean reward >= {least:g} in learn_yaw"
    assert (f"--strict: not met: {bar} ({mean:.3f})" in output) is not met
    # a sweep too: exit 1 when a run missed a bar, whichever
    code, _ = invoke("sweep", path, "--seeds", "0", "--out", tmp_path / "s", "--quiet", "--strict")
    assert code == (0 if met else 1)


def test_task_timeout_fails_the_mission_and_skips_later_tasks(
    write_mission: Any, tmp_path: Path
) -> None:
    path = write_mission(
        [
            {
                "name": "learn_yaw",
                "learn": ["target_following.yaw"],
                # over 1 m from the wall: it cannot get within 1 cm of it in 3 s
                "until": [{"wall_distance_below": 0.01}],
                "timeout": 3,
            },
            {"name": "never_run", "until": [{"duration": 1}]},
        ]
    )
    out = tmp_path / "run"
    code, output = invoke("run", path, "--out", out, "--quiet")
    assert code == 1, output
    s = summary(out)
    check_summary_contract(s)
    assert s["outcome"] == "failure"
    assert [(t["name"], t["outcome"]) for t in s["tasks"]] == [("learn_yaw", "failure")]
    assert s["sim_time_s"] == pytest.approx(3.0)
    assert s["steps"] == 10
    started = [e["task"] for e in events(out) if e["event"] == "task_start"]
    assert started == ["learn_yaw"]


def test_abort_condition_aborts_the_mission(write_mission: Any, tmp_path: Path) -> None:
    path = write_mission(
        [
            # Always true: no point of a 4.5 m tank is 5 m from the wall.
            {
                "name": "doomed",
                "until": [{"duration": 10}],
                "abort": [{"wall_distance_below": 5.0}],
            },
            {"name": "never_run", "until": [{"duration": 1}]},
        ]
    )
    out = tmp_path / "run"
    code, output = invoke("run", path, "--out", out, "--quiet")
    assert code == 1, output
    s = summary(out)
    check_summary_contract(s, rewarded=False)  # one step: no learning sample yet
    assert s["outcome"] == "aborted"
    assert [(t["name"], t["outcome"]) for t in s["tasks"]] == [("doomed", "aborted")]
    assert s["steps"] == 1
    assert [e["event"] for e in events(out) if e["event"].startswith("task_")] == [
        "task_start",
        "task_end",
    ]


# --------------------------------------------------------------------------- interruption


def session_processes(sid: int) -> list[int]:
    """The processes still alive in session ``sid`` (Linux's /proc)."""
    alive = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                if os.getsid(int(entry)) == sid:
                    alive.append(int(entry))
            except OSError:  # gone meanwhile, or not ours to ask
                pass
    return alive


def interrupt(
    args: list[str],
    path: Path,
    lines: int,
    signum: int,
    limit: float = 60,
    times: int = 1,
    group: bool = False,
    stderr_to: list[bytes] | None = None,
) -> bytes:
    """Run ``args``, send ``signum`` (``times`` times, 50 ms apart: a user pressing Ctrl-C
    again; with ``group``, to its whole process group, as a job scheduler ends a job) once
    ``path`` has more than ``lines`` lines, and return its stdout (its stderr appended to
    ``stderr_to``); it must exit 130 without a traceback, leaving no process behind."""
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    proc = subprocess.Popen(
        args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, start_new_session=True
    )
    try:
        deadline = time.monotonic() + limit
        while not (path.exists() and len(path.read_bytes().splitlines()) > lines):
            if proc.poll() is not None or time.monotonic() > deadline:
                pytest.fail(f"no {lines} lines in {path} ({proc.poll()}): {proc.communicate()}")
            time.sleep(0.05)
        for _ in range(times):
            if group:
                os.killpg(proc.pid, signum)
            else:
                proc.send_signal(signum)
            time.sleep(0.05)
        try:
            stdout, stderr = proc.communicate(timeout=60)
        except subprocess.TimeoutExpired:  # hung, or its workers hold the pipes: killed below
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            for pid in session_processes(proc.pid):
                os.kill(pid, signal.SIGKILL)
            proc.communicate()
            pytest.fail(f"{args[3]} did not end within 60 s of the signal")
    finally:
        if proc.poll() is None:
            # the whole session: workers left behind would hold its pipes open forever
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
        deadline = time.monotonic() + 5
        while session_processes(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.05)
        left = session_processes(proc.pid)
        for pid in left:
            os.kill(pid, signal.SIGKILL)
    assert proc.returncode == 130, stderr.decode()
    assert b"Traceback" not in stdout + stderr and b"Exception ignored" not in stderr
    assert not left, f"processes left running: {left}"
    if stderr_to is not None:
        stderr_to.append(stderr)
    return stdout


@pytest.mark.parametrize(
    ("signum", "realtime", "times"),
    [
        (signal.SIGINT, False, 1),
        (signal.SIGTERM, False, 1),
        (signal.SIGINT, True, 1),
        (signal.SIGINT, False, 3),
    ],
    ids=["SIGINT", "SIGTERM", "SIGINT-realtime", "SIGINT-thrice"],
)
def test_signal_interrupts_the_run_cleanly(
    write_mission: Any, tmp_path: Path, signum: int, realtime: bool, times: int
) -> None:
    path = write_mission(
        [
            {
                "name": "forever",
                "learn": ["target_following.yaw"],
                "until": [{"duration": 100000}],
            }
        ]
    )
    out = tmp_path / "run"
    args = [sys.executable, "-m", "missionkit", "run", str(path), "--out", str(out), "--quiet"]
    if realtime:
        args.append("--realtime")
    interrupt(args, out / "telemetry.csv", 3, signum, times=times)
    s = summary(out)
    check_summary_contract(s)
    assert s["outcome"] == "interrupted"
    assert s["tasks"][-1]["outcome"] == "interrupted"
    cols = read_telemetry(out / "telemetry.csv")
    assert len(cols["t"]) == s["steps"] >= 3
    assert float(cols["t"][-1]) == pytest.approx(s["sim_time_s"])
    if realtime:
        assert s["sim_time_s"] < 60  # paced: nowhere near the end
    assert [e["event"] for e in events(out)][-1] == "task_end"
    for ref in LEARNED:
        SONQL.load(out / "weights" / f"{ref}.pt")


# --------------------------------------------------------------------------- bad input


def test_bad_set_value_exits_2_naming_the_field(write_mission: Any, tmp_path: Path) -> None:
    out = tmp_path / "run"
    code, output = invoke(
        "run",
        write_mission(),
        "--out",
        out,
        "--set",
        "behaviors.target_following.dofs.yaw.sonql.alpha=-1",
    )
    assert code == 2
    assert "behaviors.target_following.dofs.yaw.sonql.alpha" in output
    assert not out.exists()


def test_set_of_an_unknown_path_exits_2(write_mission: Any, tmp_path: Path) -> None:
    out = tmp_path / "run"
    code, output = invoke("run", write_mission(), "--out", out, "--set", "tasks.0.no_such=1")
    assert code == 2
    assert "tasks.0.no_such" in output
    assert not out.exists()


def test_malformed_set_exits_2(write_mission: Any, tmp_path: Path) -> None:
    code, output = invoke("run", write_mission(), "--out", tmp_path / "r", "--set", "seed")
    assert code == 2
    assert "PATH=VALUE" in output


def test_existing_out_directory_exits_2_and_is_untouched(
    write_mission: Any, tmp_path: Path
) -> None:
    out = tmp_path / "taken"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    before = os.stat(out / "notes.txt")
    code, output = invoke("run", write_mission(), "--out", out, "--quiet")
    assert code == 2
    assert "--out" in output and "exists" in output
    assert [p.name for p in out.iterdir()] == ["notes.txt"]
    assert (out / "notes.txt").read_text() == "keep me"
    assert os.stat(out / "notes.txt").st_mtime_ns == before.st_mtime_ns


def test_out_that_cannot_be_created_exits_2(write_mission: Any, tmp_path: Path) -> None:
    (tmp_path / "a_file").write_text("keep me")
    out = tmp_path / "a_file" / "run"
    code, output = invoke("run", write_mission(), "--out", out, "--quiet")
    assert code == 2, output
    assert "--out: cannot create" in output and str(out) in output
    assert (tmp_path / "a_file").read_text() == "keep me"


def test_a_write_failure_mid_run_exits_1_with_the_files_so_far(
    write_mission: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from missionkit.telemetry import RunDirectory

    rows = 0
    real_row = RunDirectory.row

    def row_then_disk_full(self: RunDirectory, values: Any) -> None:
        nonlocal rows
        rows += 1
        if rows > 5:
            raise OSError(28, "No space left on device")
        real_row(self, values)

    monkeypatch.setattr(RunDirectory, "row", row_then_disk_full)
    out = tmp_path / "run"
    code, output = invoke("run", write_mission(), "--out", out, "--quiet")
    assert code == 1, output
    assert "writing the run's files failed: No space left on device" in output
    assert len(read_telemetry(out / "telemetry.csv")["t"]) == 5
    assert summary(out)["outcome"] == "failure"
    # the summary that cannot be saved is shown all the same (not with --quiet)
    from missionkit.telemetry import RunDirectory as Files

    def full(self: Files, values: Any) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Files, "summary", full)
    code, output = invoke("run", write_mission(), "--out", tmp_path / "shown")
    assert code == 1 and "tiny  seed 0  failure" in output, output
    assert "writing the run's files failed: No space left on device" in output
    assert not (tmp_path / "shown" / "summary.json").exists()


@pytest.mark.parametrize("kind", ["file", "missing", "empty_dir", "garbage", "truncated", "misfit"])
def test_bad_weights_exit_2(write_mission: Any, tmp_path: Path, kind: str) -> None:
    from missionkit.learning.sonql import SONQL

    weights = tmp_path / "w"
    checkpoint = weights / "weights" / f"{LEARNED[1]}.pt"
    if kind == "file":
        weights.write_text("not a run")
    elif kind != "missing":
        weights.mkdir()
    if kind in ("truncated", "misfit"):
        SONQL.from_settings(hidden=[4] if kind == "misfit" else [6]).save(checkpoint)
    if kind == "truncated":
        checkpoint.write_bytes(checkpoint.read_bytes()[:100])
    elif kind == "garbage":
        checkpoint.parent.mkdir()
        checkpoint.write_bytes(b"not a checkpoint")
    out = tmp_path / "run"
    code, output = invoke("run", write_mission(), "--out", out, "--weights", weights)
    assert code == 2, output
    assert "--weights" in output and str(weights) in output
    assert "Traceback" not in output
    if kind in ("garbage", "truncated"):
        assert "not a SONQL checkpoint" in output and LEARNED[1] in output
    if kind == "misfit":  # the mission's hidden [6] against the checkpoint's [4]
        assert "hidden [4] (wanted [6])" in output
    if kind == "missing":
        assert f"--weights: {weights} does not exist" in output
    assert not out.exists()


@pytest.mark.parametrize("option", [("--seed", "-1"), ("--set", "seed=-1")])
def test_negative_seed_exits_2(write_mission: Any, tmp_path: Path, option: tuple[str, str]) -> None:
    out = tmp_path / "run"
    code, output = invoke("run", write_mission(), "--out", out, "--quiet", *option)
    assert code == 2
    assert "seed" in output or "non-negative" in output
    assert "--weights" not in output  # the seed, not the weights, is wrong
    assert not out.exists()


def test_an_out_directory_that_cannot_be_made_exits_2(
    write_mission: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = write_mission()
    (tmp_path / "gone").symlink_to(tmp_path / "nowhere")  # a dangling link
    code, output = invoke("run", path, "--out", tmp_path / "gone" / "run", "--quiet")
    assert code == 2 and f"--out: cannot create {tmp_path / 'gone' / 'run'}: " in output
    code, output = invoke("run", path, "--out", tmp_path / "gone", "--quiet")
    assert code == 2 and f"--out: {tmp_path / 'gone'} already exists" in output
    monkeypatch.chdir(tmp_path)
    (tmp_path / "runs").symlink_to(tmp_path / "nowhere")
    for command in ("run", "sweep"):  # once, a search for a free name that never ended
        code, output = invoke(command, path, "--quiet")
        assert code == 2
        assert "--out: cannot create runs/ (where a run goes without --out): File exists" in output


def test_a_run_stopped_before_it_starts_leaves_no_directory(
    write_mission: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Ctrl-C while the learners are built (numba compiles them on a first run) or a build
    that fails: the directory claimed for the run is removed, being still empty."""
    from missionkit.runner import MissionRun

    def interrupted(self: MissionRun, *args: Any) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(MissionRun, "__init__", interrupted)
    path = write_mission()
    code, _ = invoke("run", path, "--out", tmp_path / "nest" / "a" / "run", "--quiet")
    assert code == 130 and not (tmp_path / "nest").exists()  # nor the parents made for it
    (tmp_path / "kept").mkdir()
    code, _ = invoke("run", path, "--out", tmp_path / "kept" / "run", "--quiet")
    assert code != 0 and [*tmp_path.joinpath("kept").iterdir()] == []  # a parent of the user's
    monkeypatch.chdir(tmp_path)
    code, _ = invoke("run", path, "--quiet")
    assert code != 0 and not (tmp_path / "runs").exists()

    def terminated(self: MissionRun, *args: Any) -> None:  # `kill` while it compiles
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)  # the handler interrupts this

    monkeypatch.setattr(MissionRun, "__init__", terminated)
    code, _ = invoke("run", path, "--out", tmp_path / "term", "--quiet")
    assert code == 130 and not (tmp_path / "term").exists()


def test_missing_mission_file_exits_2(tmp_path: Path) -> None:
    code, output = invoke("run", tmp_path / "nope.yaml", "--out", tmp_path / "run")
    assert code == 2
    assert "nope.yaml" in output
    assert not (tmp_path / "run").exists()


# --------------------------------------------------------------------------- --weights


def test_weights_of_a_converged_run_skip_its_learning(write_mission: Any, tmp_path: Path) -> None:
    path = write_mission(
        [
            {
                "name": "learn_yaw",
                "learn": ["target_following.yaw"],
                "idle": ["target_following.x"],
                "until": [{"converged": "target_following.yaw"}],
                "timeout": 100,
            }
        ]
    )
    first, second = tmp_path / "first", tmp_path / "second"
    code, output = invoke("run", path, "--seed", "7", "--out", first, "--quiet")
    assert code == 0, output
    s1 = summary(first)
    assert isinstance(s1["learning"]["target_following.yaw"]["iterations_to_converge"], int)
    code, output = invoke(
        "run", path, "--seed", "7", "--out", second, "--weights", first, "--quiet"
    )
    assert code == 0, output
    s2 = summary(second)
    assert s1["weights"] is None and s2["weights"] == str(first)
    converged_at = torch.load(first / "weights" / "target_following.yaw.pt")["counters"]
    at = converged_at["converged_at"]
    assert at == s1["learning"]["target_following.yaw"]["iterations_to_converge"]  # as said
    (task,) = s2["tasks"]
    assert (task["outcome"], task["steps"], task["duration_s"]) == ("success", 0, 0.0)
    assert task["reason"] == (
        f"skipped: target_following.yaw (after {at} iterations) had converged where its "
        "--weights come from"
    )
    assert s2["steps"] == 0 and s2["learning"]["target_following.yaw"]["learning_iterations"] == 0
    # a run from that run's weights skips it too: what the checkpoint says is kept
    third = tmp_path / "third"
    assert invoke("run", path, "--out", third, "--weights", second, "--quiet")[0] == 0
    assert summary(third)["tasks"][0]["reason"] == task["reason"]
    # a task that must also run a while is run, and the DOF's learning goes on from its weights
    longer = ["--set", "tasks.0.until=[{all: [{converged: target_following.yaw}, {duration: 3}]}]"]
    fourth = tmp_path / "fourth"
    assert invoke("run", path, *longer, "--out", fourth, "--weights", first, "--quiet")[0] == 0
    assert summary(fourth)["tasks"][0]["steps"] >= 10


def test_run_shows_the_missions_warnings_unless_quiet_or_trained(
    finished: dict[str, Any], tmp_path: Path
) -> None:
    # In the tiny mission's "hold" X acts greedily, and no task learns it.
    short = ["--set", "tasks.0.until.0.duration=0.9", "--set", "tasks.1.until.0.duration=0.3"]
    args = ["run", str(finished["path"]), *short]
    first = cli.invoke(app, [*args, "--out", str(tmp_path / "a")])
    assert first.exit_code == 0, first.output
    assert "tasks.1.name: warning: 'target_following.x' acts greedily" in first.stderr
    assert "warning" not in first.stdout
    quiet = cli.invoke(app, [*args, "--out", str(tmp_path / "b"), "--quiet"])
    assert (quiet.exit_code, quiet.output) == (0, "")
    # An earlier run's checkpoint of X starts it trained: nothing to warn of.
    weights = ["--weights", str(finished["dir"])]
    trained = cli.invoke(app, [*args, "--out", str(tmp_path / "c"), *weights])
    assert trained.exit_code == 0, trained.output
    assert "warning" not in trained.output


# --------------------------------------------------------------------------- determinism


def test_same_seed_twice_gives_the_same_run_directory(write_mission: Any, tmp_path: Path) -> None:
    path = write_mission()
    dirs = [tmp_path / "a", tmp_path / "b", tmp_path / "c"]
    for out, seed in zip(dirs, ["4", "4", "5"], strict=True):
        code, output = invoke("run", path, "--seed", seed, "--out", out, "--quiet")
        assert code == 0, output
    a, b, c = dirs
    for name in ("telemetry.csv", "events.jsonl", "mission.yaml"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    assert (a / "telemetry.csv").read_bytes() != (c / "telemetry.csv").read_bytes()
    wall = ("wall_time_s", "real_time_factor")
    sa, sb = summary(a), summary(b)
    assert {k: v for k, v in sa.items() if k not in wall} == {
        k: v for k, v in sb.items() if k not in wall
    }
    assert summary(c)["seed"] == 5


def test_a_run_directory_runs_again_with_its_seed_and_the_mission_s_own_profile(
    write_mission: Any, tmp_path: Path
) -> None:
    profile = tmp_path / "vehicles" / "mine.yaml"
    profile.parent.mkdir()
    text = (ROOT / "missionkit" / "profiles" / "uris.yaml").read_text(encoding="utf-8")
    profile.write_text(text.replace("name: uris", "name: mine"), encoding="utf-8")
    first, again = tmp_path / "first", tmp_path / "again"
    mission = write_mission(vehicle="vehicles/mine.yaml")
    code, output = invoke("run", mission, "--seed", "7", "--out", first, "--quiet")
    assert code == 0, output
    assert (first / "vehicle.yaml").read_text(encoding="utf-8") == profile.read_text("utf-8")
    profile.unlink()  # the run directory alone is enough to run it again
    code, output = invoke("run", first / "mission.yaml", "--out", again, "--quiet")
    assert code == 0, output
    assert summary(again)["seed"] == summary(first)["seed"] == 7  # the run's, not the file's
    for name in ("telemetry.csv", "events.jsonl", "mission.yaml", "vehicle.yaml"):
        assert (again / name).read_bytes() == (first / name).read_bytes(), name


def test_a_run_directory_run_again_by_other_code_says_so(
    write_mission: Any, tmp_path: Path
) -> None:
    """A default the file leaves out may have changed since: the replay may differ."""
    first = tmp_path / "first"
    code, output = invoke("run", write_mission(), "--out", first, "--quiet")
    assert code == 0, output
    code, output = invoke("run", first / "mission.yaml", "--out", tmp_path / "same")
    assert code == 0 and "its run was made by" not in output, output
    made = summary(first)
    (first / "summary.json").write_text(
        json.dumps(made | {"code": {"missionkit": "0.0.1", "sha256": "ab" * 32}}), "utf-8"
    )
    code, output = invoke("run", first / "mission.yaml", "--out", tmp_path / "other")
    assert code == 0, output
    said = f"{first / 'mission.yaml'}: warning: its run was made by missionkit 0.0.1 (code abab"
    assert said in output and made["code"]["sha256"][:12] in output, output
    del made["code"]  # a run of a version that did not record its code
    (first / "summary.json").write_text(json.dumps(made), "utf-8")
    code, output = invoke("run", first / "mission.yaml", "--out", tmp_path / "old", "--quiet")
    assert code == 0 and "warning" not in output, output  # --quiet: no warnings
    code, output = invoke("run", first / "mission.yaml", "--out", tmp_path / "old2")
    assert "made by a missionkit that did not record its code" in output, output


def test_the_live_view_renders_in_the_loop_thread_while_the_run_goes(write_mission: Any) -> None:
    """On a terminal the status panel is drawn as the run goes (no refresh thread)."""
    import io
    import threading

    from rich.console import Console

    from missionkit.display import LiveView
    from missionkit.runner import MissionRun, RunOptions

    console = Console(file=io.StringIO(), force_terminal=True, width=100)
    run = MissionRun(load_mission(write_mission()), RunOptions(seed=0, max_sim_time=6.0))
    threads = threading.active_count()
    with LiveView(console, run, interval=0.0) as view:
        assert threading.active_count() == threads
        result = run.run(on_step=view)
    assert result.summary["steps"] > 0
    drawn = console.file.getvalue()  # type: ignore[attr-defined]
    assert drawn.count("missionkit run") >= 2  # redrawn, not drawn once
    assert "learned DOF" in drawn and "sim " in drawn


def test_the_status_panel_shows_a_dash_before_any_reward() -> None:
    from rich.console import Console

    from missionkit.display import status_panel
    from missionkit.runner import DofStatus, RunStatus

    def drawn(mean: float, mode: str = "greedy", wall: float = 0.1, width: int = 100) -> str:
        dofs = {"target_following.yaw": DofStatus(mode, mean, 0.0, 0, None)}
        status = RunStatus("t", "-", 1.0, wall, 3, False, 1.0, 0, dofs, {}, {})
        console = Console(record=True, width=width)
        console.print(status_panel(status, "m"))
        return console.export_text()

    def mean_cell(text: str) -> str:
        row = next(line for line in text.splitlines() if line.startswith("│ yaw "))
        return row.split()[3]  # after the border, the DOF (named short) and its mode

    assert mean_cell(drawn(math.nan)) == "-"
    assert mean_cell(drawn(0.25)) == "0.25"
    assert mean_cell(drawn(-1.0, "idle")) == "-"  # an idle DOF's rewards are others' doing
    assert "(-)" in drawn(0.25, wall=0.1) and "(2x)" in drawn(0.25, wall=0.5)
    narrow = drawn(0.25, width=40)
    assert "│ yaw " in narrow and "…" not in narrow  # named short and folded, not cut
    status = RunStatus("t", "-", 1.0, 1.0, 3, False, 1.0, 0, {}, {}, {})
    console = Console(record=True, width=100)
    console.print(status_panel(status, "m"))
    assert "learned DOF" not in console.export_text()  # no DOF, no empty table


def test_numbers_show_no_negative_zero() -> None:
    from missionkit.display import fixed

    assert fixed(-0.00001, ".3f") == "0.000"
    assert fixed(-0.0006, ".3f") == "-0.001"
    assert fixed(0.25, ".2f") == "0.25"
    assert fixed(-1234.0, ",.0f") == "-1,234" and fixed(-0.4, ",.0f") == "0"
    assert fixed(-1000.0, ",.0f") == "-1,000"


def test_a_behavior_that_crashes_is_named_and_the_run_summarized(
    write_mission: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A plug-in whose step raised gave ~90 lines of rich traceback, no summary, and an
    error that named no behavior: the summary comes first, then the traceback (a bug's
    author needs it), then which behavior it was."""
    from missionkit.behaviors.preprogrammed import Repulsion

    real = Repulsion.step

    def broken(self: Repulsion, obs: Any) -> Any:
        if obs.t >= 1.5:
            raise ZeroDivisionError("the plug-in's bug")
        return real(self, obs)

    monkeypatch.setattr(Repulsion, "step", broken)
    out = tmp_path / "run"
    result = cli.invoke(app, ["run", str(write_mission()), "--out", str(out)])
    assert result.exit_code == 1, result.output
    said = (
        "ZeroDivisionError: the plug-in's bug (in the step of behavior 'wall_avoidance' (type "
        "repulsion))"
    )
    assert result.stderr.splitlines()[-1] == f"missionkit: the run crashed: {said}"
    assert "Traceback (most recent call last)" in result.stderr  # plain, not rich's boxes
    assert "tasks" in result.stdout and str(out) in result.stdout  # the summary, and where
    s = summary(out)
    assert s["error"] == said and s["outcome"] == "failure"


def test_weights_of_another_vehicle_are_said(write_mission: Any, tmp_path: Path) -> None:
    """ODIN's x took URIS's checkpoint without a word (the DOF names and network fit):
    the checkpoint names its vehicle, and a run on another one is warned."""
    tasks = [{"name": "learn_yaw", "learn": ["target_following.yaw"],
              "idle": ["target_following.x"], "until": [{"duration": 3}]}]  # fmt: skip
    first = tmp_path / "first"
    assert invoke("run", write_mission(tasks), "--out", first, "--quiet")[0] == 0
    assert torch.load(first / "weights" / "target_following.yaw.pt")["vehicle"] == "uris"
    uris = Path(__file__).resolve().parent.parent / "missionkit" / "profiles" / "uris.yaml"
    copy = tmp_path / "uris_copy.yaml"
    copy.write_text(uris.read_text(encoding="utf-8").replace("name: uris", "name: uris_copy"))
    other = write_mission(tasks, file="other.yaml", vehicle=str(copy))
    result = cli.invoke(
        app, ["run", str(other), "--out", str(tmp_path / "b"), "--weights", str(first)]
    )
    assert result.exit_code == 0, result.output
    assert (
        "--weights: warning: target_following.yaw: its checkpoint was learned on vehicle 'uris', "
        "and this run's is 'uris_copy'"
    ) in " ".join(result.stderr.split())
    # its own checkpoints now name the vehicle they learn on; the same vehicle: no warning
    assert (
        torch.load(tmp_path / "b" / "weights" / "target_following.yaw.pt")["vehicle"] == "uris_copy"
    )
    same = cli.invoke(app, ["run", str(write_mission(tasks, file="same.yaml")), "--out",
                            str(tmp_path / "c"), "--weights", str(first)])  # fmt: skip
    assert same.exit_code == 0 and "warning" not in same.stderr


def test_a_learner_that_diverges_is_a_warning_that_quiet_silences(tmp_path: Path) -> None:
    """The learner's log line went out raw through Python's last-resort handler, --quiet
    or not (a sweep's workers too)."""
    diverging = "behaviors.target_following.dofs.x.reward.regions.0.reward=1e9"
    mission = ROOT / "missions" / "uris_wall.yaml"
    code, output = invoke("run", mission, "--set", diverging, "--out", tmp_path / "a")
    assert code == 0, output
    assert "\nwarning: SONQL diverged: sweep " in output
    code, output = invoke("run", mission, "--set", diverging, "--out", tmp_path / "b", "--quiet")
    assert (code, output) == (0, "")
    assert "diverged" in (tmp_path / "b" / "summary.json").read_text()  # said there all the same
