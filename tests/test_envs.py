"""missionkit.envs: a learned DOF as a gymnasium environment, an outside agent in SONQL's place."""

from __future__ import annotations

import threading
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import pytest
from conftest import MissionWriter
from gymnasium.utils.env_checker import check_env
from test_runner import without_wall_times

from missionkit.envs import DofEnv, episode_mission
from missionkit.learning.sonql import SONQL
from missionkit.mission.loader import load_mission
from missionkit.runner import MissionRun, RunOptions
from missionkit.telemetry import read_telemetry

X = "target_following.x"
TASKS: list[dict[str, Any]] = [
    {
        "name": "learn_yaw",
        "learn": ["target_following.yaw"],
        "idle": [X],
        "until": [{"duration": 3.0}],
    },
    {
        "name": "learn_x",
        "learn": [X],
        "idle": ["target_following.yaw"],  # the target stays ahead: X learns on it
        "until": [{"converged": {"dof": X}}],
        "timeout": 15.0,
        "retries": 2,
        "relearn": True,
        "on_failure": "continue",
    },
    {
        "name": "follow",
        "adapt": [X],
        "idle": ["target_following.yaw"],
        "until": [{"duration": 3.0}],
    },
]


@pytest.fixture
def mission(write_mission: MissionWriter) -> Path:
    return write_mission(TASKS)


def _play(env: DofEnv, actions: list[int] | None = None, seed: int | None = None) -> list[Any]:
    """An episode, each step's action the next of ``actions`` (cycled) or 0 (the middle
    of the grid): every (obs, reward, truncated, info) in order, the reset's first."""
    obs, info = env.reset(seed=seed)
    seen: list[Any] = [(obs.tolist(), 0.0, False, info)]
    i = 0
    while True:
        a = actions[i % len(actions)] if actions else len(env.actions) // 2
        i += 1
        obs, r, terminated, truncated, info = env.step(a)
        assert not terminated  # the tank has no terminal state
        seen.append((obs.tolist(), r, truncated, info))
        if truncated:
            return seen


def test_an_episode_is_the_mission_through_the_dofs_learning_task_run_once(mission: Path) -> None:
    loaded = load_mission(mission)
    cut = episode_mission(loaded, X)
    assert [t.name for t in cut.mission.tasks] == ["learn_yaw", "learn_x"]
    learn_x = cut.mission.tasks[1]
    assert (learn_x.retries, learn_x.relearn, learn_x.on_failure) == (0, False, "stop")
    assert cut.mission.tasks[0] == loaded.mission.tasks[0]  # before it: as the mission says
    # the run directory's mission.yaml is the episode's, so it runs the same episode again
    assert [t["name"] for t in cut.data["tasks"]] == ["learn_yaw", "learn_x"]
    assert cut.data["tasks"][1]["on_failure"] == "stop"
    whole = episode_mission(loaded, X, through="follow")
    assert [t.name for t in whole.mission.tasks] == ["learn_yaw", "learn_x", "follow"]
    assert loaded.mission.tasks[1].retries == 2  # the mission itself is untouched


@pytest.mark.parametrize(
    ("dof", "through", "message"),
    [
        ("target_following.z", None, "not a learned DOF of 'tiny' (learned: target_following.x"),
        (X, "learn_yaw", "through: 'learn_yaw' is not a task from 'learn_x' on (learn_x, follow)"),
        (X, "nowhere", "through: 'nowhere' is not a task"),
    ],
)
def test_a_dof_or_task_an_episode_cannot_have_is_named(
    mission: Path, dof: str, through: str | None, message: str
) -> None:
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        DofEnv(mission, dof, through=through)


def test_no_task_learning_the_dof_is_an_error(write_mission: MissionWriter) -> None:
    with pytest.raises(ValueError, match=r"no task of 'tiny' learns 'target_following\.x'"):
        DofEnv(write_mission(TASKS[:1]), X)


def test_the_spaces_are_the_dofs_state_and_grid_actions(mission: Path) -> None:
    env = DofEnv(mission, X)
    assert env.state_names == ("f_x", "df_x")
    assert env.action_space == gymnasium.spaces.Discrete(21)
    assert env.actions[0] == -1.0 and env.actions[-1] == 1.0 and env.actions[10] == 0.0
    assert env.observation_space.shape == (2,)


def test_an_action_that_is_no_grid_index_is_refused(mission: Path) -> None:
    env = DofEnv(mission, X, max_sim_time=6.0)
    try:
        env.reset(seed=0)
        for bad in (21, -1, 1.7, "3", True):
            with pytest.raises(ValueError, match="the index of a grid action, 0 to 20"):
                env.step(bad)  # type: ignore[arg-type]
        assert env.step(np.int64(20))[1] is not None  # numpy's ints are indices too
    finally:
        env.close()


# an image's position has bounds, its derivative none: the state's space is unbounded
@pytest.mark.filterwarnings("ignore:.*A Box observation space (minimum|maximum) value")
def test_gymnasiums_checker_passes(mission: Path) -> None:
    env = DofEnv(mission, X, max_sim_time=6.0)
    try:
        check_env(env, skip_render_check=True)
    finally:
        env.close()


def test_registered_with_gymnasium(mission: Path) -> None:
    env = gymnasium.make("missionkit/Dof-v0", mission=mission, dof=X, max_sim_time=5.0)
    try:
        obs, info = env.reset(seed=1)
        assert info["task"] == "learn_x" and obs.shape == (2,)
        _, _, _, truncated, _ = env.step(env.action_space.sample())
        assert not truncated
    finally:
        env.close()


def test_an_agent_replaying_sonqls_actions_makes_sonqls_run(mission: Path) -> None:
    """The seat is a drop-in: SONQL's own actions, given by an agent, make the same run and
    the same measures (the learner changes nothing but the actions)."""
    loaded = episode_mission(load_mission(mission), X, through="follow")
    run = MissionRun(loaded, RunOptions(seed=4))
    learner = run.layer.unit(X).learner
    assert isinstance(learner, SONQL)
    taken: list[float] = []
    act_info = learner.act_info

    def recording(state: Any, greedy: bool = False) -> tuple[float, bool]:
        a, explored = act_info(state, greedy)
        taken.append(a)
        return a, explored

    learner.act_info = recording  # type: ignore[method-assign]
    sonql = run.run().summary
    assert sonql["learning"][X]["learning_iterations"] > 20  # X learnt, not a trivial run

    env = DofEnv(loaded, X, through="follow")
    grid = env.actions
    indices = [int(np.argmin(np.abs(grid - a))) for a in taken]
    episode = _play(env, indices, seed=4)
    assert len(episode) == len(taken) + 1  # asked exactly when SONQL was
    agent = episode[-1][3]["summary"]
    assert without_wall_times(agent) == without_wall_times(sonql)


def test_rewards_are_the_dofs_and_executed_actions_reported(mission: Path, tmp_path: Path) -> None:
    env = DofEnv(mission, X, out=tmp_path / "runs")
    episode = _play(env, [20, 0, 15])  # full ahead, full reverse, half ahead
    run_dir = tmp_path / "runs" / "episode-1"
    data = read_telemetry(run_dir / "telemetry.csv")
    learns = zip(data[f"{X}.reward"], data[f"{X}.mode"], strict=True)
    rewards = [float(r) for r, mode in learns if r != "" and mode in ("learning", "adapting")]
    # the reward of every sample the DOF learns from reaches the agent, and only those
    assert sum(r for _, r, _, _ in episode) == pytest.approx(sum(rewards))
    # what the behavior proposed is the agent's choice (0 while it does not act)
    proposed = {round(float(a), 6) for a in data[X] if a != ""}
    assert {-1.0, 0.5, 1.0} <= proposed <= {-1.0, 0.0, 0.5, 1.0}
    executed = [info["executed"] for _, _, truncated, info in episode[1:] if not truncated]
    assert all(-1.0 <= a <= 1.0 for a in executed if a == a)
    assert (run_dir / "summary.json").is_file()
    # a second environment into the same folder (a notebook cell run again) is refused at
    # once, not at its first reset()
    with pytest.raises(FileExistsError, match="already holds episodes \\(episode-1\\)"):
        DofEnv(mission, X, out=tmp_path / "runs")


def test_a_bad_seed_or_time_cap_is_refused_when_made(mission: Path) -> None:
    with pytest.raises(ValueError, match="seed -1: a seed is an integer >= 0"):
        DofEnv(mission, X, seed=-1)
    with pytest.raises(ValueError, match="max_sim_time -5"):
        DofEnv(mission, X, max_sim_time=-5)
    env = DofEnv(mission, X)
    for bad in (-1, 3.0):  # said as the constructor says it, not by gymnasium's bare Error
        with pytest.raises(ValueError, match=f"seed {bad}: a seed is an integer >= 0"):
            env.reset(seed=bad)  # type: ignore[arg-type]
    env.close()


def test_the_same_seed_and_actions_give_the_same_episode(mission: Path) -> None:
    actions = [3, 17, 10, 20, 0]
    first = _play(DofEnv(mission, X, seed=7), actions)
    again = _play(DofEnv(mission, X, seed=7), actions)
    assert [s[:3] for s in first] == [s[:3] for s in again]
    other = _play(DofEnv(mission, X, seed=8), actions)
    assert [s[:3] for s in other] != [s[:3] for s in first]


def test_episodes_take_the_next_seed_and_keep_their_summaries(mission: Path) -> None:
    env = DofEnv(mission, X, seed=5)
    _play(env)
    _play(env)
    assert [s["seed"] for s in env.summaries] == [5, 6]
    assert env.summaries[0]["tasks"][-1]["name"] == "learn_x"


def test_close_mid_episode_ends_the_run_as_interrupted(mission: Path) -> None:
    before = threading.active_count()
    env = DofEnv(mission, X)
    env.reset(seed=2)
    env.step(20)
    env.close()
    assert threading.active_count() == before
    assert env.summaries[-1]["outcome"] == "interrupted"
    assert env.summaries[-1]["tasks"][-1]["reason"] == "the environment ended the episode"
    with pytest.raises(RuntimeError, match="before reset"):
        env.step(0)


def test_close_after_a_step_cut_short_still_ends_the_run(mission: Path) -> None:
    """A Ctrl-C in step() leaves the action given and the next state unread; close() then
    reads past it to the run's end."""
    env = DofEnv(mission, X)
    env.reset(seed=2)
    assert env._seat is not None
    env._seat.give(1.0)  # what step() does before it waits for the next state
    env.close()
    assert env.summaries[-1]["outcome"] == "interrupted"


def test_an_error_in_the_run_reaches_the_agent(
    mission: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    env = DofEnv(mission, X)
    env.reset(seed=0)

    def broken(*args: Any, **kwargs: Any) -> None:
        raise ZeroDivisionError("the vehicle broke")

    monkeypatch.setattr("missionkit.sim.vehicle.Vehicle.step", broken)
    with pytest.raises(ZeroDivisionError, match="the vehicle broke"):
        env.step(0)
    env.close()  # nothing left running


def test_a_stable_baselines3_dqn_learns_in_it(mission: Path) -> None:
    from stable_baselines3 import DQN
    from stable_baselines3.common.logger import Logger

    env = DofEnv(mission, X, max_sim_time=15.0)
    model = DQN(
        "MlpPolicy",
        env,
        learning_starts=10,
        train_freq=1,
        seed=0,
        device="cpu",
        policy_kwargs={"net_arch": [8]},
    )
    model.set_logger(Logger(folder=None, output_formats=[]))  # no folder of SB3's in /tmp
    model.learn(total_timesteps=60)
    env.close()
    assert model.num_timesteps == 60
    assert env.summaries and env.summaries[0]["learning"][X]["learning_iterations"] > 0


def test_overrides_change_the_mission_as_set_does(mission: Path) -> None:
    env = DofEnv(mission, X, overrides=["tasks.1.timeout=7.5"])
    _play(env)
    assert env.summaries[0]["tasks"][-1]["reason"] == "timeout after 7.5 s"
    with pytest.raises(ValueError, match="not to a loaded mission"):
        DofEnv(env.loaded, X, overrides=["seed=1"])
