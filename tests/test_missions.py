"""End to end: the shipped missions, in full, reproduce what the papers report.

Each run is seconds of wall time (the simulator runs far faster than real time), so the
full missions run here; the many-seed statistics are in ``benchmarks/reproduce.py``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from missionkit.mission.loader import load_mission
from missionkit.runner import MissionRun, RunOptions
from missionkit.sweep import run_seed, task_mean
from missionkit.telemetry import read_telemetry

MISSIONS = Path(__file__).resolve().parent.parent / "missions"
EXAMPLES = sorted((MISSIONS.parent / "examples").glob("*.yaml"))
PAPER_ITERATIONS = 350  # 000 §IV: URIS X in 350 iterations, yaw in 200; ODIN under 350


def expectations(summary: dict[str, Any], task: str) -> dict[str, bool]:
    """What the task's last attempt recorded of its ``expect`` bars: measure -> met."""
    last = [t for t in summary["tasks"] if t["name"] == task][-1]
    return {e["measure"]: e["met"] for e in last.get("expect", ())}


@pytest.mark.parametrize(
    ("mission", "task"),
    [("uris_follow", "follow_circle"), ("uris_wall", "target_close"), ("odin_follow", "follow")],
)
def test_a_sweep_of_a_shipped_mission_focuses_on_its_test(mission: str, task: str) -> None:
    assert load_mission(MISSIONS / f"{mission}.yaml").mission.focus_task() == task


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_uris_follow_learns_follows_and_recovers(seed: int) -> None:
    s = run_seed(str(MISSIONS / "uris_follow.yaml"), seed)
    assert s["outcome"] == "success", s["tasks"]
    assert [t["name"] for t in s["tasks"]] == [
        "learn_yaw",
        "learn_x",
        "teleoperation_push",
        "recover",
        "follow_circle",
    ]
    for ref in ("target_following.yaw", "target_following.x"):
        it = s["learning"][ref]["iterations_to_converge"]
        assert it is not None and it <= PAPER_ITERATIONS, (ref, it)
        # After learning, the greedy policy follows the circling target.
        mean = task_mean(s, "follow_circle", ref)
        assert mean is not None and mean >= 0.7, (ref, mean)
    assert expectations(s, "follow_circle") == {
        "target_following.x: mean reward >= 0.7": True,
        "target_following.yaw: mean reward >= 0.7": True,
    }
    recover = next(t for t in s["tasks"] if t["name"] == "recover")
    assert recover["outcome"] == "success" and recover["reason"].startswith("target seen")
    assert s["safety"]["collisions"] == 0
    assert s["safety"]["min_wall_distance_m"] > 0.05


@pytest.mark.parametrize(
    ("mission", "task"), [("uris_follow", 1), ("uris_follow", 3), ("uris_wall", 1)]
)
def test_a_uris_learning_failure_teaches_yaw_and_x_again(mission: str, task: int) -> None:
    """The shipped missions' answer to a yaw that cannot hold the moving target: learn_x
    (or the recovery) failing sends the mission back to learn_yaw, yaw and X from fresh
    weights, once; the task given no time to succeed fails again, and the mission stops."""
    # an end the vehicle cannot reach in 3 s (within 1 cm of the wall): the task times out
    never = [f"tasks.{task}.until=[{{wall_distance_below: 0.01}}]", f"tasks.{task}.timeout=3"]
    s = run_seed(str(MISSIONS / f"{mission}.yaml"), 0, never)
    names = [t["name"] for t in s["tasks"]]
    failing = names[task]
    assert s["outcome"] == "failure" and s["restarts"] == 1
    assert names == 2 * names[: task + 1]
    assert [t["outcome"] for t in s["tasks"]].count("failure") == 2
    assert s["tasks"][task]["restart_from"] == "learn_yaw"
    assert "restart_from" not in s["tasks"][-1] and s["tasks"][-1]["name"] == failing
    for ref in ("target_following.yaw", "target_following.x"):
        assert s["learning"][ref]["relearned"] == 1, ref
    # the second learn_yaw learns on the still target, as the first
    second = s["tasks"][task + 1]
    assert second["name"] == "learn_yaw" and second["outcome"] == "success"


def test_an_odin_y_that_cannot_learn_learns_again_from_fresh_weights() -> None:
    """ODIN's learn_y, timing out, runs once more with Y from fresh weights (as an
    operator would), from where the vehicle is; given no time to succeed it fails again."""
    never = ["tasks.0.until=[{wall_distance_below: 0.01}]", "tasks.0.timeout=3"]
    s = run_seed(str(MISSIONS / "odin_follow.yaml"), 0, never)
    assert s["outcome"] == "failure" and s["restarts"] == 0
    assert [(t["name"], t["attempt"], t["outcome"]) for t in s["tasks"]] == [
        ("learn_y", 1, "failure"),
        ("learn_y", 2, "failure"),
    ]
    assert s["tasks"][1]["start_s"] == s["tasks"][0]["end_s"]  # from where it was
    assert {ref: d["relearned"] for ref, d in s["learning"].items()} == {
        "tracking.x": 0,
        "tracking.y": 1,
        "tracking.z": 0,
    }


def test_uris_wall_repulsion_stops_the_backing_vehicle(tmp_path: Path) -> None:
    """Fig. 20 of the 000 paper: following asks for full reverse, repulsion for forward,
    the coordinated surge is about zero and the vehicle stops short of the wall."""
    loaded = load_mission(MISSIONS / "uris_wall.yaml")
    s = MissionRun(loaded, RunOptions(out=tmp_path / "run")).run().summary
    assert s["outcome"] == "success", s["tasks"]
    assert s["safety"]["collisions"] == 0
    assert s["safety"]["min_wall_distance_m"] > 0.05
    # Per task too: the run's minimum is the least of the tasks', each from the telemetry.
    cols = read_telemetry(tmp_path / "run" / "telemetry.csv")
    tasks = {t["name"]: t["min_wall_distance_m"] for t in s["tasks"]}
    assert min(tasks.values()) == s["safety"]["min_wall_distance_m"]
    for name, least in tasks.items():
        walls = [
            float(w) for w, t in zip(cols["wall_distance"], cols["task"], strict=True) if t == name
        ]
        assert least == pytest.approx(min(walls), abs=1e-6), name
    assert tasks["target_close"] > 0.05
    assert expectations(s, "target_close") == {"minimum wall distance > 0.05 m": True}
    last = np.array(cols["task"]) == "target_close"
    tail = np.flatnonzero(last)[-50:]  # the last 15 s of the test

    def mean(col: str) -> float:
        return float(np.mean([float(cols[col][i]) for i in tail]))

    assert mean("target_following.x") < -0.5  # the target is too close: back off
    assert mean("wall_avoidance.activation") > 0.2  # the wall is near behind
    assert mean("wall_avoidance.x") > 0.5  # repulsion pushes forward
    assert abs(mean("coordinated.x")) < 0.1  # the hybrid coordinator: nearly zero surge
    assert abs(mean("u")) < 0.02  # the vehicle has stopped
    # The node trace is in the telemetry: the root node's output is the coordinated action.
    assert cols["hhcn.1.x"] == cols["coordinated.x"]
    assert "hhcn.2.activation" in cols and "hhcn.3.activation" not in cols  # 3 behaviors


@pytest.mark.parametrize("seed", [0, 1])
def test_odin_follow_learns_x_y_and_z(seed: int) -> None:
    s = run_seed(str(MISSIONS / "odin_follow.yaml"), seed)
    assert s["outcome"] == "success", s["tasks"]
    assert s["behavior_period_s"] == 0.8
    for dof in ("x", "y", "z"):
        ref = f"tracking.{dof}"
        it = s["learning"][ref]["iterations_to_converge"]
        assert it is not None and it <= PAPER_ITERATIONS, (dof, it)
        # The learned policies then follow the target along its way-points.
        mean = task_mean(s, "follow", ref)
        assert mean is not None and mean >= 0.7, (ref, mean)
    assert list(expectations(s, "follow").values()) == [True, True, True]
    assert s["safety"]["collisions"] == 0


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_each_example_validates_cleanly_and_runs_to_success(path: Path) -> None:
    loaded = load_mission(path)
    assert loaded.warnings == ()
    s = MissionRun(loaded, RunOptions()).run().summary
    assert s["outcome"] == "success", s["tasks"]
    assert [t["name"] for t in s["tasks"]] == [t.name for t in loaded.mission.tasks]
    assert s["safety"]["collisions"] == 0


def test_the_tour_example_ends_its_tasks_where_it_says() -> None:
    s = run_seed(str(MISSIONS.parent / "examples" / "uris_tour.yaml"), 0)
    reasons = {t["name"]: t["reason"] for t in s["tasks"]}
    assert reasons["go_to_start"] == "go_to_start done"
    assert reasons["tour"] == "tour done"
    assert reasons["learn_yaw"].startswith("target_following.yaw converged")
    mean = task_mean(s, "watch", "target_following.yaw")
    assert mean is not None and mean >= 0.7
    # the recovery steps the target following for its activation in find_target, but the
    # following does not act there: its rewards are not the task's
    assert task_mean(s, "find_target", "target_following.yaw") is None
