"""The SONQL learning-sample database (density replacement, capped, oldest out).

numpy and numba, never torch. Samples live in one preallocated
``(capacity, 2 * state_dim + 2)`` float64 matrix whose columns are
``[s..., a, r, s_next...]``, kept oldest first: the ``(s, a, r)`` part the replacement
rule measures is then one contiguous column block, and a learning sweep can take the
whole database with a single copy. Not thread-safe by itself: :class:`SONQL` guards it
with its lock. The replacement rule is one compiled loop (:func:`_insert`): in numpy it
took ~10 array calls per sample, a tenth of a URIS behavior step.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from missionkit.mission.base import is_integer, is_real

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

__all__ = ["SampleDatabase"]


def finite_vector(name: str, value: ArrayLike, size: int) -> FloatArray:
    """Return ``value`` as a float64 vector of ``size`` elements, or raise ValueError."""
    if value is None:  # numpy would make it one NaN
        raise ValueError(f"{name} must be numeric, got None")
    try:
        arr = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric, got {value!r}") from exc
    if arr.size != size:
        raise ValueError(f"{name} must have {size} element(s), got {arr.size}")
    if not all(map(math.isfinite, arr.tolist())):  # a few values: cheaper than np.isfinite
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    return arr


@njit(cache=True, nogil=True)
def _insert(
    data: FloatArray, seq: IntArray, n: int, row: FloatArray, key: int, density2: float, number: int
) -> tuple[int, int, int]:
    """Drop the rows within ``sqrt(density2)`` of ``row`` in its first ``key`` columns
    (keeping the order of the rest), drop the oldest if still full, append ``row``.
    Returns (new length, rows dropped by density, rows dropped because full)."""
    # Element by element: row assignments would compile numba's broadcasting (seconds).
    width = data.shape[1]
    removed = 0
    if density2 > 0.0:
        kept = 0
        for i in range(n):
            d2 = 0.0
            for c in range(key):
                diff = data[i, c] - row[c]
                d2 += diff * diff
            if d2 >= density2:
                if kept != i:
                    for c in range(width):
                        data[kept, c] = data[i, c]
                    seq[kept] = seq[i]
                kept += 1
        removed = n - kept
        n = kept
    evicted = 0
    if n == data.shape[0]:
        for i in range(n - 1):
            for c in range(width):
                data[i, c] = data[i + 1, c]
            seq[i] = seq[i + 1]
        n -= 1
        evicted = 1
    for c in range(width):
        data[n, c] = row[c]
    seq[n] = number
    return n + 1, removed, evicted


def _finite_scalar(name: str, value: Any) -> float:
    """Return ``value`` as a finite float, or raise ValueError."""
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number, got {value!r}") from exc
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite, got {x}")
    return x


class SampleDatabase:
    """The most recent, representative learning samples ``(s, a, r, s_next)``.

    A new sample first removes every stored sample closer than ``density`` to it in
    ``(s, a, r)`` space (Euclidean), then is appended; if the database is still full the
    oldest sample goes. ``density=0`` disables replacement (a plain FIFO).
    """

    def __init__(self, state_dim: int, capacity: int, density: float) -> None:
        for name, value in (("state_dim", state_dim), ("capacity", capacity)):
            if not is_integer(value):  # 2.7 was cut to 2 without a word
                raise TypeError(f"{name} must be an integer, got {value!r}")
        if not is_real(density):
            raise TypeError(f"density must be a number, got {density!r}")
        if state_dim < 1:
            raise ValueError(f"state_dim must be >= 1, got {state_dim}")
        if capacity < 1:
            raise ValueError(f"capacity must be >= 1, got {capacity}")
        if not np.isfinite(density) or density < 0:
            raise ValueError(f"density must be finite and >= 0, got {density}")
        self.state_dim = int(state_dim)
        self.capacity = int(capacity)
        self.density = float(density)
        self._density2 = self.density * self.density
        self._width = 2 * self.state_dim + 2
        self._key = self.state_dim + 2  # columns of (s, a, r)
        self._data: FloatArray = np.zeros((self.capacity, self._width), dtype=np.float64)
        self._seq: IntArray = np.zeros(self.capacity, dtype=np.int64)
        self._n = 0
        #: samples ever added (the next sample's sequence number)
        self.added = 0
        #: samples removed by the density rule
        self.replaced = 0
        #: samples dropped because the database was full (oldest out)
        self.evicted = 0

    def __len__(self) -> int:
        return self._n

    def __repr__(self) -> str:
        return (
            f"SampleDatabase(len={self._n}, capacity={self.capacity}, "
            f"density={self.density}, state_dim={self.state_dim})"
        )

    def add(self, s: ArrayLike, a: float, r: float, s_next: ArrayLike) -> int:
        """Insert one sample; return how many stored samples it replaced (density rule).

        Raises ValueError on a wrong shape or a non-finite value, before changing anything.
        """
        return self.insert_row(self.make_row(s, a, r, s_next))

    def make_row(self, s: ArrayLike, a: float, r: float, s_next: ArrayLike) -> FloatArray:
        """Validate one sample into a row ``[s..., a, r, s_next...]`` (ValueError if bad).

        Split from :meth:`insert_row` so a caller can validate outside its lock.
        """
        sd = self.state_dim
        row = np.empty(self._width, dtype=np.float64)
        row[:sd] = finite_vector("state", s, sd)
        row[sd] = _finite_scalar("action", a)
        row[sd + 1] = _finite_scalar("reward", r)
        row[sd + 2 :] = finite_vector("next state", s_next, sd)
        return row

    def insert_row(self, row: FloatArray) -> int:
        """Apply the replacement rule and append a row from :meth:`make_row`."""
        self._n, removed, evicted = _insert(
            self._data, self._seq, self._n, row, self._key, self._density2, self.added
        )
        self.added += 1
        self.replaced += removed
        self.evicted += evicted
        return removed

    def clear(self) -> None:
        """Forget every sample (the counters keep counting)."""
        self._n = 0

    # Views onto the stored samples, oldest first. They are views: copy before keeping.
    @property
    def matrix(self) -> FloatArray:
        """All samples as rows ``[s..., a, r, s_next...]`` (a view)."""
        return self._data[: self._n]

    @property
    def states(self) -> FloatArray:
        return self._data[: self._n, : self.state_dim]

    @property
    def actions(self) -> FloatArray:
        return self._data[: self._n, self.state_dim]

    @property
    def rewards(self) -> FloatArray:
        return self._data[: self._n, self.state_dim + 1]

    @property
    def next_states(self) -> FloatArray:
        return self._data[: self._n, self.state_dim + 2 :]

    @property
    def sequence(self) -> IntArray:
        """Each stored sample's insertion number (0 = first sample ever added)."""
        return self._seq[: self._n]

    def snapshot(self) -> FloatArray:
        """A copy of :attr:`matrix`: what a learning sweep trains on, taken under a lock."""
        return self._data[: self._n].copy()

    # Persistence: plain numpy arrays and ints, so checkpoints can store them safely.
    def state_dict(self) -> dict[str, Any]:
        """Everything needed to rebuild this database exactly."""
        return {
            "state_dim": self.state_dim,
            "capacity": self.capacity,
            "density": self.density,
            "data": self._data[: self._n].copy(),
            "seq": self._seq[: self._n].copy(),
            "added": self.added,
            "replaced": self.replaced,
            "evicted": self.evicted,
        }

    @classmethod
    def from_state_dict(cls, state: Mapping[str, Any]) -> SampleDatabase:
        """Inverse of :meth:`state_dict` (arrays may be numpy arrays or tensors)."""
        db = cls(int(state["state_dim"]), int(state["capacity"]), float(state["density"]))
        data = np.asarray(state["data"], dtype=np.float64).reshape(-1, db._width)
        seq = np.asarray(state["seq"], dtype=np.int64).reshape(-1)
        n = data.shape[0]
        if n > db.capacity or seq.shape[0] != n:
            raise ValueError("database state is inconsistent with its capacity")
        if not np.isfinite(data).all():
            raise ValueError("database state holds non-finite values")
        db._data[:n] = data
        db._seq[:n] = seq
        db._n = n
        db.added = int(state["added"])
        db.replaced = int(state["replaced"])
        db.evicted = int(state["evicted"])
        return db


@functools.cache
def warm_up() -> None:
    """Compile (or load from the disk cache) the replacement rule, so no run pays it;
    once per process."""
    SampleDatabase(1, 1, 0.1).add([0.0], 0.0, 0.0, [0.0])
