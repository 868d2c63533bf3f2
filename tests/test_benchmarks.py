"""The benchmarks still run (a short variant; their figures are not checked here)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]


def test_bench_runner_runs_and_breaks_a_step_down() -> None:
    script = str(ROOT / "benchmarks" / "bench_runner.py")
    options = ["--quick", "--repeat", "1", "--max-sim-time", "10", "--json"]
    done = subprocess.run(
        [sys.executable, script, "uris_follow", *options],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
    )
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    entry = result["uris_follow"]
    for key in ("out=None", "out=dir"):
        run = entry["runs"][key]
        assert run["sim_s"] >= 10.0 and run["steps"] > 0 and run["rtf"] > 0
        assert run["sweeps"] > 0  # learning was on
    components = entry["breakdown"]["components"]
    assert "  SONQL._sweep" in components and "5 vehicle: Vehicle.step" in components
    assert result["learner"]["sweep_us"] > 0


def test_far_states_reads_the_learner_as_its_task_left_it(tmp_path: Path) -> None:
    """What it prints of a seed is the checkpoint of the same mission cut after learn_x."""
    import yaml

    from missionkit.learning import SONQL
    from missionkit.mission.loader import load_mission
    from missionkit.runner import RunOptions, run_mission

    mission = ROOT / "missions" / "uris_follow.yaml"
    data = yaml.safe_load(mission.read_text())
    data["tasks"] = data["tasks"][:2]  # learn_yaw, learn_x
    cut = tmp_path / "cut.yaml"
    cut.write_text(yaml.safe_dump(data))
    run_mission(load_mission(cut), RunOptions(seed=3, out=tmp_path / "run"))
    x = SONQL.load(tmp_path / "run" / "weights" / "target_following.x.pt")
    greedy = " ".join(f"{x.greedy_action([p, 0.0]):+.1f}" for p in (0.6, 0.8, 1.0))
    top = float(x.database.states[:, 0].max())
    done = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "far_states.py"), "--seeds", "3"],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
    )
    assert done.returncode == 0, done.stderr
    expected = f"seed 3: largest sample {top:+.2f}, greedy at (0.6, 0.8, 1.0): {greedy}"
    assert expected in done.stdout
    assert "target_following.x after learn_x, 1 seeds:" in done.stdout


def test_papers_figures_draws_each_figure_from_runs_of_the_shipped_missions(
    tmp_path: Path,
) -> None:
    script = str(ROOT / "benchmarks" / "papers_figures.py")
    out, runs = tmp_path / "figures", tmp_path / "runs"
    options = ["--trials", "2", "--max-sim-time", "20", "--out", str(out), "--runs", str(runs)]
    done = subprocess.run(
        [sys.executable, script, *options], capture_output=True, text=True, timeout=300, cwd=ROOT
    )
    assert done.returncode == 0, done.stderr
    written = [Path(line) for line in done.stdout.splitlines()]
    assert {p.name for p in out.iterdir()} == {p.name for p in written}
    assert {p.name for p in runs.iterdir()} == {
        ".papers_figures",  # its own: replaced the next time
        "uris_follow-0",
        "uris_follow-1",
        "uris_wall-0",
        "odin_follow-0",
    }
    assert "001_fig12_uris_yaw_convergence.png" in {p.name for p in written}
    assert len(written) == 12
    assert all(p.read_bytes().startswith(b"\x89PNG") for p in written)
    mine = tmp_path / "mine"  # a directory of the user's, given as --runs: refused, kept
    (mine / "a-run").mkdir(parents=True)
    options[options.index(str(runs))] = str(mine)
    done = subprocess.run([sys.executable, script, *options], capture_output=True, text=True)
    assert done.returncode == 2 and "was not made by this script" in done.stderr
    assert [p.name for p in mine.iterdir()] == ["a-run"]


def test_bench_dqn_sets_the_learners_on_the_same_episodes(tmp_path: Path) -> None:
    """A short variant: each learner's row, SONQL's figures those of the run it stands for."""
    from missionkit.envs import episode_mission
    from missionkit.mission.loader import load_mission
    from missionkit.runner import RunOptions, run_mission

    out = tmp_path / "dqn.json"
    options = ["--seeds", "0", "--max-sim-time", "40", "--workers", "1", "--json", str(out)]
    learners = ["--learners", "sonql,dqn-table1,random"]
    done = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "bench_dqn.py"), *options, *learners],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
    )
    assert done.returncode == 0, done.stderr
    rows = {r["learner"]: r for r in json.loads(out.read_text())["runs"]}
    assert set(rows) == {"sonql", "dqn-table1", "random"}
    x = "target_following.x"
    loaded = load_mission(ROOT / "missions" / "uris_follow.yaml")
    summary = run_mission(
        episode_mission(loaded, x, "follow_circle"), RunOptions(seed=0, max_sim_time=40)
    ).summary
    assert rows["sonql"]["learning_iterations"] == summary["learning"][x]["learning_iterations"]
    assert (
        rows["sonql"]["iterations_to_converge"] == summary["learning"][x]["iterations_to_converge"]
    )
    for row in rows.values():
        assert row["learning_iterations"] > 0 and row["wall_ms_per_step"] > 0
        assert row["outcome"] == "interrupted"  # the 40 s cap, in learn_x
    for learner in rows:
        assert f"| {learner} |" in done.stdout


def _bench_dqn() -> Any:
    """``benchmarks/bench_dqn.py`` as a module (the benchmarks are scripts, not a package)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("bench_dqn", ROOT / "benchmarks" / "bench_dqn.py")
    assert spec is not None and spec.loader is not None
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    return bench


def test_the_executed_dqn_learns_from_the_executed_action(monkeypatch: Any) -> None:
    """``dqn-table1-executed``'s buffer holds the grid action nearest each executed one (the
    wall's repulsion overrides X's reverse here, the vehicle starting 0.75 m off the wall),
    where SB3's own holds what it chose."""
    import numpy as np

    from missionkit.envs import DofEnv
    from missionkit.mission.loader import load_mission

    bench = _bench_dqn()
    loaded = load_mission(ROOT / "missions" / "uris_follow.yaml")
    buffers = []
    for executed in (False, True):
        env = DofEnv(loaded, "target_following.x", seed=0, max_sim_time=40)
        seen: list[tuple[int, float]] = []
        step = env.step

        def recorded(action: Any, step: Any = step, seen: list[tuple[int, float]] = seen) -> Any:
            result = step(action)
            seen.append((int(action), result[4].get("executed", float("nan"))))
            return result

        monkeypatch.setattr(env, "step", recorded)
        model = bench._dqn_model(env, "dqn-table1-executed" if executed else "dqn-table1", 0)
        model.learn(total_timesteps=45)  # within its 50-sample buffer
        stored = model.replay_buffer.actions[: len(seen), 0, 0].astype(int).tolist()
        env.close()
        nearest = [int(np.abs(env.actions - e).argmin()) for _, e in seen]
        assert stored == (nearest if executed else [a for a, _ in seen])
        buffers.append(stored)
        assert sum(a != n for (a, _), n in zip(seen, nearest, strict=True)) > 0  # they differ
    assert buffers[0] != buffers[1]


def test_the_state_action_dqn_has_sonqls_network() -> None:
    """``dqn-table1-sa``'s Q of each grid action is one network of (state, action), sized as
    SONQL's for the DOF (Table 1: 6 tanh neurons, one linear output)."""
    import torch

    from missionkit.envs import DofEnv
    from missionkit.learning.network import Layout
    from missionkit.mission.loader import load_mission

    bench = _bench_dqn()
    env = DofEnv(load_mission(ROOT / "missions" / "uris_follow.yaml"), "target_following.x")
    model = bench._dqn_model(env, "dqn-table1-sa", 0)
    net = model.q_net.q_net
    assert sum(p.numel() for p in net.parameters()) == Layout([3, 6, 1]).numel
    assert isinstance(net[1], torch.nn.Tanh)
    states = torch.tensor([[0.3, 0.0], [0.9, -0.1]])
    q = model.q_net(states).detach()
    assert q.shape == (2, len(env.actions))
    for i, j in ((0, 0), (1, 7), (1, 20)):
        pair = torch.tensor([[*states[i].tolist(), float(env.actions[j])]])
        assert torch.allclose(q[i, j], net(pair).detach()[0, 0])
    env.close()
