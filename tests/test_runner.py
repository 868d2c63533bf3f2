"""The mission runner through its Python API: determinism, weights, pacing, stopping."""

from __future__ import annotations

import copy
import dataclasses
import itertools
import json
import math
import re
import threading
import time
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch
import yaml
from conftest import BASE_MISSION
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rich.console import Console

from missionkit import runner as runner_module
from missionkit.display import TaskLog, events_timeline, summary_table
from missionkit.learning import SONQL
from missionkit.mission.errors import MissionInvalid
from missionkit.mission.loader import load_mission
from missionkit.mission.profile import VehicleProfile
from missionkit.runner import (
    EXIT_CODES,
    MissionRun,
    RunOptions,
    RunResult,
    WeightsError,
    default_run_dir,
    run_mission,
)
from missionkit.telemetry import read_telemetry

torch.set_num_threads(1)

LEARNED = ["target_following.x", "target_following.yaw"]
YAW = "target_following.yaw"
WALL_FIELDS = ("wall_time_s", "real_time_factor")

#: Learn yaw with the static target straight ahead, until converged (a few hundred steps
#: at most); a run that starts from converged weights ends it in a few dozen.
LEARN_YAW = [
    {
        "name": "learn_yaw",
        "learn": [YAW],
        "idle": ["target_following.x"],
        "until": [{"converged": YAW}],
        "timeout": 100,
    }
]


def without_wall_times(summary: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in summary.items() if k not in WALL_FIELDS}


def q_grid(seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Some states over the camera's [-1, 1] codification, each with some action."""
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.0, 1.0, (40, 2)), rng.uniform(-1.0, 1.0, 40)


# --------------------------------------------------------------------------- determinism


def test_same_seed_gives_byte_identical_telemetry_and_summary(
    write_mission: Any, tmp_path: Path
) -> None:
    loaded = load_mission(write_mission())
    a = run_mission(loaded, RunOptions(seed=5, out=tmp_path / "a"))
    b = run_mission(loaded, RunOptions(seed=5, out=tmp_path / "b"))
    run_mission(loaded, RunOptions(seed=6, out=tmp_path / "c"))
    in_memory = run_mission(loaded, RunOptions(seed=5))  # no files: the same run

    ta = (tmp_path / "a" / "telemetry.csv").read_bytes()
    assert ta == (tmp_path / "b" / "telemetry.csv").read_bytes()
    assert ta != (tmp_path / "c" / "telemetry.csv").read_bytes()
    assert a.summary["steps"] > 10
    assert without_wall_times(a.summary) == without_wall_times(b.summary)
    assert without_wall_times(a.summary) == without_wall_times(in_memory.summary)
    assert in_memory.run_dir is None
    assert a.run_dir == tmp_path / "a"
    # The files hold what the API returned.
    on_disk = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert without_wall_times(on_disk) == without_wall_times(a.summary)
    assert (tmp_path / "a" / "events.jsonl").read_bytes() == (
        tmp_path / "b" / "events.jsonl"
    ).read_bytes()
    for ref in LEARNED:
        qa = SONQL.load(tmp_path / "a" / "weights" / f"{ref}.pt").q(*q_grid())
        qb = SONQL.load(tmp_path / "b" / "weights" / f"{ref}.pt").q(*q_grid())
        np.testing.assert_array_equal(qa, qb)


def test_run_options_are_checked_and_take_paths_as_strings(
    write_mission: Any, tmp_path: Path
) -> None:
    """A negative cap stopped the run at once ("stopped at the -5 s cap"), NaN ran it whole,
    and a string ``out`` failed deep in the run."""
    for cap in (-5.0, math.nan, math.inf, "10", True):
        with pytest.raises(ValueError, match=r"max_sim_time .*: a time in seconds >= 0, or None"):
            RunOptions(max_sim_time=cap)  # type: ignore[arg-type]
    options = RunOptions(out=str(tmp_path / "a"), weights=str(tmp_path), max_sim_time=1)  # type: ignore[arg-type]
    assert options.out == tmp_path / "a" and options.weights == tmp_path
    assert options.max_sim_time == 1.0 and type(options.max_sim_time) is float
    loaded = load_mission(write_mission())
    result = run_mission(loaded, RunOptions(out=str(tmp_path / "b"), max_sim_time=3))  # type: ignore[arg-type]
    assert result.run_dir == tmp_path / "b" and (tmp_path / "b" / "summary.json").exists()


def test_run_mission_takes_a_path_and_refuses_what_is_no_mission_or_options(
    write_mission: Any,
) -> None:
    """A researcher's first try: ``run_mission("mission.yaml")`` (an AttributeError), and
    ``RunOptions(realtime="no")``, which paced the run by the wall clock."""
    path = write_mission()
    by_path = run_mission(str(path), RunOptions(max_sim_time=2))
    by_loaded = run_mission(load_mission(path), RunOptions(max_sim_time=2))
    assert without_wall_times(by_path.summary) == without_wall_times(by_loaded.summary)
    with pytest.raises(TypeError, match="options must be RunOptions"):
        run_mission(path, {"seed": 1})  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="a mission is a LoadedMission or a file's path"):
        run_mission(42)  # type: ignore[arg-type]
    for flag in ("realtime", "out_claimed"):
        with pytest.raises(TypeError, match=f"{flag} must be True or False, got 'no'"):
            RunOptions(**{flag: "no"})


def test_a_relearned_dof_no_longer_counts_as_converged_from_its_weights(
    write_mission: Any, tmp_path: Path
) -> None:
    """Once a retry or a restart relearns a DOF, what its checkpoint said is another
    learner's: its learning task runs."""
    tasks = [
        {
            "name": "learn_yaw",
            "learn": ["target_following.yaw"],
            "idle": ["target_following.x"],
            "until": [{"converged": "target_following.yaw"}],
            "timeout": 100,
        }
    ]
    loaded = load_mission(write_mission(tasks))
    first = run_mission(loaded, RunOptions(seed=7, out=tmp_path / "first"))
    assert first.summary["learning"]["target_following.yaw"]["iterations_to_converge"]
    run = MissionRun(loaded, RunOptions(seed=7, weights=tmp_path / "first"))
    spec = loaded.mission.tasks[0]
    assert run._skipped(spec) is not None
    run._relearn(["target_following.yaw"], "test")
    assert run._skipped(spec) is None


def test_the_mission_seed_is_the_default(write_mission: Any) -> None:
    loaded = load_mission(write_mission(seed=11))
    default = run_mission(loaded)
    explicit = run_mission(loaded, RunOptions(seed=11))
    assert default.summary["seed"] == 11
    assert without_wall_times(default.summary) == without_wall_times(explicit.summary)


# --------------------------------------------------------------------------- outcomes


def test_a_collision_names_the_boundary_it_met(write_mission: Any, tmp_path: Path) -> None:
    """Heaving up into the surface: the reason and the event say so (a vehicle too buoyant
    to dive read as one that had run into the wall)."""
    path = write_mission(
        [
            {
                "name": "up",
                "behaviors": ["teleoperation"],
                "events": [{"teleoperate": {"at": 0.0, "duration": 60.0, "action": {"z": -1.0}}}],
                "until": [{"duration": 60}],
            }
        ],
        world={k: v for k, v in BASE_MISSION["world"].items() if k != "hold_depth"},
    )
    result = run_mission(load_mission(path), RunOptions(out=tmp_path / "run"))
    assert result.outcome == "aborted"
    assert result.summary["tasks"][0]["reason"] == "collision with the tank's surface"
    events = [json.loads(x) for x in (tmp_path / "run" / "events.jsonl").read_text().splitlines()]
    assert [e["boundary"] for e in events if e["event"] == "collision"] == ["surface"]


def test_the_collision_condition_holds_while_the_hull_touches(
    write_mission: Any, tmp_path: Path
) -> None:
    """A task that starts against the wall, the operator still pushing into it: its
    default abort held only at a contact's start, so it ran on, pinned, "without" one."""
    world = {
        **BASE_MISSION["world"],
        "teleoperation": [{"at": 0, "duration": 100, "action": {"x": -1.0}}],
    }
    path = write_mission(
        [
            {
                "name": "hit_it",
                "behaviors": ["teleoperation"],
                "until": [{"collision": True}],
                "abort": [],
                "timeout": 60,
            },
            {"name": "after", "behaviors": ["teleoperation"], "until": [{"duration": 3}]},
        ],
        world=world,
    )
    result = run_mission(load_mission(path), RunOptions(out=tmp_path / "run"))
    s = result.summary
    assert [(t["name"], t["outcome"], t["reason"]) for t in s["tasks"]] == [
        ("hit_it", "success", "collision with the tank's wall"),
        ("after", "aborted", "collision with the tank's wall"),
    ]
    assert s["tasks"][1]["steps"] == 1 and s["safety"]["collisions"] == 1  # one contact
    text = (tmp_path / "run" / "summary.json").read_text(encoding="utf-8")
    assert "-0.0," not in text and s["safety"]["min_wall_distance_m"] == 0.0


def test_collision_aborts_the_mission(write_mission: Any, tmp_path: Path) -> None:
    """Teleoperated backwards into the wall with wall avoidance off: the default abort
    condition (a collision) ends the mission."""
    path = write_mission(
        [
            {
                "name": "reverse_into_wall",
                "behaviors": ["teleoperation"],
                "events": [{"teleoperate": {"at": 0.0, "duration": 60.0, "action": {"x": -1.0}}}],
                "until": [{"duration": 60}],
            },
            {"name": "never", "until": [{"duration": 1}]},
        ]
    )
    result = run_mission(load_mission(path), RunOptions(out=tmp_path / "run"))
    assert result.outcome == "aborted"
    assert result.exit_code == 1
    s = result.summary
    assert s["safety"]["collisions"] >= 1
    assert s["safety"]["min_wall_distance_m"] <= 0.0 + 1e-6
    assert [t["name"] for t in s["tasks"]] == ["reverse_into_wall"]
    assert s["tasks"][0]["outcome"] == "aborted"
    assert s["tasks"][0]["reason"] == "collision with the tank's wall"
    assert s["sim_time_s"] < 60
    events = [json.loads(x) for x in (tmp_path / "run" / "events.jsonl").read_text().splitlines()]
    assert [e["boundary"] for e in events if e["event"] == "collision"] == ["wall"]
    cols = read_telemetry(str(tmp_path / "run" / "telemetry.csv"))  # a string path too
    assert int(cols["collisions"][-1]) == s["safety"]["collisions"]


#: URIS wandering at full speed in a box: turning away from one wall at a corner, it slides
#: on (it cannot push sideways) into the other; these seeds collide within 13 s without
#: the repulsion's ``lookahead`` (61 of seeds 0-255 within 300 s; with 2 s, none).
STROLL_BOX = """\
name: stroll_box
vehicle: uris
world:
  tank: {shape: box, length: 4.0, width: 3.0, depth: 1.2}
  hold_depth: 0.6
  vehicle: {position: [0.0, 0.0, 0.6]}
  target: {position: [1.0, 0.0, 0.6]}
behaviors:
  wall_avoidance: {type: repulsion, safety_distance: 0.2, influence_distance: 0.55}
  wander: {type: stroll, speed: 1.0, turn_interval: 5.0}
priority: [wall_avoidance, wander]
tasks:
  - {name: wander, until: [{duration: 20}]}
"""


@pytest.mark.parametrize("seed", [3, 59, 77, 182, 221])
def test_a_repulsion_looking_ahead_keeps_a_sliding_vehicle_out_of_a_box_corner(
    tmp_path: Path, seed: int
) -> None:
    path = tmp_path / "stroll_box.yaml"
    path.write_text(STROLL_BOX)
    for lookahead, outcome in ((0.0, "aborted"), (2.0, "success")):
        loaded = load_mission(path, [f"behaviors.wall_avoidance.lookahead={lookahead}"])
        s = run_mission(loaded, RunOptions(seed=seed, out=None)).summary
        assert s["outcome"] == outcome, (lookahead, s["tasks"])
    assert s["safety"]["min_wall_distance_m"] > 0.1


#: The vehicle turned away from the target, spun by the operator: the camera finds the
#: target again after ~9 s, so a 3 s attempt at it fails a few times first.
SPIN = {"teleoperate": {"at": 0.0, "duration": 60.0, "action": {"yaw": 0.5}}}


def _find_then_hold(write_mission: Any, retries: int, on_failure: str) -> Path:
    world = copy.deepcopy(BASE_MISSION["world"])
    world["vehicle"]["yaw_deg"] = 180.0
    find = {
        "name": "find",
        "behaviors": ["teleoperation"],
        "events": [SPIN],
        "until": [{"target_seen": 2}],
        "timeout": 3,
        "retries": retries,
        "on_failure": on_failure,
    }
    return write_mission([find, {"name": "hold", "until": [{"duration": 0.6}]}], world=world)


def test_a_failed_task_is_retried_from_its_start(write_mission: Any, tmp_path: Path) -> None:
    path = _find_then_hold(write_mission, retries=20, on_failure="stop")
    labels: set[str] = set()
    run = MissionRun(load_mission(path), RunOptions(out=tmp_path / "run"))
    result = run.run(on_step=lambda r: labels.add(r.status().task))
    assert result.outcome == "success"
    tasks = result.summary["tasks"]
    *finds, hold = tasks
    assert len(finds) > 1 and hold["name"] == "hold"
    assert [t["attempt"] for t in finds] == list(range(1, len(finds) + 1))
    assert all(t["outcome"] == "failure" and t["reason"] == "timeout after 3 s" for t in finds[:-1])
    assert finds[-1]["outcome"] == "success"
    # each attempt starts where the last ended, its clock (and its script) from zero
    assert all(b["start_s"] == a["end_s"] for a, b in itertools.pairwise(tasks))
    assert all(t["duration_s"] == pytest.approx(3.0) for t in finds[:-1])
    events = [json.loads(x) for x in (tmp_path / "run" / "events.jsonl").read_text().splitlines()]
    starts = [(e["task"], e["attempt"]) for e in events if e["event"] == "task_start"]
    assert starts == [(t["name"], t["attempt"]) for t in tasks]
    # what a person sees: the attempt while it runs, each attempt in the summary table
    assert {"find (attempt 1 of 21)", f"find (attempt {len(finds)} of 21)", "hold"} <= labels
    console = Console(record=True, width=120)
    console.print(summary_table(result.summary))
    text = console.export_text()
    rows = [line.split()[:3] for line in text.splitlines()]
    assert ["find", "failure", "0.0"] in rows and ["find", "#2", "failure"] in rows
    failed = len(finds) - 1
    assert (
        f"success  ({failed} failed, retried, restarted from or allowed to fail)"
        in text.splitlines()[0]
    )


def test_a_task_that_misses_what_it_requires_fails_and_is_retried(write_mission: Any) -> None:
    """``expect: {required: true}``: a task that ends on its own but misses a bar fails, as a
    timeout does (its retries apply, and then the mission fails); one that meets them all
    succeeds, and a task without ``required`` only measures."""
    hold = {"name": "hold", "until": [{"duration": 1.5}], "retries": 1}
    never = {"min_wall_distance": 2.0, "required": True}  # it starts 0.75 m off the wall
    path = write_mission([{**LEARN_YAW[0], "until": [{"duration": 3.0}]}, hold | {"expect": never}])
    loaded = load_mission(path)
    assert not [w for w in loaded.warnings if "never fails" in w.message]  # it can fail now
    result = MissionRun(loaded, RunOptions()).run()
    assert result.outcome == "failure"
    tries = result.summary["tasks"][1:]
    assert [(t["name"], t["attempt"], t["outcome"]) for t in tries] == [
        ("hold", 1, "failure"),
        ("hold", 2, "failure"),
    ]
    least = tries[0]["min_wall_distance_m"]
    assert tries[0]["reason"] == (
        f"ran 1.5 s, but missed what it requires: minimum wall distance > 2 m ({least:.3g})"
    )
    assert tries[0]["expect"][0]["met"] is False
    met = {"mean_reward": {"target_following": {"yaw": -1.0}}, "required": True}
    path = write_mission([{**LEARN_YAW[0], "until": [{"duration": 3.0}]}, hold | {"expect": met}])
    result = MissionRun(load_mission(path), RunOptions()).run()
    assert result.outcome == "success" and result.summary["tasks"][-1]["reason"] == "ran 1.5 s"
    measured = {k: v for k, v in never.items() if k != "required"}
    path = write_mission(
        [{**LEARN_YAW[0], "until": [{"duration": 3.0}]}, hold | {"expect": measured}]
    )
    loaded = load_mission(path)
    assert [w.path for w in loaded.warnings if "never fails" in w.message] == ["tasks.1.retries"]
    assert MissionRun(loaded, RunOptions()).run().outcome == "success"


def test_a_task_records_whether_it_met_what_it_expects(write_mission: Any) -> None:
    """Each bar against the task's own measure; a bar missed does not fail the task."""
    bars = {YAW: -1.0, "target_following.x": 1.0}
    expect = {
        "mean_reward": {"target_following": {"yaw": -1.0, "x": 1.0}},
        "min_wall_distance": 2.0,
    }
    path = write_mission(
        [
            {**LEARN_YAW[0], "until": [{"duration": 3.0}]},
            {"name": "hold", "until": [{"duration": 1.5}], "expect": expect},
        ]
    )
    result = MissionRun(load_mission(path), RunOptions()).run()
    assert result.outcome == "success"
    learn, hold = result.summary["tasks"]
    assert "expect" not in learn
    got = {e["measure"]: e for e in hold["expect"]}
    assert list(got) == [
        f"{YAW}: mean reward >= -1",
        "target_following.x: mean reward >= 1",
        "minimum wall distance > 2 m",
    ]
    for ref, bar in bars.items():
        e = got[f"{ref}: mean reward >= {bar:g}"]
        assert (e["dof"], e["bar"], e["value"]) == (ref, bar, hold["mean_reward"][ref])
        assert e["met"] == (e["value"] >= bar)
    assert got[f"{YAW}: mean reward >= -1"]["met"]  # no mean is below the worst reward
    wall = got["minimum wall distance > 2 m"]
    assert (wall["value"], wall["met"]) == (hold["min_wall_distance_m"], False)
    console = Console(record=True, width=200)
    console.print(summary_table(result.summary))
    text = console.export_text()
    assert "expected: yaw >= -1 ✓" in text
    assert f"minimum wall distance > 2 m ✗ {wall['value']:.3f}" in text
    assert result.summary["expects"] == [f"{m} in hold" for m in got]
    # a task cut short (a signal, the sweep's cap) is not judged
    cut = MissionRun(load_mission(path), RunOptions(max_sim_time=3.9)).run()
    assert cut.outcome == "interrupted"
    assert [e["met"] for e in cut.summary["tasks"][-1]["expect"]] == [None, None, None]
    console = Console(record=True, width=200)
    console.print(summary_table(cut.summary))
    assert "yaw >= -1 not judged (cut short)" in console.export_text()


def test_a_retry_that_relearns_starts_the_learning_dofs_over(
    write_mission: Any, tmp_path: Path
) -> None:
    """The same run again gives the same fresh weights; the retry's are not the first
    attempt's, and its samples start from none."""
    learn = {**LEARN_YAW[0], "until": [{"converged": YAW}], "timeout": 6.5, "retries": 1}
    checkpoints: dict[bool, list[Any]] = {}
    for relearn in (False, True):
        path = write_mission([{**learn, "relearn": relearn}])
        run = MissionRun(load_mission(path), RunOptions(out=tmp_path / f"run{relearn}"))
        seen: list[Any] = []

        def on_step(r: MissionRun, seen: list[Any] = seen) -> None:
            unit = r.layer.unit(YAW)
            seen.append((r.task.attempt if r.task else 0, len(unit.learner.database)))

        result = run.run(on_step=on_step)
        assert [t["attempt"] for t in result.summary["tasks"]] == [1, 2]
        assert result.summary["learning"][YAW]["relearned"] == (1 if relearn else 0)
        first_of_second = next(n for attempt, n in seen if attempt == 2)
        last_of_first = [n for attempt, n in seen if attempt == 1][-1]
        assert last_of_first > 5
        assert (first_of_second <= 1) == relearn  # a new database fills from its first sample
        checkpoints[relearn] = [SONQL.load(tmp_path / f"run{relearn}" / "weights" / f"{YAW}.pt")]
    grid = q_grid()
    # a relearn that did nothing would leave the two runs the same
    assert not np.array_equal(checkpoints[False][0].q(*grid), checkpoints[True][0].q(*grid))
    again = MissionRun(load_mission(path), RunOptions(out=tmp_path / "again")).run()
    assert without_wall_times(again.summary) == without_wall_times(result.summary)
    events = [
        json.loads(x) for x in (tmp_path / "runTrue" / "events.jsonl").read_text().splitlines()
    ]
    assert [(e["dof"], e["attempt"]) for e in events if e["event"] == "relearn"] == [(YAW, 2)]


def test_a_dof_started_over_converges_anew(write_mission: Any) -> None:
    """What the learner a relearn replaced had reached is not the new one's."""
    run = MissionRun(load_mission(write_mission(LEARN_YAW)), RunOptions())
    rec = run.records[YAW]
    rec.iterations, rec.converged_at = 80, 24  # as after an attempt that converged
    run._relearn([YAW], "attempt 2", attempt=2)
    assert (rec.iterations, rec.converged_at, rec.relearned) == (0, None, 1)
    assert run.summary("success")["learning"][YAW]["iterations_to_converge"] is None


def test_the_weights_are_kept_at_each_tasks_end(write_mission: Any, tmp_path: Path) -> None:
    """A run killed (kill -9, a power cut) after a task keeps what that task learned."""
    from missionkit.learning import SONQL

    hold = {"name": "hold", "idle": [YAW], "until": [{"steps": 5}]}
    out = tmp_path / "run"
    seen: list[bool] = []

    def during_hold(r: MissionRun) -> None:
        if r.task is not None and r.task.name == "hold":
            seen.append((out / "weights" / f"{YAW}.pt").is_file())

    run = MissionRun(load_mission(write_mission([*LEARN_YAW, hold])), RunOptions(out=out))
    run.run(during_hold)
    assert seen and all(seen)
    kept = SONQL.load(out / "weights" / f"{YAW}.pt")
    assert kept.iterations == run.layer.unit(YAW).learner.iterations


def test_a_dof_idle_throughout_has_no_final_mean_reward(write_mission: Any) -> None:
    """An idle DOF proposes nothing: the rewards of what the others did are not its own."""
    x = "target_following.x"
    alone = MissionRun(load_mission(write_mission(LEARN_YAW)), RunOptions()).run()
    assert alone.summary["learning"][x]["final_mean_reward"] is None  # idle in learn_yaw
    hold = {"name": "hold", "idle": [YAW], "until": [{"steps": 30}]}  # x acts, greedy
    result = MissionRun(load_mission(write_mission([*LEARN_YAW, hold])), RunOptions()).run()
    learning = result.summary["learning"]
    assert learning[x]["final_mean_reward"] is not None  # its own, in hold
    yaw = alone.summary["learning"][YAW]["final_mean_reward"]
    assert learning[YAW]["final_mean_reward"] == yaw >= 0.8  # idle in hold: learn_yaw's kept


def test_the_final_mean_reward_outlives_a_last_task_that_does_not_run_the_dof(
    write_mission: Any,
) -> None:
    drift = {"name": "drift", "behaviors": ["wall_avoidance"], "until": [{"steps": 5}]}
    tasks = [*LEARN_YAW, drift]
    run = MissionRun(load_mission(write_mission(tasks)), RunOptions())
    means: list[float] = []
    result = run.run(
        lambda r: (
            means.append(r.layer.dof_telemetry(YAW).mean_reward)
            if r.task is not None and r.task.name == "learn_yaw"
            else None
        )
    )
    assert result.outcome == "success"
    assert math.isnan(run.layer.dof_telemetry(YAW).mean_reward)  # drift started it empty
    assert means[-1] >= 0.8  # converged
    assert result.summary["learning"][YAW]["final_mean_reward"] == round(means[-1], 4)


@pytest.mark.parametrize(("on_failure", "outcome"), [("stop", "failure"), ("continue", "success")])
def test_a_task_failing_every_attempt_stops_the_mission_unless_it_may_fail(
    write_mission: Any, on_failure: str, outcome: str
) -> None:
    result = run_mission(load_mission(_find_then_hold(write_mission, 1, on_failure)))
    assert result.outcome == outcome
    assert result.exit_code == EXIT_CODES[outcome]
    names = [(t["name"], t["attempt"], t["outcome"]) for t in result.summary["tasks"]]
    failed = [("find", 1, "failure"), ("find", 2, "failure")]
    assert names == (failed if on_failure == "stop" else [*failed, ("hold", 1, "success")])


def test_a_failed_task_restarts_the_mission_from_an_earlier_one(
    write_mission: Any, tmp_path: Path
) -> None:
    """``on_failure: {restart_from}`` runs the tasks from there again, the DOFs of those
    that say ``relearn`` from fresh weights, ``times`` times; then the failure stops it."""
    learn = {**LEARN_YAW[0], "until": [{"steps": 8}], "timeout": 30, "relearn": True}
    hold = {"name": "hold", "until": [{"steps": 3}]}
    # the vehicle holds still facing the static target, never lost: this can only time out
    fail = {
        "name": "wait_lost",
        "behaviors": ["teleoperation"],
        "until": [{"target_lost": 2}],
        "timeout": 0.9,
        "on_failure": {"restart_from": "learn_yaw", "times": 2},
    }
    path = write_mission([learn, hold, fail, {"name": "never", "until": [{"steps": 1}]}])
    databases: list[tuple[str, int]] = []

    def on_step(r: MissionRun) -> None:
        if r.task is not None:
            databases.append((r.task.name, len(r.layer.unit(YAW).learner.database)))

    out = tmp_path / "run"
    labels: set[str] = set()
    log = TaskLog(Console(record=True, width=200))  # what a pipe shows as each task ends
    result = MissionRun(load_mission(path), RunOptions(out=out)).run(
        on_step=lambda r: (on_step(r), labels.add(r.status().task), log(r))
    )
    logged = log.console.export_text().splitlines()
    assert len(logged) == 9 and logged[2].endswith("; restarting from learn_yaw")
    assert not logged[8].endswith("learn_yaw")
    assert result.outcome == "failure" and result.exit_code == 1
    # what a person sees while it runs: which pass of the mission this is
    assert {"learn_yaw", "wait_lost", "learn_yaw (pass 2)", "wait_lost (pass 3)"} <= labels
    tasks = result.summary["tasks"]
    assert [(t["name"], t["attempt"], t["outcome"]) for t in tasks] == 3 * [
        ("learn_yaw", 1, "success"),
        ("hold", 1, "success"),
        ("wait_lost", 1, "failure"),
    ]
    assert [t.get("restart_from") for t in tasks[2::3]] == ["learn_yaw", "learn_yaw", None]
    assert result.summary["restarts"] == 2
    assert result.summary["learning"][YAW]["relearned"] == 2
    assert all(b["start_s"] == a["end_s"] for a, b in itertools.pairwise(tasks))
    # each pass's learn_yaw starts from an empty database: the samples are the new learner's
    firsts = [
        n
        for (name, n), prev in zip(databases[1:], databases, strict=False)
        if name == "learn_yaw" and prev[0] != "learn_yaw"
    ]
    assert len(firsts) == 2 and all(n <= 1 for n in firsts)
    assert databases[0][1] <= 1
    events = [json.loads(x) for x in (out / "events.jsonl").read_text().splitlines()]
    restarts = [(e["task"], e["to"], e["time"], e["of"]) for e in events if e["event"] == "restart"]
    assert restarts == [("wait_lost", "learn_yaw", 1, 2), ("wait_lost", "learn_yaw", 2, 2)]
    assert [(e["dof"], e["restart"]) for e in events if e["event"] == "relearn"] == [
        (YAW, 1),
        (YAW, 2),
    ]
    # the same run again is the same run (the fresh weights seeded as the run is)
    again = MissionRun(load_mission(path), RunOptions()).run()
    assert without_wall_times(again.summary) == without_wall_times(result.summary)
    console = Console(record=True, width=160)
    console.print(summary_table(result.summary))
    text = console.export_text()
    assert text.count("timeout after 0.9 s; restarting from learn_yaw") == 2
    assert "(relearned 2x)" in text


def test_a_dof_a_restart_relearns_starts_over_when_its_task_does(
    write_mission: Any, tmp_path: Path
) -> None:
    """Not at the restart: a task between the restart's target and the relearning task
    acts on what was learned, not on fresh random weights."""
    learn = {**LEARN_YAW[0], "until": [{"steps": 8}], "timeout": 30}
    use = {"name": "use", "idle": ["target_following.x"], "until": [{"steps": 3}]}
    tune = {
        **LEARN_YAW[0],
        "name": "tune",
        "until": [{"wall_distance_below": 0.01}],  # cannot hold: the task times out
        "timeout": 0.9,
        "relearn": True,
        "on_failure": {"restart_from": "use"},
    }
    seen: list[tuple[str, int, int]] = []
    run = MissionRun(
        load_mission(write_mission([learn, use, tune])), RunOptions(out=tmp_path / "r")
    )
    result = run.run(
        on_step=lambda r: (
            seen.append((r.task.name, r.restarts, id(r.layer.unit(YAW).learner)))
            if r.task
            else None
        )
    )
    assert [t["name"] for t in result.summary["tasks"]] == [
        "learn_yaw",
        "use",
        "tune",
        "use",
        "tune",
    ]
    learner = {(name, n): ident for name, n, ident in seen}
    assert learner[("use", 1)] == learner[("tune", 0)]  # the first pass's, kept
    assert learner[("tune", 1)] != learner[("tune", 0)]  # fresh, once tune starts again
    events = [json.loads(x) for x in (tmp_path / "r" / "events.jsonl").read_text().splitlines()]
    relearn = next(e for e in events if e["event"] == "relearn")
    assert relearn["t"] == result.summary["tasks"][4]["start_s"]


def test_each_learner_a_restart_and_its_retries_start_is_a_new_one(
    write_mission: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A retry after a restart draws other fresh weights than the first pass's retry."""
    learn = {**LEARN_YAW[0], "until": [{"target_lost": 2}], "timeout": 0.9}
    learn |= {"retries": 1, "relearn": True, "behaviors": ["teleoperation", "target_following"]}
    learn["on_failure"] = {"restart_from": "learn_yaw"}
    run = MissionRun(load_mission(write_mission([learn])), RunOptions())
    seeds: list[int] = []
    unit = run.layer.unit(YAW)
    first, relearn = unit.seed, unit.relearn
    monkeypatch.setattr(unit, "relearn", lambda seed: (seeds.append(seed), relearn(seed)))
    result = run.run()
    assert [(t["attempt"], t["outcome"]) for t in result.summary["tasks"]] == 2 * [
        (1, "failure"),
        (2, "failure"),
    ]
    assert len(seeds) == 3 and len({*seeds, first}) == 4  # retry, restart, its retry


def test_a_restart_can_lead_to_success(write_mission: Any) -> None:
    """Each pass starts where the last ended: a spin that did not find the target in one
    pass goes on in the next, and the mission succeeds, counting none of the failures."""
    path = _find_then_hold(write_mission, retries=0, on_failure="stop")
    doc = yaml.safe_load(path.read_text())
    doc["tasks"].insert(0, {"name": "pause", "until": [{"steps": 1}]})
    doc["tasks"][1]["on_failure"] = {"restart_from": "pause", "times": 20}
    path.write_text(yaml.safe_dump(doc))
    result = run_mission(load_mission(path))
    assert result.outcome == "success"
    names = [(t["name"], t["outcome"]) for t in result.summary["tasks"]]
    passes = result.summary["restarts"]
    assert passes >= 1
    assert names == passes * [("pause", "success"), ("find", "failure")] + [
        ("pause", "success"),
        ("find", "success"),
        ("hold", "success"),
    ]
    assert result.summary["learning"][YAW]["relearned"] == 0  # no task said relearn


def test_an_aborted_task_is_not_retried(write_mission: Any) -> None:
    reverse = {
        "name": "reverse_into_wall",
        "behaviors": ["teleoperation"],
        "events": [{"teleoperate": {"at": 0.0, "duration": 60.0, "action": {"x": -1.0}}}],
        "until": [{"duration": 60}],
        "timeout": 60,
        "retries": 3,
        "on_failure": "continue",
    }
    result = run_mission(load_mission(write_mission([reverse, {"name": "never", "timeout": 1}])))
    assert result.outcome == "aborted"
    assert [(t["attempt"], t["outcome"]) for t in result.summary["tasks"]] == [(1, "aborted")]


def test_a_task_ends_when_its_transit_or_navigation_is_done(
    write_mission: Any, tmp_path: Path
) -> None:
    behaviors = {
        "wall_avoidance": BASE_MISSION["behaviors"]["wall_avoidance"],
        "go": {"type": "transit", "goal": [0.5, -0.8, 0.6], "tolerance": 0.15},
        "tour": {
            "type": "navigation",
            "waypoints": [[0.8, 0.6, 0.6], [-0.6, 0.6, 0.6]],
            "tolerance": 0.15,
        },
    }
    tasks = [
        {"name": "go", "behaviors": ["wall_avoidance", "go"], "until": [{"done": "go"}]},
        {"name": "tour", "behaviors": ["wall_avoidance", "tour"], "until": [{"done": "tour"}]},
    ]
    for task in tasks:
        task["timeout"] = 120
    path = write_mission(tasks, behaviors=behaviors, priority=["wall_avoidance", "go", "tour"])
    result = run_mission(load_mission(path), RunOptions(out=tmp_path / "run"))
    assert result.outcome == "success"
    go, tour = result.summary["tasks"]
    assert (go["reason"], tour["reason"]) == ("go done", "tour done")
    cols = read_telemetry(tmp_path / "run" / "telemetry.csv")
    t, x, y = (np.asarray(cols[k], dtype=float) for k in ("t", "x", "y"))

    def where(at: float) -> np.ndarray:
        i = int(np.argmin(np.abs(t - at)))
        return np.array([x[i], y[i]])

    # done at the goal, and not before: one step earlier it was still outside the tolerance
    period = result.summary["behavior_period_s"]
    assert np.linalg.norm(where(go["end_s"]) - [0.5, -0.8]) < 0.15 + 0.02
    assert np.linalg.norm(where(go["end_s"] - period) - [0.5, -0.8]) > 0.15 - 0.02
    # the tour passed its first way-point before ending at its last
    between = (t > tour["start_s"]) & (t <= tour["end_s"])
    xy = np.column_stack([x[between], y[between]])
    assert np.min(np.linalg.norm(xy - [0.8, 0.6], axis=1)) < 0.15 + 0.02
    assert np.linalg.norm(xy[-1] - [-0.6, 0.6]) < 0.15 + 0.02


@pytest.mark.parametrize("vehicle", ["uris", "odin"])
def test_a_transit_arrives_from_anywhere_in_the_tank(write_mission: Any, vehicle: str) -> None:
    """Random starts, headings and goals: the vehicle reaches the goal (URIS, sliding
    sideways when it turns, used to orbit goals when steered by its heading)."""
    rng = np.random.default_rng(7)
    behaviors = {"wall_avoidance": BASE_MISSION["behaviors"]["wall_avoidance"]}
    depth = 0.6 if vehicle == "uris" else 1.0
    took = []
    for _ in range(8):
        while True:
            start, goal = rng.uniform(-1.4, 1.4, (2, 2)).round(3)
            if np.linalg.norm(start - goal) > 0.8 and max(map(np.linalg.norm, (start, goal))) < 1.5:
                break
        world = copy.deepcopy(BASE_MISSION["world"])
        if vehicle == "odin":
            world["tank"] = {"shape": "cylinder", "diameter": 5.0, "depth": 2.0}
            world["hold_depth"] = depth
        heading = round(float(rng.uniform(-180, 180)), 1)
        world["vehicle"] = {"position": [*start.tolist(), depth], "yaw_deg": heading}
        world["target"] = {"position": [0.0, 0.0, depth - 0.3]}
        behaviors["go"] = {"type": "transit", "goal": [*goal.tolist(), depth], "tolerance": 0.15}
        task = {"name": "go", "behaviors": ["wall_avoidance", "go"], "until": [{"done": "go"}]}
        path = write_mission(
            [{**task, "timeout": 90}],
            vehicle=vehicle,
            world=world,
            behaviors=behaviors,
            priority=["wall_avoidance", "go"],
        )
        result = run_mission(load_mission(path))
        assert result.outcome == "success", (start, goal, heading)
        took.append(result.summary["tasks"][0]["duration_s"])
    assert max(took) < 60


def test_a_non_holonomic_hover_closes_in_on_its_point(write_mission: Any, tmp_path: Path) -> None:
    """URIS cannot hold a point the way ODIN can (it has no sway and does not reverse to
    steer), but it closes in on it rather than circling it (it circled at ~1.1 m)."""
    world = copy.deepcopy(BASE_MISSION["world"])
    world["vehicle"] = {"position": [-0.5, 0.3, 0.6], "yaw_deg": 120.0}
    behaviors = {
        "wall_avoidance": BASE_MISSION["behaviors"]["wall_avoidance"],
        "hold": {"type": "hover", "position": [0.3, -0.2, 0.6]},
    }
    task = {"name": "hold", "behaviors": ["wall_avoidance", "hold"], "until": [{"duration": 90}]}
    path = write_mission(
        [task], world=world, behaviors=behaviors, priority=["wall_avoidance", "hold"]
    )
    run_mission(load_mission(path), RunOptions(out=tmp_path / "run"))
    cols = read_telemetry(tmp_path / "run" / "telemetry.csv")
    x, y = (np.asarray(cols[k], dtype=float) for k in ("x", "y"))
    off = np.hypot(x - 0.3, y + 0.2)
    assert off[0] > 0.9 and np.max(off[-100:]) < 0.15 and off[-1] < off[-100]


def test_a_tasks_mean_rewards_are_those_of_the_dofs_acting_in_it(write_mission: Any) -> None:
    """Idle DOFs, and those of a behavior the task does not run, earn rewards they did not
    act on: the task's mean rewards leave them out."""
    tasks = [
        {**LEARN_YAW[0], "until": [{"duration": 6}]},  # x idle
        {"name": "spin", "behaviors": ["target_recovery"], "until": [{"duration": 3}]},
        {"name": "follow", "until": [{"duration": 3}]},
    ]
    s = run_mission(load_mission(write_mission(tasks))).summary
    means = {t["name"]: set(t.get("mean_reward", {})) for t in s["tasks"]}
    assert means == {"learn_yaw": {YAW}, "spin": set(), "follow": set(LEARNED)}


def test_an_all_condition_holds_when_every_part_does(write_mission: Any) -> None:
    """Turned away from the target and spun by the operator, the vehicle sees it after ~9 s:
    "3 s and the target seen" holds then; "30 s and the target seen" not before 30 s,
    though the spinning vehicle has seen it many times by then."""
    world = copy.deepcopy(BASE_MISSION["world"])
    world["vehicle"]["yaw_deg"] = 180.0
    seen = {"target_seen": 2}
    tasks = [
        {"name": "short", "behaviors": ["teleoperation"], "events": [SPIN]},
        {"name": "long", "behaviors": ["teleoperation"], "events": [SPIN]},
    ]
    tasks[0]["until"] = [{"all": [{"duration": 3}, seen]}]
    tasks[1]["until"] = [{"all": [{"duration": 30}, {"all": [seen, {"steps": 2}]}]}]
    s = run_mission(load_mission(write_mission(tasks, world=world))).summary
    short, long = s["tasks"]
    assert 6 < short["duration_s"] < 15  # the target, not the 3 s
    assert short["reason"] == "ran 3 s and target seen for 2 steps"
    assert long["duration_s"] >= 30.0 - 1e-9
    assert long["reason"] == "ran 30 s and target seen for 2 steps and ran 2 steps"


def test_the_parts_of_an_all_condition_are_watched_as_alone(write_mission: Any) -> None:
    """A converged or done condition inside an ``all`` gets its reward window, the
    behaviors above it watched, its behavior asked whether it is done."""
    from missionkit.deliberative import ActiveTask

    behaviors = {
        **copy.deepcopy(BASE_MISSION["behaviors"]),
        "go": {"type": "transit", "goal": [0.5, -0.8, 0.6]},
    }
    converged = {"converged": {"dof": YAW, "window": 10, "unassisted": True}}
    task = {**LEARN_YAW[0], "until": [{"all": [converged, {"done": "go"}]}]}
    priority = ["wall_avoidance", "go", "teleoperation", "target_following", "target_recovery"]
    loaded = load_mission(write_mission([task], behaviors=behaviors, priority=priority))
    active = ActiveTask(loaded.mission.tasks[0], loaded.mission, 0.0)
    assert active.watched == ("wall_avoidance", "go", "teleoperation")
    assert active.finishing == ("go",)
    assert active.describe_end() == (
        f"({YAW} converged (mean10 >= 0.8) and done go) or timeout 100 s"
    )


def test_a_diverging_simulation_aborts_the_mission(write_mission: Any, tmp_path: Path) -> None:
    """Physics too stiff for their step (which validation rejects: the profile is changed
    after it) end the run as aborted, with the reason and everything so far on disk."""
    loaded = load_mission(write_mission())
    data = loaded.profile.model_dump()
    data["physics"]["inertia_z"] = 1e-6
    stiff = dataclasses.replace(loaded, profile=VehicleProfile.model_validate(data))
    result = run_mission(stiff, RunOptions(out=tmp_path / "run"))
    assert result.outcome == "aborted" and result.exit_code == 1
    (task,) = result.summary["tasks"]
    assert task["outcome"] == "aborted"
    assert task["reason"].startswith("the simulation diverged: the vehicle's state is no longer")
    cols = read_telemetry(tmp_path / "run" / "telemetry.csv")
    assert all(np.isfinite(cols["x"])) and len(cols["t"]) == result.summary["steps"]
    json.dumps(result.summary, allow_nan=False)  # no NaN reached the summary


def test_sweep_cap_interrupts(write_mission: Any) -> None:
    path = write_mission([{"name": "forever", "until": [{"duration": 100000}]}])
    result = run_mission(load_mission(path), RunOptions(max_sim_time=1.5))
    assert result.outcome == "interrupted"
    assert result.exit_code == 130
    assert result.summary["steps"] == 5
    assert result.summary["sim_time_s"] == pytest.approx(1.5)
    assert result.summary["tasks"][0]["outcome"] == "interrupted"


def test_exit_codes_of_outcomes() -> None:
    assert EXIT_CODES == {"success": 0, "failure": 1, "aborted": 1, "interrupted": 130}
    for outcome, code in EXIT_CODES.items():
        assert RunResult({"outcome": outcome}, None).exit_code == code


# --------------------------------------------------------------------------- weights


@pytest.fixture(scope="module")
def learned_yaw(tmp_path_factory: pytest.TempPathFactory, make_mission: Any) -> dict[str, Any]:
    """A run that learns yaw until it converges, its directory and final learners."""
    root = tmp_path_factory.mktemp("learned_yaw")
    path = make_mission(root, LEARN_YAW)
    loaded = load_mission(path)
    run = MissionRun(loaded, RunOptions(seed=6, out=root / "first"))
    result = run.run()
    return {
        "path": path,
        "loaded": loaded,
        "dir": root / "first",
        "result": result,
        "learners": {ref: run.layer.unit(ref).learner for ref in LEARNED},
    }


def test_iterations_to_converge_are_the_papers_measure_on_the_telemetry(
    learned_yaw: dict[str, Any],
) -> None:
    """Rebuilt from telemetry.csv: the first learning sample at which the mean of the last
    20 rewards reaches 0.8 (REFERENCE §3), counting the rewards of the learning steps."""
    cols = read_telemetry(learned_yaw["dir"] / "telemetry.csv")
    rewards = [
        float(r)
        for r, mode in zip(cols[f"{YAW}.reward"], cols[f"{YAW}.mode"], strict=True)
        if r != "" and mode == "learning"
    ]
    first = next(
        i for i in range(20, len(rewards) + 1) if sum(rewards[i - 20 : i]) / 20 >= 0.8 - 1e-12
    )
    learning = learned_yaw["result"].summary["learning"][YAW]
    assert learning["iterations_to_converge"] == first
    assert learning["learning_iterations"] == len(rewards)
    assert len(rewards) == first  # the task ended on that convergence, at that step


def test_learning_run_converges_and_saves_its_final_weights(learned_yaw: dict[str, Any]) -> None:
    s = learned_yaw["result"].summary
    assert s["outcome"] == "success", s["tasks"]
    conv = s["learning"][YAW]["iterations_to_converge"]
    assert isinstance(conv, int) and conv >= 20  # a full window of 20 rewards at least
    assert s["learning"]["target_following.x"]["iterations_to_converge"] is None  # idle
    states, actions = q_grid()
    for ref in LEARNED:
        saved = SONQL.load(learned_yaw["dir"] / "weights" / f"{ref}.pt")
        np.testing.assert_array_equal(
            saved.q(states, actions), learned_yaw["learners"][ref].q(states, actions)
        )


@pytest.mark.parametrize("where", ["run_dir", "weights_dir"])
def test_weights_start_the_learners_from_an_earlier_run(
    learned_yaw: dict[str, Any], where: str
) -> None:
    first = learned_yaw["dir"]
    weights = first if where == "run_dir" else first / "weights"
    loaded = learned_yaw["loaded"]
    states, actions = q_grid(1)
    fresh = MissionRun(loaded, RunOptions(seed=6))
    started = MissionRun(loaded, RunOptions(seed=6, weights=weights))
    for ref in LEARNED:
        expected = SONQL.load(first / "weights" / f"{ref}.pt").q(states, actions)
        np.testing.assert_array_equal(started.layer.unit(ref).learner.q(states, actions), expected)
    # ... which is not where the same seed starts from without them (yaw learned).
    expected = SONQL.load(first / "weights" / f"{YAW}.pt").q(states, actions)
    assert not np.allclose(fresh.layer.unit(YAW).learner.q(states, actions), expected)


@pytest.mark.parametrize("seed", [6, 21])
def test_a_run_from_converged_weights_skips_the_learning(
    learned_yaw: dict[str, Any], seed: int
) -> None:
    first = learned_yaw["result"].summary["tasks"][0]
    again = run_mission(learned_yaw["loaded"], RunOptions(seed=seed, weights=learned_yaw["dir"]))
    task = again.summary["tasks"][0]
    assert task["outcome"] == "success", task
    assert "converged" in task["reason"]
    assert task["steps"] < first["steps"]
    assert task["steps"] <= 60  # a window of 20 rewards and a few steps to settle


def test_an_adapting_dof_keeps_learning_from_its_greedy_actions(
    learned_yaw: dict[str, Any], make_mission: Any, tmp_path: Path
) -> None:
    tasks = [{"name": "work", "adapt": [YAW], "idle": ["target_following.x"],
              "until": [{"steps": 40}]}]  # fmt: skip
    # Sweeping at every step (by default only while the rewards fall short).
    every_step = "behaviors.target_following.dofs.yaw.sonql.adapt_below=null"
    loaded = load_mission(make_mission(tmp_path, tasks), [every_step])
    run = MissionRun(loaded, RunOptions(seed=6, out=tmp_path / "run", weights=learned_yaw["dir"]))
    learner = run.layer.unit(YAW).learner
    states, actions = q_grid()
    start_q, start_iterations = learner.q(states, actions), learner.iterations
    summary = run.run().summary
    cols = read_telemetry(tmp_path / "run" / "telemetry.csv")
    assert set(cols[f"{YAW}.mode"]) == {"adapting"}
    assert set(cols[f"{YAW}.explore"]) == {"0"}  # 40 steps at epsilon 0.3 would explore
    assert learner.iterations > start_iterations + 20  # it observed its samples...
    assert not np.allclose(learner.q(states, actions), start_q)  # ... and swept them
    # The summary's learning iterations are those of the learning mode (the papers');
    # the adapting ones are counted apart, one per sample the learner observed.
    record = summary["learning"][YAW]
    assert record["learning_iterations"] == 0
    assert record["adapting_iterations"] == learner.iterations - start_iterations


@pytest.mark.parametrize("unassisted", [False, True])
def test_an_unassisted_convergence_waits_for_the_behaviors_above_to_rest(
    write_mission: Any, tmp_path: Path, unassisted: bool
) -> None:
    """Started 0.33 m from the wall (the repulsion acts from 0.6 m), with a bar any reward
    meets: plain, the task ends at the first reward; unassisted, at the first step with the
    repulsion off, once it has pushed the vehicle out of its zone."""
    converged = {"dof": "target_following.yaw", "threshold": -1.0, "window": 1}
    task = {
        "name": "learn_yaw",
        "learn": ["target_following.yaw"],
        "idle": ["target_following.x"],
        "until": [{"converged": {**converged, "unassisted": unassisted}}],
        "timeout": 30,
    }
    world = copy.deepcopy(BASE_MISSION["world"])
    world["vehicle"]["position"] = [-1.75, 0.0, 0.6]
    out = tmp_path / "run"
    result = run_mission(load_mission(write_mission([task], world=world)), RunOptions(out=out))
    assert result.summary["tasks"][0]["outcome"] == "success"
    repulsion = [
        float(a) for a in read_telemetry(out / "telemetry.csv")["wall_avoidance.activation"]
    ]
    assert repulsion[0] > 0.0
    if unassisted:
        assert len(repulsion) > 3 and repulsion[-1] == 0.0 and min(repulsion[:-1]) > 0.0
    else:
        assert len(repulsion) <= 2 and repulsion[-1] > 0.0


def test_weights_without_any_checkpoint_are_refused(write_mission: Any, tmp_path: Path) -> None:
    (tmp_path / "empty").mkdir()
    with pytest.raises(WeightsError, match=r"target_following\.yaw\.pt"):
        MissionRun(load_mission(write_mission()), RunOptions(weights=tmp_path / "empty"))


# --------------------------------------------------------------------------- run directory


def test_default_run_dir_is_new_under_root(tmp_path: Path) -> None:
    path = default_run_dir("tiny", root=tmp_path)
    assert path.parent == tmp_path
    assert re.fullmatch(r"tiny-\d{8}-\d{6}", path.name), path.name
    assert path.is_dir() and not any(path.iterdir())  # made, so that no other run takes it
    stamp = datetime.strptime(path.name.removeprefix("tiny-"), "%Y%m%d-%H%M%S")
    assert abs((stamp - datetime.now()).total_seconds()) < 120


def test_default_run_dir_never_reuses_a_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    class FrozenClock(datetime):
        @classmethod
        def now(cls, tz: Any = None) -> FrozenClock:
            return cls(2024, 5, 6, 7, 8, 9)

    monkeypatch.setattr(runner_module, "datetime", FrozenClock)
    (tmp_path / "m-20240506-070809-2").write_text("a file of the user's")
    (tmp_path / "elsewhere").symlink_to(tmp_path / "nowhere")  # a root that cannot be made
    with pytest.raises(FileExistsError):  # at once, not a name after another
        default_run_dir("m", root=tmp_path / "elsewhere")
    seen = [default_run_dir("m", root=tmp_path).name for _ in range(3)]
    assert seen == ["m-20240506-070809", "m-20240506-070809-3", "m-20240506-070809-4"]
    assert (tmp_path / "m-20240506-070809-2").read_text() == "a file of the user's"


def test_run_refuses_an_existing_directory(write_mission: Any, tmp_path: Path) -> None:
    out = tmp_path / "taken"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    with pytest.raises(FileExistsError):
        run_mission(load_mission(write_mission()), RunOptions(out=out))
    assert [p.name for p in out.iterdir()] == ["keep.txt"]


def test_run_takes_an_empty_directory_only_if_claimed_for_it(
    write_mission: Any, tmp_path: Path
) -> None:
    """Making the directory is what claims it: one that exists, empty or not, is another
    run's, unless the caller says it made it for this one (``out_claimed``)."""
    out = tmp_path / "claimed"
    out.mkdir()
    loaded = load_mission(write_mission())
    with pytest.raises(FileExistsError):
        run_mission(loaded, RunOptions(out=out))
    result = run_mission(loaded, RunOptions(out=out, out_claimed=True))
    assert result.outcome == "success"
    assert (out / "summary.json").exists() and (out / "telemetry.csv").exists()
    with pytest.raises(FileExistsError):  # claimed or not, never one with files in it
        run_mission(loaded, RunOptions(out=out, out_claimed=True))


# --------------------------------------------------------------------------- realtime


def _no_learner_threads() -> bool:
    return not any(t.name == "sonql-learner" and t.is_alive() for t in threading.enumerate())


def test_realtime_paces_by_the_wall_clock(write_mission: Any) -> None:
    path = write_mission([{"name": "three_seconds", "learn": [YAW], "until": [{"duration": 3}]}])
    run = MissionRun(load_mission(path), RunOptions(realtime=True))
    start = time.perf_counter()
    result = run.run()
    elapsed = time.perf_counter() - start
    assert result.outcome == "success"
    assert result.summary["sim_time_s"] == pytest.approx(3.0)
    assert elapsed >= 2.5
    assert result.summary["wall_time_s"] >= 2.5
    assert _no_learner_threads()
    assert not any(run.layer.unit(ref).learner.background_running for ref in LEARNED)


def test_realtime_run_stopped_midway_stops_its_learning_threads(write_mission: Any) -> None:
    path = write_mission([{"name": "forever", "learn": [YAW], "until": [{"duration": 100000}]}])
    run = MissionRun(load_mission(path), RunOptions(realtime=True))
    running: list[bool] = []

    def on_step(r: MissionRun) -> None:
        running.append(r.layer.unit(YAW).learner.background_running)
        if r.steps >= 3:
            r.request_stop()

    result = run.run(on_step)
    assert result.outcome == "interrupted"
    assert result.summary["steps"] == 3
    assert running[:3] == [True] * 3  # it learned in the background while it ran
    assert _no_learner_threads()


def test_a_learning_thread_that_crashes_is_reported(
    write_mission: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The DOF acts on from its last weights, as on the vehicle; the run says what broke."""

    def broken(self: SONQL) -> bool:
        raise ArithmeticError("no more")

    monkeypatch.setattr(SONQL, "_sweep", broken)
    path = write_mission([{"name": "learn", "learn": [YAW], "until": [{"duration": 1.5}]}])
    result = run_mission(load_mission(path), RunOptions(out=tmp_path / "run", realtime=True))
    assert result.outcome == "success"
    assert result.summary["learning"][YAW]["learner_error"] == "ArithmeticError: no more"
    assert "learner_error" not in result.summary["learning"]["target_following.x"]
    events = [json.loads(x) for x in (tmp_path / "run" / "events.jsonl").read_text().splitlines()]
    errors = [e for e in events if e["event"] == "learner_error"]
    assert [(e["dof"], e["error"]) for e in errors] == [(YAW, "ArithmeticError: no more")]


# --------------------------------------------------------------------------- stopping early


def test_a_run_stopped_before_its_first_step_still_writes_its_directory(
    write_mission: Any, tmp_path: Path
) -> None:
    run = MissionRun(load_mission(write_mission()), RunOptions(out=tmp_path / "run"))
    run.request_stop()
    result = run.run()
    assert result.outcome == "interrupted"
    assert result.summary["steps"] == 0
    assert [t["outcome"] for t in result.summary["tasks"]] == ["interrupted"]
    assert read_telemetry(tmp_path / "run" / "telemetry.csv")["t"] == []
    for ref in LEARNED:
        SONQL.load(tmp_path / "run" / "weights" / f"{ref}.pt")


@pytest.mark.parametrize(
    ("error", "outcome"), [(RuntimeError, "failure"), (KeyboardInterrupt, "interrupted")]
)
def test_a_crashed_run_does_not_claim_success(
    write_mission: Any, tmp_path: Path, error: type[BaseException], outcome: str
) -> None:
    run = MissionRun(load_mission(write_mission()), RunOptions(out=tmp_path / "run"))

    def crash(r: MissionRun) -> None:
        if r.steps == 3:
            raise error("boom")

    with pytest.raises(error):
        run.run(crash)
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert s["outcome"] == outcome
    assert s["steps"] == 3
    assert len(read_telemetry(tmp_path / "run" / "telemetry.csv")["t"]) == 3
    # the task it stopped is in the record, with why, as an interruption by a signal is
    crashed = f"the run crashed: {error.__name__}: boom"
    reason = "interrupted" if outcome == "interrupted" else crashed
    [task] = s["tasks"]
    assert (task["outcome"], task["reason"], task["steps"]) == (outcome, reason, 3)
    events = [json.loads(x) for x in (tmp_path / "run" / "events.jsonl").read_text().splitlines()]
    assert [e["event"] for e in events if e["event"].startswith("task_")] == [
        "task_start",
        "task_end",
    ]


def test_a_crash_between_tasks_is_recorded(
    write_mission: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """No task is open to take the reason: the events and the summary say what crashed."""
    run = MissionRun(load_mission(write_mission()), RunOptions(out=tmp_path / "run"))
    start = run._start_task

    def second_fails(index: int, attempt: int) -> Any:
        if index == 1:
            raise RuntimeError("boom")
        return start(index, attempt)

    monkeypatch.setattr(run, "_start_task", second_fails)
    with pytest.raises(RuntimeError):
        run.run()
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert (s["outcome"], s["error"]) == ("failure", "RuntimeError: boom")
    assert [t["outcome"] for t in s["tasks"]] == ["success"]
    events = [json.loads(x) for x in (tmp_path / "run" / "events.jsonl").read_text().splitlines()]
    assert events[-1]["event"] == "crash"
    assert events[-1]["error"] == "RuntimeError: boom"
    console = Console(record=True, width=200)
    console.print(events_timeline(events))
    console.print(summary_table(s))  # what `show` prints of it says so too
    text = console.export_text()
    assert "the run crashed between tasks: RuntimeError: boom" in text
    assert "the run crashed: RuntimeError: boom" in text
    assert text.count("RuntimeError: boom") == 2


def test_files_that_cannot_be_written_do_not_hide_one_another(
    write_mission: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A full disk when the weights are saved at the end: the summary is still written, and
    the run's own error is the one raised."""
    run = MissionRun(load_mission(write_mission()), RunOptions(out=tmp_path / "run"))
    saves: list[Any] = []

    def full_at_the_end(directory: Any) -> None:  # each task's end saved them before
        saves.append(directory)
        if len(saves) > len(run.mission.tasks):
            raise OSError(28, "No space left on device")

    def full(directory: Any) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(run.layer, "save_weights", full_at_the_end)
    with pytest.raises(OSError, match="No space left"):
        run.run()
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["outcome"] == "success"

    def crash(r: MissionRun) -> None:
        raise RuntimeError("boom")

    again = MissionRun(load_mission(write_mission()), RunOptions(out=tmp_path / "again"))
    monkeypatch.setattr(again.layer, "save_weights", full)
    with pytest.raises(OSError) as info:
        again.run(crash)
    assert isinstance(info.value.__context__, RuntimeError)  # the crash, chained, not lost
    summary = json.loads((tmp_path / "again" / "summary.json").read_text())
    assert summary["outcome"] == "failure"


# --------------------------------------------------------------------------- valid means runnable


def _numeric_leaves(node: Any, path: tuple[str, ...] = ()) -> list[str]:
    if isinstance(node, dict):
        return [p for k, v in node.items() for p in _numeric_leaves(v, (*path, str(k)))]
    if isinstance(node, list):
        return [p for i, v in enumerate(node) for p in _numeric_leaves(v, (*path, str(i)))]
    is_number = isinstance(node, int | float) and not isinstance(node, bool)
    return [".".join(path)] if is_number else []


_SHIPPED = sorted((Path(__file__).resolve().parent.parent / "missions").glob("*.yaml"))
_LEAVES = [
    (m, leaf)
    for m in _SHIPPED
    for leaf in _numeric_leaves(yaml.safe_load(m.read_text(encoding="utf-8")))
]
_EDGES = ["0", "1e-9", "-1", "0.5", "1", "2", "3", "100", "1e6"]


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.sampled_from(_LEAVES), st.sampled_from(_EDGES)), max_size=3))
def test_a_mission_that_validates_runs(edits: list[tuple[tuple[Path, str], str]]) -> None:
    """Edge values anywhere in the shipped missions: refused by validation, or run (20 s of
    it) without an exception: no valid mission ends in a traceback."""
    if not edits:
        return
    mission = edits[0][0][0]
    overrides = [f"{leaf}={value}" for (m, leaf), value in edits if m == mission]
    try:
        loaded = load_mission(mission, overrides)
    except MissionInvalid:
        return
    result = MissionRun(loaded, RunOptions(max_sim_time=20.0)).run()  # "interrupted" at 20 s
    assert result.summary["steps"] >= 1 and result.summary["tasks"]
