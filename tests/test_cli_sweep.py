"""``missionkit sweep``: one run per seed, the report across them, what is kept on disk."""

from __future__ import annotations

import json
import os
import re
import shlex
import signal
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
from conftest import BASE_MISSION, PLUGIN
from test_cli_run import interrupt, invoke, session_processes
from typer.testing import CliRunner

from missionkit.cli import app, parse_seeds, parse_vary
from missionkit.mission.base import plural
from missionkit.sweep import counts, run_seed, share, task_mean

WALL_FIELDS = ("wall_time_s", "real_time_factor")

#: A few seconds of learning, then a hold: short runs whose outcome is a success.
SHORT = [
    {
        "name": "learn_yaw",
        "learn": ["target_following.yaw"],
        "idle": ["target_following.x"],
        "until": [{"duration": 3}],
    },
    {"name": "hold", "until": [{"duration": 1.5}]},
]


def lines(path: Path) -> list[dict[str, Any]]:
    return [json.loads(x) for x in path.read_text().splitlines()]


def without_wall_times(summary: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in summary.items() if k not in WALL_FIELDS}


@pytest.mark.parametrize(
    ("text", "seeds"),
    [
        ("7", [7]),
        ("0-3", [0, 1, 2, 3]),
        ("3,1, 2", [3, 1, 2]),
        ("0-1,5-6,1", [0, 1, 5, 6]),
        ("0-999999,5", list(range(1_000_000))),  # a million, each once: not over the cap
    ],
)
def test_seeds_are_numbers_lists_and_ranges(text: str, seeds: list[int]) -> None:
    assert parse_seeds(text) == seeds


@pytest.mark.parametrize("text", ["", "a", "1-", "-3", "5-2", "1,,2", "1.5"])
def test_malformed_seeds_are_refused(text: str) -> None:
    with pytest.raises(ValueError):
        parse_seeds(text)


@pytest.mark.parametrize("workers", ["1", "2"])
def test_a_sweep_runs_each_seed_as_run_would_and_reports_across_them(
    write_mission: Any, tmp_path: Path, workers: str
) -> None:
    path = write_mission(SHORT)
    out = tmp_path / "sweep"
    args = ("sweep", path, "--seeds", "0-2", "--workers", workers, "--out", out)
    code, output = invoke(*args, "--quiet")
    assert code == 0, output
    runs = lines(out / "summaries.jsonl")
    assert [r["seed"] for r in runs] == [0, 1, 2]
    for r in runs:  # each a pure function of (mission, seed)
        assert without_wall_times(r) == without_wall_times(run_seed(str(path), r["seed"]))
    report = json.loads((out / "report.json").read_text())
    assert report["seeds"] == [0, 1, 2] and report["focus"] == "hold"
    assert report["interrupted"] is False and report["stopped"] is None
    # each succeeded; the learners that, 4.5 s into learning, earned a mean reward below
    # 0.7 in the focus task (the mission expects nothing) are listed per DOF, worst first
    assert report["failed"] == []
    for ref in runs[0]["learning"]:
        means = [(r["seed"], task_mean(r, "hold", ref)) for r in runs]
        low = sorted([(s, m) for s, m in means if m is not None and m < 0.7], key=lambda p: p[1])
        poor = report["poor"].get(f"{ref}: mean reward >= 0.7 in hold", [])
        assert [tuple(p) for p in poor] == low
    assert report["report"]["missions that succeed"] == share(3, 3)
    assert report["report"]["collisions"] == "0"
    unseen = [t["target_unseen_s"] for r in runs for t in r["tasks"] if t["name"] == "hold"]
    shown = f"median {statistics.median(unseen):.1f} s, max {max(unseen):.1f} s"
    assert report["report"]["target out of view in hold"] == shown
    assert "missions that succeed" in output and "3/3" in output
    assert "warning" not in output  # --quiet
    assert str(out / "summaries.jsonl") in output


def test_a_sweep_focuses_on_the_last_task_that_expects_something_and_counts_its_bars(
    write_mission: Any, tmp_path: Path
) -> None:
    learn = {**SHORT[0], "expect": {"mean_reward": {"target_following": {"yaw": 0.99}}}}
    path = write_mission([learn, SHORT[1]])
    out = tmp_path / "s"
    code, output = invoke("sweep", path, "--seeds", "0-1", "--out", out, "--quiet")
    assert code == 0, output  # a bar missed is a measure, not a failed run
    report = json.loads((out / "report.json").read_text())
    assert report["focus"] == "learn_yaw"
    measure = "target_following.yaw: mean reward >= 0.99 in learn_yaw"
    means = {
        r["seed"]: task_mean(r, "learn_yaw", "target_following.yaw")
        for r in lines(out / "summaries.jsonl")
    }
    low = sorted(
        [(s, m) for s, m in means.items() if m is not None and m < 0.99], key=lambda p: p[1]
    )
    assert low  # 3 s into learning from scratch
    assert [tuple(p) for p in report["poor"][measure]] == low
    assert f"not met: {measure}, in {len(low)} run" in output
    assert list(report["poor"]) == [measure]  # x, greedy in hold, is held to no bar
    # a report from before `expect` listed the runs below 0.7 in the focus task per DOF
    old = report | {"poor": {"target_following.yaw": report["poor"][measure]}}
    (out / "report.json").write_text(json.dumps(old))
    code, shown = invoke("show", out)
    assert code == 0
    assert "not met: target_following.yaw: mean reward >= 0.7 in learn_yaw, in" in shown
    # a wall-distance bar is no DOF's, whatever its name holds
    wall = "minimum wall distance > 1.5 m in learn_yaw"
    (out / "report.json").write_text(json.dumps(report | {"poor": {wall: [[0, 1.2]]}}))
    code, shown = invoke("show", out)
    assert code == 0 and f"not met: {wall}, in 1 run: seeds 0 (1.200)" in shown


def test_failing_seeds_exit_1_and_say_how_to_run_them_again(
    write_mission: Any, tmp_path: Path
) -> None:
    path = write_mission(
        # 20 rewards averaging 0.8 within 6.6 s of learning from scratch: never
        [{**SHORT[0], "until": [{"converged": "target_following.yaw"}], "timeout": 6.6}]
    )
    out = tmp_path / "s"
    args = ("--seeds", "4,5", "--out", out, "--quiet", "--set", "tasks.0.timeout=6.9")
    code, output = invoke("sweep", path, *args)
    assert code == 1
    for seed in (4, 5):
        assert f"seed {seed}: failure (learn_yaw failure: timeout after 6.9 s)" in output
        replay = f"missionkit run {path} --seed {seed} --set tasks.0.timeout=6.9"
        assert replay in output
    report = json.loads((out / "report.json").read_text())["report"]
    assert report["tasks that did not succeed"] == "learn_yaw (failure): 2 runs"
    # `show` of the sweep's directory shows it again
    code, shown = invoke("show", out)
    assert code == 0
    assert shown.replace(str(out), "") == output.replace(str(out), "")
    for option in ("--events", "--policy"):  # a run's, not kept by a sweep: said, not skipped
        code, shown = invoke("show", out, option)
        assert code == 2 and f"{option}: {out} is a sweep" in shown


def test_the_json_report_is_the_one_on_disk(write_mission: Any, tmp_path: Path) -> None:
    path = write_mission(SHORT)
    out = tmp_path / "s"
    args = ["sweep", str(path), "--seeds", "1", "--out", str(out), "--format", "json"]
    result = CliRunner().invoke(app, [*args, "--focus", "learn_yaw"])
    assert result.exit_code == 0
    assert "warning" in result.stderr  # the mission's, beside the JSON, not in it
    doc = json.loads(result.stdout)
    assert doc == json.loads((out / "report.json").read_text())
    assert "target_following.yaw: mean reward in learn_yaw" in doc["report"]
    summaries = lines(out / "summaries.jsonl")
    assert doc["counts"] == {
        m: {"passed": k, "runs": n} for m, (k, n) in counts(summaries, "learn_yaw").items()
    }
    succeeded = int(summaries[0]["outcome"] == "success")
    assert doc["counts"]["missions that succeed"] == {"passed": succeeded, "runs": 1}


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (("--seeds", "9-1"), "--seeds: '9-1' is an empty range"),
        (
            ("--seeds", "0-99999999999"),
            "--seeds: more than 1,000,000 seeds (up to '0-99999999999')",
        ),
        (("--seeds", "0-999999,1000000"), "--seeds: more than 1,000,000 seeds (up to '1000000')"),
        (
            ("--focus", "nope"),
            "--focus: the mission has no task 'nope' (its tasks: learn_yaw, hold)",
        ),
        (("--set", "tasks.0.timeout=-1"), "--set:1:17: tasks.0.timeout: must be > 0 (got -1)"),
        (("--workers", "0"), "--workers"),
    ],
)
def test_bad_options_exit_2(
    write_mission: Any, tmp_path: Path, extra: tuple[str, ...], message: str
) -> None:
    path = write_mission(SHORT)
    code, output = invoke("sweep", path, "--out", tmp_path / "s", *extra)
    assert code == 2
    assert message in output, output
    assert not (tmp_path / "s" / "summaries.jsonl").exists()


def test_an_existing_out_directory_is_never_overwritten(write_mission: Any, tmp_path: Path) -> None:
    out = tmp_path / "s"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    code, output = invoke("sweep", write_mission(SHORT), "--out", out)
    assert code == 2 and "already exists" in output
    assert [p.name for p in out.iterdir()] == ["keep.txt"]


@pytest.mark.parametrize(
    ("signum", "times"),
    [(signal.SIGINT, 1), (signal.SIGTERM, 1), (signal.SIGINT, 3)],
    ids=["SIGINT", "SIGTERM", "SIGINT-thrice"],
)
def test_an_interrupted_sweep_keeps_and_reports_the_runs_done(
    write_mission: Any, tmp_path: Path, signum: int, times: int
) -> None:
    path = write_mission(SHORT)
    out = tmp_path / "s"
    args = [sys.executable, "-m", "missionkit", "sweep", str(path), "--seeds", "0-399"]
    args += ["--workers", "2", "--out", str(out), "--quiet", "--format", "json"]
    summaries = out / "summaries.jsonl"
    stdout = interrupt(args, summaries, 1, signum, limit=120, times=times)
    runs = lines(summaries)
    assert 2 <= len(runs) < 400
    assert [r["seed"] for r in runs] == list(range(len(runs)))
    doc = json.loads(stdout)
    assert doc["interrupted"] is True and doc["stopped"] == "interrupted"
    assert doc["seeds"] == [r["seed"] for r in runs]
    assert doc["report"]["missions that succeed"] == share(len(runs), len(runs))


def test_an_interrupted_sweep_keeps_the_runs_it_waited_for(
    write_mission: Any, tmp_path: Path
) -> None:
    """The runs the workers had started end before the sweep does: each is in the report,
    as its kept directory, whole, says (none is waited for and then dropped)."""
    path = write_mission([SHORT[0], {**SHORT[1], "until": [{"duration": 40}]}])
    out = tmp_path / "s"
    args = [sys.executable, "-m", "missionkit", "sweep", str(path), "--seeds", "0-99"]
    args += ["--workers", "2", "--out", str(out), "--quiet", "--format", "json", "--keep-runs"]
    stdout = interrupt(args, out / "summaries.jsonl", 0, signal.SIGINT, limit=120)
    doc = json.loads(stdout)
    kept = sorted(int(d.name[5:]) for d in (out / "runs").iterdir())
    assert doc["seeds"] == kept == list(range(len(kept))) and 1 <= len(kept) < 100
    for seed in kept:  # each ended as it would have, not cut short
        s = json.loads((out / "runs" / f"seed-{seed}" / "summary.json").read_text())
        assert s["outcome"] == "success"


def test_sigterm_to_the_whole_group_cuts_the_runs_short_whole_and_uncounted(
    write_mission: Any, tmp_path: Path
) -> None:
    """A job scheduler's SIGTERM reaches every process of the sweep: each worker's run ends
    at its next step as interrupted, its directory whole, and none starts; the report holds
    the runs done, not those cut short (an interruption is not the mission's outcome), and
    says which were cut."""
    path = write_mission([SHORT[0], {**SHORT[1], "until": [{"duration": 40}]}])
    out = tmp_path / "s"
    args = [sys.executable, "-m", "missionkit", "sweep", str(path), "--seeds", "0-99"]
    args += ["--workers", "2", "--out", str(out), "--quiet", "--format", "json", "--keep-runs"]
    stderr: list[bytes] = []
    stdout = interrupt(
        args, out / "summaries.jsonl", 0, signal.SIGTERM, limit=120, group=True, stderr_to=stderr
    )
    doc = json.loads(stdout)
    assert doc["interrupted"] is True and 1 <= len(doc["seeds"]) < 100
    assert doc["seeds"] == [r["seed"] for r in lines(out / "summaries.jsonl")]
    kept = {int(d.name[5:]): d for d in (out / "runs").iterdir()}
    summaries = {s: json.loads((d / "summary.json").read_text()) for s, d in kept.items()}
    cut = sorted(s for s, run in summaries.items() if run["outcome"] == "interrupted")
    assert sorted(set(summaries) - set(cut)) == doc["seeds"]
    assert 1 <= len(cut) <= 2  # the runs in hand (none started after)
    for seed in cut:  # cut short, whole: the telemetry has every step the summary counts
        rows = (kept[seed] / "telemetry.csv").read_text().splitlines()
        assert len(rows) - 1 == summaries[seed]["steps"]
    said = ", ".join(f"seed {seed}" for seed in cut)
    assert f"not counted, cut short by SIGTERM in their worker: {said}" in stderr[0].decode()


def signal_workers(
    args: list[str], out: Path, signum: int, every: bool
) -> tuple[int, bytes, bytes]:
    """Run the sweep ``args``, send ``signum`` to its workers (``every`` one, or the first)
    once it has a run in ``out``, and return its exit code, stdout and stderr."""
    proc = subprocess.Popen(
        args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True
    )
    try:
        deadline = time.monotonic() + 120
        while not ((out / "summaries.jsonl").exists() and lines(out / "summaries.jsonl")):
            assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
            time.sleep(0.05)
        workers = [pid for pid in session_processes(proc.pid) if pid != proc.pid]
        for pid in workers if every else workers[:1]:
            os.kill(pid, signum)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        for pid in session_processes(proc.pid):
            os.kill(pid, signal.SIGKILL)
    return proc.returncode, stdout, stderr


def test_sigterm_to_one_worker_stops_the_sweep_as_a_worker_lost(
    write_mission: Any, tmp_path: Path
) -> None:
    """Only a worker told to end (the parent not): its run ends cut short and it leaves, so
    the sweep stops as when a worker dies, exit 1, the runs done reported; it went on with
    every later seed dropped, and exit 0."""
    path = write_mission([SHORT[0], {**SHORT[1], "until": [{"duration": 40}]}])
    out = tmp_path / "s"
    args = [sys.executable, "-m", "missionkit", "sweep", str(path), "--seeds", "0-99"]
    args += ["--workers", "2", "--out", str(out), "--quiet", "--format", "json", "--keep-runs"]
    code, stdout, stderr = signal_workers(args, out, signal.SIGTERM, every=False)
    said = stderr.decode()
    assert code == 1, said
    assert "Traceback" not in said and "a worker process died (one was sent SIGTERM: seed" in said
    doc = json.loads(stdout)
    assert doc["stopped"] == "a worker process died" and len(doc["seeds"]) < 100
    assert doc["seeds"] == [r["seed"] for r in lines(out / "summaries.jsonl")]
    kept = {  # every run kept is whole: done, or cut short (one done after it, not counted)
        int(d.name[5:]): json.loads((d / "summary.json").read_text())["outcome"]
        for d in (out / "runs").iterdir()
    }
    assert all(kept[seed] != "interrupted" for seed in doc["seeds"])
    cut = re.search(r"seed (\d+) cut short", said)
    assert cut is None or kept[int(cut[1])] == "interrupted"


def test_a_worker_killed_stops_the_sweep_with_the_runs_done_kept(
    write_mission: Any, tmp_path: Path
) -> None:
    """A worker the system kills (out of memory, kill -9) breaks the pool: the sweep stops
    with its runs reported, without a traceback or a wait, and fails (exit 1): nobody
    interrupted it."""
    out = tmp_path / "s"
    args = [sys.executable, "-m", "missionkit", "sweep", str(write_mission(SHORT))]
    args += ["--seeds", "0-399", "--workers", "2", "--out", str(out), "--quiet", "--format", "json"]
    code, stdout, stderr = signal_workers(args, out, signal.SIGKILL, every=True)
    assert code == 1, stderr.decode()
    assert b"Traceback" not in stderr and b"the sweep stopped after" in stderr
    doc = json.loads(stdout)
    assert doc["interrupted"] is False and doc["stopped"] == "a worker process died"
    assert doc["seeds"] == [r["seed"] for r in lines(out / "summaries.jsonl")]
    code, shown = invoke("show", out)
    assert code == 0 and f"{plural(len(doc['seeds']), 'seed')} (a worker process died)" in shown
    # a report from before `stopped` says what its `interrupted` says
    old = {k: v for k, v in doc.items() if k != "stopped"} | {"interrupted": True}
    (out / "report.json").write_text(json.dumps(old))
    code, shown = invoke("show", out)
    assert code == 0 and f"{plural(len(doc['seeds']), 'seed')} (interrupted)" in shown


def test_one_worker_killed_while_another_runs_ends_the_sweep_without_a_hang(
    write_mission: Any, tmp_path: Path
) -> None:
    """The pool, broken, sends its other workers SIGTERM and waits for them to exit: the one
    mid-run stops its run and leaves within LEAVE_GRACE_S (it serves no more jobs), so the
    sweep ends, exit 1, its runs kept whole."""
    path = write_mission([SHORT[0], {**SHORT[1], "until": [{"duration": 40}]}])
    out = tmp_path / "s"
    args = [sys.executable, "-m", "missionkit", "sweep", str(path), "--seeds", "0-99"]
    args += ["--workers", "2", "--out", str(out), "--quiet", "--format", "json", "--keep-runs"]
    # a hang is signal_workers' TimeoutExpired (60 s after the signal)
    code, stdout, stderr = signal_workers(args, out, signal.SIGKILL, every=False)
    assert code == 1 and b"Traceback" not in stderr, stderr.decode()
    doc = json.loads(stdout)
    assert doc["stopped"] == "a worker process died"
    assert doc["seeds"] == [r["seed"] for r in lines(out / "summaries.jsonl")]


def test_a_sweep_shows_the_missions_warnings(write_mission: Any, tmp_path: Path) -> None:
    # In SHORT's "hold" X acts greedily, and no task learns it.
    code, output = invoke("sweep", write_mission(SHORT), "--seeds", "0", "--out", tmp_path / "s")
    assert code == 0
    assert "tasks.1.name: warning: 'target_following.x' acts greedily" in output


def test_two_sweeps_side_by_side(write_mission: Any, tmp_path: Path) -> None:
    path = write_mission(SHORT)
    for name, seeds in (("a", "0-1"), ("b", "2-4")):
        code, _ = invoke("sweep", path, "--seeds", seeds, "--out", tmp_path / name, "--quiet")
        assert code == 0
    code, output = invoke("compare", tmp_path / "a", tmp_path / "b")
    assert code == 0, output
    text = " ".join(output.split())
    assert "(2 runs)" in text and "(3 runs)" in text
    assert f"{share(2, 2, '')} {share(3, 3, '')}" in text  # the counts of every measure
    assert "within noise" in text and "differs" not in text  # 2 and 3 runs say little
    code, output = invoke("compare", tmp_path / "a", tmp_path)
    assert code == 2 and "no report.json: not a sweep directory" in output
    code, output = invoke("compare", tmp_path / "a", tmp_path / "b" / "report.json")  # as show
    assert code == 0 and "(3 runs)" in " ".join(output.split())
    assert "note:" not in output
    report = json.loads((tmp_path / "b" / "report.json").read_text())
    (tmp_path / "b" / "report.json").write_text(json.dumps({**report, "mission": "other"}))
    code, output = invoke("compare", tmp_path / "a", tmp_path / "b")
    assert code == 0 and "note: A is a sweep of 'tiny', B of 'other'" in output
    (tmp_path / "b" / "report.json").write_text(json.dumps(report))
    summaries = (tmp_path / "b" / "summaries.jsonl").read_text()
    runs = lines(tmp_path / "b" / "summaries.jsonl")
    assert {r["code"]["sha256"] for r in runs} == {
        r["code"]["sha256"] for r in lines(tmp_path / "a" / "summaries.jsonl")
    }  # one program: the same fingerprint in every run
    other_code = {"missionkit": runs[0]["code"]["missionkit"], "sha256": "0" * 64}
    edited = "".join(json.dumps({**runs[0], "code": other_code}) + "\n" for _ in [0])
    (tmp_path / "b" / "summaries.jsonl").write_text(edited + summaries.split("\n", 1)[1])
    code, output = invoke("compare", tmp_path / "a", tmp_path / "b")
    assert code == 0 and "note: A and B ran different code" in output
    (tmp_path / "b" / "summaries.jsonl").write_text(summaries)
    for other, message in (
        (tmp_path / "c", "c: does not exist"),
        (tmp_path / "b" / "summaries.jsonl", "summaries.jsonl: not a sweep directory, nor its"),
    ):
        code, output = invoke("compare", tmp_path / "a", other)
        assert code == 2 and message in output, output
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "summaries.jsonl").write_text("")  # stopped before a run ended
    (tmp_path / "empty" / "report.json").write_text((tmp_path / "b" / "report.json").read_text())
    code, output = invoke("compare", tmp_path / "a", tmp_path / "empty")
    assert code == 2 and "the sweep stopped before its first run ended" in output
    # a report's focus that no run reached is no error (a sweep whose runs all stopped sooner)
    report = json.loads((tmp_path / "b" / "report.json").read_text())
    (tmp_path / "b" / "report.json").write_text(json.dumps({**report, "focus": "later"}))
    assert invoke("compare", tmp_path / "b", tmp_path / "a")[0] == 0
    code, output = invoke("compare", tmp_path / "a", tmp_path / "b", "--focus", "nope")
    assert code == 2
    assert "--focus: neither sweep's runs have a task 'nope' (theirs: hold, learn_yaw)" in output


NOT_A_SWEEP = "{b}: not a sweep written by missionkit sweep"


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ('{"seed": 1}', NOT_A_SWEEP),
        ("report focus", NOT_A_SWEEP),
        ("[1]", NOT_A_SWEEP),
        (
            '{"seed": 1, "outcome": "success", "tasks": [3], "learning": {}, "safety": {}}',
            NOT_A_SWEEP,
        ),
        (
            '{"seed": 1, "outcome": "success", "tasks": [], "learning": [], "safety": {}}',
            "{a} or {b}: runs that missionkit sweep did not write",
        ),
    ],
)
def test_compare_of_summaries_it_did_not_write_exits_2(
    write_mission: Any, tmp_path: Path, line: str, message: str
) -> None:
    code, _ = invoke("sweep", write_mission(SHORT), "--seeds", "0", "--out", tmp_path / "a")
    assert code == 0
    forged = tmp_path / "b"
    forged.mkdir()
    if line == "report focus":  # good runs, a report edited by hand
        (forged / "report.json").write_text('{"focus": ["hold"]}')
        line = (tmp_path / "a" / "summaries.jsonl").read_text().strip()
    else:
        (forged / "report.json").write_text("{}")
    (forged / "summaries.jsonl").write_text(line + "\n")
    code, output = invoke("compare", tmp_path / "a", forged)
    assert code == 2
    assert message.format(a=tmp_path / "a", b=forged) in output


def test_a_signal_waits_until_a_runs_record_is_whole() -> None:
    """The runs reported and the lines of summaries.jsonl are the same runs: a signal that
    comes between keeping a run and writing it is held until both are done (once, it made
    the report count one run more than the file)."""
    from missionkit.cli import _Interrupt

    interrupt = _Interrupt()
    kept: list[str] = []
    with pytest.raises(KeyboardInterrupt), interrupt.held():
        kept.append("run")
        interrupt(signal.SIGTERM, None)  # no exception here, mid-record
        kept.append("line")
    assert kept == ["run", "line"]
    try:
        interrupt(signal.SIGINT, None)  # and once: another would cut the pool's shutdown short
    except KeyboardInterrupt:
        pytest.fail("a second signal raised again")
    with pytest.raises(KeyboardInterrupt):
        _Interrupt()(signal.SIGINT, None)  # between runs: at once


def test_a_disarmed_handler_lets_the_report_of_a_whole_sweep_finish() -> None:
    """Once a sweep's runs are over, a signal does not cut its report short: the handler is
    disarmed, held or not."""
    from missionkit.cli import _Interrupt

    interrupt = _Interrupt()
    interrupt.disarm()
    interrupt(signal.SIGINT, None)
    with interrupt.held():
        interrupt(signal.SIGTERM, None)  # pending, and dropped at the end of the hold


@pytest.mark.parametrize("workers", ["1", "2"])
def test_a_sweep_that_keeps_its_runs_writes_each_as_run_would(
    write_mission: Any, tmp_path: Path, workers: str
) -> None:
    path = write_mission(SHORT)
    out = tmp_path / "sweep"
    args = ("--seeds", "1,0", "--workers", workers, "--out", out, "--quiet", "--keep-runs")
    code, output = invoke("sweep", path, *args)
    assert code == 0, output
    assert sorted(p.name for p in (out / "runs").iterdir()) == ["seed-0", "seed-1"]
    for summary in lines(out / "summaries.jsonl"):
        kept = out / "runs" / f"seed-{summary['seed']}"
        on_disk = json.loads((kept / "summary.json").read_text())
        assert without_wall_times(on_disk) == without_wall_times(summary)
        alone = tmp_path / f"alone{summary['seed']}"  # the same run by `missionkit run`
        code, _ = invoke("run", path, "--seed", str(summary["seed"]), "--out", alone, "--quiet")
        assert code == 0
        assert (kept / "telemetry.csv").read_bytes() == (alone / "telemetry.csv").read_bytes()
    code, shown = invoke("show", out, "--policy")
    assert code == 2 and f"the runs it kept are {out / 'runs'}/seed-N" in shown
    code, shown = invoke("plot", out)  # their convergence, beside the report
    assert code == 0, shown
    assert {p.name for p in (out / "figures").iterdir()} == {"convergence_target_following.yaw.png"}
    code, shown = invoke("plot", out, "--task", "hold")
    assert code == 2 and "--task: draws one run's part" in shown
    # a sweep beside a run: the sweep's runs and the run, side by side
    both = tmp_path / "both"
    code, shown = invoke("plot", out, tmp_path / "alone0", "--out", both)
    assert code == 0, shown
    name = "convergence_target_following.yaw.png"
    assert {p.name for p in both.iterdir()} == {name}
    assert (both / name).read_bytes() != (out / "figures" / name).read_bytes()  # 3 runs, not 2


def test_a_sweep_keeps_no_runs_unless_asked(write_mission: Any, tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    code, output = invoke("sweep", write_mission(SHORT), "--seeds", "0", "--out", out, "--quiet")
    assert code == 0, output
    assert sorted(p.name for p in out.iterdir()) == ["report.json", "summaries.jsonl", "sweep.json"]
    code, shown = invoke("plot", out)
    assert code == 2 and "`sweep --keep-runs` keeps each run" in shown


def test_a_sweep_on_ray_runs_what_the_pool_runs(write_mission: Any, tmp_path: Path) -> None:
    path = write_mission(SHORT)
    out = tmp_path / "sweep"
    args = ("sweep", path, "--seeds", "0-1", "--workers", "2", "--backend", "ray")
    code, output = invoke(*args, "--out", out, "--quiet")
    assert code == 0, output
    runs = lines(out / "summaries.jsonl")
    assert [without_wall_times(r) for r in runs] == [
        without_wall_times(run_seed(str(path), s)) for s in (0, 1)
    ]
    assert json.loads((out / "report.json").read_text())["backend"] == "ray"


@pytest.mark.parametrize(
    ("address", "message"),
    [
        ("127.0.0.1:9", "no Ray cluster answers at 127.0.0.1:9"),  # discard's port: refused
        ("nonsense", "'nonsense' is not a cluster's HOST:PORT (or auto)"),
    ],
)
def test_a_ray_cluster_that_is_not_there_is_said_at_once(
    write_mission: Any, tmp_path: Path, address: str, message: str
) -> None:
    """Ray itself would retry a wrong address for ever: the sweep says so and keeps no
    directory of a sweep that never ran."""
    out = tmp_path / "nest" / "s"
    args = ("sweep", write_mission(SHORT), "--backend", "ray", "--address", address)
    code, output = invoke(*args, "--out", out, "--quiet")
    assert code == 2 and f"--backend ray: {message}" in output
    assert not (tmp_path / "nest").exists()


def test_a_ray_address_needs_the_ray_backend(write_mission: Any) -> None:
    code, output = invoke("sweep", write_mission(SHORT), "--address", "auto")
    assert code == 2 and "--address: a Ray cluster's address, for --backend ray" in output


def test_the_ray_backend_without_ray_says_how_to_get_it(
    write_mission: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` raises ImportError
    code, output = invoke("sweep", write_mission(SHORT), "--backend", "ray")
    assert code == 2 and "pip install 'missionkit[ray]'" in output


@pytest.mark.parametrize("to_group", [True, False], ids=["SIGINT-to-group", "SIGTERM"])
def test_a_signal_stops_a_ray_sweep_and_its_ray(
    write_mission: Any, tmp_path: Path, to_group: bool
) -> None:
    """A terminal's Ctrl-C reaches the whole process group, the local Ray's processes too;
    Ray sets a SIGTERM handler of its own: either way the sweep ends as interrupted, with
    the report of the runs done, and leaves no process of Ray's behind."""
    out = tmp_path / "s"
    args = [sys.executable, "-m", "missionkit", "sweep", str(write_mission(SHORT))]
    args += ["--seeds", "0-399", "--workers", "2", "--out", str(out), "--backend", "ray"]
    proc = subprocess.Popen(
        [*args, "--quiet", "--format", "json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 120
        while not ((out / "summaries.jsonl").exists() and lines(out / "summaries.jsonl")):
            assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
            time.sleep(0.05)
        if to_group:
            os.killpg(proc.pid, signal.SIGINT)  # as a terminal sends it
        else:
            proc.send_signal(signal.SIGTERM)
        stdout, stderr = proc.communicate(timeout=60)
        deadline = time.monotonic() + 30
        while session_processes(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.2)  # Ray's own processes take a moment to go
        assert session_processes(proc.pid) == []
    finally:
        for pid in session_processes(proc.pid):
            os.kill(pid, signal.SIGKILL)
    assert proc.returncode == 130, stderr.decode()[-2000:]
    assert b"Traceback" not in stderr
    doc = json.loads(stdout)
    assert doc["stopped"] == "interrupted" and doc["seeds"] == [
        r["seed"] for r in lines(out / "summaries.jsonl")
    ]


@pytest.mark.parametrize(
    ("text", "parsed"),
    [
        ("tasks.0.timeout=30,60", ("tasks.0.timeout", {"30": 17, "60": 20})),
        (" seed = 1 , 2 ", ("seed", {"1": 9, "2": 13})),
        ("world.vehicle.position=[-1.5, 0, 0.6],[-1, 0, 0.6]", None),
        ("a={x: 1, y: 2},{x: 3}", ("a", {"{x: 1, y: 2}": 3, "{x: 3}": 16})),
        ("a='1,2',\"3,4\",5", ("a", {"'1,2'": 3, '"3,4"': 9, "5": 15})),
    ],
)
def test_a_varied_field_is_a_path_and_values_at_their_columns(text: str, parsed: Any) -> None:
    if parsed is None:
        parsed = ("world.vehicle.position", {"[-1.5, 0, 0.6]": 24, "[-1, 0, 0.6]": 39})
    assert parse_vary(text) == parsed
    for value, col in parsed[1].items():
        assert text[col - 1 :].startswith(value)


@pytest.mark.parametrize("text", ["a", "=1,2", "a=", "a=1,,2", "a=1,", "a=1,1"])
def test_a_malformed_varied_field_is_refused(text: str) -> None:
    with pytest.raises(ValueError):
        parse_vary(text)


#: Two fields varied: how learn_yaw ends (its 6.6 s timeout, set for every variant, fails
#: the convergence: see test_failing_seeds_exit_1...), and how long the hold lasts.
CONVERGED = "{converged: target_following.yaw}"
VARY = (
    *("--set", "tasks.0.timeout=6.6", "--vary", f"tasks.0.until.0={{duration: 3}},{CONVERGED}"),
    *("--vary", "tasks.1.until.0.duration=1.5,1"),
)


@pytest.mark.parametrize("workers", ["1", "2"])
def test_a_sweep_of_variants_is_a_sweep_per_variant_side_by_side(
    write_mission: Any, tmp_path: Path, workers: str
) -> None:
    path = write_mission(SHORT)
    out = tmp_path / "grid"
    args = ("--seeds", "0-1", "--workers", workers, "--out", out, "--quiet", *VARY)
    code, output = invoke("sweep", path, *args)
    assert code == 1, output  # the variants that wait for the convergence fail
    names = [f"variant-{i}" for i in range(1, 5)]
    assert sorted(p.name for p in out.iterdir()) == ["report.json", "sweep.json", *names]
    doc = json.loads((out / "report.json").read_text())
    ends, holds = ["{duration: 3}", CONVERGED], ["1.5", "1"]
    assert doc["vary"] == {"tasks.0.until.0": ends, "tasks.1.until.0.duration": holds}
    assert doc["overrides"] == ["tasks.0.timeout=6.6"]
    assert [v["values"] for v in doc["variants"]] == [
        {"tasks.0.until.0": e, "tasks.1.until.0.duration": h} for e in ends for h in holds
    ]
    for name, v in zip(names, doc["variants"], strict=True):
        # each variant a sweep of its own: the runs `sweep --set` gives, its report
        assert v["overrides"] == doc["overrides"] + [f"{k}={x}" for k, x in v["values"].items()]
        sets = [a for o in v["overrides"] for a in ("--set", o)]
        alone = tmp_path / f"alone-{name}"
        invoke("sweep", path, "--seeds", "0-1", "--out", alone, "--quiet", *sets)
        kept = lines(out / name / "summaries.jsonl")
        assert [without_wall_times(r) for r in kept] == [
            without_wall_times(r) for r in lines(alone / "summaries.jsonl")
        ]
        report = json.loads((out / name / "report.json").read_text())
        assert report["overrides"] == v["overrides"] and report["seeds"] == [0, 1]
        fails = v["values"]["tasks.0.until.0"] == CONVERGED
        assert v["brief"]["missions that succeed"] == ("0/2" if fails else "2/2")
    text = " ".join(output.split())
    assert "tiny: 4 variants, 2 seeds" in text
    assert "2: variant-2, tasks.0.until.0={duration: 3} tasks.1.until.0.duration=1" in text
    assert (
        f"variant-3 (B) against variant-1 (A): missions that succeed: {share(0, 2, '')} "
        f"against {share(2, 2, '')}" in text
    )
    assert "of 2: only B fails 2 (0, 1), only A none" in text
    replay = f"missionkit run {path} --seed 0 " + " ".join(
        f"--set {shlex.quote(o)}" for o in doc["variants"][2]["overrides"]
    )
    assert replay in text
    # what reads a sweep reads each variant's; the grid's own report is shown again
    code, shown = invoke("compare", out / "variant-1", out / "variant-4")
    assert code == 0 and "variant-4 (2 runs)" in " ".join(shown.split())
    code, shown = invoke("show", out)
    assert code == 0 and shown.replace(str(out), "") == output.replace(str(out), "")
    for command in ("compare", "plot"):
        code, shown = invoke(command, out, *((out / "variant-1",) if command == "compare" else ()))
        assert code == 2 and f"{out}: a sweep of 4 variants, each a sweep" in shown


def test_a_sweep_of_variants_keeps_each_variants_runs(write_mission: Any, tmp_path: Path) -> None:
    out = tmp_path / "grid"
    args = ("--seeds", "3", "--out", out, "--quiet", "--keep-runs", "--format", "json")
    code, output = invoke("sweep", write_mission(SHORT), *args, "--vary", "tasks.1.timeout=10,9")
    assert code == 0, output
    assert json.loads(output) == json.loads((out / "report.json").read_text())
    for name in ("variant-1", "variant-2"):
        run = out / name / "runs" / "seed-3"
        assert json.loads((run / "summary.json").read_text())["seed"] == 3


@pytest.mark.parametrize(
    ("vary", "message"),
    [
        (["tasks.1.timeout"], "--vary: 'tasks.1.timeout' is not PATH=V1,V2"),
        (["tasks.1.timeout=1,,2"], "--vary: 'tasks.1.timeout=1,,2': an empty value"),
        (
            ["tasks.1.timeout=1,2", "tasks.1.timeout=3"],
            "--vary: a field varied twice: give its values in one --vary",
        ),
        (
            ["tasks.1.timeout=10,-1"],
            "--vary:1:20: tasks.1.timeout: must be > 0 (got -1)\n"
            "✗ {path}: 1 problem (--vary tasks.1.timeout=-1)",
        ),
        (
            ["tasks.1.untill=1,2"],
            "--vary:1:9: tasks.1.untill: unknown key 'untill' (did you mean 'until'?)",
        ),
        (["seed=1,2"], "--vary: seed: each run's seed is one of --seeds, which varies it"),
    ],
)
def test_a_bad_variant_exits_2_before_any_run(
    write_mission: Any, tmp_path: Path, vary: list[str], message: str
) -> None:
    path = write_mission(SHORT)
    options = [a for v in vary for a in ("--vary", v)]
    code, output = invoke("sweep", path, "--out", tmp_path / "s", *options)
    assert code == 2
    assert message.format(path=path) in output, output
    assert not (tmp_path / "s").exists()


def test_a_field_set_and_varied_takes_only_the_varied_values(
    write_mission: Any, tmp_path: Path
) -> None:
    """The --set value of a varied field is never run, so it is not validated either."""
    out = tmp_path / "s"
    args = ("--seeds", "0", "--out", out, "--quiet", "--set", "tasks[1].timeout=-1")
    code, output = invoke("sweep", write_mission(SHORT), *args, "--vary", "tasks.1.timeout=10,9")
    assert code == 0, output
    report = json.loads((out / "report.json").read_text())
    assert report["overrides"] == []
    assert [v["overrides"] for v in report["variants"]] == [
        ["tasks.1.timeout=10"],
        ["tasks.1.timeout=9"],
    ]


def test_an_interrupted_sweep_of_variants_has_run_them_on_the_same_seeds(
    write_mission: Any, tmp_path: Path
) -> None:
    out = tmp_path / "g"
    args = [sys.executable, "-m", "missionkit", "sweep", str(write_mission(SHORT))]
    args += ["--seeds", "0-399", "--workers", "2", "--out", str(out), "--quiet"]
    args += ["--format", "json", "--vary", "tasks.1.timeout=10,9"]
    stdout = interrupt(args, out / "variant-2" / "summaries.jsonl", 1, signal.SIGINT, limit=120)
    doc = json.loads(stdout)
    assert doc["interrupted"] is True and doc["stopped"] == "interrupted"
    first, second = (lines(out / f"variant-{i}" / "summaries.jsonl") for i in (1, 2))
    assert 2 <= len(second) <= len(first) <= len(second) + 1 < 400  # seed by seed
    assert [r["seed"] for r in first] == list(range(len(first)))
    assert [v["seeds"] for v in doc["variants"]] == [len(first), len(second)]
    assert json.loads((out / "variant-2" / "report.json").read_text())["interrupted"] is True


def test_a_sweep_of_variants_stopped_before_a_run_ended_says_so(tmp_path: Path) -> None:
    """A grid's report with no run in a variant (a Ctrl-C at once) compares nothing."""
    variant = {"values": {"a": "1"}, "overrides": ["a=1"], "seeds": 0, "failed": [], "poor": {}}
    doc = {"mission": "m", "file": "m.yaml", "stopped": "interrupted", "focus": "f"}
    doc["variants"] = [
        variant | {"dir": "variant-1", "brief": {"runs": "0"}},
        variant | {"dir": "variant-2", "brief": {"runs": "0"}, "values": {"a": "2"}},
    ]
    doc["against_first"] = {"variant-2": None}
    (tmp_path / "report.json").write_text(json.dumps(doc))
    code, shown = invoke("show", tmp_path)
    assert code == 0, shown
    text = " ".join(shown.split())
    assert "m: 2 variants, 0 seeds (interrupted)" in text
    assert "variant-2 (B) against variant-1 (A): no runs to compare" in text


def test_a_sweep_stopped_dead_goes_on_with_resume_as_if_run_whole(
    write_mission: Any, tmp_path: Path
) -> None:
    """A sweep killed (a lost machine, SIGKILL: no report, a line cut short, a run's
    directory half written) goes on with --resume: the seeds it has are not run again,
    and the summaries and the report are those of the sweep run whole."""
    path = write_mission(SHORT)
    whole, out = tmp_path / "whole", tmp_path / "cut"
    for d in (whole, out):
        code, output = invoke("sweep", path, "--seeds", "0-5", "--out", d, "--quiet", "--keep-runs")
        assert code == 0, output
    runs = (out / "summaries.jsonl").read_text().splitlines(keepends=True)
    (out / "summaries.jsonl").write_text("".join(runs[:3]) + runs[3][:40])  # killed writing
    (out / "report.json").unlink()
    code, shown = invoke("show", out)
    assert code == 2 and f"`sweep FILE --out {out} --resume`, with its options" in shown
    for seed in (3, 4, 5):  # 3 was being written, its run ended; 4 and 5 had not ended
        (out / "runs" / f"seed-{seed}" / "summary.json").unlink()
    first_runs = {
        s: (out / "runs" / f"seed-{s}" / "summary.json").stat().st_mtime_ns for s in (0, 1, 2)
    }
    code, output = invoke(
        "sweep", path, "--seeds", "0-7", "--out", out, "--resume", "--keep-runs", "--format", "json"
    )
    assert code == 0, output
    assert "going on with" in output and "3 of 8 runs done, 5 to run" in output
    got = lines(out / "summaries.jsonl")
    assert [r["seed"] for r in got] == list(range(8))
    expected = lines(whole / "summaries.jsonl") + [run_seed(str(path), s) for s in (6, 7)]
    assert [without_wall_times(r) for r in got] == [without_wall_times(r) for r in expected]
    for s, mtime in first_runs.items():  # not run again
        assert (out / "runs" / f"seed-{s}" / "summary.json").stat().st_mtime_ns == mtime
    for s in (3, 4, 5):  # run again; the directories cut short kept aside, not written over
        assert (out / "runs" / f"seed-{s}" / "summary.json").is_file()
        assert (out / "runs" / f"seed-{s}.cut" / "telemetry.csv").is_file()
    report = json.loads((out / "report.json").read_text())
    assert report["seeds"] == list(range(8)) and report["interrupted"] is False
    assert report["report"]["missions that succeed"] == share(8, 8)


def test_resume_goes_on_only_with_the_same_sweep(write_mission: Any, tmp_path: Path) -> None:
    path = write_mission(SHORT)
    out = tmp_path / "s"
    code, output = invoke("sweep", path, "--seeds", "0-1", "--out", out, "--quiet")
    assert code == 0, output
    code, output = invoke("sweep", path, "--seeds", "0-1", "--out", out)
    assert code == 2 and "already exists" in output and "--resume goes on with it" in output
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    refused = [
        (["--set", "tasks.1.until.0.duration=2"], "ran another mission: its mission is not"),
        (["--vary", "tasks.1.until.0.duration=1.5,2"], "ran 1 variant, these options give 2"),
        (["--seeds", "1-3"], "has runs of seeds --seeds leaves out (0)"),
    ]
    for extra, said in refused:
        code, output = invoke("sweep", path, "--seeds", "0-1", "--out", out, "--resume", *extra)
        assert code == 2 and f"--resume: {out}" in output and said in output, output
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # nothing touched
    import fcntl

    fd = os.open(out, os.O_RDONLY)  # as a sweep still going in it holds it
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        code, output = invoke("sweep", path, "--seeds", "0-2", "--out", out, "--resume")
        assert code == 2 and f"--resume: {out} is being swept by another process" in output
    finally:
        os.close(fd)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    record = json.loads((out / "sweep.json").read_text())
    (out / "sweep.json").write_text(json.dumps(record | {"code_sha256": "0" * 64}))
    code, output = invoke("sweep", path, "--seeds", "0-2", "--out", out, "--resume")
    assert code == 2 and "was swept by other code (missionkit's" in output
    code, output = invoke("sweep", path, "--resume")
    assert code == 2 and "--resume: give the directory of the sweep" in output
    (out / "sweep.json").unlink()
    code, output = invoke("sweep", path, "--seeds", "0-1", "--out", out, "--resume")
    assert code == 2 and "has no sweep.json: not a sweep's directory" in output
    code, output = invoke("sweep", path, "--out", tmp_path / "none", "--resume")
    assert code == 2 and "is not a directory" in output


def test_resume_is_refused_when_a_plugin_the_mission_uses_has_changed(
    write_mission: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The plug-in is code that runs too: a changed one would make other runs."""
    from missionkit import provenance
    from missionkit.behaviors import registry

    lib = tmp_path / "lib"  # an installed distribution: its package and its entry point
    (lib / "mk_spin_plugin").mkdir(parents=True)
    (lib / "mk_spin_plugin" / "__init__.py").write_text("from mk_spin_plugin.spin import Spin\n")
    (lib / "mk_spin_plugin" / "spin.py").write_text(PLUGIN.replace("RATE", "0.3"))
    (lib / "mk_spin_plugin-1.0.dist-info").mkdir()
    (lib / "mk_spin_plugin-1.0.dist-info" / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: mk-spin-plugin\nVersion: 1.0\n"
    )
    (lib / "mk_spin_plugin-1.0.dist-info" / "entry_points.txt").write_text(
        f"[{registry.ENTRY_POINT_GROUP}]\nspin = mk_spin_plugin:Spin\n"
    )
    monkeypatch.syspath_prepend(str(lib))
    monkeypatch.setattr(registry, "_discovered", None)
    provenance._fingerprint.cache_clear()  # another test's "spin" may have been read
    for name in ("mk_spin_plugin", "mk_spin_plugin.spin"):
        monkeypatch.delitem(sys.modules, name, raising=False)  # and again when it ends
    path = write_mission(
        [{"name": "spin", "behaviors": ["spinner"], "until": [{"duration": 0.9}]}],
        behaviors={**BASE_MISSION["behaviors"], "spinner": {"type": "spin"}},
        priority=[*BASE_MISSION["priority"], "spinner"],
    )
    out = tmp_path / "s"
    args = ["sweep", path, "--seeds", "0-1", "--out", out, "--quiet", "--workers", "1"]
    code, output = invoke(*args)
    assert code == 0, output
    code, output = invoke(*args, "--seeds", "0-2", "--resume")  # the same code: it goes on
    assert code == 0, output
    (lib / "mk_spin_plugin" / "spin.py").write_text(PLUGIN.replace("RATE", "0.5"))
    # the resume as a new process would be: the edited plug-in imported afresh
    for name in ("mk_spin_plugin", "mk_spin_plugin.spin"):
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setattr(registry, "_discovered", None)
    provenance._fingerprint.cache_clear()
    code, output = invoke(*args, "--seeds", "0-3", "--resume")
    assert code == 2 and "was swept by other code" in output and "plug-in" in output, output
    assert [r["seed"] for r in lines(out / "summaries.jsonl")] == [0, 1, 2]


def test_a_sweep_interrupted_on_the_pool_goes_on_with_resume(
    write_mission: Any, tmp_path: Path
) -> None:
    """Ctrl-C, then the same command with --resume: every seed once, each the run it is.
    (Runs of SHORT's 4.5 s, ~15 ms each, could all end before the signal reached the sweep:
    60 of 60 done in 4 of 6 tries on an idle machine.)"""
    path = write_mission([SHORT[0], {**SHORT[1], "until": [{"duration": 15}]}])
    out = tmp_path / "s"
    args = [sys.executable, "-m", "missionkit", "sweep", str(path), "--seeds", "0-59"]
    args += ["--workers", "2", "--out", str(out), "--quiet", "--format", "json"]
    interrupt(args, out / "summaries.jsonl", 1, signal.SIGINT, limit=120)
    done = [r["seed"] for r in lines(out / "summaries.jsonl")]
    assert 2 <= len(done) < 60
    code, output = invoke(*args[3:], "--resume")
    assert code == 0, output
    got = lines(out / "summaries.jsonl")
    assert [r["seed"] for r in got] == list(range(60))
    for r in got[len(done) - 1 : len(done) + 1]:  # the last run before, the first after
        assert without_wall_times(r) == without_wall_times(run_seed(str(path), r["seed"]))
    assert json.loads((out / "report.json").read_text())["interrupted"] is False


def test_a_sweep_names_the_runs_whose_learner_diverged_in_its_report_only(tmp_path: Path) -> None:
    """Each worker's warning went out raw, naming no seed, over the progress line."""
    mission = Path(__file__).resolve().parents[1] / "missions" / "uris_wall.yaml"
    diverging = "behaviors.target_following.dofs.x.reward.regions.0.reward=1e9"
    args = [sys.executable, "-m", "missionkit", "sweep", str(mission), "--seeds", "0-1"]
    args += ["--workers", "2", "--out", str(tmp_path / "s"), "--set", diverging]
    done = subprocess.run(args, capture_output=True, text=True, timeout=300, check=False)
    output = done.stdout + done.stderr
    assert done.returncode == 0, output
    # the mission's own warning (validate's, with its place), none of the workers'
    (warned,) = [line for line in output.splitlines() if "warning" in line]
    assert warned.startswith(f"{mission}:") and "rewards as large as 1e+09" in warned
    assert "Traceback" not in output
    assert "target_following.x: diverged (weights restored, learning stopped)" in output
