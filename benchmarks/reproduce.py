"""What the papers report, measured over many seeds of the shipped missions.

    python benchmarks/reproduce.py [--seeds 16] [--first-seed 0] [--workers 2]

Prints one markdown table per mission (the README's results come from it) and writes every
run's summary to benchmarks/out/reproduce.json (after each mission; the missions not run
keep their last results there). ``--first-seed`` checks seeds the missions
were not tuned on (tuning on seeds 0-63 and counting them flatters the result).
"""

from __future__ import annotations

import argparse
import collections
import json
import statistics
from pathlib import Path
from typing import Any

from missionkit.sweep import sweep, task_mean
from missionkit.telemetry import write_atomic

ROOT = Path(__file__).resolve().parent.parent
OUT = Path(__file__).resolve().parent / "out"

# mission -> (learned DOFs, the task whose mean reward shows the learned policy at work)
MISSIONS: dict[str, tuple[list[str], str]] = {
    "uris_follow": (["target_following.yaw", "target_following.x"], "follow_circle"),
    "uris_wall": (["target_following.yaw", "target_following.x"], "target_close"),
    "odin_follow": (["tracking.x", "tracking.y", "tracking.z"], "follow"),
}


def _stats(values: list[int]) -> str:
    if not values:
        return "-"
    return f"median {statistics.median(values):.0f}, max {max(values)}"


def report(name: str, runs: list[dict[str, Any]]) -> str:
    refs, test_task = MISSIONS[name]
    n = len(runs)
    first, last = runs[0]["seed"], runs[-1]["seed"]
    lines = [f"### {name} ({n} seeds, {first}-{last})", "", "| measure | value |", "|---|---|"]
    ok = sum(r["outcome"] == "success" for r in runs)
    lines.append(f"| missions that succeed | {ok}/{n} |")
    ended = collections.Counter(
        f"{t['name']} ({t['outcome']})"
        for r in runs
        for t in r["tasks"]
        if t["outcome"] != "success"
    )
    if ended:
        failed = ", ".join(f"{k}: {v}" for k, v in sorted(ended.items()))
        lines.append(f"| tasks that did not succeed | {failed} |")
    for ref in refs:
        its = [r["learning"][ref]["iterations_to_converge"] for r in runs]
        conv = [i for i in its if i is not None]
        within = sum(i <= 350 for i in conv)
        lines.append(
            f"| {ref}: converged (mean20 >= 0.8) | {len(conv)}/{n}, within 350 iterations "
            f"{within}/{n}; {_stats(conv)} |"
        )
        means = [m for r in runs if (m := task_mean(r, test_task, ref)) is not None]
        if means:
            good = sum(m >= 0.7 for m in means)
            lines.append(
                f"| {ref}: mean reward in {test_task} | median {statistics.median(means):.2f}, "
                f">= 0.7 in {good}/{len(means)} |"
            )
    walls = [r["safety"]["min_wall_distance_m"] for r in runs]
    lines.append(f"| minimum wall distance | {min(walls):.3f} m |")
    in_test = [
        t["min_wall_distance_m"]
        for r in runs
        for t in r["tasks"]
        if t["name"] == test_task and t.get("min_wall_distance_m") is not None
    ]
    if in_test:
        lines.append(f"| minimum wall distance in {test_task} | {min(in_test):.3f} m |")
    lines.append(f"| collisions | {sum(r['safety']['collisions'] for r in runs)} |")
    rtf = [r["real_time_factor"] for r in runs if r.get("real_time_factor")]
    lines.append(f"| real-time factor (learning on) | median {statistics.median(rtf):.0f}x |")
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seeds", type=int, default=16, help="how many seeds")
    ap.add_argument("--first-seed", type=int, default=0, help="the first seed")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--missions", nargs="*", default=list(MISSIONS))
    args = ap.parse_args()
    OUT.mkdir(exist_ok=True)
    out = OUT / "reproduce.json"
    # The missions not run this time keep their last results.
    try:
        results: dict[str, list[dict[str, Any]]] = json.loads(out.read_text())
    except (OSError, ValueError):
        results = {}
    for name in args.missions:
        path = str(ROOT / "missions" / f"{name}.yaml")
        seeds = range(args.first_seed, args.first_seed + args.seeds)
        results[name] = sweep(path, seeds, workers=args.workers)
        print(report(name, results[name]), flush=True)
        write_atomic(out, json.dumps(results, indent=1) + "\n")


if __name__ == "__main__":
    main()
