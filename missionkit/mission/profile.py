"""Vehicle profile model: what a vehicle is (geometry, DOFs, sensors, thrusters, physics).

A profile is data, not code: the built-in ``uris`` and ``odin`` profiles are YAML files in
``missionkit/profiles/`` validated by this model, and a user's own vehicle is a file of the
same shape named by path from the mission.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Literal

from pydantic import Field, field_validator

from missionkit.mission import stability as st
from missionkit.mission.base import (
    DOF_NAMES,
    DOFS,
    Dof,
    NonNegFloat,
    PosFloat,
    Problem,
    StrictModel,
    Vec3,
)

if TYPE_CHECKING:
    import numpy as np
    import numpy.typing as npt

#: Standard gravity (m/s^2), as in the shipped profiles' W = m g; a weight more than
#: WEIGHT_TOLERANCE (relative) from mass x g is warned of.
GRAVITY = 9.81
WEIGHT_TOLERANCE = 0.01

#: The variables each sensor provides; sonql states, reward regions and conditions name them.
CAMERA_VARIABLES: tuple[str, ...] = ("f_x", "f_y", "f_z", "df_x", "df_y", "df_z", "target_seen")
#: What the camera reads of the target: nothing while it is out of view (the readings are
#: then 0 by convention, which a learner must not take for a state).
TARGET_VARIABLES: frozenset[str] = frozenset(CAMERA_VARIABLES) - {"target_seen"}
POSITIONING_VARIABLES: tuple[str, ...] = (
    "x",
    "y",
    "z",
    "yaw",
    "u",
    "v",
    "w",
    "r",
    "wall_distance",
)


class Geometry(StrictModel):
    """The hull: a sphere for URIS and ODIN."""

    shape: Literal["sphere"] = "sphere"
    diameter: PosFloat = Field(description="Hull diameter (m).")


def camera_eye(
    offset: Sequence[float], x: float, y: float, z: float, c: float, s: float
) -> tuple[float, float, float]:
    """Where a camera mounted at ``offset`` (body frame) is, for the vehicle at (x, y, z)
    heading with cosine ``c`` and sine ``s``: one formula for the simulated camera and the
    mission check of what it sees from the start."""
    ox, oy, oz = offset
    return x + ox * c - oy * s, y + ox * s + oy * c, z + oz


class CameraSpec(StrictModel):
    """Forward-looking camera with a target detector (color segmentation in the papers).

    ``f_x`` codes the target's range: ``f_x = (range - range_ref) / range_scale`` clipped to
    [-1, 1], so ``f_x = 0`` at ``range_ref`` and positive when the target is farther away.
    ``f_y`` / ``f_z`` are its horizontal / vertical image positions in [-1, 1].
    """

    fov_h_deg: PosFloat = Field(le=180, description="Horizontal field of view (deg).")
    fov_v_deg: PosFloat = Field(le=180, description="Vertical field of view (deg).")
    min_range: NonNegFloat = Field(0.1, description="Closest detectable target (m).")
    max_range: PosFloat = Field(description="Farthest detectable target (m).")
    range_ref: PosFloat = Field(description="Range coded as f_x = 0 (m).")
    range_scale: PosFloat = Field(description="Range change per unit of f_x (m).")
    pixel_noise: NonNegFloat = Field(0.0, description="Std of noise on f_x, f_y, f_z.")
    dropout: float = Field(0.0, ge=0, lt=1, description="Probability a frame misses the target.")
    offset: Vec3 = Field([0.0, 0.0, 0.0], description="Camera position in body frame (m).")


class PositioningSpec(StrictModel):
    """Vision-based positioning from the tank's coded floor pattern (001 paper, Fig. 8)."""

    position_noise: NonNegFloat = Field(0.0, description="Std of position noise (m).")
    yaw_noise: NonNegFloat = Field(0.0, description="Std of heading noise (rad).")
    velocity_noise: NonNegFloat = Field(0.0, description="Std of velocity noise (m/s, rad/s).")


class Sensors(StrictModel):
    camera: CameraSpec | None = None
    positioning: PositioningSpec | None = None

    def variables(self) -> tuple[str, ...]:
        """Names of every variable these sensors provide."""
        out: tuple[str, ...] = ()
        if self.camera is not None:
            out += CAMERA_VARIABLES
        if self.positioning is not None:
            out += POSITIONING_VARIABLES
        return out


class Thruster(StrictModel):
    name: str
    position: Vec3 = Field(description="Thruster position in body frame (m).")
    direction: Vec3 = Field(description="Thrust direction in body frame (normalized on use).")
    max_thrust: PosFloat = Field(description="Maximum thrust, either direction (N).")

    @field_validator("direction")
    @classmethod
    def _nonzero_direction(cls, v: list[float]) -> list[float]:
        if sum(c * c for c in v) == 0.0:
            raise ValueError("must not be the zero vector")
        return v

    def generalized_force(self) -> tuple[float, float, float, float]:
        """[X, Y, Z, N] per newton of thrust: the unit direction ``d`` and the yaw moment
        ``(p x d)_z = p_x d_y - p_y d_x``."""
        norm = math.sqrt(sum(c * c for c in self.direction))
        dx, dy, dz = (c / norm for c in self.direction)
        px, py = self.position[0], self.position[1]
        return dx, dy, dz, px * dy - py * dx


class Physics(StrictModel):
    """Fossen-style parameters over the controlled DOFs (no paper gives them: assumptions)."""

    mass: PosFloat = Field(description="Rigid-body mass (kg).")
    inertia_z: PosFloat = Field(description="Rigid-body yaw inertia (kg m^2).")
    added_mass: dict[Dof, NonNegFloat] = Field(description="Added mass/inertia per DOF.")
    linear_damping: dict[Dof, NonNegFloat] = Field(description="Linear damping per DOF.")
    quadratic_damping: dict[Dof, NonNegFloat] = Field(description="Quadratic damping per DOF.")
    weight: PosFloat = Field(description="Weight W = m g (N).")
    buoyancy: PosFloat = Field(description="Buoyancy B (N); B > W floats the vehicle up.")
    dt: float = Field(
        0.01, ge=1e-6, allow_inf_nan=False, description="Physics integration step (s)."
    )


class PidGains(StrictModel):
    kp: NonNegFloat
    ki: NonNegFloat = 0.0
    kd: NonNegFloat = 0.0


class ControlSpec(StrictModel):
    """Low-level velocity controllers, one per controlled DOF, plus an optional depth hold."""

    velocity: dict[Dof, PidGains] = Field(description="Velocity PID per controlled DOF.")
    depth: PidGains | None = Field(None, description="Depth-hold PID (depth error -> heave).")


class VehicleProfile(StrictModel):
    """Everything missionkit knows about one vehicle."""

    name: str
    description: str = ""
    geometry: Geometry
    dofs: list[Dof] = Field(min_length=1, description="Controlled DOFs, in action-vector order.")
    max_velocity: dict[Dof, PosFloat] = Field(
        description="Velocity a normalized action of 1 asks for (m/s, rad/s for yaw)."
    )
    behavior_period: PosFloat = Field(description="High-level (behavior) period (s).")
    control_period: PosFloat = Field(description="Low-level control period (s).")
    sensors: Sensors
    thrusters: list[Thruster] = Field(min_length=1)
    physics: Physics
    control: ControlSpec

    def allocation_matrix(self) -> npt.NDArray[np.float64]:
        """B (4 x thrusters): generalized force [X, Y, Z, N] per newton of each thruster."""
        import numpy as np  # validation runs without numpy unless a check needs it

        return np.array([t.generalized_force() for t in self.thrusters], dtype=np.float64).T

    def _thrust_load(
        self, taus: npt.NDArray[np.float64]
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.bool_]]:
        """For each column of generalized forces ``taus`` (4 x N): the largest share of a
        thruster's maximum the pseudo-inverse allocation asks for, and whether the
        allocation gives that force exactly (not a least-squares stand-in)."""
        import numpy as np

        b = self.allocation_matrix()
        thrusts = np.linalg.pinv(b) @ taus
        max_thrust = np.array([t.max_thrust for t in self.thrusters], dtype=np.float64)
        load = (np.abs(thrusts) / max_thrust[:, None]).max(axis=0)
        scale = max(1.0, float(np.abs(taus).max(initial=0.0)))
        return load, np.abs(b @ thrusts - taus).max(axis=0) <= 1e-9 * scale

    def force_limits(self) -> dict[str, float]:
        """The largest pure force (N) or yaw moment (N m) the thrusters give in each of
        x, y, z, yaw (0: out of reach), through the pseudo-inverse allocation whose thrusts
        are scaled down together when one saturates (``sim.control.ThrustAllocator``)."""
        import numpy as np

        load, _ = self._thrust_load(np.eye(4))
        return {d: 1.0 / float(x) if x > 1e-12 else 0.0 for d, x in zip(DOFS, load, strict=True)}

    def current_margin(self, speed: float) -> float:
        """How many times over the thrusters can cancel the drag of a horizontal current of
        ``speed`` m/s on the vehicle holding still, at its best heading (below 1: the
        current carries it away whichever way it faces)."""
        import numpy as np

        lin, quad = self.physics.linear_damping, self.physics.quadratic_damping
        heading = np.linspace(0.0, 2.0 * math.pi, 720, endpoint=False)
        # The current in the body frame at each heading, and its drag [X, Y, 0, 0].
        drag = np.zeros((4, heading.size))
        axes: tuple[Dof, ...] = ("x", "y")
        components = (np.cos(heading), np.sin(heading))
        for k, (d, component) in enumerate(zip(axes, components, strict=True)):
            rel = speed * component
            drag[k] = (lin.get(d, 0.0) + quad.get(d, 0.0) * np.abs(rel)) * rel
        load, reachable = self._thrust_load(drag)
        best = load[reachable].min(initial=math.inf)
        with np.errstate(divide="ignore", over="ignore"):  # a current too weak to tell: inf
            return float(1.0 / best)

    def heave_margin(self, current_z: float) -> float:
        """How many times over the heave thrust can hold the vehicle still against a
        vertical current of ``current_z`` m/s (positive down) and its net buoyancy (inf:
        nothing to hold against; 0: heave not controlled, or no thrust for it)."""
        lin = self.physics.linear_damping.get("z", 0.0)
        quad = self.physics.quadratic_damping.get("z", 0.0)
        drag = (lin + quad * abs(current_z)) * current_z  # on the still hull, downward
        need = abs(drag - (self.physics.buoyancy - self.physics.weight))
        limit = self.force_limits()["z"] if "z" in self.dofs else 0.0
        return math.inf if need == 0.0 else limit / need

    def problems(self) -> list[Problem]:
        """Cross-field checks, each at its own path (run by the loader)."""
        out: list[Problem] = []
        seen: set[str] = set()
        for i, d in enumerate(self.dofs):
            if d in seen:
                out.append(Problem(("dofs", i), f"DOF '{d}' is listed twice"))
            seen.add(d)
        for field, table in (
            ("max_velocity", self.max_velocity),
            ("physics.added_mass", self.physics.added_mass),
            ("physics.linear_damping", self.physics.linear_damping),
            ("physics.quadratic_damping", self.physics.quadratic_damping),
            ("control.velocity", self.control.velocity),
        ):
            missing = [d for d in self.dofs if d not in table]
            if missing:
                path = tuple(field.split("."))
                out.append(Problem(path, f"missing controlled DOF(s): {', '.join(missing)}"))
        columns = [t.generalized_force() for t in self.thrusters]
        base_rank = _rank(columns)
        for i, d in enumerate(self.dofs):
            if d in self.dofs[:i]:
                continue  # listed twice: reported above
            pure = tuple(1.0 if k == d else 0.0 for k in DOFS)
            if _rank([*columns, pure]) > base_rank:
                out.append(
                    Problem(
                        ("dofs", i),
                        f"no combination of the thrusters gives a pure {DOF_NAMES[d]} "
                        f"{'moment' if d == 'yaw' else 'force'}: the vehicle cannot be "
                        f"controlled in '{d}'",
                    )
                )
        out += self._trim_problems()
        camera = self.sensors.camera
        if camera is not None and camera.min_range >= camera.max_range:
            out.append(
                Problem(
                    ("sensors", "camera", "min_range"),
                    f"must be less than max_range ({camera.min_range:g} >= {camera.max_range:g}):"
                    " the camera would never see the target",
                )
            )
        reach = 0.0 if camera is None else math.dist(camera.offset, (0.0, 0.0, 0.0))
        if reach > self.geometry.diameter:
            out.append(
                Problem(
                    ("sensors", "camera", "offset"),
                    f"the camera is {reach:.3g} m from the vehicle's center, beyond its hull "
                    f"(diameter {self.geometry.diameter:g} m): it sees the target from there "
                    "(the offset is in meters, body frame)",
                    warning=True,
                )
            )
        if self.control_period > self.behavior_period:
            out.append(
                Problem(
                    ("control_period",),
                    "must not exceed behavior_period "
                    f"({self.control_period} > {self.behavior_period})",
                )
            )
        if self.physics.dt > self.control_period:
            out.append(
                Problem(
                    ("physics", "dt"),
                    f"must not exceed control_period ({self.physics.dt} > {self.control_period})",
                )
            )
        # each period is stepped as a whole number of the next (the controllers and the
        # loop check integrate over the period given, not over a rounded one)
        for path, outer, inner, names in (
            (("control_period",), self.behavior_period, self.control_period, "behavior_period"),
            (("physics", "dt"), self.control_period, self.physics.dt, "control_period"),
        ):
            n = round(outer / inner)
            if inner <= outer and abs(outer - n * inner) > 1e-4 * outer:
                out.append(
                    Problem(
                        path,
                        f"must divide {names} ({outer:g} s) a whole number of times (got "
                        f"{inner:g} s: {outer / inner:.4g} times; {outer / n:.6g} would "
                        "do)",
                    )
                )
        ph = self.physics
        if abs(ph.weight - ph.mass * GRAVITY) > WEIGHT_TOLERANCE * ph.mass * GRAVITY:
            out.append(
                Problem(
                    ("physics", "weight"),
                    f"{ph.weight:g} N is not mass x g ({ph.mass:g} kg x {GRAVITY:g} m/s^2 = "
                    f"{ph.mass * GRAVITY:.4g} N): the vehicle floats or sinks by buoyancy - "
                    "weight, so a mass changed alone leaves that as it was",
                    warning=True,
                )
            )
        if all(p.warning for p in out):  # the tables are complete
            # the loops are judged as the simulator integrates them: not once it diverges
            out += self._stiffness_problems(columns) or self._loop_problems()
        return out

    def _trim_problems(self) -> list[Problem]:
        """Buoyancy - weight the thrusters cannot cancel: the vehicle rises to the surface
        (or sinks to the floor) with its vertical thrust at full, and the run ends at its
        first collision. Uncontrolled in heave, any difference carries it there."""
        ph = self.physics
        net = ph.buoyancy - ph.weight
        if net == 0.0:
            return []
        drift = "rises to the surface" if net > 0 else "sinks to the floor"
        excess = (
            f"buoyancy exceeds weight by {net:.4g} N"
            if net > 0
            else f"weight exceeds buoyancy by {-net:.4g} N"
        )
        if "z" not in self.dofs:
            return [
                Problem(
                    ("physics", "buoyancy"),
                    f"{excess} and heave ('z') is not controlled: the vehicle {drift}",
                    warning=True,
                )
            ]
        margin = self.heave_margin(0.0)  # against the net buoyancy alone
        if margin == 0.0 or margin > 1.0:  # 0: no heave thrust at all, said of 'dofs'
            return []
        limit = self.force_limits()["z"]
        return [
            Problem(
                ("physics", "buoyancy"),
                f"{excess}, more than the {limit:.4g} N of heave the thrusters give: the "
                f"vehicle {drift} with them at full and cannot hold a depth",
            )
        ]

    def _loop_problems(self) -> list[Problem]:
        """Gains the sampled loops cannot take (:mod:`missionkit.mission.stability`): each
        velocity PID on its DOF, then the depth hold on the heave loop. Unstable, the loop's
        oscillation grows until the thrusters saturate. With proportional control alone the
        velocity loop's pole a - (1 - a) kp / d passes -1 once kp reaches d (1 + a) / (1 - a),
        where a is what the DOF keeps of its velocity over a control period T (exp(-T d / M)
        as the physics step goes to 0); the integral and derivative terms lower that bound."""
        out: list[Problem] = []
        for d in dict.fromkeys(self.dofs):
            out += self._velocity_loop_problems(d)
        if not out and self.control.depth is not None and "z" in self.dofs:
            out += self._depth_loop_problems()
        return out

    def _plant(self, dof: Dof) -> st.Plant:
        mass, _ = self._inertia(dof)
        return st.Plant(
            mass, self.physics.linear_damping[dof], self.control_period, self.physics.dt
        )

    def _velocity_loop_problems(self, d: Dof) -> list[Problem]:
        plant, g = self._plant(d), self.control.velocity[d]
        gains = st.Gains.of(g)
        if st.stable(st.velocity_loop(plant, gains)):
            return []
        mass, what = self._inertia(d)
        where = (
            f"the sampled {DOF_NAMES[d]} velocity loop unstable (it oscillates): with {what} "
            f"{mass:g} (added included) and linear damping {plant.damping:g}, at "
            f"control_period {plant.period:g} s"
        )
        s = st.largest_stable_scale(lambda s: st.velocity_loop(plant, gains.with_kp(s * g.kp)))
        if s > 0:
            rest = " and ".join(f"{k} {v:g}" for k, v in (("ki", g.ki), ("kd", g.kd)) if v)
            bound = f"kp must be below {s * g.kp:.4g}" + (f" (with {rest})" if rest else "")
            return [Problem(("control", "velocity", d, "kp"), f"{g.kp:g} makes {where}, {bound}")]
        s = st.largest_stable_scale(
            lambda s: st.velocity_loop(plant, gains.scaled(s).with_kp(g.kp))
        )
        key = "ki" if g.ki else "kd"
        return [
            Problem(
                ("control", "velocity", d, key),
                f"{getattr(g, key):g} makes {where}, with kp {g.kp:g}: "
                + _bounds(s, g, ("ki", "kd")),
            )
        ]

    def _depth_loop_problems(self) -> list[Problem]:
        depth, v = self.control.depth, self.control.velocity["z"]
        assert depth is not None
        plant, pid, gains = self._plant("z"), st.Gains.of(v), st.Gains.of(depth)
        s = st.largest_stable_scale(lambda s: st.depth_loop(plant, pid, gains.scaled(s)))
        if s >= 1.0:
            return []
        bounds = _bounds(s, depth, ("kp", "ki", "kd"))
        return [
            Problem(
                ("control", "depth", "kp"),
                f"{depth.kp:g} makes the depth hold unstable (it oscillates about the depth) on "
                f"the heave velocity loop (control.velocity.z) at control_period "
                f"{plant.period:g} s: {bounds}",
            )
        ]

    def _inertia(self, dof: Dof) -> tuple[float, str]:
        """What resists acceleration in ``dof``, added mass included, and its name."""
        ph = self.physics
        if dof == "yaw":
            return ph.inertia_z + ph.added_mass.get(dof, 0.0), "inertia"
        return ph.mass + ph.added_mass.get(dof, 0.0), "mass"

    def _stiffness_problems(self, columns: Sequence[Sequence[float]]) -> list[Problem]:
        """A physics step too long for a DOF's damping: the vehicle's explicit (Euler)
        velocity update du = h (F - (d_l + d_q |u|) u) / M overshoots once the damping rate
        h (d_l + 2 d_q |u|) / M passes 1 and diverges from 2 (sooner with the quadratic
        term, whose rate grows with each overshoot), at the top speed |u| the largest force
        F on it can hold: for a controlled DOF every thruster at full thrust toward it (a
        bound); for one the vehicle does not control, which is integrated all the same (URIS
        slides sideways as it turns), the Coriolis force of the controlled DOFs at the
        ``max_velocity`` their controllers hold (m_u u r on sway) or, in heave, buoyancy -
        weight. (Measured on URIS turning at full surge and yaw rate for 20 s: a sway
        quadratic damping of 1e6 overshoots, flagged; 1e7 diverges; 3e5 runs.)"""
        ph = self.physics
        tops: dict[Dof, float] = {}
        for d in dict.fromkeys(self.dofs):
            k = DOFS.index(d)
            thrusts = zip(self.thrusters, columns, strict=True)
            tops[d] = self._top_speed(d, sum(t.max_thrust * abs(c[k]) for t, c in thrusts))
        mu, mv = self._inertia("x")[0], self._inertia("y")[0]
        asked = {d: self.max_velocity.get(d, 0.0) for d in DOFS}  # what the controllers hold
        coupled = {  # C(nu) nu of the simulated vehicle (missionkit.sim.vehicle)
            "x": mv * asked["y"] * asked["yaw"],
            "y": mu * asked["x"] * asked["yaw"],
            "z": abs(ph.buoyancy - ph.weight),
            "yaw": abs(mv - mu) * asked["x"] * asked["y"],
        }
        out: list[Problem] = []
        for d in DOFS:
            controlled = d in tops
            top = tops[d] if controlled else self._top_speed(d, coupled[d])
            mass, what = self._inertia(d)
            unit = "rad/s" if d == "yaw" else "m/s"
            quad = ph.quadratic_damping.get(d, 0.0)
            rate = ph.linear_damping.get(d, 0.0) + 2 * quad * top
            if ph.dt * rate / mass < 1.0:
                continue
            at = f" (at its top speed, {top:.3g} {unit})" if quad > 0 else ""
            free = "" if controlled else " (not controlled, integrated all the same)"
            steps = math.floor(self.control_period * rate / mass) + 1  # a whole number
            out.append(
                Problem(
                    ("physics", "dt"),
                    f"{ph.dt:g} s is too long for the {DOF_NAMES[d]} dynamics{free}: its "
                    f"{what} {mass:g} (added included) against a damping of up to "
                    f"{rate:.3g}{at} makes the integration overshoot and diverge; it needs "
                    f"dt < {mass / rate:.3g} s (such as {self.control_period / steps:.6g} s, "
                    f"{steps} steps a control period)",
                )
            )
        return out

    def _top_speed(self, dof: Dof, force: float) -> float:
        """The speed at which ``dof``'s damping balances ``force``."""
        lin = self.physics.linear_damping.get(dof, 0.0)
        quad = self.physics.quadratic_damping.get(dof, 0.0)
        if quad > 0:
            return (-lin + math.sqrt(lin * lin + 4 * quad * force)) / (2 * quad)
        return force / lin if lin > 0 else 0.0


def _rank(vectors: Sequence[Sequence[float]], tol: float = 1e-9) -> int:
    """The rank of a few short vectors (Gaussian elimination: validation runs without numpy)."""
    rows = [list(v) for v in vectors]
    rank = 0
    for c in range(len(rows[0]) if rows else 0):
        pivot = max(range(rank, len(rows)), key=lambda r: abs(rows[r][c]), default=None)
        if pivot is None or abs(rows[pivot][c]) < tol:
            continue
        rows[rank], rows[pivot] = rows[pivot], rows[rank]
        for r in range(rank + 1, len(rows)):
            f = rows[r][c] / rows[rank][c]
            rows[r] = [a - f * b for a, b in zip(rows[r], rows[rank], strict=True)]
        rank += 1
    return rank


def _bounds(s: float, gains: PidGains, keys: Sequence[str]) -> str:
    """'ki below 12.5, kd below 0.3': the given gains scaled by ``s`` (the same ratio)."""
    named = [k for k in keys if getattr(gains, k)]
    if s <= 0.0:  # even without them (the loop beneath, or the plant, is the problem)
        return (
            f"no {' or '.join(named)} makes it stable, not even 0: the rest of the loop (kp, "
            "the damping, the loop beneath) must change"
        )
    terms = [f"{k} below {s * getattr(gains, k):.4g}" for k in named]
    return ", ".join(terms) + (" (in the same ratio)" if len(terms) > 1 else "")
