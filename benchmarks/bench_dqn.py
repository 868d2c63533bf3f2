"""SONQL beside a Stable-Baselines3 DQN, and beside two policies that learn nothing (not a test).

    .venv/bin/python benchmarks/bench_dqn.py [--mission uris_follow] [--dof target_following.x]
        [--seeds 0-7] [--learners sonql,sonql-frozen,dqn-zoo,dqn-table1,...]
        [--workers 2] [--full-budget] [--max-sim-time S] [--json PATH]

Every learner meets the same episodes, side by side in one run, seed by seed: the mission
(``missionkit.envs.episode_mission``) through its focus task (``follow_circle``), the DOF's
learning task (``learn_x``) run once, no retry or restart, the tasks before it (``learn_yaw``)
learned by SONQL from the seed. The DQNs act through ``missionkit.envs.DofEnv``, in SONQL's
place, and the run's own measures count for all. Per learner:

- **learnt**: the learning task ended on its own condition (``learn_x``: the 40-reward mean
  at 0.8 with no behavior above X acting), not its 1200 s timeout;
- **iterations to converge**: the papers' measure, the first learning iteration at which the
  mean of the last 20 rewards reaches 0.8 (the summary's ``iterations_to_converge``);
  within 350 is the papers' figure for URIS's X (000 §IV-B);
- **follows**: the DOF's mean reward over the focus task at or above its bar (0.7), the
  learnt policy at work: greedy from then on, and for ``sonql`` also adapting, as shipped;
- **cost**: wall time per behavior step and the real-time factor of the episode through the
  learning task (the simulation, the SONQL of the tasks before it, and the learner).

Learners:

- ``sonql``: the mission as shipped (SONQL learns in ``learn_x``, adapts in ``follow_circle``);
- ``sonql-frozen``: the same, greedy from frozen weights after learning (no ``adapt``);
- ``dqn-zoo``: SB3's DQN with rl-baselines3-zoo's CartPole-v1 hyperparameters (a tuned
  configuration for a small problem), its exploration decaying over the learning task's
  budget (its timeout in steps), trained in the learning task and frozen after it;
- ``dqn-table1``: SB3's DQN as close to the papers' Table 1 as it goes: gamma 0.9, epsilon
  0.3 throughout, one hidden layer of 6 tanh neurons, SGD at 0.1, a 50-sample buffer (the
  newest, not SONQL's density database) swept 10 times a step, its target the current
  network (SONQL's has no lagging copy). It learns from the action it chose, SONQL from the
  executed one (they differ when the repulsion acts);
- ``dqn-table1-executed``: the same, learning from the executed action as SONQL does (the
  grid action nearest the coordinated one, ``info["executed"]``, in its buffer);
- ``dqn-table1-sa``: the same, with SONQL's network: (state, action) in, one Q out (6 tanh
  neurons), evaluated at each grid action, where SB3's maps a state to 21 Qs;
- ``random``: a uniform grid action at each step; ``still``: 0 at each step. They learn
  nothing, and show what the measures give without learning.

``--full-budget`` makes every learner's learning task run its whole timeout (it does not
end when the DOF converges): a DQN's best chance, as it trains more. Any mission and
learned DOF serve (``--mission``, ``--dof``). Writes ``benchmarks/out/dqn.json`` (every
run's figures).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from missionkit.mission.loader import LoadedMission, load_mission  # noqa: E402
from missionkit.mission.models import DurationCond  # noqa: E402

OUT = HERE / "out" / "dqn.json"
#: The papers' iterations for URIS's X (000 §IV-B: "X learned in 350 iterations").
PAPERS_ITERATIONS = 350

#: rl-baselines3-zoo, hyperparams/dqn.yml, CartPole-v1 (n_timesteps 5e4 there).
ZOO_CARTPOLE: dict[str, Any] = {
    "learning_rate": 2.3e-3,
    "batch_size": 64,
    "buffer_size": 100_000,
    "learning_starts": 1000,
    "gamma": 0.99,
    "target_update_interval": 10,
    "train_freq": 256,
    "gradient_steps": 128,
    "exploration_fraction": 0.16,
    "exploration_final_eps": 0.04,
    "net_arch": [256, 256],
}
#: The papers' Table 1 (001/002), where a DQN has the same knob.
TABLE1: dict[str, Any] = {
    "learning_rate": 0.1,
    "batch_size": 50,
    "buffer_size": 50,
    "learning_starts": 50,
    "gamma": 0.9,
    "target_update_interval": 1,
    "train_freq": 1,
    "gradient_steps": 10,
    "exploration_fraction": 1.0,
    "exploration_initial_eps": 0.3,
    "exploration_final_eps": 0.3,
    "net_arch": [6],
    "tanh": True,
    "sgd": True,
}


#: Each DQN learner: its hyperparameters, whether its buffer takes the executed action, and
#: whether its network is SONQL's (state, action) -> Q.
DQNS: dict[str, tuple[dict[str, Any], bool, bool]] = {
    "dqn-zoo": (ZOO_CARTPOLE, False, False),
    "dqn-table1": (TABLE1, False, False),
    "dqn-table1-executed": (TABLE1, True, False),
    "dqn-table1-sa": (TABLE1, False, True),
}
LEARNERS = ("sonql", "sonql-frozen", *DQNS, "random", "still")


def _parse_seeds(text: str) -> list[int]:
    lo, _, hi = text.partition("-")
    return list(range(int(lo), int(hi or lo) + 1))


def _mission(path: str, dof: str, full_budget: bool = False, frozen: bool = False) -> LoadedMission:
    """The mission as a learner meets it: ``full_budget``, its learning task runs its whole
    timeout (it does not end when the DOF converges); ``frozen``, the DOF does not adapt in
    the tasks after it (greedy from its weights)."""
    loaded = load_mission(path)
    tasks = loaded.mission.tasks
    index = loaded.mission.learning_task(dof)
    assert index is not None  # main() checks the DOF first
    overrides = []
    if full_budget:
        timeout = tasks[index].timeout
        overrides += [
            f"tasks.{index}.until=[{{duration: {timeout}}}]",
            f"tasks.{index}.timeout=null",
        ]
    if frozen:
        overrides += [
            f"tasks.{i}.adapt=[{', '.join(r for r in t.adapt if r != dof)}]"
            for i, t in enumerate(tasks)
            if i > index and dof in t.adapt
        ]
    return load_mission(path, overrides) if overrides else loaded


def _tasks(loaded: LoadedMission, dof: str) -> tuple[str, str, int]:
    """(the DOF's learning task, the focus task, the learning task's budget in steps)."""
    mission = loaded.mission
    index = mission.learning_task(dof)
    if index is None:
        raise SystemExit(f"no task of {mission.name} learns {dof}")
    task = mission.tasks[index]
    if task.timeout is not None:
        budget = task.timeout
    else:  # --full-budget: the duration it runs
        budget = next(c.duration for c in task.until if isinstance(c, DurationCond))
    return task.name, mission.focus_task(), round(budget / loaded.profile.behavior_period)


def _measures(summary: dict[str, Any], dof: str, learning: str, focus: str) -> dict[str, Any]:
    """The figures of one run's summary this benchmark reports."""
    tasks = {t["name"]: t for t in summary["tasks"]}
    learnt = tasks.get(learning, {})
    follow = tasks.get(focus)
    record = summary["learning"][dof]
    names = [t["name"] for t in summary["tasks"]]
    through = summary["tasks"][: names.index(learning) + 1] if learning in names else []
    return {
        "learnt": learnt.get("outcome") == "success",
        "iterations_to_converge": record["iterations_to_converge"],
        "learning_iterations": record["learning_iterations"],
        # the episode through the learning task, which its wall time is taken over
        "learning_steps": sum(t["steps"] for t in through),
        "learning_sim_s": learnt.get("end_s"),
        "follow_mean_reward": None if follow is None else follow["mean_reward"].get(dof),
        "outcome": summary["outcome"],
    }


def _sonql(loaded: LoadedMission, dof: str, seed: int, max_sim: float | None) -> dict[str, Any]:
    from missionkit.envs import episode_mission
    from missionkit.runner import MissionRun, RunOptions

    learning, focus, _ = _tasks(loaded, dof)
    options = RunOptions(seed=seed, max_sim_time=max_sim)
    run = MissionRun(episode_mission(loaded, dof, focus), options)
    wall: float | None = None

    def clock(run: MissionRun) -> None:
        """The wall time through the learning task, as the agents' is timed: at the first
        step of a task after it."""
        nonlocal wall
        past = run.task is not None and run.task.name != learning
        if wall is None and past and any(t.name == learning for t in run.tasks_run):
            wall = time.perf_counter() - start

    start = time.perf_counter()
    summary = run.run(clock).summary
    out = _measures(summary, dof, learning, focus)
    out["learning_wall_s"] = time.perf_counter() - start if wall is None else wall
    return out


def _dqn_model(env: Any, learner: str, seed: int) -> Any:
    """SB3's DQN as ``learner`` (:data:`DQNS`) says, in ``env``."""
    import numpy as np
    import torch
    from stable_baselines3 import DQN
    from stable_baselines3.common.logger import Logger

    params, executed, state_action = DQNS[learner]

    class ExecutedDQN(DQN):
        """Learns from the action executed (the grid action nearest the coordinated one),
        as SONQL does, not from the one it chose."""

        def _store_transition(
            self, buffer: Any, action: Any, new_obs: Any, reward: Any, dones: Any, infos: Any
        ) -> None:
            taken = infos[0].get("executed", float("nan"))
            if np.isfinite(taken):  # nan: no sample closed (the episode's end)
                action = action.copy()
                action[0] = np.abs(env.actions - taken).argmin()
            super()._store_transition(buffer, action, new_obs, reward, dones, infos)

    p = dict(params)
    policy_kwargs: dict[str, Any] = {"net_arch": p.pop("net_arch")}
    if p.pop("tanh", False):
        policy_kwargs["activation_fn"] = torch.nn.Tanh
    if p.pop("sgd", False):
        policy_kwargs["optimizer_class"] = torch.optim.SGD
    policy: Any = _state_action_policy(env.actions) if state_action else "MlpPolicy"
    kind = ExecutedDQN if executed else DQN
    model = kind(policy, env, seed=seed, device="cpu", policy_kwargs=policy_kwargs, **p)
    model.set_logger(Logger(folder=None, output_formats=[]))  # SB3's own makes a folder a run
    return model


def _state_action_policy(actions: Any) -> Any:
    """An SB3 DQN policy whose network is SONQL's: (state, action) in, one Q out, evaluated
    at each of the grid's ``actions`` (SB3's own maps a state to one Q per action)."""
    import torch
    from stable_baselines3.common.torch_layers import create_mlp
    from stable_baselines3.dqn.policies import DQNPolicy, QNetwork

    grid = torch.as_tensor(actions, dtype=torch.float32).unsqueeze(1)  # (n, 1), on the CPU

    class StateActionQ(QNetwork):
        def __init__(self, *args: Any, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            layers = create_mlp(self.features_dim + 1, 1, self.net_arch, self.activation_fn)
            self.q_net = torch.nn.Sequential(*layers)

        def forward(self, obs: Any) -> Any:
            features = self.extract_features(obs, self.features_extractor)
            b, n = len(features), len(grid)
            pairs = torch.cat([features.repeat_interleave(n, 0), grid.repeat(b, 1)], 1)
            return self.q_net(pairs).view(b, n)

    class StateActionPolicy(DQNPolicy):
        def make_q_net(self) -> QNetwork:
            args = self._update_features_extractor(self.net_args, features_extractor=None)
            return StateActionQ(**args).to(self.device)

    return StateActionPolicy


def _agent(
    loaded: LoadedMission, dof: str, seed: int, learner: str, max_sim: float | None
) -> dict[str, Any]:
    """A DQN trained in the learning task and greedy after it, or a policy that learns
    nothing (``random``, ``still``) throughout."""
    import numpy as np

    from missionkit.envs import DofEnv

    learning, focus, budget = _tasks(loaded, dof)
    env = DofEnv(loaded, dof, seed=seed, through=focus, max_sim_time=max_sim)
    rng = np.random.default_rng(seed)
    try:
        start = time.perf_counter()
        if learner.startswith("dqn"):
            model = _dqn_model(env, learner, seed)
            stop = _until_task_ends(learning)
            model.learn(total_timesteps=budget, callback=stop)
            wall: float | None = time.perf_counter() - start
            summary = stop.summary
            # learn() ends at its budget too, when every step of the task was the agent's
            obs = stop.obs if stop.obs is not None else model._last_obs[0]

            def policy(obs: Any) -> Any:
                return model.predict(obs, deterministic=True)[0]
        else:
            wall, summary, (obs, _) = None, None, env.reset()
            middle = len(env.actions) // 2  # 0 on a symmetric grid

            def policy(obs: Any) -> Any:
                return rng.integers(len(env.actions)) if learner == "random" else middle

        while summary is None:  # the policy at work, frozen
            obs, _, _, truncated, info = env.step(policy(obs))
            if wall is None and (truncated or info["task"] != learning):
                wall = time.perf_counter() - start  # through the learning task, as the DQN's
            if truncated:
                summary = info["summary"]
    finally:
        env.close()
    out = _measures(summary, dof, learning, focus)
    out["learning_wall_s"] = wall
    return out


def _until_task_ends(task: str) -> Any:
    """An SB3 callback that stops training at the first step past ``task`` (the episode
    goes on with the frozen policy) or at the episode's end (its summary kept)."""
    from stable_baselines3.common.callbacks import BaseCallback

    class UntilTaskEnds(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.obs: Any = None
            self.summary: dict[str, Any] | None = None

        def _on_step(self) -> bool:
            info = self.locals["infos"][0]
            if self.locals["dones"][0]:
                self.summary = info["summary"]
                return False
            if info.get("task") != task:
                self.obs = self.locals["new_obs"][0]
                return False
            return True

    return UntilTaskEnds()


def one_run(job: tuple[str, str, str, int, bool, float | None]) -> dict[str, Any]:
    path, dof, learner, seed, full_budget, max_sim = job
    import torch

    torch.set_num_threads(1)  # one core per worker: the workers are the parallelism
    frozen = learner != "sonql"  # only the shipped SONQL adapts after learning
    loaded = _mission(path, dof, full_budget, frozen)
    if learner.startswith("sonql"):
        out = _sonql(loaded, dof, seed, max_sim)
    else:
        out = _agent(loaded, dof, seed, learner, max_sim)
    steps = out["learning_steps"] or 0
    sim = out["learning_sim_s"] or 0.0
    out["wall_ms_per_step"] = 1000 * out["learning_wall_s"] / steps if steps else None
    out["real_time_factor"] = sim / out["learning_wall_s"] if out["learning_wall_s"] else None
    return {"learner": learner, "seed": seed, **out}


def _median(values: list[float]) -> str:
    return f"{statistics.median(values):.0f}" if values else "-"


def report(rows: list[dict[str, Any]], learners: list[str], seeds: list[int], bar: float) -> str:
    n = len(seeds)
    head = (
        "| learner | learnt | converged (20-reward mean 0.8) | median iterations | "
        f"within {PAPERS_ITERATIONS} | follows >= {bar:g} | ms per step | real-time factor |"
    )
    lines = [head, "|" + "---|" * 8]
    for learner in learners:
        mine = [r for r in rows if r["learner"] == learner]
        conv = [c for r in mine if (c := r["iterations_to_converge"]) is not None]
        within = sum(1 for c in conv if c <= PAPERS_ITERATIONS)
        follows = f"{sum(1 for r in mine if (r['follow_mean_reward'] or -9) >= bar)}/{n}"
        cost = [r["wall_ms_per_step"] for r in mine if r["wall_ms_per_step"]]
        rtf = [r["real_time_factor"] for r in mine if r["real_time_factor"]]
        lines.append(
            f"| {learner} | {sum(r['learnt'] for r in mine)}/{n} | {len(conv)}/{n} | "
            f"{_median(conv)} | {within}/{n} | {follows} | "
            f"{statistics.median(cost):.2f} | {statistics.median(rtf):.0f}x |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mission", default=str(HERE.parent / "missions" / "uris_follow.yaml"))
    ap.add_argument("--dof", default="target_following.x")
    ap.add_argument("--seeds", default="0-7", help="a seed or a range, e.g. 0-7")
    ap.add_argument("--learners", default=",".join(LEARNERS))
    ap.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    ap.add_argument(
        "--full-budget",
        action="store_true",
        help="the learning task runs its whole timeout for every learner (DQN's best chance)",
    )
    ap.add_argument("--max-sim-time", type=float, default=None, help="cut each run (tests)")
    ap.add_argument("--json", type=Path, default=OUT)
    args = ap.parse_args(argv)
    learners = [x.strip() for x in args.learners.split(",") if x.strip()]
    unknown = [x for x in learners if x not in LEARNERS]
    if unknown:
        ap.error(f"unknown learner(s) {', '.join(unknown)} (of {', '.join(LEARNERS)})")
    seeds = _parse_seeds(args.seeds)
    loaded = _mission(args.mission, args.dof)  # a DOF no task learns fails here, not in the pool
    _, focus, _ = _tasks(loaded, args.dof)
    focus_task = next(t for t in loaded.mission.tasks if t.name == focus)
    bar = (focus_task.expect.mean_rewards() if focus_task.expect else {}).get(args.dof, 0.7)
    jobs = [
        (args.mission, args.dof, lr, s, args.full_budget, args.max_sim_time)
        for s in seeds
        for lr in learners
    ]
    start = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(one_run, jobs))
    elapsed = time.perf_counter() - start
    budget = ", the learning task's whole timeout" if args.full_budget else ""
    print(f"{loaded.mission.name}, {args.dof}, seeds {args.seeds}{budget} ({elapsed:.0f} s)\n")
    print(report(rows, learners, seeds, bar))
    args.json.parent.mkdir(parents=True, exist_ok=True)
    result = {
        "mission": loaded.mission.name,
        "dof": args.dof,
        "seeds": args.seeds,
        "full_budget": args.full_budget,
        "runs": rows,
    }
    args.json.write_text(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
