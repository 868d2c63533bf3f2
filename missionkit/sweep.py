"""Seed (and parameter) sweeps: many runs of one mission, each a pure function of its seed.

Runs go to a process pool; each worker loads the mission itself (a path and overrides
pickle, models need not), so the same call serves a laptop's cores today and a cluster's
workers later.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from missionkit.mission.loader import LoadedMission


def run_seed(path: str, seed: int, overrides: Sequence[str] = ()) -> dict[str, Any]:
    """The summary of one run of the mission at ``path`` (no run directory)."""
    from missionkit.mission.loader import load_mission

    return _summary(load_mission(path, overrides), seed)


def _summary(loaded: LoadedMission, seed: int) -> dict[str, Any]:
    from missionkit.runner import MissionRun, RunOptions

    return MissionRun(loaded, RunOptions(seed=seed)).run().summary


def sweep(
    path: str, seeds: Iterable[int], overrides: Sequence[str] = (), workers: int = 1
) -> list[dict[str, Any]]:
    """Summaries of one run per seed, in seed order; ``workers > 1`` uses processes.

    The mission is loaded here first, so that an invalid one (or override) raises
    :class:`~missionkit.mission.errors.MissionInvalid` before any run starts.
    """
    from missionkit.mission.loader import load_mission

    seeds = list(seeds)
    loaded = load_mission(path, overrides)
    if workers <= 1:
        return [_summary(loaded, s) for s in seeds]
    with ProcessPoolExecutor(workers) as pool:
        return list(pool.map(run_seed, [path] * len(seeds), seeds, [tuple(overrides)] * len(seeds)))


def task_mean(summary: dict[str, Any], task: str, ref: str) -> float | None:
    """The mean reward of a learned DOF during one task of a run (its last attempt), if it ran."""
    for t in reversed(summary["tasks"]):
        if t["name"] == task:
            value = t.get("mean_reward", {}).get(ref)
            return None if value is None else float(value)
    return None
