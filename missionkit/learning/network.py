"""The arithmetic of SONQL's Q-network, compiled with numba (REFERENCE §3).

The network is a tanh MLP ``Q([s..., a])`` with a linear output, its weights in one flat
float64 vector: layer ``l`` has ``W`` (fan_out, fan_in) row-major at ``offsets[l]``,
then its bias. Why compiled: at the papers' sizes (50 samples, 21 actions, 6 neurons) a
sweep is ~25 tiny array operations, and in torch or numpy each costs a few microseconds
of call overhead, more than its arithmetic. Here a sweep is one call, ~5x cheaper than
the hand-written torch sweep it replaced (``benchmarks/RESULTS.md``), and it releases the
GIL, so the background learner of ``--realtime`` runs beside the control thread.
``tests/test_learning.py`` holds the sweep and the grid's Q to an autograd reference.

Two details make it fast:

* Activations are laid out (neurons, columns), columns being samples or grid actions,
  so every inner loop runs over contiguous memory and vectorizes.
* Over the action grid the first layer's ``tanh(p + a_j w_k)`` is
  ``1 - 2 / (exp(2p) exp(2 a_j w_k) + 1)``: ``exp(2 a_j w_k)`` is made once per call and
  ``exp(2p)`` once per state, so the n x res x h values of a target pass take one
  multiply and one divide each instead of a transcendental. (Where the product could
  overflow, ``|2p| + max|2 a w| >= 700``, it takes ``tanh`` itself.) The absolute error
  is a few ulps of 1, the relative error of ``tanh`` near 0 is larger, but what the
  network computes from these values is a weighted sum, where only the absolute error
  counts.

``error_model="numpy"``: a division by zero gives inf/NaN as in numpy (the divergence
guard catches those) instead of raising, which would also stop the loops vectorizing.
Compiled on first use and cached on disk (``cache=True``), so only the first run on a
machine pays the compilation (~11 s here); :func:`warm_up` does it up front.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Sequence

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = ["Layout", "forward", "grid_q", "sweep", "sweep_per_sample", "warm_up"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

_jit = njit(cache=True, nogil=True, error_model="numpy")


class Layout:
    """Where each layer's weights and bias live in the flat vector, as the kernels read it."""

    def __init__(self, sizes: Sequence[int]) -> None:
        widths = [int(s) for s in sizes]  # [inputs, hidden..., 1]
        #: (w_start, w_end, b_end, fan_in, fan_out) per layer
        self.slices: list[tuple[int, int, int, int, int]] = []
        offset = 0
        for fan_in, fan_out in itertools.pairwise(widths):
            w_end = offset + fan_in * fan_out
            self.slices.append((offset, w_end, w_end + fan_out, fan_in, fan_out))
            offset = w_end + fan_out
        self.numel = offset
        self.sizes: IntArray = np.array(widths, dtype=np.int64)
        self.offsets: IntArray = np.array([s[0] for s in self.slices], dtype=np.int64)
        n_hidden = len(widths) - 2
        #: names like ``torch.nn.Linear`` layers in a ``Sequential``, for checkpoints
        self.names = [f"hidden.{i}" for i in range(n_hidden)] + ["output"]

    def views(self, flat: FloatArray) -> list[tuple[FloatArray, FloatArray]]:
        """(W, b) views of ``flat``, W shaped (fan_out, fan_in)."""
        return [
            (flat[start:w_end].reshape(fan_out, fan_in), flat[w_end:b_end])
            for start, w_end, b_end, fan_in, fan_out in self.slices
        ]


@_jit
def _tanh(x: float) -> float:
    # exp-based: the same function as the grid's factored form (below), and cheaper than
    # libm's tanh. Beyond 2x = 700 it is exactly 1 anyway; the bound keeps plain Python
    # (NUMBA_DISABLE_JIT=1) from an OverflowError where compiled code gives inf.
    return 1.0 - 2.0 / (math.exp(min(2.0 * x, 700.0)) + 1.0)


@_jit
def _dense(
    w: FloatArray, o: int, fi: int, fo: int, src: FloatArray, dst: FloatArray, squash: bool
) -> None:
    """dst (fo, m) = [tanh](W src + b) for src (fi, m); the layer's weights at ``o``."""
    m = src.shape[1]
    for r in range(fo):
        row = dst[r]
        bias = w[o + fo * fi + r]
        for j in range(m):
            row[j] = bias
        for k in range(fi):
            wk = w[o + r * fi + k]
            col = src[k]
            for j in range(m):
                row[j] += wk * col[j]
        if squash:
            for j in range(m):
                row[j] = _tanh(row[j])


@_jit
def grid_q(
    states: FloatArray,
    w: FloatArray,
    sizes: IntArray,
    offsets: IntArray,
    actions: FloatArray,
    out: FloatArray,
) -> FloatArray:
    """``out[i, j] = Q(states[i], actions[j])``; states (n, sd), out (n, res)."""
    n = states.shape[0]
    res = actions.shape[0]
    sd = sizes[0] - 1
    n_layers = sizes.shape[0] - 1
    h1 = sizes[1]
    o1 = offsets[0]
    b1 = o1 + h1 * (sd + 1)
    widest = 1
    for layer in range(1, n_layers + 1):
        widest = max(widest, sizes[layer])
    g = np.empty((h1, res))  # exp(2 a_j w_k), w_k the action's weight into neuron k
    g_peak = 0.0
    for k in range(h1):
        w_a = w[o1 + k * (sd + 1) + sd]
        for j in range(res):
            x = 2.0 * actions[j] * w_a
            g_peak = max(g_peak, abs(x))
            g[k, j] = math.exp(min(x, 700.0))  # beyond, the states take the tanh path
    t = np.empty(res)  # one first-layer neuron's activations over the grid
    cur = np.empty((widest, res))
    nxt = np.empty((widest, res))
    f2 = sizes[2]
    o2 = offsets[1]
    for i in range(n):
        # The first layer's activations go straight into the second layer's sums.
        for r in range(f2):
            bias = w[o2 + f2 * h1 + r]
            for j in range(res):
                cur[r, j] = bias
        for k in range(h1):
            p = w[b1 + k]
            for s in range(sd):
                p += w[o1 + k * (sd + 1) + s] * states[i, s]
            if abs(2.0 * p) + g_peak < 700.0:
                e = math.exp(2.0 * p)
                gk = g[k]
                for j in range(res):
                    t[j] = 1.0 - 2.0 / (e * gk[j] + 1.0)
            else:
                w_a = w[o1 + k * (sd + 1) + sd]
                for j in range(res):
                    t[j] = math.tanh(p + actions[j] * w_a)
            for r in range(f2):
                wk = w[o2 + r * h1 + k]
                row = cur[r]
                for j in range(res):
                    row[j] += wk * t[j]
        for layer in range(2, n_layers):
            rows = cur[: sizes[layer]]
            for r in range(rows.shape[0]):
                for j in range(res):
                    rows[r, j] = _tanh(rows[r, j])
            fo = sizes[layer + 1]
            _dense(w, offsets[layer], sizes[layer], fo, rows, nxt[:fo], False)
            cur, nxt = nxt, cur
        for j in range(res):
            out[i, j] = cur[0, j]
    return out


@_jit
def _hidden_rows(sizes: IntArray) -> int:
    """How many activation rows the hidden layers take (the sum of their sizes)."""
    total = 0
    for layer in range(1, sizes.shape[0] - 1):
        total += sizes[layer]
    return total


@_jit
def _forward_into(
    x_t: FloatArray,
    w: FloatArray,
    sizes: IntArray,
    offsets: IntArray,
    hidden: FloatArray,
    q: FloatArray,
) -> None:
    """Q of each column of ``x_t`` (sd + 1, n) into q (1, n), the hidden layers'
    activations stacked in ``hidden`` (sum of hidden sizes, n) for backpropagation."""
    n_layers = sizes.shape[0] - 1
    src = x_t
    row = 0
    for layer in range(n_layers):
        fi = sizes[layer]
        fo = sizes[layer + 1]
        if layer == n_layers - 1:
            _dense(w, offsets[layer], fi, fo, src, q, False)
        else:
            dst = hidden[row : row + fo]
            _dense(w, offsets[layer], fi, fo, src, dst, True)
            src = dst
            row += fo


@_jit
def forward(x: FloatArray, w: FloatArray, sizes: IntArray, offsets: IntArray) -> FloatArray:
    """Q of each row ``[s..., a]`` of ``x`` (n, sd + 1), shape (n,)."""
    n = x.shape[0]
    q = np.empty((1, n))
    hidden = np.empty((_hidden_rows(sizes), n))
    _forward_into(np.ascontiguousarray(x.T), w, sizes, offsets, hidden, q)
    return q.reshape(n)


@_jit
def sweep(
    data: FloatArray,
    w: FloatArray,
    grad: FloatArray,
    sizes: IntArray,
    offsets: IntArray,
    actions: FloatArray,
    gamma: float,
    alpha: float,
) -> tuple[float, float, float]:
    """One SONQL sweep: every sample of ``data`` one gradient step toward its TD target.

    ``data`` rows are ``[s, a, r, s']``; the loss is 0.5 * mean squared TD error with
    targets ``r + gamma * max_a' Q(s', a')`` from the weights before the step; ``w`` is
    updated in place (``grad`` is scratch). Returns the loss before the step, the largest
    ``|max_a' Q(s', a')|`` and the largest ``|weight|`` after it: the divergence guard's
    inputs.
    """
    n = data.shape[0]
    sd = sizes[0] - 1
    res = actions.shape[0]
    n_layers = sizes.shape[0] - 1
    q_grid = grid_q(data[:, sd + 2 :], w, sizes, offsets, actions, np.empty((n, res)))
    target = np.empty(n)
    q_peak = 0.0
    for i in range(n):
        best = q_grid[i, 0]
        for j in range(1, res):
            best = max(best, q_grid[i, j])
        if math.isnan(best) or abs(best) > q_peak:
            q_peak = abs(best)  # NaN stays NaN and fails the guard
        target[i] = data[i, sd + 1] + gamma * best

    hidden_total = _hidden_rows(sizes)
    x_t = np.ascontiguousarray(data[:, : sd + 1].T)
    hidden = np.empty((hidden_total, n))
    delta = np.empty((1, n))
    _forward_into(x_t, w, sizes, offsets, hidden, delta)
    loss = 0.0
    for i in range(n):
        e = delta[0, i] - target[i]
        loss += e * e
        delta[0, i] = e / n  # dLoss/dQ
    loss = 0.5 * loss / n

    # Backpropagate layer by layer, from the output down: delta (fo, n) is dLoss/d(pre).
    row_end = hidden_total
    for layer in range(n_layers - 1, -1, -1):
        fi = sizes[layer]
        fo = sizes[layer + 1]
        o = offsets[layer]
        row = row_end - fi
        src = x_t if layer == 0 else hidden[row:row_end]
        for r in range(fo):
            d = delta[r]
            acc_b = 0.0
            for j in range(n):
                acc_b += d[j]
            grad[o + fo * fi + r] = acc_b
            for k in range(fi):
                col = src[k]
                acc = 0.0
                for j in range(n):
                    acc += d[j] * col[j]
                grad[o + r * fi + k] = acc
        if layer:
            below = np.zeros((fi, n))
            for r in range(fo):
                d = delta[r]
                for k in range(fi):
                    wk = w[o + r * fi + k]
                    b = below[k]
                    for j in range(n):
                        b[j] += wk * d[j]
            for k in range(fi):
                a = src[k]
                b = below[k]
                for j in range(n):
                    b[j] *= 1.0 - a[j] * a[j]
            delta = below
            row_end = row

    biggest = 0.0
    for p in range(w.shape[0]):
        w[p] -= alpha * grad[p]
        v = abs(w[p])
        if math.isnan(v) or v > biggest:
            biggest = v
    return loss, q_peak, biggest


@_jit
def sweep_per_sample(
    data: FloatArray,
    w: FloatArray,
    grad: FloatArray,
    sizes: IntArray,
    offsets: IntArray,
    actions: FloatArray,
    gamma: float,
    alpha: float,
) -> tuple[float, float, float]:
    """One SONQL sweep as the papers word it: a back-propagation step of ``alpha`` per
    sample, in the database's order, each one's target from the weights the step before it
    left (:func:`sweep` on each row). Returns the mean of the samples' losses and the
    largest ``|max_a' Q(s', a')|`` and ``|weight|``, as :func:`sweep` does."""
    n = data.shape[0]
    loss = 0.0
    q_peak = 0.0
    biggest = 0.0
    for i in range(n):
        one, q, b = sweep(data[i : i + 1], w, grad, sizes, offsets, actions, gamma, alpha)
        loss += one
        if math.isnan(q) or q > q_peak:  # NaN stays NaN and fails the guard
            q_peak = q
        if math.isnan(b) or b > biggest:
            biggest = b
    return loss / n, q_peak, biggest


@functools.cache
def warm_up() -> None:
    """Compile (or load from the disk cache) every kernel for the array layouts the
    learner passes, so no run pays it in its first steps; once per process."""
    layout = Layout([3, 2, 1])
    w = np.full(layout.numel, 0.1)
    actions = np.linspace(-1.0, 1.0, 3)
    actions.setflags(write=False)  # as SONQL's grid: numba types read-only arrays apart
    data = np.zeros((2, 6))
    grid_q(np.zeros((1, 2)), w, layout.sizes, layout.offsets, actions, np.empty((1, 3)))
    forward(np.zeros((2, 3)), w, layout.sizes, layout.offsets)
    sweep(data, w, np.empty_like(w), layout.sizes, layout.offsets, actions, 0.9, 0.1)
    sweep_per_sample(data, w, np.empty_like(w), layout.sizes, layout.offsets, actions, 0.9, 0.1)
