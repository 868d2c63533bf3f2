"""Seed sweeps: the same summaries in a process pool as in one process; bad input up front."""

from __future__ import annotations

import pickle
from typing import Any

import pytest

from missionkit.mission.errors import Diagnostic, MissionInvalid
from missionkit.sweep import interval, share, sweep, task_mean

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


@pytest.mark.parametrize(("k", "n"), [(0, 1), (3, 3), (5, 8), (1018, 1023), (4083, 4093)])
def test_the_interval_of_a_count_is_wilsons(k: int, n: int) -> None:
    # Wilson's bounds are the rates p at which the seen rate is z standard errors away:
    # (k/n - p)^2 = z^2 p (1 - p) / n, except where the interval meets 0 or 1.
    z = 1.96
    lo, hi = interval(k, n)
    assert 0.0 <= lo < k / n <= hi <= 1.0 or 0.0 == lo == k / n < hi
    for p in (lo, hi):
        if 0.0 < p < 1.0:
            assert (k / n - p) ** 2 == pytest.approx(z * z * p * (1 - p) / n, rel=1e-9)
    if k == n:  # no failure seen: the lower bound is n / (n + z^2)
        assert hi == 1.0 and lo == pytest.approx(n / (n + z * z))
    more = interval(4 * k, 4 * n)  # the same rate seen over more runs: narrower
    assert more[1] - more[0] < hi - lo


def test_every_one_of_1024_seeds_still_allows_a_failure_rate() -> None:
    assert share(1024, 1024) == "1024/1024 (95% interval 99.63-100.00%)"
    with pytest.raises(ValueError):
        interval(0, 0)
