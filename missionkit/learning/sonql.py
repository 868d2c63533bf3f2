"""SONQL: semi-online neural Q-learning for one degree of freedom (REFERENCE §3).

A small tanh MLP ``Q([s..., a])`` learns from a density-replacement database of the most
recent samples (:class:`~missionkit.learning.database.SampleDatabase`). One *sweep*
moves every stored sample one plain gradient step toward ``r + gamma * max_a' Q(s', a')``
(max over the action grid); one control *iteration* is ``act`` + ``observe`` + ``learn``.

Design notes (why it looks like this):

* The network's arithmetic (the grid forward of ``act``, the sweep with its hand-written
  backpropagation) is compiled with numba in :mod:`missionkit.learning.network`; this
  class holds the state around it: the database, the two weight copies, the locks, the
  random generator, the divergence guard, checkpoints. At the papers' sizes a torch
  sweep cost ~25 calls of a few microseconds each, ten times its arithmetic; compiled
  it is one call, ~5x cheaper (``benchmarks/RESULTS.md``). torch stays for what it is
  good at here: the seeded initialization (as ``torch.nn.Linear``), the ``state_dict``
  named like ``nn.Linear`` layers, and the checkpoint file (``torch.save``, loaded with
  ``weights_only``). The tests hold the sweep to torch autograd.
* A sweep is by default one batch gradient step of size ``alpha`` on 0.5 * the *mean*
  squared TD error over the database: each sample moves the weights alpha / N of what a
  per-sample back-propagation step of ``alpha`` (the papers' wording) would, N the samples
  stored (up to Table 1's 50), so the database size also sets the pace of learning. Every
  figure of ``benchmarks/RESULTS.md`` was measured with this step; a 10 times larger one
  (alpha 1.0, a fifth of the summed loss's at 50 samples) learns URIS's yaw and X in half
  the iterations but less surely (``RESULTS.md``, "Tried and rejected"). ``update:
  per_sample`` takes the papers' step, one per sample in the database's order.
* float64 throughout, all weights in one flat vector: "are the weights finite?",
  "publish" and "restore" are single copies.
* Two weight copies: the *training* weights (only ever touched by the thread holding the
  training lock) and the *published* weights (read by ``act``/``q``, guarded by the data
  lock). A sweep publishes only after its result passed the divergence check, so the
  published copy is always the last good one and restoring after a divergence is a copy.
* ``torch.set_num_threads(settings.torch_threads)`` is called on construction (default 1,
  a process-wide setting): torch's work here is far too small to gain from intra-op
  threads, and the machines running this are shared. ``torch_threads=None`` leaves it.
* Deterministic mode is the default: ``learn()`` runs a fixed ``sweeps_per_step`` sweeps
  and all randomness comes from generators seeded with ``seed``, so the same calls give
  bit-for-bit the same weights and actions on one machine. Thread mode
  (``start_background``) trades that for wall-clock learning, as on the real vehicles.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import logging
import math
import os
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from numpy.typing import ArrayLike, NDArray

from missionkit.atomic import write_atomic
from missionkit.learning import database, network
from missionkit.learning.database import SampleDatabase, finite_vector
from missionkit.learning.network import Layout, forward, grid_q, sweep, sweep_per_sample
from missionkit.mission.base import is_integer, is_real

__all__ = ["CHECKPOINT_FORMAT", "SONQL", "LearnerDiverged", "SONQLSettings"]

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

CHECKPOINT_FORMAT = "missionkit.sonql"
CHECKPOINT_VERSION = 1

#: A sweep's kernel by ``SONQLSettings.update``: one step on the mean squared TD error over
#: the database, or one per sample, in order (the papers' wording).
UPDATES = {"batch": sweep, "per_sample": sweep_per_sample}

#: The settings a checkpoint's weights are only meaningful under (SONQL.load with settings);
#: one that either side leaves None (``state``: unnamed) is not compared.
_NETWORK_SETTINGS = ("state_dim", "state", "hidden", "action_range")


#: SONQLSettings' fields that are integers, and real numbers (torch_threads may be None).
_INTS = ("state_dim", "action_resolution", "database_size", "seed", "sweeps_per_step")
_REALS = ("alpha", "gamma", "epsilon", "density", "max_abs_weight")


def _is_str(value: Any) -> bool:
    return isinstance(value, str)


def _shown(value: Any) -> str:
    """Tuples as lists, as a mission file writes them, names unquoted: ``[f_y, df_y]``."""
    if isinstance(value, tuple):
        return "[" + ", ".join(str(v) for v in value) + "]"
    return str(value)


# Divergence bound on |Q| in units of the largest possible return max(1, max|r|)/(1-gamma):
# a learner ten times beyond what any policy could earn has certainly lost its footing.
_Q_LIMIT_FACTOR = 10.0


class LearnerDiverged(RuntimeError):
    """Raised by :meth:`SONQL.raise_if_diverged` once the divergence guard has tripped."""


@dataclass(frozen=True)
class SONQLSettings:
    """Every setting of one SONQL learner; a mission's ``sonql`` block maps onto it.

    ``sweeps_per_step`` is how many database sweeps ``learn()`` does per control step;
    it stands in for the real vehicles' background learning thread. The default 10 was
    measured on the acceptance task of ``tests/test_learning.py`` (300 iterations, the
    papers' parameters, density 0.3): seeds that learned were 3/30 with 1 sweep, 17/30
    with 3, 26/30 with 5, 58/60 with 10 and 26/30 with 20 (more sweeps fit the current 50
    samples harder and forget the rest). ``max_abs_weight`` is one of the guard's bounds:
    a weight beyond it, a non-finite loss, or a ``|Q|`` ten times beyond the largest
    possible return stops learning and restores the last good weights.
    ``update``: ``"batch"``, a sweep is one gradient step on the mean squared TD error (every
    figure of ``benchmarks/RESULTS.md``), or ``"per_sample"``, one back-propagation step of
    ``alpha`` per sample (REFERENCE §3's wording; on URIS with one sweep a step, within
    seed noise of the batch's 10, ``RESULTS.md``). ``sweeps_per_step`` stays 10 here
    whatever the update: a mission's DOF with per-sample updates defaults to 1.
    ``torch_threads``: passed to ``torch.set_num_threads`` on construction (process-wide;
    None leaves torch alone).
    ``state``: the names of the state variables, in the network's input order (a mission
    DOF's ``state``), or None for an unnamed state. Part of the network's fit: a checkpoint
    trained on ``[f_y, df_y]`` fed ``[df_y, f_y]`` would act on swapped inputs.
    """

    state_dim: int = 2
    action_range: tuple[float, float] = (-1.0, 1.0)
    action_resolution: int = 21
    alpha: float = 0.1
    gamma: float = 0.9
    epsilon: float = 0.3
    hidden: tuple[int, ...] = (6,)
    database_size: int = 50
    density: float = 0.1
    seed: int = 0
    sweeps_per_step: int = 10
    update: str = "batch"
    max_abs_weight: float = 1.0e6
    torch_threads: int | None = 1
    state: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        problems = self._plain()
        if problems:  # of type: the checks of value below would not make sense of them
            raise ValueError("invalid SONQL settings: " + "; ".join(problems))
        lo, hi = self.action_range
        if self.state_dim < 1:
            problems.append(f"state_dim must be >= 1, got {self.state_dim}")
        if self.state is not None and len(self.state) != self.state_dim:
            problems.append(
                f"state must name {self.state_dim} variable(s), got {_shown(self.state)}"
            )
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            problems.append(f"action_range must be finite with low < high, got {(lo, hi)}")
        if self.action_resolution < 2:
            problems.append(f"action_resolution must be >= 2, got {self.action_resolution}")
        if not (math.isfinite(self.alpha) and self.alpha > 0):
            problems.append(f"alpha must be > 0, got {self.alpha}")
        if not 0.0 <= self.gamma < 1.0:
            problems.append(f"gamma must be in [0, 1), got {self.gamma}")
        if not 0.0 <= self.epsilon <= 1.0:
            problems.append(f"epsilon must be in [0, 1], got {self.epsilon}")
        if not self.hidden or any(h < 1 for h in self.hidden):
            problems.append(f"hidden must be one or more positive sizes, got {list(self.hidden)}")
        if not 0 <= self.seed < 2**63:  # torch's generator takes a signed 64-bit seed
            problems.append(f"seed must be in [0, 2**63), got {self.seed}")
        if self.database_size < 1:
            problems.append(f"database_size must be >= 1, got {self.database_size}")
        if not (math.isfinite(self.density) and self.density >= 0):
            problems.append(f"density must be >= 0, got {self.density}")
        if self.sweeps_per_step < 0:
            problems.append(f"sweeps_per_step must be >= 0, got {self.sweeps_per_step}")
        if self.update not in UPDATES:
            problems.append(f"update must be one of {', '.join(UPDATES)}, got {self.update!r}")
        if not self.max_abs_weight > 0:
            problems.append(f"max_abs_weight must be > 0, got {self.max_abs_weight}")
        if self.torch_threads is not None and self.torch_threads < 1:
            problems.append(f"torch_threads must be >= 1 or None, got {self.torch_threads}")
        if problems:
            raise ValueError("invalid SONQL settings: " + "; ".join(problems))

    def _plain(self) -> list[str]:
        """Each field made the plain Python value it names (numpy's scalars, lists from
        YAML: a checkpoint holds these, and loads only plain values), or why it cannot be."""
        optional = ["torch_threads"] if self.torch_threads is not None else []
        found = [
            *(self._plain_value(n, is_integer, int, "an integer") for n in [*_INTS, *optional]),
            *(self._plain_value(n, is_real, float, "a number") for n in _REALS),
            self._plain_value("update", _is_str, str, f"one of {', '.join(UPDATES)}"),
            self._plain_items("hidden", is_integer, int, "layer sizes (e.g. [6])"),
            self._plain_items("action_range", is_real, float, "two numbers (low, high)", 2),
        ]
        if self.state is not None:
            found.append(self._plain_items("state", _is_str, str, "variable names"))
        return [p for p in found if p is not None]

    def _plain_value(
        self, name: str, ok: Callable[[Any], bool], make: Callable[[Any], Any], what: str
    ) -> str | None:
        """The field ``name`` made ``make`` of itself if it is ``ok``, else why not."""
        value = getattr(self, name)
        if not ok(value):
            return f"{name} must be {what}, got {value!r}"
        object.__setattr__(self, name, make(value))
        return None

    def _plain_items(
        self,
        name: str,
        ok: Callable[[Any], bool],
        make: Callable[[Any], Any],
        what: str,
        length: int | None = None,
    ) -> str | None:
        """The sequence field ``name`` made a tuple (the dataclass hashes) of ``make`` of
        each item if every one is ``ok`` (and there are ``length``), else why not."""
        value = getattr(self, name)
        if isinstance(value, str | bytes) or not isinstance(value, Iterable):
            return f"{name} must be a list of {what}, got {value!r}"
        items = tuple(value)
        if not all(map(ok, items)) or (length is not None and len(items) != length):
            return f"{name} must be a list of {what}, got {list(items)!r}"
        object.__setattr__(self, name, tuple(make(v) for v in items))
        return None

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON/YAML-friendly values (tuples become lists); ``update`` only when not
        the batch step and ``state`` only when named, so that such checkpoints still load
        in versions without them."""
        d = dataclasses.asdict(self)
        d["action_range"] = list(self.action_range)
        d["hidden"] = list(self.hidden)
        if self.update == "batch":
            del d["update"]
        if self.state is None:
            del d["state"]
        else:
            d["state"] = list(self.state)
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> SONQLSettings:
        """Inverse of :meth:`to_dict`; unknown keys raise TypeError."""
        return cls(**dict(d))


class SONQL:
    """One SONQL learner: epsilon-greedy actions, a sample database, Q-network sweeps.

    Thread-safe for one control thread (``act``/``observe``/``q``/``save``) plus learning
    sweeps from ``learn`` or the background thread; a sweep releases the GIL while it
    computes, so the background thread learns beside the control thread.
    """

    def __init__(self, settings: SONQLSettings | None = None, vehicle: str | None = None) -> None:
        if settings is not None and not isinstance(settings, SONQLSettings):
            raise TypeError(
                f"settings must be SONQLSettings, got {type(settings).__name__} (for a "
                "mapping of them: SONQL.from_settings(**d) or SONQLSettings.from_dict(d))"
            )
        self.settings = settings if settings is not None else SONQLSettings()
        st = self.settings
        if st.torch_threads is not None and torch.get_num_threads() != st.torch_threads:
            torch.set_num_threads(st.torch_threads)
        sd, res = st.state_dim, st.action_resolution

        self._actions: FloatArray = np.linspace(*st.action_range, res, dtype=np.float64)
        self._actions.setflags(write=False)
        self.database = SampleDatabase(sd, st.database_size, st.density)

        # Weights: initialized like torch.nn.Linear (uniform +-1/sqrt(fan_in)), seeded.
        self._layout = Layout([sd + 1, *st.hidden, 1])
        gen = torch.Generator().manual_seed(st.seed)
        self._train: FloatArray = np.empty(self._layout.numel, dtype=np.float64)
        for start, _w_end, b_end, fan_in, _fan_out in self._layout.slices:
            bound = 1.0 / math.sqrt(fan_in)
            chunk = torch.rand(b_end - start, generator=gen, dtype=torch.float64)
            self._train[start:b_end] = chunk.mul_(2.0 * bound).sub_(bound).numpy()
        self._published = self._train.copy()
        self._grad = np.zeros_like(self._train)
        self._state_grid = np.empty((1, sd), dtype=np.float64)  # act's one state
        self._q_grid = np.empty((1, res), dtype=np.float64)
        # The sweeps' copy of the database and the divergence bound it implies.
        self._sweep_data = np.empty((0, 2 * sd + 2), dtype=np.float64)
        self._sweep_source: tuple[SampleDatabase, int, int] | None = None
        self._q_limit = math.inf
        # The compiled kernels ready before the first act (loaded once per process).
        network.warm_up()
        database.warm_up()

        self._rng = np.random.default_rng(st.seed)
        self._lock = threading.Lock()  # database, published weights, rng, counters
        self._train_lock = threading.Lock()  # training weights: one sweep at a time
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()

        #: observe() calls so far (the papers' learning iterations)
        self.iterations = 0
        #: successful database sweeps so far (learn() and the background thread)
        self.sweeps = 0
        #: 0.5 * mean squared TD error of the last successful sweep (before its step)
        self.last_loss = math.nan
        #: whether the last act() took a random (exploratory) action
        self.last_action_was_random = False
        #: set once the divergence guard trips; learning then stops for good
        self.diverged = False
        self.divergence_reason = ""
        #: set by the run when the DOF's convergence measure first holds (the learner has
        #: no reward window of its own); a checkpoint keeps it, so a later run knows
        self.converged_at: int | None = None
        #: the vehicle it learns on (a profile's name), kept in its checkpoints: a run that
        #: starts from them on another vehicle is told
        self.vehicle = vehicle
        #: an exception that ended the background thread, if any
        self.background_error: BaseException | None = None

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_settings(cls, **settings: Any) -> SONQL:
        """Build from keyword settings (see :class:`SONQLSettings`; lists are accepted)."""
        return cls(SONQLSettings(**settings))

    def __repr__(self) -> str:
        return (
            f"SONQL(iterations={self.iterations}, sweeps={self.sweeps}, "
            f"database={len(self.database)}/{self.settings.database_size}, "
            f"diverged={self.diverged})"
        )

    @property
    def actions(self) -> FloatArray:
        """The action grid (read-only): ``action_resolution`` points over ``action_range``."""
        return self._actions

    @property
    def updates(self) -> int:
        """Same as :attr:`sweeps` (``learn(updates=...)`` counts sweeps)."""
        return self.sweeps

    # ------------------------------------------------------------------ acting
    def act(self, state: ArrayLike, greedy: bool = False) -> float:
        """Epsilon-greedy action for ``state`` (a grid value; ``greedy`` never explores)."""
        return self.act_info(state, greedy)[0]

    def act_info(self, state: ArrayLike, greedy: bool = False) -> tuple[float, bool]:
        """Like :meth:`act`, also returning whether the action was a random one."""
        s = finite_vector("state", state, self.settings.state_dim)
        with self._lock:
            explore = not greedy and float(self._rng.random()) < self.settings.epsilon
            if explore:
                idx = int(self._rng.integers(self.settings.action_resolution))
            else:
                idx = self._greedy_index(s)
            self.last_action_was_random = explore
        return float(self._actions[idx]), explore

    def greedy_action(self, state: ArrayLike) -> float:
        """The grid action of highest Q (lowest index on ties); uses no randomness."""
        s = finite_vector("state", state, self.settings.state_dim)
        with self._lock:
            idx = self._greedy_index(s)
        return float(self._actions[idx])

    def q_values(self, state: ArrayLike) -> FloatArray:
        """Q of every grid action in ``state``, shape ``(action_resolution,)``."""
        s = finite_vector("state", state, self.settings.state_dim)
        with self._lock:
            return self._grid_q(s).copy()

    def _grid_q(self, s: FloatArray) -> FloatArray:
        """Q of every grid action in ``s`` with the published weights (caller holds the
        lock); a view of a buffer the next call overwrites."""
        self._state_grid[0] = s
        lay, out = self._layout, self._q_grid
        grid_q(self._state_grid, self._published, lay.sizes, lay.offsets, self._actions, out)
        return out.reshape(-1)

    def _greedy_index(self, s: FloatArray) -> int:
        """The first grid action of highest Q, as ``torch.argmax`` (caller holds the lock)."""
        return int(self._grid_q(s).argmax())

    def q(self, states: ArrayLike, actions: ArrayLike) -> FloatArray:
        """Batched Q: states ``(N, state_dim)`` and actions ``(N,)`` give Q ``(N,)``; one
        state is taken with every action given, one action with every state."""
        sd = self.settings.state_dim
        s = np.asarray(states, dtype=np.float64)
        if s.ndim == 1 and s.size == sd:
            s = s.reshape(1, sd)
        a = np.asarray(actions, dtype=np.float64).reshape(-1)
        if s.ndim != 2 or s.shape[1] != sd:
            raise ValueError(f"states must have shape (N, {sd}), got {s.shape}")
        if a.shape[0] != s.shape[0] and 1 not in (a.shape[0], s.shape[0]):
            raise ValueError(f"got {s.shape[0]} states but {a.shape[0]} actions")
        n = max(a.shape[0], s.shape[0])
        x = np.concatenate([np.broadcast_to(s, (n, sd)), np.broadcast_to(a, (n,))[:, None]], 1)
        if not np.isfinite(x).all():  # as act() and observe() refuse them
            raise ValueError("states and actions must be finite")
        lay = self._layout
        with self._lock:
            return forward(x, self._published, lay.sizes, lay.offsets)

    # ------------------------------------------------------------------ learning
    def observe(self, s: ArrayLike, a: float, r: float, s_next: ArrayLike) -> int:
        """Add the sample ``(s_t, a_t, r_{t+1}, s_{t+1})``; ``a`` is the executed action.

        Returns how many stored samples it replaced. Non-finite or misshapen input raises
        ValueError and changes nothing. An action outside ``action_range`` is taken as it
        is: the executed action may be another behavior's, and the network reads actions
        as numbers, not as grid indices.
        """
        row = self.database.make_row(s, a, r, s_next)
        with self._lock:
            removed = self.database.insert_row(row)
            self.iterations += 1
        return removed

    def learn(self, updates: int | None = None) -> int:
        """Run ``updates`` sweeps (None: ``sweeps_per_step``); return how many succeeded.

        Does nothing once diverged or while the database is empty.
        """
        if updates is None:
            n = self.settings.sweeps_per_step
        elif is_integer(updates) and updates >= 0:
            n = int(updates)
        else:
            raise ValueError(f"updates must be an integer >= 0 or None, got {updates!r}")
        done = 0
        for _ in range(n):
            if not self._sweep():
                break
            done += 1
        return done

    def _sweep(self) -> bool:
        """One pass over the database; False if nothing was learned (empty or diverged)."""
        st = self.settings
        lay = self._layout
        with self._train_lock:
            with self._lock:
                if self.diverged or len(self.database) == 0:
                    return False
                data = self._take_samples()
            w, grad, actions = self._train, self._grad, self._actions
            loss, q_peak, biggest = UPDATES[st.update](
                data, w, grad, lay.sizes, lay.offsets, actions, st.gamma, st.alpha
            )
            # |Q| can't exceed max|r| / (1 - gamma); far beyond that the net is diverging.
            q_limit = self._q_limit
            # Written so that NaN fails every comparison.
            ok = math.isfinite(loss) and biggest <= st.max_abs_weight and q_peak <= q_limit
            with self._lock:
                if ok:
                    np.copyto(self._published, self._train)
                    self.sweeps += 1
                    self.last_loss = loss
                    return True
                np.copyto(self._train, self._published)
                self.diverged = True
                self.divergence_reason = (
                    f"sweep {self.sweeps + 1}: loss {loss:.6g}, largest |weight| {biggest:.6g}"
                    f" (limit {st.max_abs_weight:g}), largest |max Q(s')| {q_peak:.6g}"
                    f" (limit {q_limit:.6g}); restored the weights of the last good sweep"
                    " and stopped learning"
                )
            log.warning("SONQL diverged: %s", self.divergence_reason)
            return False

    def _take_samples(self) -> FloatArray:
        """The database's samples for the sweeps (caller holds both locks).

        Copied (and ``max|r|`` of the divergence bound found) only when the database
        changed since the last sweep: the sweeps of one ``learn()`` share one copy.
        """
        db = self.database
        source = (db, db.added, len(db))
        if source != self._sweep_source:
            self._sweep_data = db.snapshot()
            r_peak = float(np.abs(db.rewards).max())
            self._q_limit = _Q_LIMIT_FACTOR * max(1.0, r_peak) / (1.0 - self.settings.gamma)
            self._sweep_source = source
        return self._sweep_data

    def raise_if_diverged(self) -> None:
        """Raise :class:`LearnerDiverged` (with the reason) if the guard has tripped."""
        if self.diverged:
            raise LearnerDiverged(self.divergence_reason)

    def clear_divergence(self) -> None:
        """Let a learner that diverged learn again, from the last good weights the guard
        restored: what a retry under new settings needs (``load(path, settings)`` keeps
        the checkpoint's flag, which would otherwise stop every sweep at once)."""
        with self._train_lock, self._lock:
            self.diverged = False
            self.divergence_reason = ""

    # ------------------------------------------------------------------ thread mode
    @property
    def background_running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def start_background(
        self,
        idle_sleep: float = 0.002,
        pause: float = 0.0,
        gate: Callable[[], bool] | None = None,
    ) -> None:
        """Sweep continuously in a daemon thread until :meth:`stop_background`.

        ``idle_sleep``: wait while the database is empty or ``gate()`` says no; ``pause``:
        rest between sweeps (0 only yields the GIL, so learning takes whatever CPU is left,
        as in the papers). ``gate``: asked before each sweep (None: always sweep), e.g. an
        adapting behavior's "are the rewards below the bar?". Calling it while running
        does nothing.
        """
        if self.background_running:
            return
        self._stop.clear()
        self.background_error = None
        self._thread = threading.Thread(
            target=self._background_loop,
            args=(idle_sleep, pause, gate),
            name="sonql-learner",
            daemon=True,
        )
        self._thread.start()

    def stop_background(self, timeout: float | None = 10.0) -> None:
        """Stop and join the background thread (idempotent)."""
        thread = self._thread
        if thread is None:
            return
        self._stop.set()
        thread.join(timeout)
        if thread.is_alive():
            raise RuntimeError(f"SONQL background learner did not stop within {timeout} s")
        self._thread = None

    @contextlib.contextmanager
    def background(self, idle_sleep: float = 0.002, pause: float = 0.0) -> Iterator[SONQL]:
        """``with agent.background(): ...`` runs the thread for the block's duration."""
        self.start_background(idle_sleep, pause)
        try:
            yield self
        finally:
            self.stop_background()

    def _background_loop(
        self, idle_sleep: float, pause: float, gate: Callable[[], bool] | None
    ) -> None:
        try:
            while not self._stop.is_set():
                if self.diverged:
                    return
                if (gate is not None and not gate()) or not self._sweep():
                    self._stop.wait(idle_sleep)
                elif pause > 0:
                    self._stop.wait(pause)
                else:
                    time.sleep(0)  # let the control thread take the GIL
        except Exception as exc:  # keep the vehicle acting on the last good weights
            self.background_error = exc
            log.exception("SONQL background learner stopped")

    # ------------------------------------------------------------------ weights, checkpoints
    def state_dict(self) -> dict[str, torch.Tensor]:
        """Copies of the published weights, named like ``torch.nn.Linear`` layers."""
        with self._lock:
            return self._published_state_dict()

    def _published_state_dict(self) -> dict[str, torch.Tensor]:
        """:meth:`state_dict` for a caller that already holds the lock."""
        out: dict[str, torch.Tensor] = {}
        views = self._layout.views(self._published)
        for name, (w, b) in zip(self._layout.names, views, strict=True):
            out[f"{name}.weight"] = torch.from_numpy(w.copy())
            out[f"{name}.bias"] = torch.from_numpy(b.copy())
        return out

    def load_state_dict(self, state: Mapping[str, torch.Tensor]) -> None:
        """Set both weight copies from :meth:`state_dict` output (shapes must match)."""
        flat = np.empty_like(self._train)
        names = [f"{n}.{part}" for n in self._layout.names for part in ("weight", "bias")]
        if missing := [k for k in names if k not in state]:
            raise ValueError(f"state dict without {', '.join(missing)} (it has: {list(state)})")
        for name, (w, b) in zip(self._layout.names, self._layout.views(flat), strict=True):
            for key, dst in ((f"{name}.weight", w), (f"{name}.bias", b)):
                src = torch.as_tensor(state[key], dtype=torch.float64).numpy()
                if src.shape != dst.shape:
                    raise ValueError(f"{key}: shape {src.shape}, expected {dst.shape}")
                dst[...] = src
        if not np.isfinite(flat).all():
            raise ValueError("weights must be finite")
        with self._train_lock, self._lock:
            np.copyto(self._train, flat)
            np.copyto(self._published, flat)

    def _checkpoint(self) -> dict[str, Any]:
        """A consistent snapshot of everything ``load`` needs (published weights).

        The state's names are a key of their own beside ``settings``: a missionkit that
        does not know them ignores that key, where its ``from_dict`` would refuse the
        unknown setting, so version 1 stays one format both ways."""
        settings = self.settings.to_dict()
        names = settings.pop("state", None)
        with self._lock:  # one critical section: weights, samples and counters agree
            db = self.database.state_dict()
            return {
                "format": CHECKPOINT_FORMAT,
                "version": CHECKPOINT_VERSION,
                "settings": settings,
                "state": names,
                "vehicle": self.vehicle,  # a key of its own, as "state": older ones ignore it
                "weights": self._published_state_dict(),
                "database": {
                    **db,
                    "data": torch.from_numpy(db["data"]),
                    "seq": torch.from_numpy(db["seq"]),
                },
                "rng": self._rng.bit_generator.state,
                "counters": {
                    "iterations": self.iterations,
                    "sweeps": self.sweeps,
                    "last_loss": self.last_loss,
                    "last_action_was_random": self.last_action_was_random,
                    "converged_at": self.converged_at,
                    "diverged": self.diverged,
                    "divergence_reason": self.divergence_reason,
                },
            }

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write a checkpoint atomically: temp file in the same folder, fsync, rename.

        A crash or error midway leaves any previous checkpoint at ``path`` intact and no
        temp file behind. Safe to call while the background thread runs.
        """
        target = Path(path)
        target.parent.mkdir(parents=True, exist_ok=True)
        buffer = io.BytesIO()
        torch.save(self._checkpoint(), buffer)
        write_atomic(target, buffer.getvalue())
        return target

    @classmethod
    def load(cls, path: str | os.PathLike[str], settings: SONQLSettings | None = None) -> SONQL:
        """Rebuild a learner from :meth:`save`; continuing it equals continuing the original.

        With ``settings`` (a mission's, for a run that starts from earlier weights) the
        checkpoint must hold the same network (``state_dim``, ``hidden``) of the same
        inputs (``state``'s names, when both name them: a checkpoint of an older
        missionkit has none) over the same ``action_range``; everything else is the new
        settings': the learning parameters, the action grid's resolution, the seed of the
        exploration, and the database's size and density (its newest samples are kept).
        Uses ``torch.load(weights_only=True)``: a checkpoint can hold only tensors and plain
        values, never code. Raises ValueError for a file that is not a SONQL checkpoint or a
        network that does not fit. A learner that had diverged still has (see
        :meth:`clear_divergence`).
        """
        try:
            obj = torch.load(Path(path), map_location="cpu", weights_only=True)
        except (OSError, EOFError) as e:
            why = str(e) or ("it ends too soon" if isinstance(e, EOFError) else type(e).__name__)
            raise ValueError(f"{path}: cannot be read ({why})") from e
        except Exception as e:  # pickle, zip and torch errors: whatever a foreign file raises
            raise ValueError(f"{path}: not a SONQL checkpoint ({type(e).__name__})") from e
        if not isinstance(obj, dict) or obj.get("format") != CHECKPOINT_FORMAT:
            raise ValueError(f"{path}: not a SONQL checkpoint")
        if obj.get("version") != CHECKPOINT_VERSION:
            raise ValueError(f"{path}: unsupported SONQL checkpoint version {obj.get('version')}")
        try:
            return cls._from_checkpoint(obj, settings)
        except (KeyError, TypeError, AttributeError) as e:
            raise ValueError(f"{path}: not a SONQL checkpoint (missing or bad {e})") from e
        except ValueError as e:
            raise ValueError(f"{path}: {e}") from e

    @classmethod
    def _from_checkpoint(cls, obj: Mapping[str, Any], settings: SONQLSettings | None) -> SONQL:
        saved = SONQLSettings.from_dict({**obj["settings"], "state": obj.get("state")})
        if settings is not None:
            pairs = [(k, getattr(saved, k), getattr(settings, k)) for k in _NETWORK_SETTINGS]
            misfits = [
                f"{key} {_shown(have)} (wanted {_shown(want)})"
                for key, have, want in pairs
                if have != want and have is not None and want is not None
            ]
            if misfits:
                raise ValueError("the checkpoint's network does not fit: " + ", ".join(misfits))
        agent = cls(saved if settings is None else settings)
        agent.load_state_dict(obj["weights"])
        db = dict(obj["database"])
        data, seq = db["data"].numpy(), db["seq"].numpy()
        if settings is not None:
            keep = settings.database_size
            data, seq = data[-keep:], seq[-keep:]
            db.update(capacity=keep, density=settings.density)
        db["data"], db["seq"] = data, seq
        agent.database = SampleDatabase.from_state_dict(db)
        if settings is None:
            agent._rng.bit_generator.state = obj["rng"]
        c = obj["counters"]
        agent.iterations = int(c["iterations"])
        agent.sweeps = int(c["sweeps"])
        agent.last_loss = float(c["last_loss"])
        agent.last_action_was_random = bool(c["last_action_was_random"])
        agent.diverged = bool(c["diverged"])
        agent.divergence_reason = str(c["divergence_reason"])
        at = c.get("converged_at")  # older checkpoints do not say
        agent.converged_at = None if at is None else int(at)
        vehicle = obj.get("vehicle")
        agent.vehicle = None if vehicle is None else str(vehicle)
        return agent
