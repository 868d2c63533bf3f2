"""Seed sweeps: the same summaries in a process pool as in one process; bad input up front."""

from __future__ import annotations

import copy
import pickle
from typing import Any, Literal

import pytest
from conftest import BASE_MISSION
from pydantic import BaseModel

from missionkit.behaviors import Behavior, Observation, registry
from missionkit.coordination import Response
from missionkit.mission.errors import Diagnostic, MissionInvalid
from missionkit.mission.loader import load_mission
from missionkit.runner import MissionRun
from missionkit.sweep import (
    brief,
    compare,
    counts,
    difference,
    expected,
    failed,
    interval,
    iter_grid,
    iter_sweep,
    poor,
    report,
    run_seed,
    share,
    sign_test,
    sweep,
    task_mean,
)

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


def test_the_pool_runs_the_mission_loaded_before_any_run(write_mission: Any) -> None:
    """An edit of the file while the sweep runs changes none of its runs."""
    path = write_mission(TASKS)
    runs = iter_sweep(path, range(4), workers=2)
    first = next(runs)
    path.write_text(path.read_text().replace("name: tiny", "name: edited"))
    assert [s["mission"] for s in [first, *runs]] == ["tiny"] * 4


@pytest.mark.parametrize(
    ("seeds", "overrides", "error"),
    [
        ([-1], (), "seed -1: a seed is an integer >= 0"),
        ([1.5], (), "seed 1.5: a seed is an integer >= 0"),
        ([2, 1, 2], (), "seed 2 given twice"),
        ([1], "seed=3", "each variant is a list of overrides"),
        (8, (), r"seeds are an iterable of integers \(range\(16\), \[3, 7\]\), got 8"),
    ],
)
def test_bad_seeds_and_overrides_are_refused_before_any_run(
    write_mission: Any, seeds: list[Any], overrides: Any, error: str
) -> None:
    with pytest.raises((ValueError, TypeError), match=error):
        sweep(write_mission(TASKS), seeds, overrides)


def test_a_sweep_is_of_a_file_and_its_report_takes_the_iterator(write_mission: Any) -> None:
    """``sweep(load_mission(...))`` failed in pathlib; ``report(iter_sweep(...))`` on len."""
    path = write_mission(TASKS)
    with pytest.raises(TypeError, match="a sweep runs a mission file: give its path"):
        sweep(load_mission(path), [0])  # type: ignore[arg-type]
    rows = dict(report(iter_sweep(str(path), range(2))))
    assert rows["missions that succeed"] == share(2, 2)


def test_a_report_of_runs_of_one_seed_twice_is_refused() -> None:
    runs = [_summary(0, True, 100, 0.9)]
    with pytest.raises(ValueError, match="seed 0 given twice"):
        report(runs + runs, "follow")


def test_ray_gives_the_summaries_of_the_pool(write_mission: Any, tmp_path: Any) -> None:
    """A local Ray instance runs the same runs (its workers get each variant's loaded
    mission, not its file), and keeps their run directories as the pool does."""
    path = str(write_mission(TASKS))
    variants = [(), ("tasks.0.until.0.duration=2",)]
    pooled = list(iter_grid(path, [3, 1, 2], variants, workers=2))
    dirs = [tmp_path / "a", tmp_path / "b"]
    on_ray = list(iter_grid(path, [3, 1, 2], variants, 2, dirs, backend="ray"))
    assert [(v, _comparable(s)) for v, s in on_ray] == [(v, _comparable(s)) for v, s in pooled]
    for d in dirs:
        assert sorted(p.name for p in d.iterdir()) == ["seed-1", "seed-2", "seed-3"]
    import ray

    assert not ray.is_initialized()  # the instance it started is shut down


@pytest.mark.parametrize("workers", [1, 2])
def test_a_grid_runs_the_variants_seed_by_seed_as_their_own_sweeps(
    write_mission: Any, workers: int
) -> None:
    """The variants of a seed one after the other (a grid cut short has run them on the same
    seeds), each run the run its own sweep would give."""
    path = str(write_mission(TASKS))
    variants = [(), ("tasks.0.until.0.duration=2",), ("tasks.0.until.0.duration=1",)]
    got = list(iter_grid(path, [5, 2], variants, workers=workers))
    assert [(v, s["seed"]) for v, s in got] == [(0, 5), (1, 5), (2, 5), (0, 2), (1, 2), (2, 2)]
    for i, overrides in enumerate(variants):
        alone = sweep(path, [5, 2], overrides)
        assert [_comparable(s) for v, s in got if v == i] == [_comparable(s) for s in alone]
    assert got[0][1]["sim_time_s"] > got[1][1]["sim_time_s"] > got[2][1]["sim_time_s"]


def test_a_grid_loads_every_variant_before_any_run(write_mission: Any, tmp_path: Any) -> None:
    path = str(write_mission(TASKS))
    grid = iter_grid(path, range(4), [(), ("tasks.0.timeout=-5",)], 2, [tmp_path / "a", None])
    with pytest.raises(MissionInvalid) as caught:
        next(grid)
    assert [d.path for d in caught.value.diagnostics] == ["tasks.0.timeout"]
    assert not (tmp_path / "a").exists()
    with pytest.raises(ValueError, match="2 variants, but 1 run directories"):
        next(iter_grid(path, [0], [(), ()], runs_dirs=[None]))


def test_a_worker_starts_no_run_once_the_sweep_stops_or_it_is_told_to_leave(
    write_mission: Any, tmp_path: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The jobs a pool has queued to its workers (one more than the workers) are given out
    already: after Ctrl-C (the pool's stop) or a worker's SIGTERM they must run nothing."""
    import threading

    from missionkit import sweep as sw

    loaded = sw._load(write_mission(TASKS), ())
    stop = threading.Event()
    monkeypatch.setattr(sw, "_WORKER_MISSIONS", [loaded])
    monkeypatch.setattr(sw, "_WORKER_STOP", [stop])
    monkeypatch.setattr(sw, "_WORKER_LEAVING", threading.Event())
    job = sw._Job(0, 4, tmp_path / "runs")
    assert sw._run_job(job)["outcome"] == "success"  # type: ignore[index]
    stop.set()
    assert sw._run_job(job._replace(seed=5)) == sw._NotStarted(5)
    stop.clear()
    sw._WORKER_LEAVING.set()
    assert sw._run_job(job._replace(seed=6)) == sw._NotStarted(6)
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == ["seed-4"]


def test_a_sweep_never_writes_over_runs_and_raises_before_running(
    write_mission: Any, tmp_path: Any
) -> None:
    """Re-running a notebook's sweep into the same runs directory made every run a crash of
    its own (its directory exists), counted as a mission that failed, and raised nothing."""
    path = str(write_mission(TASKS))
    runs = str(tmp_path / "runs")  # a string is a path too
    (first,) = sweep(path, [1], runs_dir=runs)
    assert first["outcome"] == "success"
    assert (tmp_path / "runs" / "seed-1" / "summary.json").exists()
    for again in (
        lambda: sweep(path, [0, 1, 2], runs_dir=runs),
        lambda: run_seed(path, 1, runs_dir=runs),
    ):
        with pytest.raises(FileExistsError, match="seed-1 already exists: a sweep never writes"):
            again()
        assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == ["seed-1"]  # none ran
    with pytest.raises(ValueError, match="two variants share a runs directory"):
        next(iter_grid(path, [0], [(), ("tasks.0.timeout=9",)], runs_dirs=[runs + "x"] * 2))


def test_the_brief_of_a_sweep_is_its_counts_and_medians() -> None:
    runs = [_expecting(0, 0.9, 0.3), _expecting(1, 0.5, 0.05), _expecting(2, None, 0.2)]
    cells = brief(runs, "follow")
    assert cells["missions that succeed"] == "3/3"
    assert cells["f.x: median iterations to converge"] == "100"
    assert cells["f.x: mean reward >= 0.7 in follow"] == "1/3"
    assert cells["minimum wall distance > 0.1 m in follow"] == "2/3"
    assert cells["f.x: median mean reward in follow"] == "0.70"
    assert brief([]) == {"runs": "0"}


def test_an_unknown_backend_is_refused(write_mission: Any) -> None:
    with pytest.raises(ValueError, match="backend 'dask': one of process, ray"):
        sweep(str(write_mission(TASKS)), [0], backend="dask")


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


class SpinSpec(BaseModel):
    """A plug-in whose fields include ``dofs``: its own, not a learned behavior's."""

    type: Literal["spin"]
    dofs: dict[str, float] = {"yaw": 0.3}


class Spin(Behavior[SpinSpec]):
    Spec = SpinSpec

    def step(self, obs: Observation) -> Response:
        return Response(1.0, self.action(self.spec.dofs))


def test_a_sweep_runs_the_plugins_that_run_knows(write_mission: Any) -> None:
    registry.register("spin", Spin)
    try:
        behaviors = {**BASE_MISSION["behaviors"], "spinner": {"type": "spin"}}
        path = str(
            write_mission(
                [{"name": "spin", "behaviors": ["spinner"], "until": [{"duration": 0.9}]}],
                behaviors=behaviors,
                priority=[*BASE_MISSION["priority"], "spinner"],
            )
        )
        [run] = sweep(path, [0])
    finally:
        registry.unregister("spin")
    assert run["outcome"] == "success", run
    assert run["steps"] == 3 and "mean_reward" not in run["tasks"][0]  # no learned DOF ran


def test_a_run_that_crashes_is_a_failed_run_of_the_sweep(
    write_mission: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    """One seed's bug does not lose the others' runs, and says what it was."""
    real = MissionRun._behavior_step

    def flaky(self: MissionRun) -> Any:
        if self.seed == 1 and self.steps == 4:
            raise ZeroDivisionError("seed 1's bug")
        return real(self)

    monkeypatch.setattr(MissionRun, "_behavior_step", flaky)
    runs = sweep(str(write_mission(TASKS)), [0, 1, 2])
    assert [r["outcome"] for r in runs] == ["success", "failure", "success"]
    crashed = runs[1]
    assert crashed["error"] == "ZeroDivisionError: seed 1's bug" and crashed["steps"] == 4
    assert crashed["tasks"][0]["outcome"] == "failure"
    assert failed(runs) == [
        "seed 1: failure (learn_yaw failure: the run crashed: ZeroDivisionError: seed 1's bug)"
    ]
    assert dict(report(runs))["missions that succeed"] == share(2, 3)


def test_a_run_that_cannot_be_made_is_a_failed_run_of_the_sweep(
    write_mission: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A behavior plug-in whose constructor raises lost the whole sweep (and its report)."""
    real = MissionRun.__init__

    def broken(self: MissionRun, loaded: Any, options: Any) -> None:
        if options.seed == 1:
            raise RuntimeError("the plug-in's constructor broke")
        real(self, loaded, options)

    monkeypatch.setattr(MissionRun, "__init__", broken)
    runs = sweep(str(write_mission(TASKS)), [0, 1, 2])
    assert [r["outcome"] for r in runs] == ["success", "failure", "success"]
    assert runs[1]["error"] == (
        "the run could not be made: RuntimeError: the plug-in's constructor broke"
    )
    assert failed(runs) == [
        "seed 1: failure (the run could not be made: RuntimeError: the plug-in's constructor broke)"
    ]
    rows = dict(report(runs))
    assert rows["missions that succeed"] == share(2, 3)


@pytest.mark.parametrize(
    ("a", "b", "expected"),
    [  # Newcombe (1998), Statistics in Medicine 17: 873-890, Table II, method 10
        ((48, 80), (56, 70), (0.0524, 0.3339)),
        ((3, 10), (9, 10), (0.1705, 0.8090)),
        ((0, 10), (0, 10), (-0.2775, 0.2775)),
    ],
)
def test_a_difference_of_rates_has_newcombes_interval(
    a: tuple[int, int], b: tuple[int, int], expected: tuple[float, float]
) -> None:
    d, lo, hi = difference(*a, *b)
    assert d == pytest.approx(b[0] / b[1] - a[0] / a[1])
    assert (round(lo, 4), round(hi, 4)) == expected


def _summary(seed: int, ok: bool, converged: int | None, follow: float) -> dict[str, Any]:
    ref = "f.x"
    return {
        "seed": seed,
        "outcome": "success" if ok else "failure",
        "learning": {ref: {"iterations_to_converge": converged}},
        "tasks": [{"name": "follow", "outcome": "success", "mean_reward": {ref: follow}}],
        "safety": {"collisions": 0, "min_wall_distance_m": 0.5},
    }


def test_two_sweeps_compared_count_by_count() -> None:
    a = [_summary(s, True, 100, 0.9) for s in range(200)]
    b = [_summary(s, s >= 40, 400 if s < 40 else 100, 0.9 if s % 100 else 0.1) for s in range(200)]
    assert counts(b, "follow") == {
        "missions that succeed": (160, 200),
        "f.x: within 350 iterations": (160, 200),
        "f.x: mean reward >= 0.7 in follow": (198, 200),
        "runs without a collision": (200, 200),
    }
    rows = {row[0]: row[1:] for row in compare(a, b, "follow")}
    changed = [row[0] for row in compare(a, b, "follow", changed_only=True)]
    assert changed == [m for m in rows if m != "runs without a collision"]
    missions = rows["missions that succeed"]
    assert missions[:2] == (share(200, 200, ""), share(160, 200, ""))
    assert missions[2].startswith("-20 pp (") and missions[2].endswith("differs")
    assert missions[3] == (
        "of 200: only B fails 40 (0, 1, 2, 3, 4, 5, 6, 7, ...), only A none; sign test p = 1.8e-12"
    )
    follows = rows["f.x: mean reward >= 0.7 in follow"]
    assert follows[2].endswith("within noise")  # 2 of 200
    assert follows[3] == "of 200: only B fails 2 (0, 100), only A none; sign test p = 0.5"
    assert rows["runs without a collision"][3] == "of 200: only B fails none, only A none"
    # on other seeds the counts still compare, the seeds do not
    other = [{**r, "seed": r["seed"] + 1000} for r in b]
    assert compare(a, other, "follow")[0][4] == "no seed in both"
    # a bar only one side's mission expects (the 0.7 stand-in of a mission without bars)
    rows = {row[0]: row[1:] for row in compare(a, [_expecting(s, 0.9, 0.3) for s in range(3)])}
    assert rows["minimum wall distance > 0.1 m in follow"][1:3] == (share(3, 3, ""), "only in B")


@pytest.mark.parametrize(
    ("b", "c", "p"), [(6, 1, 0.125), (1, 6, 0.125), (10, 0, 2 / 1024), (5, 5, 1.0), (0, 0, 1.0)]
)
def test_the_sign_test_is_the_binomial_tail(b: int, c: int, p: float) -> None:
    assert sign_test(b, c) == pytest.approx(p)


def test_the_report_names_the_runs_a_failure_restarted() -> None:
    """Their learning was done again: a reader of the counts is told which they are."""
    runs = [_summary(s, True, 100, 0.9) for s in range(6)]
    for s in (1, 4):
        runs[s]["restarts"] = 1
        runs[s]["tasks"].insert(0, {"name": "learn", "outcome": "failure", "restart_from": "a"})
    rows = dict(report(runs, "follow"))
    assert rows["runs restarted (on_failure: restart_from)"] == "2 (1, 4)"
    assert rows["tasks that did not succeed"] == "learn (failure): 2 runs"
    assert "runs restarted (on_failure: restart_from)" not in dict(report(runs[:1], "follow"))


def test_a_task_that_failed_again_and_again_counts_once_a_run() -> None:
    """The row counts runs, as every other row does; its attempts are said beside them."""
    runs = [_summary(s, False, 100, 0.9) for s in range(3)]
    retried = {"name": "learn", "outcome": "failure"}
    runs[0]["tasks"][:0] = [dict(retried) for _ in range(9)]
    runs[0]["tasks"][8]["reason"] = "timeout after 60 s"  # the last attempt's
    runs[2]["tasks"].insert(0, dict(retried))
    rows = dict(report(runs, "follow"))
    assert rows["tasks that did not succeed"] == "learn (failure): 2 runs (10 attempts)"
    assert failed(runs) == [
        "seed 0: failure (learn failure x9: timeout after 60 s)",
        "seed 1: failure ()",
        "seed 2: failure (learn failure)",
    ]


def _expecting(seed: int, x: float | None, wall: float) -> dict[str, Any]:
    """A run whose follow task expected f.x >= 0.7 and 0.1 m off the wall."""
    summary = _summary(seed, True, 100, 0.0 if x is None else x)
    bars = [
        {"measure": "f.x: mean reward >= 0.7", "dof": "f.x", "bar": 0.7, "value": x},
        {"measure": "minimum wall distance > 0.1 m", "bar": 0.1, "value": wall},
    ]
    for e in bars:
        e["met"] = e["value"] is not None and e["value"] >= e["bar"]
    summary["tasks"][0]["expect"] = bars
    summary["expects"] = [f"{e['measure']} in follow" for e in bars]
    return summary


def test_a_sweep_counts_the_bars_its_tasks_expect() -> None:
    runs = [_expecting(0, 0.9, 0.3), _expecting(1, 0.5, 0.05), _expecting(2, None, 0.2)]
    bars = expected(runs, "follow")
    assert list(bars) == [
        "f.x: mean reward >= 0.7 in follow",
        "minimum wall distance > 0.1 m in follow",
    ]
    assert bars["f.x: mean reward >= 0.7 in follow"].seeds == {
        0: (0.9, True),
        1: (0.5, False),
        2: (None, False),
    }
    assert counts(runs)["minimum wall distance > 0.1 m in follow"] == (2, 3)  # no focus needed
    rows = dict(report(runs, "follow"))
    assert rows["f.x: mean reward in follow"] == f"median 0.70, >= 0.7 in {share(1, 3)}"
    assert rows["minimum wall distance in follow"] == f"0.050 m, > 0.1 m in {share(2, 3)}"
    # the runs that missed each bar, worst first: no value at all before a low one
    assert poor(runs, "follow") == {
        "f.x: mean reward >= 0.7 in follow": [(2, None), (1, 0.5)],
        "minimum wall distance > 0.1 m in follow": [(1, 0.05)],
    }


def test_a_bar_over_attempts_and_runs_that_never_judged_it() -> None:
    """A retried task: its last mean reward, the least wall distance of every attempt. A
    task cut short is not judged; a run that never reached it is not counted, and the 0.7
    of a mission without bars does not stand in for them."""
    retried = _expecting(0, 0.9, 0.3)
    first = copy.deepcopy(retried["tasks"][0])
    first["expect"][0] |= {"value": 0.1, "met": False}
    first["expect"][1] |= {"value": 0.08, "met": False}
    retried["tasks"].insert(0, first)
    cut = _expecting(1, 0.9, 0.3)
    for e in cut["tasks"][0]["expect"]:
        e["met"] = None
    unreached = _expecting(2, 0.9, 0.3)
    unreached["tasks"] = []
    bars = expected([retried, cut, unreached], "follow")
    assert bars["f.x: mean reward >= 0.7 in follow"].seeds == {0: (0.9, True)}
    assert bars["minimum wall distance > 0.1 m in follow"].seeds == {0: (0.08, False)}
    assert expected([cut, unreached], "follow") == {}


def test_runs_that_expect_nothing_are_held_to_07_in_the_focus_task() -> None:
    """A mission without ``expect``, or summaries from before it."""
    runs = [_summary(s, True, 100, m) for s, m in enumerate([0.9, 0.2, 0.75])]
    assert counts(runs, "follow")["f.x: mean reward >= 0.7 in follow"] == (2, 3)
    assert poor(runs, "follow") == {"f.x: mean reward >= 0.7 in follow": [(1, 0.2)]}
    rows = dict(report(runs, "follow"))
    assert rows["f.x: mean reward in follow"] == f"median 0.75, >= 0.7 in {share(2, 3)}"
    assert rows["minimum wall distance"] == "0.500 m"
    assert expected(runs) == {}  # and no bar without a focus


def test_the_speed_of_runs_that_learn_nothing_is_not_said_to_be_with_learning_on() -> None:
    runs = [_summary(s, True, 100, 0.9) | {"real_time_factor": 800.0} for s in range(2)]
    assert dict(report(runs, "follow"))["real-time factor (learning on)"] == "median 800x"
    for r in runs:
        r["learning"] = {}
    rows = dict(report(runs, "follow"))
    assert rows["real-time factor"] == "median 800x"
    assert "real-time factor (learning on)" not in rows
    assert brief(runs, "follow")["real-time factor"] == "800x"


def test_the_report_names_the_runs_whose_learner_diverged() -> None:
    """Each run said it (an event, its summary), the sweep's report did not: the counts
    went on as if the learner had learnt."""
    from pathlib import Path

    mission = str(Path(__file__).resolve().parents[1] / "missions" / "uris_wall.yaml")
    diverging = ["behaviors.target_following.dofs.x.reward.regions.0.reward=1e9"]
    sound = run_seed(mission, 2)
    rows = dict(report([*(run_seed(mission, seed, diverging) for seed in (0, 1)), sound]))
    assert rows["target_following.x: diverged (weights restored, learning stopped)"] == "2 (0, 1)"
    assert not any("yaw: diverged" in row for row in rows)
    assert not any("diverged" in row for row in dict(report([sound])))
