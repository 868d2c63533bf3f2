"""A learned DOF as a gymnasium environment, so that an outside agent can learn it.

``DofEnv("missions/uris_follow.yaml", "target_following.x")`` is the mission's tank with an
agent in SONQL's place for that one DOF.

- An episode is a run of the mission through the first task in which the DOF learns
  (``learn_x``), or through a later one (``through``). The tasks before it run as the
  mission says (their DOFs learned by SONQL, from the episode's seed); from it on, each
  task runs once, retries and restarts left out.
- An agent's step is a step of that DOF. The observation is its state as the DOF sees it
  (``[f_x, df_x]``); the action one of its grid actions, which the behaviors above it and
  the coordinator may override, as they do SONQL's.
- The reward is the DOF's own, from the mission's reward regions, for the samples the DOF
  learns from: in the tasks where it learns or adapts (0 where it only acts). A transition
  that loses the target earns its ``lost`` reward; the steps on which the DOF does not act
  (its target unseen) pass without the agent.

The run's own measures hold unchanged, so the summary in the last step's ``info``
(``iterations_to_converge``, the papers' 20-reward measure, and the task's outcome) is
comparable to SONQL's: ``benchmarks/bench_dqn.py`` sets a Stable-Baselines3 DQN beside it.

The episode ends with ``truncated``, never ``terminated``: the tank has no terminal state,
the task just stops (converged, or its timeout). Its last step's reward is 0 and its
observation the last state, as the run stops before the last action has an outcome.

The run goes on in a thread of its own, which waits while the agent decides (one side
runs at a time, so an episode is still a pure function of its seed and the agent's
actions). It needs gymnasium (the ``rl`` extra).
"""

from __future__ import annotations

import dataclasses
import queue
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as e:  # an optional dependency: say which extra brings it
    raise ImportError(
        "missionkit.envs needs gymnasium: pip install 'missionkit[rl]' (or gymnasium)"
    ) from e

from missionkit.mission.base import check_seed, did_you_mean
from missionkit.mission.loader import LoadedMission, load_mission
from missionkit.mission.models import SonqlBehavior, SonqlDof
from missionkit.runner import MissionRun, RunOptions

if TYPE_CHECKING:
    from missionkit.learning.sonql import SONQLSettings

__all__ = ["DofEnv", "episode_mission"]


@dataclasses.dataclass(frozen=True)
class _Message:
    """What the run's thread tells the environment: the DOF wants an action for ``state``
    (``reward``: of the samples closed since the last action, ``executed``: the last action
    as executed), or the run ended (``summary``) or crashed (``error``)."""

    state: np.ndarray | None = None
    reward: float = 0.0
    executed: float = float("nan")
    summary: dict[str, Any] | None = None
    error: BaseException | None = None


def episode_mission(loaded: LoadedMission, ref: str, through: str | None = None) -> LoadedMission:
    """``loaded`` as an episode of the DOF ``ref`` (``behavior.dof``) runs it: its tasks cut
    after ``through`` (None: the first task that learns ``ref``), and from that learning
    task on each task run once (no retries, no relearn, a failure stops the mission), so
    that SONQL never takes the agent's place again. ValueError when ``ref`` is not learned
    by a task, or ``through`` is no task of the mission at or after that one."""
    mission = loaded.mission
    refs = mission.learned_dofs()
    if ref not in refs:
        raise ValueError(
            f"'{ref}' is not a learned DOF of '{mission.name}' "
            f"(learned: {', '.join(refs) or 'none'}){did_you_mean(ref, refs)}"
        )
    names = [t.name for t in mission.tasks]
    first = mission.learning_task(ref)
    if first is None:
        raise ValueError(f"no task of '{mission.name}' learns '{ref}' (a task's 'learn')")
    last = first if through is None else names.index(through) if through in names else -1
    if last < first:
        after = ", ".join(names[first:])
        raise ValueError(f"through: '{through}' is not a task from '{names[first]}' on ({after})")
    once = {"retries": 0, "relearn": False, "on_failure": "stop"}
    tasks = [t if i < first else t.model_copy(update=once) for i, t in enumerate(mission.tasks)]
    data_tasks = [t if i < first else {**t, **once} for i, t in enumerate(loaded.data["tasks"])]
    return dataclasses.replace(
        loaded,
        mission=mission.model_copy(update={"tasks": tasks[: last + 1]}),
        data={**loaded.data, "tasks": data_tasks[: last + 1]},
    )


def _dof(loaded: LoadedMission, ref: str) -> SonqlDof:
    behavior, _, dof = ref.rpartition(".")
    spec = loaded.mission.behaviors[behavior]
    assert isinstance(spec, SonqlBehavior)
    return next(d for name, d in spec.dofs.items() if name == dof)


class _Seat:
    """The learner the agent sits in, as a learned DOF sees it (missionkit's ``Learner``):
    it hands each state to the environment and waits for the agent's action."""

    def __init__(self, settings: SONQLSettings, to_env: queue.Queue[_Message]) -> None:
        self.settings = settings
        self.iterations = 0
        self.diverged = False
        self.divergence_reason = ""
        self.converged_at: int | None = None
        self.background_error: BaseException | None = None
        self._to_env = to_env
        self._actions: queue.Queue[float | None] = queue.Queue(maxsize=1)
        self._reward = 0.0  # the rewards of the transitions closed since the last action
        self._executed = float("nan")
        self._closed = False

    def act_info(self, state: ArrayLike, greedy: bool = False) -> tuple[float, bool]:
        if self._closed:  # the environment closed: the run ends at this step's end
            return 0.0, False
        s = np.array(state, dtype=np.float32)
        self._to_env.put(_Message(s, self._reward, self._executed))
        self._reward = 0.0
        action = self._actions.get()
        if action is None:
            self._closed = True
            return 0.0, False
        return action, False  # the agent explores as it likes: not known here

    def give(self, action: float | None) -> None:
        """The agent's action (None: stop; the run is then asked to end)."""
        self._actions.put(action)

    def observe(self, s: ArrayLike, a: float, r: float, s_next: ArrayLike) -> int:
        self._reward += r
        self._executed = a
        self.iterations += 1
        return 0

    def learn(self, updates: int | None = None) -> int:
        return 0  # the agent learns in its own loop

    @property
    def background_running(self) -> bool:
        return False

    def start_background(self, *args: Any, **kwargs: Any) -> None:
        raise RuntimeError("an outside agent does not learn in missionkit's threads")

    def stop_background(self, timeout: float | None = 10.0) -> None:
        pass

    def save(self, path: object) -> None:
        return None  # the agent keeps its own weights


class DofEnv(gymnasium.Env[np.ndarray, np.int64]):
    """One learned DOF of a mission, learned by the agent (see the module's docstring).

    ``seed``: the first episode's (None: the mission's); each later episode the next one,
    unless ``reset(seed=...)`` says (a seeded SB3 agent does, with its own seed, at its
    first reset). ``out``: a folder to write each episode's run directory
    in (``episode-N``, what ``missionkit run`` writes, for ``missionkit plot``); None writes
    nothing. ``max_sim_time``: end an episode at this simulated time (a short variant).
    ``through``: the last task of an episode (None: the DOF's learning task; a later one,
    such as ``follow_circle``, to see the agent's policy at work after it learned).
    ``overrides``: ``--set``'s ``path=value`` strings, for a mission given as a file. The
    agent drives the DOF wherever it acts, in the tasks before its learning task too (the
    shipped missions keep it idle there).
    After each episode, :attr:`summaries` holds its run's summary.
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012 (gymnasium's own)

    def __init__(
        self,
        mission: LoadedMission | str | Path,
        dof: str,
        *,
        seed: int | None = None,
        out: str | Path | None = None,
        max_sim_time: float | None = None,
        through: str | None = None,
        overrides: Sequence[str] = (),
    ) -> None:
        if isinstance(mission, LoadedMission):
            if overrides:
                raise ValueError("overrides apply to a mission file, not to a loaded mission")
            loaded = mission
        else:
            loaded = load_mission(mission, overrides)
        self.loaded = episode_mission(loaded, dof, through)
        self.dof = dof
        spec = _dof(self.loaded, dof)
        self.state_names: tuple[str, ...] = tuple(spec.state)
        #: the DOF's grid actions: the agent's action ``i`` is ``actions[i]``
        lo, hi = spec.action.range
        self.actions = np.linspace(lo, hi, spec.action.resolution)
        self.action_space = spaces.Discrete(len(self.actions))
        self.observation_space = spaces.Box(
            -np.inf, np.inf, shape=(len(self.state_names),), dtype=np.float32
        )
        self.out = None if out is None else Path(out)
        if self.out is not None and self.out.is_dir():
            taken = sorted(p.name for p in self.out.glob("episode-*"))
            if taken:  # reset() would find its episode-1 there (a notebook cell run again)
                raise FileExistsError(
                    f"{self.out} already holds episodes ({', '.join(taken[:3])}"
                    f"{', ...' if len(taken) > 3 else ''}): give a new folder"
                )
        # checked now, as a run checks them, not at the first reset()
        self.max_sim_time = RunOptions(seed=seed, max_sim_time=max_sim_time).max_sim_time
        self.summaries: list[dict[str, Any]] = []
        self._next_seed = self.loaded.mission.seed if seed is None else check_seed(seed)
        self._episodes = 0
        self._run: MissionRun | None = None
        self._seat: _Seat | None = None
        self._thread: threading.Thread | None = None
        self._from_run: queue.Queue[_Message] = queue.Queue()
        self._last = np.zeros(len(self.state_names), dtype=np.float32)

    # ------------------------------------------------------------------ gymnasium API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if seed is not None:
            seed = check_seed(seed)  # gymnasium's own refusal names no value
        super().reset(seed=seed)
        self._stop_episode()
        run_seed = self._next_seed if seed is None else seed
        self._next_seed = run_seed + 1
        self._episodes += 1
        out = None if self.out is None else self.out / f"episode-{self._episodes}"
        run = MissionRun(
            self.loaded, RunOptions(seed=run_seed, out=out, max_sim_time=self.max_sim_time)
        )
        unit = run.layer.unit(self.dof)
        seat = _Seat(unit.settings, self._from_run)
        unit.learner = seat
        self._run, self._seat = run, seat
        self._thread = threading.Thread(target=self._drive, args=(run,), daemon=True)
        self._thread.start()
        message = self._from_run.get()
        if message.state is None:
            summary = self._finish(message)
            raise RuntimeError(
                f"seed {run_seed}: the run ended before {self.dof} acted ({_outcomes(summary)})"
            )
        self._last = message.state
        return message.state, self._info()

    def step(self, action: np.int64 | int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._seat is None:
            raise RuntimeError("step() before reset(), or after the episode ended")
        # -1 would index the last action, True the second
        if isinstance(action, bool | np.bool_) or not self.action_space.contains(action):
            n = len(self.actions)
            raise ValueError(f"action {action!r}: the index of a grid action, 0 to {n - 1}")
        self._seat.give(float(self.actions[int(action)]))
        message = self._from_run.get()
        if message.state is not None:
            self._last = message.state
            info = {**self._info(), "executed": message.executed}
            return message.state, message.reward, False, False, info
        summary = self._finish(message)
        return self._last, 0.0, False, True, {**self._info(), "summary": summary}

    def close(self) -> None:
        self._stop_episode()
        super().close()

    # ------------------------------------------------------------------ the run's thread
    def _drive(self, run: MissionRun) -> None:
        try:
            self._from_run.put(_Message(summary=run.run().summary))
        except BaseException as e:  # the environment raises it in the agent's thread
            self._from_run.put(_Message(error=e))

    def _finish(self, message: _Message) -> dict[str, Any]:
        """The run's end: its thread joined, its summary kept (its error raised)."""
        assert self._thread is not None and message.state is None
        self._thread.join()
        self._run = self._seat = self._thread = None
        if message.error is not None:
            raise message.error
        assert message.summary is not None
        self.summaries.append(message.summary)
        return message.summary

    def _stop_episode(self) -> None:
        """End a running episode: the run stops at its step's end (outcome
        ``interrupted``), its files written as a Ctrl-C would leave them."""
        if self._run is None or self._seat is None:
            return
        self._run.request_stop("the environment ended the episode")
        self._seat.give(None)  # a closed seat asks for no more actions
        message = self._from_run.get()
        while message.state is not None:  # one no step took (its wait cut short by Ctrl-C)
            message = self._from_run.get()
        self._finish(message)

    def _info(self) -> dict[str, Any]:
        run = self._run
        if run is None or run.task is None:
            return {}
        return {"t": run.t, "task": run.task.name}


def _outcomes(summary: dict[str, Any]) -> str:
    return ", ".join(f"{t['name']}: {t['outcome']} ({t['reason']})" for t in summary["tasks"])


# ``gymnasium.make("missionkit/Dof-v0", mission=PATH, dof="behavior.dof", ...)``
if "missionkit/Dof-v0" not in gymnasium.registry:
    gymnasium.register(id="missionkit/Dof-v0", entry_point="missionkit.envs:DofEnv")
