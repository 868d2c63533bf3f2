"""Seed sweeps: the same summaries in a process pool as in one process; bad input up front."""

from __future__ import annotations

import pickle
from typing import Any

import pytest

from missionkit.mission.errors import Diagnostic, MissionInvalid
from missionkit.sweep import sweep, task_mean

TASKS = [
    {
        "name": "learn_yaw",
        "learn": ["target_following.yaw"],
        "idle": ["target_following.x"],
        "until": [{"duration": 3.0}],
    },
]


def _comparable(summary: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in summary.items() if k not in ("wall_time_s", "real_time_factor")}


def test_pool_gives_the_summaries_of_one_process(write_mission: Any) -> None:
    path = str(write_mission(TASKS))
    alone = sweep(path, [3, 1, 2])
    pooled = sweep(path, [3, 1, 2], workers=2)
    assert [s["seed"] for s in pooled] == [3, 1, 2]
    assert [_comparable(s) for s in pooled] == [_comparable(s) for s in alone]
    assert len({str(s["learning"]) for s in alone}) > 1  # the seeds do change the runs
    mean = task_mean(alone[0], "learn_yaw", "target_following.yaw")
    assert mean is not None and -1.0 <= mean <= 1.0
    assert task_mean(alone[0], "no_such_task", "target_following.yaw") is None


def test_bad_override_fails_before_any_run(write_mission: Any) -> None:
    path = str(write_mission(TASKS))
    with pytest.raises(MissionInvalid) as caught:
        sweep(path, range(4), ["tasks.0.timeout=-5"], workers=2)
    (d,) = caught.value.diagnostics
    assert (d.file, d.line, d.path) == ("--set", 1, "tasks.0.timeout")


def test_mission_invalid_survives_a_process_boundary() -> None:
    """A worker's error reaches the parent with its diagnostics, not its message's letters."""
    problems = [Diagnostic("m.yaml", 3, 7, "tasks.0", "bad"), Diagnostic("m.yaml", 4, 1, "", "no")]
    error = MissionInvalid(problems)
    back = pickle.loads(pickle.dumps(error))
    assert back.diagnostics == error.diagnostics and str(back) == str(error)
