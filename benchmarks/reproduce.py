"""What the papers report, measured over many seeds of the shipped missions.

    python benchmarks/reproduce.py [--seeds 16] [--first-seed 0] [--workers 2]

Prints one markdown table per mission (the README's results come from it) and writes every
run's summary to benchmarks/out/reproduce.json (after each mission; the missions not run
keep their last results there). ``--first-seed`` checks seeds the missions
were not tuned on (tuning on seeds 0-63 and counting them flatters the result).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from missionkit.mission.loader import load_mission
from missionkit.sweep import report as sweep_report
from missionkit.sweep import sweep
from missionkit.telemetry import write_atomic

ROOT = Path(__file__).resolve().parent.parent
OUT = Path(__file__).resolve().parent / "out"

MISSIONS = ["uris_follow", "uris_wall", "odin_follow"]


def report(name: str, runs: list[dict[str, Any]]) -> str:
    """One markdown table: the runs' report (``missionkit.sweep.report``) for the mission,
    focused where ``missionkit sweep`` focuses (:meth:`Mission.focus_task`)."""
    focus = load_mission(ROOT / "missions" / f"{name}.yaml").mission.focus_task()
    first, last = runs[0]["seed"], runs[-1]["seed"]
    lines = [
        f"### {name} ({len(runs)} seeds, {first}-{last})",
        "",
        "| measure | value |",
        "|---|---|",
    ]
    lines += [f"| {measure} | {value} |" for measure, value in sweep_report(runs, focus)]
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seeds", type=int, default=16, help="how many seeds")
    ap.add_argument("--first-seed", type=int, default=0, help="the first seed")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--missions", nargs="*", default=MISSIONS)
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
