"""The papers' figures, drawn from runs of the shipped missions (not a test).

    python benchmarks/papers_figures.py [--trials 6] [--out docs/figures] [--runs DIR]
                                        [--max-sim-time S]

Runs ``uris_follow`` on seeds 0..trials-1 (001 Fig. 12 shows six learning trials),
``uris_wall`` and ``odin_follow`` on seed 0, each into a run directory under ``--runs``
(``benchmarks/out/papers_figures/``, replaced each time; a directory it did not make is
refused), and draws with ``missionkit.figures``
what ``missionkit plot`` draws, under the names of the papers' figures they correspond to.
``--max-sim-time`` cuts every run short (the tests' short variant).
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

from matplotlib.figure import Figure

from missionkit.figures import (
    RunData,
    convergence_figure,
    learning_figure,
    policy_figure,
    save_figure,
    trajectory_figure,
)
from missionkit.learning.sonql import SONQL
from missionkit.mission.loader import load_mission
from missionkit.runner import RunOptions, run_mission

ROOT = Path(__file__).resolve().parent.parent
RUNS = Path(__file__).resolve().parent / "out" / "papers_figures"


#: The file that says a runs directory is this script's own, to replace.
MARK = ".papers_figures"


def fresh_runs(ap: argparse.ArgumentParser, runs: Path) -> None:
    """``runs`` empty, made anew: replaced only if this script made it (a directory of
    the user's, given by mistake, is refused, never deleted)."""
    if runs.exists() and any(runs.iterdir()):
        if runs.resolve() != RUNS and not (runs / MARK).is_file():  # the default is its own
            ap.error(f"--runs {runs}: exists and was not made by this script (give a new one)")
        shutil.rmtree(runs)
    runs.mkdir(parents=True, exist_ok=True)
    (runs / MARK).write_text("runs of benchmarks/papers_figures.py, replaced each time\n")


def run(runs: Path, mission: str, seed: int, max_sim_time: float | None) -> RunData:
    out = runs / f"{mission}-{seed}"
    loaded = load_mission(ROOT / "missions" / f"{mission}.yaml")
    run_mission(loaded, RunOptions(seed=seed, out=out, max_sim_time=max_sim_time))
    return RunData.read(out)


def policy(run: RunData, ref: str) -> Figure:
    learner = SONQL.load(run.path / "weights" / f"{ref}.pt")
    return policy_figure(learner, ref, run.state_names(ref))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--trials", type=int, default=6, help="uris_follow seeds 0..N-1")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "figures")
    ap.add_argument("--max-sim-time", type=float, default=None)
    ap.add_argument(
        "--runs", type=Path, default=RUNS, help="where the runs go (replaced if this made it)"
    )
    args = ap.parse_args()
    fresh_runs(ap, args.runs)
    args.out.mkdir(parents=True, exist_ok=True)
    x, yaw = "target_following.x", "target_following.yaw"
    trials = [run(args.runs, "uris_follow", s, args.max_sim_time) for s in range(args.trials)]
    uris, wall = trials[0], run(args.runs, "uris_wall", 0, args.max_sim_time)
    odin = run(args.runs, "odin_follow", 0, args.max_sim_time)
    figures = {
        "001_fig11a_uris_x_policy": policy(uris, x),
        "001_fig11b_uris_yaw_policy": policy(uris, yaw),
        "001_fig12_uris_yaw_convergence": convergence_figure(trials, yaw),
        "uris_x_convergence": convergence_figure(trials, x),
        "001_fig13_uris_follow_trajectory": trajectory_figure(uris, _last_task(uris)),
        "000_fig18_uris_x_learning": learning_figure(uris, x),
        "000_fig19_uris_yaw_learning": learning_figure(uris, yaw),
        "000_fig20_uris_wall_x_coordination": learning_figure(wall, x, _last_task(wall)),
        "uris_wall_trajectory": trajectory_figure(wall, _last_task(wall)),
        **{
            f"000_fig{n}_odin_{dof}_learning": learning_figure(odin, f"tracking.{dof}")
            for n, dof in ((12, "x"), (13, "y"), (14, "z"))
        },
    }
    for name, fig in figures.items():
        print(save_figure(fig, args.out / f"{name}.png"))


def _last_task(run: RunData) -> str:
    return run.tasks()[-1].name


if __name__ == "__main__":
    main()
