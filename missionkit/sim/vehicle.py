"""4-DOF (surge, sway, heave, yaw) rigid-body model of a spherical vehicle, Fossen style.

    M nu_dot + C(nu) nu + D(nu_r) nu_r + g(eta) = tau,    eta_dot = J(psi) nu

``eta = [x, y, z, psi]`` in the tank frame (z down, psi from +x toward +y), ``nu = [u, v, w,
r]`` in the body frame (x forward, y right, z down). Roll and pitch are not modeled: URIS and
ODIN are stable in both (001 paper), so the vehicle stays level and body heave is tank heave.

Integration is semi-implicit (symplectic) Euler at ``profile.physics.dt``: the velocity is
advanced with the forces of the current state, then the pose with the new velocity. It costs
one force evaluation per step where RK4 costs four (speed is the point: a mission runs
hundreds of times faster than real time), and it is stable and accurate enough here: the
fastest damping time constant is ~20 dt for both built-in vehicles (dt * d/m < 0.05), the
explicit velocity update's O(dt^2) energy error from the skew Coriolis term is far smaller
than what damping removes, and the thrust is held over each call anyway (the low-level
controller's zero-order hold), so RK4's higher order would buy little. The steps of one
call run in one loop compiled with numba (:func:`_euler_steps`): in plain Python they were
the largest part of the physics' cost; :meth:`Vehicle.dynamics` is the same model, readable,
and the tests hold the loop to it.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from numba import njit

from missionkit.mission.base import DOFS, wrap_angle
from missionkit.mission.models import VehicleStart
from missionkit.mission.profile import VehicleProfile
from missionkit.sim.control import per_dof
from missionkit.sim.world import CONTACT_TOLERANCE, TankGeometry

FloatArray = npt.NDArray[np.float64]

#: Index of each DOF in eta/nu/tau (x/u/X, y/v/Y, z/w/Z, yaw/r/N).
DOF_INDEX: dict[str, int] = {d: i for i, d in enumerate(DOFS)}


@dataclass(frozen=True)
class StepInfo:
    """What happened at the tank boundaries during one :meth:`Vehicle.step` call."""

    collisions: int
    """Contact episodes that began during this call (0 or 1 in practice)."""
    in_contact: bool
    """Whether the hull touches a boundary at the end of the call."""
    boundary: str | None
    """The boundary touched last in this call ("wall", "floor", "surface"), or None."""


#: What a step away from every boundary returns (immutable, so one instance serves all).
_NO_CONTACT = StepInfo(0, False, None)


class SimulationDiverged(ArithmeticError):
    """The vehicle's state stopped being finite: its physics are too stiff for their step
    (validation catches the damping's case; this is the guard for the rest)."""


#: What :func:`_euler_steps` gets without a tank: no contact test.
_NO_TANK = np.zeros(7)


@njit(cache=True, nogil=True)
def _euler_steps(
    eta: FloatArray,
    nu: FloatArray,
    fx: float,
    fy: float,
    fz: float,
    fn: float,
    cx: float,
    cy: float,
    cz: float,
    p: FloatArray,
    near: FloatArray,
    n: int,
    h: float,
) -> tuple[int, bool]:
    """Up to ``n`` semi-implicit Euler steps of the model on ``eta`` and ``nu`` (in place)
    with the generalized force held (``fz`` net of the restoring term) and the water moving
    at (cx, cy, cz) in the tank frame; ``p`` holds [m_u, m_v, 1/m_u, 1/m_v, 1/m_w, 1/m_r,
    m_v - m_u, linear damping (4), quadratic damping (4)].

    Returns (steps taken, stopped): with a tank (``near[0]``) it stops after a step that
    ends within the contact tolerance of a boundary, for :meth:`Vehicle.step` to keep the
    hull in the tank (rare: a call mostly takes all ``n`` steps in one go).
    """
    x, y, z, psi = eta[0], eta[1], eta[2], eta[3]
    u, v, w, r = nu[0], nu[1], nu[2], nu[3]
    mu, mv, imu, imv, imw, imr, dmuv = p[0], p[1], p[2], p[3], p[4], p[5], p[6]
    dlu, dlv, dlw, dlr = p[7], p[8], p[9], p[10]
    dqu, dqv, dqw, dqr = p[11], p[12], p[13], p[14]
    has_current = cx != 0.0 or cy != 0.0 or cz != 0.0
    check = near[0] != 0.0
    cylinder = near[1] != 0.0
    near_a, near_b, near_r2, z_lo, z_hi = near[2], near[3], near[4], near[5], near[6]
    k = 0
    stopped = False
    while k < n:
        c = math.cos(psi)
        s = math.sin(psi)
        if has_current:
            ur = u - (cx * c + cy * s)
            vr = v - (cy * c - cx * s)
            wr = w - cz
        else:
            ur, vr, wr = u, v, w
        du = (fx + mv * v * r - (dlu + dqu * abs(ur)) * ur) * imu
        dv = (fy - mu * u * r - (dlv + dqv * abs(vr)) * vr) * imv
        dw = (fz - (dlw + dqw * abs(wr)) * wr) * imw
        dr = (fn - dmuv * u * v - (dlr + dqr * abs(r)) * r) * imr
        u += h * du
        v += h * dv
        w += h * dw
        r += h * dr
        x += h * (u * c - v * s)
        y += h * (u * s + v * c)
        z += h * w
        psi += h * r
        k += 1
        if check:
            inside = x * x + y * y <= near_r2 if cylinder else abs(x) <= near_a and abs(y) <= near_b
            if not inside or z < z_lo or z > z_hi:
                stopped = True
                break
    eta[0], eta[1], eta[2], eta[3] = x, y, z, psi
    nu[0], nu[1], nu[2], nu[3] = u, v, w, r
    return k, stopped


@functools.cache
def warm_up() -> None:
    """Compile (or load from numba's disk cache) :func:`_euler_steps`; once per process."""
    _euler_steps(np.zeros(4), np.zeros(4), *(0.0,) * 7, np.ones(15), _NO_TANK, 0, 0.1)


class Vehicle:
    """The simulated vehicle: its state, its equations of motion and their integration."""

    def __init__(self, profile: VehicleProfile, start: VehicleStart) -> None:
        ph = profile.physics
        self.profile = profile
        self.hull_radius: float = 0.5 * float(profile.geometry.diameter)
        self.dt: float = float(ph.dt)
        added = per_dof(ph.added_mass)
        rigid = (float(ph.mass),) * 3 + (float(ph.inertia_z),)
        self.mass_diag: tuple[float, float, float, float] = (
            rigid[0] + added[0],
            rigid[1] + added[1],
            rigid[2] + added[2],
            rigid[3] + added[3],
        )
        self.M: FloatArray = np.diag(self.mass_diag)
        self.linear_damping: tuple[float, ...] = per_dof(ph.linear_damping)
        self.quadratic_damping: tuple[float, ...] = per_dof(ph.quadratic_damping)
        # Fossen's heave restoring term g_z = -(W - B) (level vehicle); it sits on the
        # left-hand side, so B > W accelerates the vehicle up (toward negative z).
        self.restoring_z: float = float(ph.buoyancy) - float(ph.weight)
        self.allocation: FloatArray = profile.allocation_matrix()
        self.max_thrust: FloatArray = np.array([float(t.max_thrust) for t in profile.thrusters])
        limits = set(self.max_thrust.tolist())
        self._uniform_max_thrust = limits.pop() if len(limits) == 1 else None
        self._near_for: TankGeometry | None = None
        self._near: FloatArray = _NO_TANK
        mu, mv, mw, mr = self.mass_diag
        #: the model's constants as :func:`_euler_steps` reads them
        inverse = [1.0 / mu, 1.0 / mv, 1.0 / mw, 1.0 / mr]
        self._params: FloatArray = np.array(
            [mu, mv, *inverse, mv - mu, *self.linear_damping, *self.quadratic_damping]
        )
        self.eta: FloatArray = np.array(
            [*map(float, start.position), math.radians(float(start.yaw_deg))]
        )
        self.nu: FloatArray = np.zeros(4)
        warm_up()  # before any run's clock starts
        self.time: float = 0.0
        self.collisions: int = 0
        self.in_contact: bool = False

    # ------------------------------------------------------------------ model

    def dynamics(
        self,
        eta: Sequence[float] | FloatArray,
        nu: Sequence[float] | FloatArray,
        tau: Sequence[float] | FloatArray,
        current: Sequence[float] | FloatArray = (0.0, 0.0, 0.0),
    ) -> FloatArray:
        """nu_dot from M nu_dot = tau - C(nu) nu - D(nu_r) nu_r - g(eta).

        C is the Coriolis/centripetal matrix of the diagonal M (rigid body plus added mass),
        skew-symmetric so it does no work: C(nu) nu = [-m_v v r, m_u u r, 0, (m_v - m_u) u v].
        Damping acts on the velocity relative to the water, nu_r = nu - R(psi)^T v_current.
        """
        psi = float(eta[3])
        u, v, w, r = (float(a) for a in nu)
        c, s = math.cos(psi), math.sin(psi)
        cx, cy, cz = (float(a) for a in current)
        rel = (u - (cx * c + cy * s), v - (cy * c - cx * s), w - cz, r)
        mu, mv = self.mass_diag[0], self.mass_diag[1]
        coriolis = (-mv * v * r, mu * u * r, 0.0, (mv - mu) * u * v)
        restoring = (0.0, 0.0, self.restoring_z, 0.0)
        m = self.mass_diag
        out = np.empty(4)
        for i in range(4):
            damping = (self.linear_damping[i] + self.quadratic_damping[i] * abs(rel[i])) * rel[i]
            out[i] = (float(tau[i]) - coriolis[i] - damping - restoring[i]) / m[i]
        return out

    def kinetic_energy(self, nu: Sequence[float] | FloatArray | None = None) -> float:
        """0.5 nu^T M nu (J), of the vehicle's own state by default."""
        n = self.nu if nu is None else nu
        return 0.5 * sum(mi * float(ni) ** 2 for mi, ni in zip(self.mass_diag, n, strict=True))

    def generalized_force(self, thrusts: Sequence[float] | FloatArray) -> FloatArray:
        """tau = B T over [X, Y, Z, N], with each thrust held to its physical maximum.

        Thrusts already within their limits (the allocator's output but for rounding) skip
        the clip, which would return them as they are.
        """
        t = np.asarray(thrusts, dtype=np.float64)
        limit, values = self._uniform_max_thrust, t.tolist()
        # min/max give NaN or the extreme of the others: a NaN thrust takes the clip path.
        if limit is None or not (-limit <= min(values) and max(values) <= limit):
            t = np.clip(t, -self.max_thrust, self.max_thrust)
        return np.asarray(self.allocation @ t, dtype=np.float64)

    def _near_limits(self, tank: TankGeometry) -> FloatArray:
        """[1 (a tank), cylinder, near_a, near_b, near_r2, z_lo, z_hi]: :func:`_euler_steps`'s
        contact test, worked out once per tank."""
        if self._near_for is not tank:
            a, b, zmin, zmax = tank.limits(self.hull_radius)
            tol = CONTACT_TOLERANCE
            cylinder = 1.0 if tank.shape == "cylinder" else 0.0
            self._near = np.array(
                [1.0, cylinder, a - tol, b - tol, (a - tol) ** 2, zmin + tol, zmax - tol]
            )
            self._near_for = tank
        return self._near

    # ------------------------------------------------------------------ integration

    def step(
        self,
        thrusts: Sequence[float] | FloatArray,
        duration: float,
        tank: TankGeometry | None = None,
        current: Sequence[float] | FloatArray = (0.0, 0.0, 0.0),
    ) -> StepInfo:
        """Advance ``duration`` seconds (one control period) with the thrusts held.

        Each thrust is limited to its thruster's ``max_thrust`` (the physical limit; the
        allocator's output is already within it). After every physics step the hull is kept
        in the tank: placed on the boundary it would cross, its velocity into it zeroed. A
        collision is counted when a contact episode begins, not for each step in contact.
        """
        if len(thrusts) != self.max_thrust.shape[0]:
            raise ValueError(f"expected {self.max_thrust.shape[0]} thrusts, got {len(thrusts)}")
        fx, fy, fz, fn = self.generalized_force(thrusts).tolist()
        force = (fx, fy, fz - self.restoring_z, fn)
        cx, cy, cz = map(float, current)
        flow = (cx, cy, cz)
        n = max(1, round(duration / self.dt))
        h = duration / n
        near = _NO_TANK if tank is None else self._near_limits(tank)
        eta, nu = self.eta, self.nu
        in_contact = self.in_contact
        new_collisions = 0
        boundary: str | None = None
        done = 0
        while done < n:
            k, stopped = _euler_steps(eta, nu, *force, *flow, self._params, near, n - done, h)
            done += k
            # Each substep moves the pose by the new velocity: a velocity that is no longer
            # finite makes the pose so within the same substep, so the pose alone tells.
            if not math.isfinite(sum(eta.tolist())):
                raise SimulationDiverged(
                    f"the vehicle's state is no longer finite at t = {self.time + done * h:.6g} s "
                    f"(pose {eta.tolist()}, velocity {nu.tolist()}): its physics are too stiff "
                    f"for the physics step dt = {self.dt:g} s"
                )
            if tank is None:
                continue
            if k > 1 or not stopped:
                in_contact = False  # the steps before the last ended away from every boundary
            if not stopped:
                continue
            # The last step ended within the contact tolerance of a boundary: keep the hull
            # in the tank, its velocity into the boundary zeroed.
            x, y, z, psi = eta.tolist()
            u, v, w, _ = nu.tolist()
            c, s = math.cos(psi), math.sin(psi)
            x, y, z, vx, vy, w, touched = tank.contain_xyz(
                x, y, z, u * c - v * s, u * s + v * c, w, self.hull_radius
            )
            eta[0], eta[1], eta[2] = x, y, z
            nu[0], nu[1], nu[2] = vx * c + vy * s, vy * c - vx * s, w
            if touched is None:
                in_contact = False
            else:
                boundary = touched
                if not in_contact:
                    new_collisions += 1
                in_contact = True

        eta[3] = wrap_angle(float(eta[3]))
        self.time += n * h
        self.collisions += new_collisions
        self.in_contact = in_contact if tank is not None else False
        if not (new_collisions or self.in_contact or boundary):
            return _NO_CONTACT
        return StepInfo(new_collisions, self.in_contact, boundary)

    @property
    def position(self) -> FloatArray:
        """[x, y, z] in the tank frame (a copy)."""
        return self.eta[:3].copy()

    def velocity_tank(self) -> FloatArray:
        """[x_dot, y_dot, z_dot] in the tank frame."""
        c, s = math.cos(float(self.eta[3])), math.sin(float(self.eta[3]))
        u, v, w = float(self.nu[0]), float(self.nu[1]), float(self.nu[2])
        return np.array([u * c - v * s, u * s + v * c, w])
