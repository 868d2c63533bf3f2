"""What a learned DOF knows of the states its learning task seldom showed it.

    python benchmarks/far_states.py [--seeds 0-199] [--mission missions/uris_follow.yaml]
                                    [--dof target_following.x] [--after learn_x]

Runs the mission per seed until the task ``--after`` ends, then reads the DOF's learner:
the largest value of its first state variable among its samples, and its greedy action
there and beyond (the others at 0). For URIS's X this is the far target (f_x up to 1):
where learning left no sample, the greedy action is the network's extrapolation, and one
that reverses there is the stuck proposal of README "What still fails" (measured in
benchmarks/RESULTS.md, "What URIS's X never learns").
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

from missionkit.cli import parse_seeds
from missionkit.mission.loader import LoadedMission, load_mission
from missionkit.runner import MissionRun, RunOptions

ROOT = Path(__file__).resolve().parent.parent
#: Where the greedy action is read (the first state variable; the others at 0).
PROBES = (0.6, 0.8, 1.0)


def after_task(loaded: LoadedMission, seed: int, dof: str, task: str) -> tuple[float, list[float]]:
    """(largest first state value among the DOF's samples, greedy action at each probe)
    as ``task`` leaves the DOF, the first time it succeeds in the run of ``seed``."""
    if task not in [t.name for t in loaded.mission.tasks]:
        raise SystemExit(f"--after: the mission has no task '{task}'")
    run = MissionRun(loaded, RunOptions(seed=seed))
    seen: list[tuple[float, list[float]]] = []

    def on_step(r: MissionRun) -> None:
        # called once more as a task ends, before the next starts: its record is complete
        ended = r.task is not None and len(r.task_results) == len(r.tasks_run)
        if ended and r.task_results[-1]["name"] == task and not seen:
            if r.task_results[-1]["outcome"] != "success":
                return
            learner = r.layer.unit(dof).learner
            states = learner.database.states
            rest = [0.0] * (states.shape[1] - 1)
            greedy = [learner.greedy_action([p, *rest]) for p in PROBES]
            seen.append((float(states[:, 0].max()) if len(states) else float("nan"), greedy))
            r.request_stop()

    run.run(on_step)
    if not seen:
        raise SystemExit(f"seed {seed}: task '{task}' never succeeded")
    return seen[0]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", default="0-199", help="as missionkit sweep takes them")
    parser.add_argument("--mission", type=Path, default=ROOT / "missions" / "uris_follow.yaml")
    parser.add_argument("--dof", default="target_following.x")
    parser.add_argument("--after", default="learn_x", help="the task after which to read it")
    args = parser.parse_args()
    seeds = parse_seeds(args.seeds)
    loaded = load_mission(args.mission)
    largest, weak = [], {p: 0 for p in PROBES}
    for seed in seeds:
        top, greedy = after_task(loaded, seed, args.dof, args.after)
        largest.append(top)
        for p, a in zip(PROBES, greedy, strict=True):
            weak[p] += a < 0.5
        shown = " ".join(f"{a:+.1f}" for a in greedy)
        print(f"seed {seed}: largest sample {top:+.2f}, greedy at {PROBES}: {shown}", flush=True)
    n = len(seeds)
    print(f"\n{args.dof} after {args.after}, {n} seeds:")
    below = sum(v < PROBES[0] for v in largest)
    print(f"  largest first state value among its samples: median {statistics.median(largest):.2f}")
    print(f"  no sample at or beyond {PROBES[0]}: {below}/{n}")
    for p in PROBES:
        print(f"  greedy action below 0.5 at {p}: {weak[p]}/{n}")


if __name__ == "__main__":
    main()
