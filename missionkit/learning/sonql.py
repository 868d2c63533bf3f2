"""SONQL: semi-online neural Q-learning for one degree of freedom (REFERENCE §3).

A small tanh MLP ``Q([s..., a])`` learns from a density-replacement database of the most
recent samples (:class:`~missionkit.learning.database.SampleDatabase`). One *sweep*
moves every stored sample one plain gradient step toward ``r + gamma * max_a' Q(s', a')``
(max over the action grid); one control *iteration* is ``act`` + ``observe`` + ``learn``.

Design notes (why it looks like this):

* float64 throughout: the database is float64 numpy, so tensors are zero-copy views of
  it. At these sizes a call costs mostly torch's per-op overhead; float32 would only
  speed up the tanh of a sweep's target pass (~10% of a sweep, measured).
* Gradients are written out by hand for the MLP (checked against autograd in the tests)
  and all weights live in one flat tensor: a sweep is ~15 tiny torch ops with no autograd
  graph, so it costs a fraction of the autograd version, and "are the weights finite?",
  "publish" and "restore" are single ops. Every tensor a sweep writes is preallocated
  (:class:`_SweepBuffers`); the steps that round alike in any library run in numpy on
  views of the same memory, so a sweep costs half the plain torch code and gives the
  same bits (``tests/test_fast_paths.py`` holds it to that).
* Two weight copies: the *training* weights (only ever touched by the thread holding the
  training lock) and the *published* weights (read by ``act``/``q``, guarded by the data
  lock). A sweep publishes only after its result passed the divergence check, so the
  published copy is always the last good one and restoring after a divergence is a copy.
* ``torch.set_num_threads(settings.torch_threads)`` is called on construction (default 1,
  a process-wide setting): the matrices are far too small to gain from intra-op threads,
  and the machines running this are shared. Pass ``torch_threads=None`` to leave it.
* Deterministic mode is the default: ``learn()`` runs a fixed ``sweeps_per_step`` sweeps
  and all randomness comes from generators seeded with ``seed``, so the same calls give
  bit-for-bit the same weights and actions on one machine. Thread mode
  (``start_background``) trades that for wall-clock learning, as on the real vehicles.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import math
import os
import tempfile
import threading
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from numpy.typing import ArrayLike, NDArray

from missionkit.learning.database import SampleDatabase, finite_vector

__all__ = ["CHECKPOINT_FORMAT", "SONQL", "LearnerDiverged", "SONQLSettings"]

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

CHECKPOINT_FORMAT = "missionkit.sonql"
CHECKPOINT_VERSION = 1

_DTYPE = torch.float64
# Divergence bound on |Q| in units of the largest possible return max(1, max|r|)/(1-gamma):
# a learner ten times beyond what any policy could earn has certainly lost its footing.
_Q_LIMIT_FACTOR = 10.0
#: The largest element (NaN if any is NaN), without ``ndarray.max``'s Python-level wrapper.
_amax = np.maximum.reduce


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
    ``torch_threads``: passed to ``torch.set_num_threads`` on construction (process-wide;
    None leaves torch alone).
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
    max_abs_weight: float = 1.0e6
    torch_threads: int | None = 1

    def __post_init__(self) -> None:
        # Normalize sequences (YAML/JSON give lists) so the dataclass stays hashable.
        object.__setattr__(self, "hidden", tuple(int(h) for h in self.hidden))
        bounds = tuple(float(x) for x in self.action_range)
        if len(bounds) != 2:
            raise ValueError(f"action_range must be (low, high), got {self.action_range!r}")
        lo, hi = bounds
        object.__setattr__(self, "action_range", (lo, hi))
        problems: list[str] = []
        if self.state_dim < 1:
            problems.append(f"state_dim must be >= 1, got {self.state_dim}")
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
        if self.database_size < 1:
            problems.append(f"database_size must be >= 1, got {self.database_size}")
        if not (math.isfinite(self.density) and self.density >= 0):
            problems.append(f"density must be >= 0, got {self.density}")
        if self.sweeps_per_step < 0:
            problems.append(f"sweeps_per_step must be >= 0, got {self.sweeps_per_step}")
        if not self.max_abs_weight > 0:
            problems.append(f"max_abs_weight must be > 0, got {self.max_abs_weight}")
        if self.torch_threads is not None and self.torch_threads < 1:
            problems.append(f"torch_threads must be >= 1 or None, got {self.torch_threads}")
        if problems:
            raise ValueError("invalid SONQL settings: " + "; ".join(problems))

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON/YAML-friendly values (tuples become lists)."""
        d = dataclasses.asdict(self)
        d["action_range"] = list(self.action_range)
        d["hidden"] = list(self.hidden)
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> SONQLSettings:
        """Inverse of :meth:`to_dict`; unknown keys raise TypeError."""
        return cls(**dict(d))


class _Layout:
    """Where each layer's weight matrix and bias live inside one flat parameter vector."""

    def __init__(self, sizes: Sequence[int]) -> None:
        self.sizes = list(sizes)  # [inputs, hidden..., 1]
        self.slices: list[tuple[int, int, int, int]] = []  # (w_start, w_end, b_end, fan_out)
        offset = 0
        for fan_in, fan_out in zip(self.sizes[:-1], self.sizes[1:], strict=True):
            w_end = offset + fan_in * fan_out
            b_end = w_end + fan_out
            self.slices.append((offset, w_end, b_end, fan_out))
            offset = b_end
        self.numel = offset
        n_hidden = len(self.sizes) - 2
        self.names = [f"hidden.{i}" for i in range(n_hidden)] + ["output"]

    def views(self, flat: torch.Tensor) -> list[tuple[torch.Tensor, torch.Tensor]]:
        """(W, b) views, W shaped (fan_out, fan_in) like ``torch.nn.Linear``."""
        out = []
        fan_ins = self.sizes[:-1]
        for (start, w_end, b_end, fan_out), fan_in in zip(self.slices, fan_ins, strict=True):
            out.append((flat[start:w_end].view(fan_out, fan_in), flat[w_end:b_end]))
        return out


def _transposed(
    layers: list[tuple[torch.Tensor, torch.Tensor]],
) -> list[tuple[torch.Tensor, torch.Tensor]]:
    """(W^T, b) views for :func:`_forward`, made once: a view costs a torch op per call."""
    return [(w.t(), b) for w, b in layers]


def _forward(layers_t: list[tuple[torch.Tensor, torch.Tensor]], x: torch.Tensor) -> torch.Tensor:
    """Q for each row of ``x`` (rows ``[s..., a]``) from (W^T, b) views: tanh, then linear."""
    a = x
    for w_t, b in layers_t[:-1]:
        a = torch.tanh(torch.addmm(b, a, w_t))
    w_t, b = layers_t[-1]
    return torch.addmm(b, a, w_t).view(-1)


class _SweepBuffers:
    """Preallocated tensors for sweeps over up to ``capacity`` samples.

    Every tensor a sweep writes is made once, here, and written with ``out=``; the steps
    that round the same in any library (elementwise products and sums, the guard's
    largest ``|value|``) run in numpy on views of the same memory, which costs a fraction
    of a torch call on arrays this small. Whatever could round differently (the matrix
    products, tanh, the fused ``r + gamma * q``, the sums over samples) stays in torch,
    so a sweep gives the same bits as the plain torch code. The views of the first ``n``
    rows are made once per ``n`` (:meth:`views`: a view is a torch call too).
    """

    def __init__(self, sizes: Sequence[int], res: int, capacity: int) -> None:
        sd = sizes[0] - 1
        self.sd, self.res, self.capacity = sd, res, capacity
        self.hidden = list(sizes[1:-1])
        self.data = torch.empty((capacity, 2 * sd + 2), dtype=_DTYPE)
        # Training pass: each hidden layer's activations and backpropagated error, the
        # output (then its error) and the error scaled into dLoss/dQ.
        self.acts = [torch.empty((capacity, h), dtype=_DTYPE) for h in self.hidden]
        self.deltas = [torch.empty((capacity, h), dtype=_DTYPE) for h in self.hidden]
        self.out = torch.empty((capacity, 1), dtype=_DTYPE)
        self.delta_out = torch.empty((capacity, 1), dtype=_DTYPE)
        self.scratch = np.empty((capacity, max(self.hidden)), dtype=np.float64)
        # Target pass over the action grid: (n, res, h) activations, Q(s', a'), its max.
        self.pre = torch.empty((capacity, self.hidden[0]), dtype=_DTYPE)
        self.grid_acts = [torch.empty((capacity * res, h), dtype=_DTYPE) for h in self.hidden]
        self.q_all = torch.empty(capacity * res, dtype=_DTYPE)
        self.q_next = torch.empty(capacity, dtype=_DTYPE)
        self.target = torch.empty(capacity, dtype=_DTYPE)
        self._views: dict[int, _SweepViews] = {}

    def views(self, n: int) -> _SweepViews:
        v = self._views.get(n)
        if v is None:
            v = self._views[n] = _SweepViews(self, n)
        return v


class _SweepViews:
    """The first ``n`` rows of every :class:`_SweepBuffers` tensor, with numpy views."""

    def __init__(self, buf: _SweepBuffers, n: int) -> None:
        sd, res, h1 = buf.sd, buf.res, buf.hidden[0]
        data = buf.data[:n]
        self.data_np: FloatArray = data.numpy()
        self.state_action = data[:, : sd + 1]
        self.reward = data[:, sd + 1]
        self.reward_np: FloatArray = self.data_np[:, sd + 1]
        self.next_state = data[:, sd + 2 :]
        self.acts = [a[:n] for a in buf.acts]
        self.acts_np: list[FloatArray] = [a.numpy() for a in self.acts]
        self.deltas = [d[:n] for d in buf.deltas]
        self.deltas_t = [d.t() for d in self.deltas]
        self.deltas_np: list[FloatArray] = [d.numpy() for d in self.deltas]
        self.scratch: list[FloatArray] = [buf.scratch[:n, :h] for h in buf.hidden]
        self.out = buf.out[:n]
        self.out_np: FloatArray = self.out.numpy()
        self.err = self.out.view(-1)
        self.err_np: FloatArray = self.err.numpy()
        self.delta_out = buf.delta_out[:n]
        self.delta_out_t = self.delta_out.t()
        self.delta_out_np: FloatArray = self.delta_out.numpy()
        self.pre = buf.pre[:n]
        self.pre_3d = self.pre.unsqueeze(1)  # (n, 1, h1): broadcasts against the grid
        self.grid_acts = [g[: n * res] for g in buf.grid_acts]
        self.grid_act1_3d = self.grid_acts[0].view(n, res, h1)
        self.q_all = buf.q_all[: n * res]
        self.q_all_2d = self.q_all.view(n, res)
        self.q_next = buf.q_next[:n]
        self.q_next_np: FloatArray = self.q_next.numpy()
        self.target = buf.target[:n]
        self.target_np: FloatArray = self.target.numpy()


class SONQL:
    """One SONQL learner: epsilon-greedy actions, a sample database, Q-network sweeps.

    Thread-safe for one control thread (``act``/``observe``/``q``/``save``) plus learning
    sweeps from ``learn`` or the background thread. The gradients are written by hand, so
    the sweeps run in ``torch.inference_mode``: no autograd bookkeeping on ops this small,
    where it is a measurable part of each one.
    """

    def __init__(self, settings: SONQLSettings | None = None) -> None:
        self.settings = settings if settings is not None else SONQLSettings()
        st = self.settings
        if st.torch_threads is not None and torch.get_num_threads() != st.torch_threads:
            torch.set_num_threads(st.torch_threads)
        sd, res = st.state_dim, st.action_resolution

        self._actions: FloatArray = np.linspace(*st.action_range, res, dtype=np.float64)
        self._actions.setflags(write=False)
        self.database = SampleDatabase(sd, st.database_size, st.density)

        # Weights: initialized like torch.nn.Linear (uniform +-1/sqrt(fan_in)), seeded.
        self._layout = _Layout([sd + 1, *st.hidden, 1])
        gen = torch.Generator().manual_seed(st.seed)
        self._train = torch.empty(self._layout.numel, dtype=_DTYPE)
        for (start, _w_end, b_end, _fan_out), fan_in in zip(
            self._layout.slices, self._layout.sizes[:-1], strict=True
        ):
            bound = 1.0 / math.sqrt(fan_in)
            chunk = torch.rand(b_end - start, generator=gen, dtype=_DTYPE)
            self._train[start:b_end] = chunk.mul_(2.0 * bound).sub_(bound)
        self._published = self._train.clone()
        self._grad = torch.zeros_like(self._train)
        self._train_layers = self._layout.views(self._train)
        self._pub_layers = self._layout.views(self._published)
        self._grad_layers = self._layout.views(self._grad)
        self._train_fwd = _transposed(self._train_layers)
        self._pub_fwd = _transposed(self._pub_layers)

        # numpy views of the weights (same memory) for the exact elementwise steps.
        self._train_np: FloatArray = self._train.numpy()
        self._published_np: FloatArray = self._published.numpy()
        self._train_layers_np = [(w.numpy(), b.numpy()) for w, b in self._train_layers]

        # Preallocated inputs: grid actions are filled in once, states per call; and the
        # activations of the grid forward of ``act``.
        self._act_np = np.empty((res, sd + 1), dtype=np.float64)
        self._act_np[:, sd] = self._actions
        self._act_t = torch.from_numpy(self._act_np)
        self._act_hidden = [torch.empty((res, h), dtype=_DTYPE) for h in st.hidden]
        self._act_q = torch.empty((res, 1), dtype=_DTYPE)
        self._act_q_np: FloatArray = self._act_q.numpy()
        # The sweeps' buffers; the action grid's part of the first layer, a w_a (res, h1).
        self._sweep_buffers = _SweepBuffers(self._layout.sizes, res, st.database_size)
        self._sweep_source: tuple[SampleDatabase, int, int] | None = None
        self._q_limit = math.inf
        self._grid_col: FloatArray = self._actions.reshape(res, 1).copy()
        self._grid_w1 = torch.empty((res, st.hidden[0]), dtype=_DTYPE)
        self._grid_w1_np: FloatArray = self._grid_w1.numpy()
        w1_t = self._train_fwd[0][0]  # (sd + 1, h1): state rows, then the action row
        self._train_w1_state_t = w1_t[:sd]
        self._train_w1_action_np: FloatArray = self._train_layers_np[0][0][:, sd]
        self._train_w_out = self._train_layers[-1][0].view(-1)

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
            self._act_np[:, : self.settings.state_dim] = s
            return _forward(self._pub_fwd, self._act_t).numpy().copy()

    def _greedy_index(self, s: FloatArray) -> int:
        """Argmax over one batched forward of the grid (caller holds the lock).

        :func:`_forward` into preallocated outputs; the argmax (the first maximum, as
        ``torch.argmax``) in numpy.
        """
        self._act_np[:, : self.settings.state_dim] = s
        a = self._act_t
        for (w_t, b), h in zip(self._pub_fwd[:-1], self._act_hidden, strict=True):
            a = torch.tanh_(torch.addmm(b, a, w_t, out=h))
        w_t, b = self._pub_fwd[-1]
        torch.addmm(b, a, w_t, out=self._act_q)
        return int(self._act_q_np.argmax())

    def q(self, states: ArrayLike, actions: ArrayLike) -> FloatArray:
        """Batched Q: states ``(N, state_dim)`` and actions ``(N,)`` give Q ``(N,)``."""
        sd = self.settings.state_dim
        s = np.asarray(states, dtype=np.float64)
        if s.ndim == 1 and s.size == sd:
            s = s.reshape(1, sd)
        a = np.asarray(actions, dtype=np.float64).reshape(-1)
        if s.ndim != 2 or s.shape[1] != sd:
            raise ValueError(f"states must have shape (N, {sd}), got {s.shape}")
        if a.shape[0] != s.shape[0]:
            raise ValueError(f"got {s.shape[0]} states but {a.shape[0]} actions")
        x = torch.from_numpy(np.concatenate([s, a[:, None]], axis=1))
        with self._lock:
            return _forward(self._pub_fwd, x).numpy().copy()

    # ------------------------------------------------------------------ learning
    def observe(self, s: ArrayLike, a: float, r: float, s_next: ArrayLike) -> int:
        """Add the sample ``(s_t, a_t, r_{t+1}, s_{t+1})``; ``a`` is the executed action.

        Returns how many stored samples it replaced. Non-finite or misshapen input raises
        ValueError and changes nothing.
        """
        row = self.database.make_row(s, a, r, s_next)
        with self._lock:
            removed = self.database.insert_row(row)
            self.iterations += 1
        return removed

    @torch.inference_mode()
    def learn(self, updates: int | None = None) -> int:
        """Run ``updates`` sweeps (None: ``sweeps_per_step``); return how many succeeded.

        Does nothing once diverged or while the database is empty.
        """
        n = self.settings.sweeps_per_step if updates is None else int(updates)
        done = 0
        for _ in range(n):
            if not self._sweep():
                break
            done += 1
        return done

    def _sweep(self) -> bool:
        """One pass over the database; False if nothing was learned (empty or diverged)."""
        st = self.settings
        with self._train_lock:
            with self._lock:
                if self.diverged or len(self.database) == 0:
                    return False
                v = self._take_samples()
            n = v.data_np.shape[0]

            q_next = self._max_q_next(v)
            torch.add(v.reward, q_next, alpha=st.gamma, out=v.target)  # the TD target
            q_peak = float(_amax(np.abs(v.q_next_np)))

            # Forward keeping activations, then hand-written backprop of 0.5 * mean(e^2).
            acts = [v.state_action]
            for (w_t, b), a in zip(self._train_fwd[:-1], v.acts, strict=True):
                acts.append(torch.tanh_(torch.addmm(b, acts[-1], w_t, out=a)))
            w_out_t, b_out = self._train_fwd[-1]
            torch.addmm(b_out, acts[-1], w_out_t, out=v.out)
            np.subtract(v.err_np, v.target_np, out=v.err_np)  # the error Q(s, a) - target
            loss = 0.5 * float(torch.dot(v.err, v.err)) / n
            np.copyto(v.delta_out_np, self._scale_error(v.out_np, n))
            delta, delta_t, delta_np = v.delta_out, v.delta_out_t, v.delta_out_np
            layers, grads = self._train_layers, self._grad_layers
            for i in range(len(layers) - 1, -1, -1):
                gw, gb = grads[i]
                torch.mm(delta_t, acts[i], out=gw)
                torch.sum(delta, dim=0, out=gb)
                if i:
                    # delta <- (delta W_i) * (1 - a^2), a the activations feeding layer i.
                    if i == len(layers) - 1:  # W_out is one row: delta W is an outer product
                        np.multiply(delta_np, self._train_layers_np[i][0], out=v.deltas_np[i - 1])
                    else:
                        torch.mm(delta, layers[i][0], out=v.deltas[i - 1])
                    a_np, tmp = v.acts_np[i - 1], v.scratch[i - 1]
                    np.multiply(a_np, a_np, out=tmp)
                    np.subtract(1.0, tmp, out=tmp)
                    np.multiply(v.deltas_np[i - 1], tmp, out=v.deltas_np[i - 1])
                    delta, delta_t = v.deltas[i - 1], v.deltas_t[i - 1]
                    delta_np = v.deltas_np[i - 1]
            self._train.add_(self._grad, alpha=-st.alpha)

            biggest = float(_amax(np.abs(self._train_np)))
            # |Q| can't exceed max|r| / (1 - gamma); far beyond that the net is diverging.
            q_limit = self._q_limit
            # Written so that NaN fails every comparison.
            ok = math.isfinite(loss) and biggest <= st.max_abs_weight and q_peak <= q_limit
            with self._lock:
                if ok:
                    np.copyto(self._published_np, self._train_np)
                    self.sweeps += 1
                    self.last_loss = loss
                    return True
                self._train.copy_(self._published)
                self.diverged = True
                self.divergence_reason = (
                    f"sweep {self.sweeps + 1}: loss {loss:.6g}, largest |weight| {biggest:.6g}"
                    f" (limit {st.max_abs_weight:g}), largest |max Q(s')| {q_peak:.6g}"
                    f" (limit {q_limit:.6g}); restored the weights of the last good sweep"
                    " and stopped learning"
                )
            log.warning("SONQL diverged: %s", self.divergence_reason)
            return False

    def _take_samples(self) -> _SweepViews:
        """The database's samples in the sweep buffers (caller holds both locks).

        Copied (and ``max|r|`` of the divergence bound found) only when the database
        changed since the last sweep: the sweeps of one ``learn()`` share one copy.
        """
        db = self.database
        n = len(db)
        if n > self._sweep_buffers.capacity:  # a loaded database with more room
            res = self.settings.action_resolution
            self._sweep_buffers = _SweepBuffers(self._layout.sizes, res, n)
            self._sweep_source = None
        v = self._sweep_buffers.views(n)
        source = (db, db.added, n)
        if source != self._sweep_source:
            np.copyto(v.data_np, db.matrix)
            r_peak = float(_amax(np.abs(v.reward_np)))
            self._q_limit = _Q_LIMIT_FACTOR * max(1.0, r_peak) / (1.0 - self.settings.gamma)
            self._sweep_source = source
        return v

    def _max_q_next(self, v: _SweepViews) -> torch.Tensor:
        """max over the action grid of Q(s', a') with the training weights, shape (n,).

        One batched forward of n * res rows, with the first layer split into its state
        and action parts: ``W [s; a] + b = (W_s s + b) + a w_a`` is a broadcast sum of an
        (n, h) and a (res, h) matrix, so the skinny (n * res, sd + 1) input matrix is
        never built; and the output bias is added after the max (the max commutes with
        it exactly). Same values as the plain forward to rounding, ~20% cheaper; what is
        left is mostly the tanh of n * res * h values.
        """
        torch.addmm(self._train_fwd[0][1], v.next_state, self._train_w1_state_t, out=v.pre)
        np.multiply(self._grid_col, self._train_w1_action_np, out=self._grid_w1_np)
        torch.tanh_(torch.add(v.pre_3d, self._grid_w1, out=v.grid_act1_3d))
        a = v.grid_acts[0]
        for (w_t, b), out in zip(self._train_fwd[1:-1], v.grid_acts[1:], strict=True):
            a = torch.tanh_(torch.addmm(b, a, w_t, out=out))
        torch.mv(a, self._train_w_out, out=v.q_all)
        torch.amax(v.q_all_2d, dim=1, out=v.q_next)
        v.q_next_np += self._train_layers_np[-1][1]
        return v.q_next

    @staticmethod
    def _scale_error(err: FloatArray, n: int) -> FloatArray:
        """dLoss/dQ for 0.5 * mean squared TD error (a seam for tests to inject faults)."""
        return err / n

    def raise_if_diverged(self) -> None:
        """Raise :class:`LearnerDiverged` (with the reason) if the guard has tripped."""
        if self.diverged:
            raise LearnerDiverged(self.divergence_reason)

    # ------------------------------------------------------------------ thread mode
    @property
    def background_running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def start_background(self, idle_sleep: float = 0.002, pause: float = 0.0) -> None:
        """Sweep continuously in a daemon thread until :meth:`stop_background`.

        ``idle_sleep``: wait while the database is empty; ``pause``: rest between sweeps
        (0 only yields the GIL, so learning takes whatever CPU is left, as in the papers).
        Calling it while running does nothing.
        """
        if self.background_running:
            return
        self._stop.clear()
        self.background_error = None
        self._thread = threading.Thread(
            target=self._background_loop,
            args=(idle_sleep, pause),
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

    @torch.inference_mode()
    def _background_loop(self, idle_sleep: float, pause: float) -> None:
        try:
            while not self._stop.is_set():
                if self.diverged:
                    return
                if not self._sweep():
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
        for name, (w, b) in zip(self._layout.names, self._pub_layers, strict=True):
            out[f"{name}.weight"] = w.clone()
            out[f"{name}.bias"] = b.clone()
        return out

    def load_state_dict(self, state: Mapping[str, torch.Tensor]) -> None:
        """Set both weight copies from :meth:`state_dict` output (shapes must match)."""
        flat = torch.empty_like(self._train)
        for name, (w, b) in zip(self._layout.names, self._layout.views(flat), strict=True):
            for key, dst in ((f"{name}.weight", w), (f"{name}.bias", b)):
                src = torch.as_tensor(state[key], dtype=_DTYPE)
                if src.shape != dst.shape:
                    raise ValueError(
                        f"{key}: shape {tuple(src.shape)}, expected {tuple(dst.shape)}"
                    )
                dst.copy_(src)
        if not bool(torch.isfinite(flat).all()):
            raise ValueError("weights must be finite")
        with self._train_lock, self._lock:
            self._train.copy_(flat)
            self._published.copy_(flat)

    def _checkpoint(self) -> dict[str, Any]:
        """A consistent snapshot of everything ``load`` needs (published weights)."""
        with self._lock:  # one critical section: weights, samples and counters agree
            db = self.database.state_dict()
            return {
                "format": CHECKPOINT_FORMAT,
                "version": CHECKPOINT_VERSION,
                "settings": self.settings.to_dict(),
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
        obj = self._checkpoint()
        fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
        try:
            with os.fdopen(fd, "wb") as fh:
                torch.save(obj, fh)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp_name, target)
        except BaseException:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp_name)
            raise
        with contextlib.suppress(OSError):  # make the rename itself durable (POSIX)
            dir_fd = os.open(target.parent, os.O_RDONLY)
            try:
                os.fsync(dir_fd)
            finally:
                os.close(dir_fd)
        return target

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> SONQL:
        """Rebuild a learner from :meth:`save`; continuing it equals continuing the original.

        Uses ``torch.load(weights_only=True)``: a checkpoint can hold only tensors and plain
        values, never code. Raises ValueError for a file that is not a SONQL checkpoint.
        """
        obj = torch.load(Path(path), map_location="cpu", weights_only=True)
        if not isinstance(obj, dict) or obj.get("format") != CHECKPOINT_FORMAT:
            raise ValueError(f"{path}: not a SONQL checkpoint")
        if obj.get("version") != CHECKPOINT_VERSION:
            raise ValueError(f"{path}: unsupported SONQL checkpoint version {obj.get('version')}")
        agent = cls(SONQLSettings.from_dict(obj["settings"]))
        agent.load_state_dict(obj["weights"])
        db = dict(obj["database"])
        db["data"] = db["data"].numpy()
        db["seq"] = db["seq"].numpy()
        agent.database = SampleDatabase.from_state_dict(db)
        agent._rng.bit_generator.state = obj["rng"]
        c = obj["counters"]
        agent.iterations = int(c["iterations"])
        agent.sweeps = int(c["sweeps"])
        agent.last_loss = float(c["last_loss"])
        agent.last_action_was_random = bool(c["last_action_was_random"])
        agent.diverged = bool(c["diverged"])
        agent.divergence_reason = str(c["divergence_reason"])
        return agent
