"""Whether a vehicle's sampled low-level control loops are stable, in pure Python.

The profile check asks it of each velocity PID and of the depth hold cascaded on the heave
loop (``VehicleProfile.problems``), so ``validate`` needs neither numpy nor a simulation.
Each loop is linearized about rest: a DOF of mass (or inertia) M and linear damping d,
driven by a force held over one control period (as the controllers hold theirs), moves as
``v' = a v + b u``, worked out as the simulator integrates it (:class:`Plant`). The
controllers are those of ``missionkit.sim.control``: the derivative on the measurement, the
integral of the past errors, the damping feed-forward of the setpoint. The loop is stable
when every pole of its state-transition matrix lies inside the unit circle (the Schur-Cohn
test on its characteristic polynomial). Saturation is left out: it only bounds the swing of
a loop that is already unstable, which is what is checked.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

Matrix = list[list[float]]


class _PidLike(Protocol):
    @property
    def kp(self) -> float: ...
    @property
    def ki(self) -> float: ...
    @property
    def kd(self) -> float: ...


@dataclass(frozen=True)
class Gains:
    kp: float
    ki: float = 0.0
    kd: float = 0.0

    @classmethod
    def of(cls, pid: _PidLike) -> Gains:
        """The gains of a profile's ``PidGains`` (anything with kp, ki and kd)."""
        return cls(float(pid.kp), float(pid.ki), float(pid.kd))

    def scaled(self, s: float) -> Gains:
        return Gains(self.kp * s, self.ki * s, self.kd * s)

    def with_kp(self, kp: float) -> Gains:
        return Gains(kp, self.ki, self.kd)


@dataclass(frozen=True)
class Plant:
    """One DOF about rest, sampled at the control period as the simulator integrates it:
    ``n = round(period / dt)`` semi-implicit Euler steps of h = period / n, the velocity
    first (``v += h (u - d v) / M``), then the position with the new velocity. The pose's
    half-step lead matters to the depth hold, which goes unstable at ~1 rad a period: the
    continuous model's exact solution puts URIS's bound at 24.5 times its depth gains, the
    simulated vehicle (and this model) at 27.2."""

    mass: float  # mass or inertia, added mass included
    damping: float  # linear damping
    period: float  # control period
    dt: float  # physics step

    @property
    def steps(self) -> int:
        return max(1, round(self.period / self.dt))

    @property
    def keep(self) -> float:
        """q: what one physics step keeps of the velocity, unforced."""
        return 1.0 - self.period / self.steps * self.damping / self.mass

    @property
    def decay(self) -> float:
        """a: what one control period keeps of the velocity, unforced (exp(-T d / M) as dt
        goes to 0)."""
        return self.keep**self.steps

    @property
    def gain(self) -> float:
        """b: the velocity one period of unit force adds."""
        if self.damping > 0:
            return (1.0 - self.decay) / self.damping
        return self.period / self.mass

    @property
    def travel(self) -> tuple[float, float]:
        """(c1, c2): the distance one period covers is c1 v + c2 u."""
        t, n, m, d = self.period, self.steps, self.mass, self.damping
        h = t / n
        if d > 0:
            q = self.keep
            c1 = h * q * (1.0 - self.decay) / (1.0 - q)  # h * sum of q^k, k = 1..n
            return c1, (t - c1) / d
        return t, h * h * n * (n + 1) / (2.0 * m)


def velocity_loop(plant: Plant, pid: Gains) -> Matrix:
    """The velocity PID's closed loop; state [v, v_prev, integral] (setpoint 0)."""
    a, b, t = plant.decay, plant.gain, plant.period
    u = [-pid.kp - pid.kd / t, pid.kd / t, pid.ki]
    return [
        [a + b * u[0], b * u[1], b * u[2]],
        [1.0, 0.0, 0.0],
        [-t, 0.0, 1.0],
    ]


def depth_loop(plant: Plant, pid: Gains, depth: Gains) -> Matrix:
    """The depth PID cascaded on the heave-velocity PID; state [w, w_prev, integral,
    depth, depth integral] (target depth 0). The heave setpoint is the depth PID's output,
    and the heave force carries its damping feed-forward."""
    a, b, t = plant.decay, plant.gain, plant.period
    c1, c2 = plant.travel
    setpoint = [-depth.kd, 0.0, 0.0, -depth.kp, depth.ki]
    # u = d sp (feed-forward) + kp (sp - w) + ki I - kd (w - w_prev) / T
    own = [-pid.kp - pid.kd / t, pid.kd / t, pid.ki, 0.0, 0.0]
    u = [(plant.damping + pid.kp) * s + o for s, o in zip(setpoint, own, strict=True)]
    w_next = [b * c for c in u]
    w_next[0] += a
    integral = [t * s for s in setpoint]
    integral[0] -= t
    integral[2] += 1.0
    z_next = [c2 * c for c in u]
    z_next[0] += c1
    z_next[3] += 1.0
    return [
        w_next,
        [1.0, 0.0, 0.0, 0.0, 0.0],
        integral,
        z_next,
        [0.0, 0.0, 0.0, -t, 1.0],
    ]


def characteristic(matrix: Matrix) -> list[float]:
    """The characteristic polynomial's coefficients, highest power first (Faddeev-LeVerrier)."""
    n = len(matrix)
    coeffs = [1.0]
    m = [[0.0] * n for _ in range(n)]
    for k in range(1, n + 1):
        am = [[sum(matrix[i][j] * m[j][c] for j in range(n)) for c in range(n)] for i in range(n)]
        m = [[am[i][c] + (coeffs[-1] if i == c else 0.0) for c in range(n)] for i in range(n)]
        trace = sum(matrix[i][j] * m[j][i] for i in range(n) for j in range(n))
        coeffs.append(-trace / k)
    return coeffs


def schur_stable(coeffs: Sequence[float]) -> bool:
    """Every root of the polynomial strictly inside the unit circle (Schur-Cohn step-down:
    each reflection coefficient below 1 in magnitude)."""
    p = [float(c) for c in coeffs]
    while len(p) > 1:
        if p[0] <= 0.0 or not all(map(math.isfinite, p)):
            return False
        k = p[-1] / p[0]
        if abs(k) >= 1.0:
            return False
        n = len(p) - 1
        p = [p[i] - k * p[n - i] for i in range(n)]
    return True


def stable(matrix: Matrix) -> bool:
    """Every pole of the loop ``x' = matrix x`` inside the unit circle. A state nothing
    else reads (the integral of a controller whose ki is 0, say) is left out: its pole is
    memory the loop never feeds back, not a mode of it."""
    n = len(matrix)
    keep = [j for j in range(n) if any(matrix[i][j] != 0.0 for i in range(n) if i != j)]
    reduced = [[matrix[i][j] for j in keep] for i in keep]
    return schur_stable(characteristic(reduced)) if reduced else True


def largest_stable_scale(make: Callable[[float], Matrix], tolerance: float = 1e-6) -> float:
    """The largest s in (0, 1] at which the loop ``make(s)`` is stable, found walking down
    from 1 by halves and bisecting back; 0 if no s down to 1e-6 is."""
    if stable(make(1.0)):
        return 1.0
    hi, lo = 1.0, 0.5
    while not stable(make(lo)):
        hi, lo = lo, lo / 2
        if lo < 1e-6:
            return 0.0
    while (hi - lo) / hi > tolerance:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(make(mid)) else (lo, mid)
    return lo
