"""Low-level control: per-DOF velocity PIDs, an optional depth hold, thrust allocation.

The behaviors' coordinated action, rescaled to physical velocities, is the setpoint; this
layer turns it into thruster forces at the control period (0.1 s on URIS, 001 paper), as
the vehicles' own low-level velocity controllers did.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import numpy.typing as npt

from missionkit.mission.base import DOFS, Dof
from missionkit.mission.profile import PidGains, VehicleProfile

FloatArray = npt.NDArray[np.float64]

#: np.max without its Python-level wrapper (a third of its cost on 4 elements).
_amax = np.maximum.reduce
_TRANSLATIONAL: tuple[Dof, ...] = ("x", "y", "z")


def per_dof(table: Mapping[Dof, float], default: float = 0.0) -> tuple[float, float, float, float]:
    """A physics table over all four DOFs.

    A profile only has to list its controlled DOFs. A translational DOF it leaves out (sway
    on URIS) takes the value of the first listed translational one, since the hull is a
    sphere; a missing yaw entry is 0 (a sphere's ideal added inertia).
    """
    trans = [float(table[d]) for d in _TRANSLATIONAL if d in table]
    fill = trans[0] if trans else default
    return (
        float(table.get("x", fill)),
        float(table.get("y", fill)),
        float(table.get("z", fill)),
        float(table.get("yaw", default)),
    )


class ThrustAllocator:
    """Pseudo-inverse allocation with direction-preserving saturation.

    When a thruster would exceed its ``max_thrust`` the whole thrust vector is scaled down
    (not clipped per thruster), so the generalized force keeps its direction: a turn while
    surging stays the same turn, only slower. A force no thruster can produce (sway on URIS)
    is projected out by the pseudo-inverse and produces no thrust at all.
    """

    def __init__(self, profile: VehicleProfile) -> None:
        self.matrix: FloatArray = profile.allocation_matrix()
        self.pinv: FloatArray = np.asarray(np.linalg.pinv(self.matrix), dtype=np.float64)
        self.max_thrust: FloatArray = np.array([float(t.max_thrust) for t in profile.thrusters])
        # The largest pure force/moment each generalized DOF can get (0: not actuated).
        limits = profile.force_limits()
        self.dof_limit: FloatArray = np.array([limits[d] for d in DOFS], dtype=np.float64)

    def allocate_scaled(self, tau: Sequence[float] | FloatArray) -> tuple[FloatArray, float]:
        """Thrusts for ``tau`` and the scale applied to fit them (1.0: not saturated)."""
        thrusts = self.pinv @ np.asarray(tau, dtype=np.float64)
        worst = float(_amax(np.abs(thrusts) / self.max_thrust))  # NaN if any thrust is
        if worst > 1.0:
            scale = 1.0 / worst
            return thrusts * scale, scale
        return thrusts, 1.0

    def allocate(self, tau: Sequence[float] | FloatArray) -> FloatArray:
        """Thrusts (N) realizing ``tau`` = [X, Y, Z, N], each within +-max_thrust."""
        return self.allocate_scaled(tau)[0]


def _clamped(unsat: float, lim: float, error: float, period: float) -> tuple[float, float]:
    """A PID's output clamped to +-``lim``, and its integrator's increment: none while the
    output is saturated in the error's direction (clamping anti-windup)."""
    out = min(max(unsat, -lim), lim)
    saturated_same_way = (unsat > lim and error > 0.0) or (unsat < -lim and error < 0.0)
    return out, 0.0 if saturated_same_way else error * period


class VelocityController:
    """PID on one velocity DOF at the control period, with clamping anti-windup.

    The integrator does not grow while the output is saturated in the error's direction,
    and :meth:`undo_integration` takes back the last increment when the allocator had to
    scale the thrusts (saturation the DOF's own limit does not see). The derivative acts on
    the measurement, so a setpoint step gives no derivative kick.
    """

    def __init__(self, gains: PidGains, period: float, output_limit: float) -> None:
        self.kp, self.ki, self.kd = float(gains.kp), float(gains.ki), float(gains.kd)
        self.period = float(period)
        self.output_limit = float(output_limit)
        self.integral = 0.0
        self._last_increment = 0.0
        self._prev_measured: float | None = None

    def reset(self) -> None:
        self.integral = 0.0
        self._last_increment = 0.0
        self._prev_measured = None

    def update(self, setpoint: float, measured: float, feedforward: float = 0.0) -> float:
        """Output force (or moment) for this control period."""
        error = setpoint - measured
        derivative = 0.0
        if self._prev_measured is not None and self.kd > 0.0:
            derivative = -(measured - self._prev_measured) / self.period
        self._prev_measured = measured
        unsat = feedforward + self.kp * error + self.ki * self.integral + self.kd * derivative
        out, self._last_increment = _clamped(unsat, self.output_limit, error, self.period)
        self.integral += self._last_increment
        return out

    def undo_integration(self) -> None:
        """Take back this period's integrator increment (the actuators were saturated)."""
        self.integral -= self._last_increment
        self._last_increment = 0.0


class DepthController:
    """PID from depth error to a heave-velocity setpoint, clamped to the heave limit."""

    def __init__(self, gains: PidGains, period: float, max_rate: float) -> None:
        self.kp, self.ki, self.kd = float(gains.kp), float(gains.ki), float(gains.kd)
        self.period = float(period)
        self.max_rate = float(max_rate)
        self.integral = 0.0

    def reset(self) -> None:
        self.integral = 0.0

    def update(self, target_depth: float, depth: float, heave_rate: float) -> float:
        """Heave setpoint (m/s, positive down); the rate is the measured w (level vehicle)."""
        error = target_depth - depth
        unsat = self.kp * error + self.ki * self.integral - self.kd * heave_rate
        out, increment = _clamped(unsat, self.max_rate, error, self.period)
        self.integral += increment
        return out


class LowLevelControl:
    """Velocity setpoints over ``profile.dofs`` -> thrusts, once per control period.

    tau_i = feed-forward + PID_i over [X, Y, Z, N], then :class:`ThrustAllocator`. The
    feed-forward cancels the modeled damping at the setpoint (d_l s + d_q |s| s), the
    Coriolis coupling of the measured motion (-m_v v r in surge: a turning sphere side-slips)
    and, on a controlled heave, the net buoyancy (B - W): the PID only corrects the rest.
    Setpoints are clamped to ``max_velocity``. With ``hold_depth`` set, heave is held by a
    depth PID (``control.depth``) and the heave component of the setpoint is ignored; this
    needs ``z`` among the profile's DOFs. A DOF outside ``profile.dofs`` gets no force.
    """

    def __init__(self, profile: VehicleProfile, hold_depth: float | None = None) -> None:
        self.profile = profile
        self.dofs: tuple[Dof, ...] = tuple(profile.dofs)
        self.period = float(profile.control_period)
        self.allocator = ThrustAllocator(profile)
        self.hold_depth = None if hold_depth is None else float(hold_depth)
        self._index = tuple(DOFS.index(d) for d in self.dofs)
        self._max = tuple(float(profile.max_velocity[d]) for d in self.dofs)
        lin = per_dof(profile.physics.linear_damping)
        quad = per_dof(profile.physics.quadratic_damping)
        self._lin = tuple(lin[i] for i in self._index)
        self._quad = tuple(quad[i] for i in self._index)
        trim = float(profile.physics.buoyancy) - float(profile.physics.weight)
        self._trim = tuple(trim if i == 2 else 0.0 for i in self._index)
        added = per_dof(profile.physics.added_mass)
        m = float(profile.physics.mass)
        self._mu, self._mv = m + added[0], m + added[1]
        self.controllers: tuple[VelocityController, ...] = tuple(
            VelocityController(
                profile.control.velocity[d], self.period, float(self.allocator.dof_limit[i])
            )
            for d, i in zip(self.dofs, self._index, strict=True)
        )
        self.depth: DepthController | None = None
        self._heave_slot: int | None = None
        if self.hold_depth is not None:
            if "z" not in self.dofs:
                raise ValueError("hold_depth needs the heave DOF 'z' among the profile's dofs")
            if profile.control.depth is None:
                raise ValueError("hold_depth needs control.depth gains in the profile")
            self._heave_slot = self.dofs.index("z")
            self.depth = DepthController(
                profile.control.depth, self.period, float(profile.max_velocity["z"])
            )
        # Per controlled DOF, what step() needs: (slot, DOF index, PID, clamp, damping
        # feed-forward terms, heave trim).
        self._slots = tuple(
            zip(
                range(len(self.dofs)),
                self._index,
                self.controllers,
                self._max,
                self._lin,
                self._quad,
                self._trim,
                strict=True,
            )
        )
        self._tau: FloatArray | None = np.zeros(4)
        self._thrusts: FloatArray = np.zeros(len(profile.thrusters))

    @property
    def tau(self) -> FloatArray:
        """The generalized force [X, Y, Z, N] of the last step, after saturation."""
        if self._tau is None:  # worked out when asked for: the loop never needs it
            self._tau = np.asarray(self.allocator.matrix @ self._thrusts, dtype=np.float64)
        return self._tau

    def reset(self) -> None:
        for c in self.controllers:
            c.reset()
        if self.depth is not None:
            self.depth.reset()
        self._tau = np.zeros(4)

    def step(
        self,
        setpoint: Sequence[float] | FloatArray,
        measured_nu: Sequence[float] | FloatArray,
        measured_eta: Sequence[float] | FloatArray,
    ) -> FloatArray:
        """Thrusts (N) for this control period; ``setpoint`` in m/s / rad/s over ``dofs``."""
        if len(setpoint) != len(self.dofs):
            raise ValueError(f"expected {len(self.dofs)} setpoints, got {len(setpoint)}")
        sps = np.asarray(setpoint, dtype=np.float64).tolist()
        nu = np.asarray(measured_nu, dtype=np.float64).tolist()
        tau = [0.0, 0.0, 0.0, 0.0]
        u, v, r = nu[0], nu[1], nu[3]
        coriolis = (-self._mv * v * r, self._mu * u * r, 0.0, (self._mv - self._mu) * u * v)
        for slot, i, ctrl, vmax, lin, quad, trim in self._slots:
            if slot == self._heave_slot and self.depth is not None and self.hold_depth is not None:
                sp = self.depth.update(self.hold_depth, float(measured_eta[2]), nu[2])
            else:
                sp = min(max(sps[slot], -vmax), vmax)
            ff = lin * sp + quad * abs(sp) * sp + trim + coriolis[i]
            tau[i] = ctrl.update(sp, nu[i], ff)
        thrusts, scale = self.allocator.allocate_scaled(tau)
        if scale < 1.0:
            for ctrl in self.controllers:
                ctrl.undo_integration()
        self._thrusts, self._tau = thrusts, None
        return thrusts
