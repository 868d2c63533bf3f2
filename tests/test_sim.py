"""The simulated tank: profiles, dynamics, control, contact, sensors, targets, determinism."""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from missionkit.mission.loader import load_mission
from missionkit.mission.models import (
    ApproachMotion,
    BoxTank,
    CircleMotion,
    CylinderTank,
    RandomWalkMotion,
    Target,
    VehicleStart,
    WaypointMotion,
)
from missionkit.mission.profile import VehicleProfile
from missionkit.profiles import BUILTIN_PROFILES, builtin_profile_path
from missionkit.sim import (
    DOF_INDEX,
    Camera,
    LowLevelControl,
    Positioning,
    SimulationDiverged,
    TankGeometry,
    TargetMover,
    ThrustAllocator,
    Vehicle,
)

#: Documented settling times (s): a step from rest to the velocity limit is within 5% from
#: then on. The profiles' control comments quote them.
SETTLING_S: dict[str, dict[str, float]] = {
    "uris": {"x": 1.0, "z": 1.0, "yaw": 0.5},
    "odin": {"x": 1.5, "y": 1.5, "z": 1.0, "yaw": 0.6},
}
OVERSHOOT = 0.03  # allowed excursion above the velocity limit (fraction)

URIS_TANK = CylinderTank(shape="cylinder", diameter=4.5, depth=1.2)  # 001/002 sec. 4
OPEN_WATER = BoxTank(shape="box", length=200.0, width=200.0, depth=200.0)


def load(name: str) -> VehicleProfile:
    return VehicleProfile.model_validate(yaml.safe_load(builtin_profile_path(name).read_text()))


def with_updates(profile: VehicleProfile, **changes: Any) -> VehicleProfile:
    """A profile variant, re-validated."""
    data = profile.model_dump()
    for dotted, value in changes.items():
        node = data
        *head, last = dotted.split("__")
        for key in head:
            node = node[key]
        node[last] = value
    return VehicleProfile.model_validate(data)


@pytest.fixture(scope="module")
def uris() -> VehicleProfile:
    return load("uris")


@pytest.fixture(scope="module")
def odin() -> VehicleProfile:
    return load("odin")


# --------------------------------------------------------------------------- profiles


@pytest.mark.parametrize("name", BUILTIN_PROFILES)
def test_builtin_profiles_validate(name: str) -> None:
    profile = load(name)
    assert profile.name == name
    assert profile.problems() == []
    assert set(SETTLING_S[name]) == set(profile.dofs)


def test_paper_numbers(uris: VehicleProfile, odin: VehicleProfile) -> None:
    assert uris.geometry.diameter == 0.35
    assert uris.dofs == ["x", "z", "yaw"]
    assert (uris.behavior_period, uris.control_period) == (0.3, 0.1)
    assert len(uris.thrusters) == 4
    assert odin.dofs == ["x", "y", "z", "yaw"]
    assert odin.behavior_period == 0.8
    assert len(odin.thrusters) == 8
    for p in (uris, odin):
        vertical = [t for t in p.thrusters if t.direction[2] != 0.0]
        assert len(vertical) == len(p.thrusters) // 2
        assert p.physics.buoyancy > p.physics.weight  # slightly positive
        assert p.physics.buoyancy < 1.02 * p.physics.weight


# --------------------------------------------------------------------------- control


@pytest.mark.parametrize(
    ("name", "dof"),
    [("uris", d) for d in ("x", "z", "yaw")] + [("odin", d) for d in ("x", "y", "z", "yaw")],
)
def test_step_response(name: str, dof: str) -> None:
    profile = load(name)
    tank = TankGeometry(OPEN_WATER)
    vehicle = Vehicle(profile, VehicleStart(position=[0.0, 0.0, 100.0]))
    control = LowLevelControl(profile, hold_depth=None)
    vmax = profile.max_velocity[dof]
    setpoint = np.zeros(len(profile.dofs))
    setpoint[profile.dofs.index(dof)] = vmax
    limit = np.array([t.max_thrust for t in profile.thrusters])
    i = DOF_INDEX[dof]
    period = profile.control_period
    settle = SETTLING_S[name][dof]
    for k in range(1, round(5.0 / period) + 1):
        thrusts = control.step(setpoint, vehicle.nu, vehicle.eta)
        assert np.all(np.abs(thrusts) <= limit + 1e-9)
        vehicle.step(thrusts, period, tank)
        value = float(vehicle.nu[i])
        assert value <= vmax * (1.0 + OVERSHOOT)
        if k * period >= settle - 1e-9:
            assert abs(value - vmax) <= 0.05 * vmax, f"t={k * period:.1f}s {dof}={value}"
    others = [j for j in range(4) if j != i]
    assert np.all(np.abs(vehicle.nu[others]) < 1e-6)


def test_setpoints_clamped_to_velocity_limit(uris: VehicleProfile) -> None:
    tank = TankGeometry(OPEN_WATER)
    vehicle = Vehicle(uris, VehicleStart(position=[0.0, 0.0, 100.0]))
    control = LowLevelControl(uris)
    for _ in range(30):  # full surge while turning full left: the Coriolis coupling is fed forward
        vehicle.step(control.step([5.0, 0.0, -5.0], vehicle.nu, vehicle.eta), 0.1, tank)
    assert vehicle.nu[0] == pytest.approx(uris.max_velocity["x"], rel=0.03)
    assert vehicle.nu[3] == pytest.approx(-uris.max_velocity["yaw"], rel=0.03)


def test_allocation_conventions(uris: VehicleProfile, odin: VehicleProfile) -> None:
    b = uris.allocation_matrix()
    assert b.shape == (4, 4)
    assert np.allclose(b[1], 0.0)  # no thruster pushes sideways
    # A positive yaw rate turns the nose toward +y (right): the port thruster pushes harder.
    thrusts = ThrustAllocator(uris).allocate([0.0, 0.0, 0.0, 1.0])
    names = [t.name for t in uris.thrusters]
    assert thrusts[names.index("port")] > 0 > thrusts[names.index("starboard")]
    assert np.linalg.matrix_rank(odin.allocation_matrix()) == 4


def test_allocation_saturation_keeps_direction(odin: VehicleProfile) -> None:
    alloc = ThrustAllocator(odin)
    tau = np.array([500.0, 200.0, 0.0, 30.0])
    thrusts, scale = alloc.allocate_scaled(tau)
    assert scale < 1.0
    assert np.max(np.abs(thrusts)) == pytest.approx(30.0)
    assert alloc.matrix @ thrusts == pytest.approx(scale * tau)


def test_uris_sway_command_moves_nothing(uris: VehicleProfile) -> None:
    assert np.all(ThrustAllocator(uris).allocate([0.0, 10.0, 0.0, 0.0]) == 0.0)
    # Even a profile declaring sway as controlled cannot move URIS sideways.
    holonomic = with_updates(
        uris,
        dofs=["x", "y", "z", "yaw"],
        max_velocity={**uris.max_velocity, "y": 0.3},
        control__velocity={**uris.model_dump()["control"]["velocity"], "y": {"kp": 150.0}},
    )
    vehicle = Vehicle(holonomic, VehicleStart(position=[0.0, 0.0, 100.0]))
    control = LowLevelControl(holonomic)
    tank = TankGeometry(OPEN_WATER)
    for _ in range(50):
        thrusts = control.step([0.0, 0.3, 0.0, 0.0], vehicle.nu, vehicle.eta)
        vehicle.step(thrusts, 0.1, tank)
    assert np.all(thrusts[:2] == 0.0)  # the horizontal pair; the vertical pair trims buoyancy
    assert abs(vehicle.nu[1]) < 1e-12
    assert abs(vehicle.eta[1]) < 1e-12


def test_depth_hold_ignores_heave_setpoint(uris: VehicleProfile) -> None:
    tank = TankGeometry(URIS_TANK)
    vehicle = Vehicle(uris, VehicleStart(position=[0.0, 0.0, 0.4]))
    control = LowLevelControl(uris, hold_depth=0.6)
    for _ in range(150):
        thrusts = control.step([0.0, -0.2, 0.0], vehicle.nu, vehicle.eta)
        info = vehicle.step(thrusts, 0.1, tank)
        assert not info.in_contact
    assert vehicle.eta[2] == pytest.approx(0.6, abs=0.01)
    assert vehicle.collisions == 0


def test_hold_depth_needs_heave() -> None:
    planar = with_updates(load("uris"), dofs=["x", "yaw"])
    with pytest.raises(ValueError, match="'z'"):
        LowLevelControl(planar, hold_depth=0.6)


# --------------------------------------------------------------------------- dynamics


def test_dynamics_is_what_step_integrates(uris: VehicleProfile) -> None:
    vehicle = Vehicle(uris, VehicleStart(position=[0.0, 0.0, 50.0], yaw_deg=30.0))
    vehicle.nu[:] = [0.2, -0.05, 0.03, 0.3]
    eta0, nu0 = vehicle.eta.copy(), vehicle.nu.copy()
    thrusts = np.array([3.0, -1.0, 2.0, 2.0])
    current = (0.05, -0.02, 0.0)
    tau = vehicle.generalized_force(thrusts)
    nu1 = nu0 + uris.physics.dt * vehicle.dynamics(eta0, nu0, tau, current)
    vehicle.step(thrusts, uris.physics.dt, None, current)
    assert vehicle.nu == pytest.approx(nu1, abs=1e-14)
    c, s = math.cos(eta0[3]), math.sin(eta0[3])
    expected_xy = eta0[:2] + uris.physics.dt * np.array(
        [nu1[0] * c - nu1[1] * s, nu1[0] * s + nu1[1] * c]
    )
    assert vehicle.eta[:2] == pytest.approx(expected_xy, abs=1e-14)


def test_coriolis_does_no_work(odin: VehicleProfile) -> None:
    neutral = with_updates(odin, physics__buoyancy=odin.physics.weight)
    vehicle = Vehicle(neutral, VehicleStart())
    nu = np.array([0.3, -0.2, 0.1, 0.4])
    d_lin, d_quad = vehicle.linear_damping, vehicle.quadratic_damping
    # Power of M nu_dot is minus the damping power: C(nu) contributes nothing.
    power = nu @ (vehicle.M @ vehicle.dynamics(vehicle.eta, nu, np.zeros(4)))
    damping = sum((d_lin[i] + d_quad[i] * abs(nu[i])) * nu[i] ** 2 for i in range(4))
    assert power == pytest.approx(-damping, rel=1e-12)


@pytest.mark.parametrize("name", BUILTIN_PROFILES)
def test_energy_decays_without_input(name: str) -> None:
    profile = load(name)
    neutral = with_updates(profile, physics__buoyancy=profile.physics.weight)
    vehicle = Vehicle(neutral, VehicleStart(position=[0.0, 0.0, 100.0]))
    vehicle.nu[:] = [0.4, 0.2, -0.1, 0.6]
    zero = np.zeros(len(neutral.thrusters))
    energy = start = vehicle.kinetic_energy()
    for _ in range(300):
        vehicle.step(zero, neutral.physics.dt, None)
        now = vehicle.kinetic_energy()
        assert now < energy
        energy = now
    assert energy < 0.5 * start


def test_current_drifts_an_idle_vehicle(uris: VehicleProfile) -> None:
    neutral = with_updates(uris, physics__buoyancy=uris.physics.weight)
    vehicle = Vehicle(neutral, VehicleStart(position=[0.0, 0.0, 100.0], yaw_deg=90.0))
    for _ in range(600):
        vehicle.step(np.zeros(4), 0.1, None, (0.05, 0.0, 0.0))
    assert vehicle.velocity_tank() == pytest.approx([0.05, 0.0, 0.0], abs=2e-4)


@pytest.mark.parametrize("name", ["uris", "odin"])
def test_validate_warns_of_a_current_just_where_the_vehicle_stops_holding(name: str) -> None:
    """`validate`'s current warning (the drag over the thrusters' surge force limit) against
    the simulated vehicle facing the current with zero velocity setpoints."""
    profile = load(name)
    physics = profile.physics
    limit = profile.force_limits()["x"]
    lin, quad = physics.linear_damping["x"], physics.quadratic_damping["x"]
    holding = (-lin + math.sqrt(lin * lin + 4 * quad * limit)) / (2 * quad)  # drag = limit
    # Facing the current is the best heading of both (ODIN's diagonal gets two thrusters).
    assert profile.current_margin(holding) == pytest.approx(1.0, rel=1e-6)
    with np.errstate(over="raise", divide="raise", invalid="raise"):  # no numpy warning
        assert profile.current_margin(1e-300) > 1e100
    mission = Path(__file__).resolve().parent.parent / "missions" / f"{name}_follow.yaml"
    for speed, holds in ((0.9 * holding, True), (1.1 * holding, False)):
        # Along the pool's y: the ODIN mission's pool is longer than wide in x.
        warnings = load_mission(mission, [f"world.current=[0.0, {speed}, 0.0]"]).warnings
        vehicle = Vehicle(profile, VehicleStart(position=[0.0, 0.0, 100.0], yaw_deg=-90.0))
        control = LowLevelControl(profile, hold_depth=None)
        for _ in range(round(120.0 / profile.control_period)):  # the integral is slow
            thrusts = control.step(np.zeros(len(profile.dofs)), vehicle.nu, vehicle.eta)
            vehicle.step(thrusts, profile.control_period, None, (0.0, speed, 0.0))
        drift = float(vehicle.velocity_tank()[1])
        if holds:
            assert abs(drift) < 0.01 and not warnings
        else:
            assert drift > 0.05 and [w.path for w in warnings] == ["world.current"]


def test_a_profile_too_stiff_for_its_step_diverges_where_validation_says(
    uris: VehicleProfile,
) -> None:
    """The profile check's dt bound against the integration: full yaw thrust on a URIS whose
    inertia is 1/270 of its own diverges at the profile's dt (SimulationDiverged, not a
    traceback of inf/NaN) and tracks its yaw rate with the step the check asks for (and a
    yaw-rate gain the sampled loop takes: the next test)."""
    stiff = with_updates(uris, physics__inertia_z=0.001, control__velocity__yaw__kp=0.2)
    (problem,) = stiff.problems()
    assert problem.path == ("physics", "dt")
    enough = 0.99 * float(problem.message.split("dt < ")[1].split(" ")[0])
    yaw_full = [0.0, 0.0, 5.0]  # clamped to the maximum yaw rate
    for dt, diverges in ((uris.physics.dt, True), (enough, False)):
        profile = with_updates(stiff, physics__dt=dt)
        vehicle = Vehicle(profile, VehicleStart(position=[0.0, 0.0, 100.0]))
        control = LowLevelControl(profile)
        steps = range(round(5.0 / profile.control_period))
        if diverges:
            with pytest.raises(SimulationDiverged, match="no longer finite"):
                for _ in steps:
                    thrusts = control.step(yaw_full, vehicle.nu, vehicle.eta)
                    vehicle.step(thrusts, profile.control_period)
        else:
            for _ in steps:
                vehicle.step(control.step(yaw_full, vehicle.nu, vehicle.eta), 0.1)
            assert vehicle.nu[3] == pytest.approx(uris.max_velocity["yaw"], rel=0.02)


@pytest.mark.parametrize(("quadratic", "flagged"), [(3e5, False), (1e7, True)])
def test_a_sway_damping_too_stiff_for_the_step_is_caught_though_sway_is_not_controlled(
    uris: VehicleProfile, quadratic: float, flagged: bool
) -> None:
    """URIS does not control sway but slides as it turns: turning at full surge and yaw
    rate, a sway drag the check lets through runs, one it flags diverges at the profile's
    dt and runs with the step it asks for."""
    profile = with_updates(uris, physics__quadratic_damping__y=quadratic)
    problems = profile.problems()
    assert [p.path for p in problems] == ([("physics", "dt")] if flagged else [])

    def turn(profile: VehicleProfile) -> None:
        vehicle = Vehicle(profile, VehicleStart(position=[0.0, 0.0, 100.0]))
        control = LowLevelControl(profile)
        for _ in range(round(20.0 / profile.control_period)):
            thrusts = control.step([1.0, 0.0, 1.0], vehicle.nu, vehicle.eta)
            vehicle.step(thrusts, profile.control_period)
        assert abs(vehicle.nu[1]) > 0  # it slides

    if not flagged:
        turn(profile)
        return
    assert "sway dynamics (not controlled" in problems[0].message
    with pytest.raises(SimulationDiverged, match="no longer finite"):
        turn(profile)
    dt = re.search(r"such as (\S+) s", problems[0].message).group(1)  # type: ignore[union-attr]
    turn(with_updates(profile, physics__dt=float(dt)))


KP_X = "control__velocity__x__kp"


def oscillation(profile: VehicleProfile, dof: str, holding: bool = False) -> float:
    """How much of its swing a loop keeps from 10-20 s to 30-40 s (the velocity's standard
    deviation in each window; < 1 settling, >= 1 growing or locked in a limit cycle), at
    a small setpoint (5% of the maximum, where the damping is that of rest, as the check
    assumes) or, ``holding``, holding a depth 5 mm below the start."""
    vehicle = Vehicle(profile, VehicleStart(position=[0.0, 0.0, 100.0]))
    control = LowLevelControl(profile, 100.005 if holding else None)
    setpoint = np.zeros(len(profile.dofs))
    if not holding:
        setpoint[profile.dofs.index(dof)] = 0.05 * profile.max_velocity[dof]
    trace = []
    for _ in range(round(40.0 / profile.control_period)):
        vehicle.step(control.step(setpoint, vehicle.nu, vehicle.eta), profile.control_period)
        trace.append(float(vehicle.nu[DOF_INDEX[dof]]))
    n, scale = len(trace), 0.05 * profile.max_velocity[dof]
    early, late = np.std(trace[n // 4 : n // 2]) / scale, np.std(trace[3 * n // 4 :]) / scale
    return 0.0 if late < 1e-4 else float(late / early)  # settled: what is left is rounding


@pytest.mark.parametrize("name", ["uris", "odin"])
def test_the_loop_check_models_the_simulated_depth_hold_step_by_step(name: str) -> None:
    """The linear loop the profile check judges (quadratic damping aside: it linearizes
    about rest) is the simulated vehicle under its low-level control, period by period."""
    from missionkit.mission import stability

    profile = with_updates(load(name), physics__quadratic_damping__z=0.0)
    v, depth = profile.control.velocity["z"], profile.control.depth
    assert depth is not None
    loop = np.array(
        stability.depth_loop(
            profile._plant("z"),
            stability.Gains(v.kp, v.ki, v.kd),
            stability.Gains(depth.kp, depth.ki, depth.kd),
        )
    )
    vehicle = Vehicle(profile, VehicleStart(position=[0.0, 0.0, 100.0]))
    control = LowLevelControl(profile, 100.005)
    state = np.array([0.0, 0.0, 0.0, -0.005, 0.0])  # w, w before, integrals, depth error
    for _ in range(50):
        assert vehicle.nu[2] == pytest.approx(state[0], abs=1e-9)
        assert vehicle.eta[2] - 100.005 == pytest.approx(state[3], abs=1e-9)
        thrusts = control.step(np.zeros(len(profile.dofs)), vehicle.nu, vehicle.eta)
        vehicle.step(thrusts, profile.control_period)
        state = loop @ state


def bound_in(message: str, gain: str) -> float:
    """The bound a profile problem names on ``gain``."""
    found = re.search(rf"\b{gain} (?:must be )?below ([-+.e0-9]+)", message)
    assert found, message
    return float(found.group(1).rstrip("."))


#: The stability bounds the profiles' control comments quote: the largest kp per DOF (ki,
#: kd as they are) and the largest scale of the depth gains.
STABLE_UP_TO: dict[str, dict[str, float]] = {
    "uris": {"x": 668, "z": 668, "yaw": 5.4, "depth": 27},
    "odin": {"x": 3900, "y": 3900, "z": 3900, "yaw": 103, "depth": 27},
}


@pytest.mark.parametrize("name", ["uris", "odin"])
def test_the_stability_bounds_the_profiles_quote_are_the_checks(name: str) -> None:
    profile = load(name)
    assert profile.problems() == []
    quoted = STABLE_UP_TO[name]
    depth = profile.control.depth
    assert depth is not None
    for gain, bound in quoted.items():
        if gain == "depth":  # all its gains scaled alike
            changes = {"control__depth__kp": 1e4 * depth.kp, "control__depth__ki": 1e4 * depth.ki}
        else:
            changes = {f"control__velocity__{gain}__kp": 1e4 * profile.control.velocity[gain].kp}
        (message,) = [p.message for p in with_updates(profile, **changes).problems()]
        found = bound_in(message, "kp") / (depth.kp if gain == "depth" else 1.0)
        assert found == pytest.approx(bound, rel=0.02), (gain, found)


def weighs(mass: float) -> dict[str, float]:
    """A vehicle of ``mass`` weighs m g (and floats by what URIS floats by)."""
    return {"physics__weight": mass * 9.81, "physics__buoyancy": mass * 9.81 + 2.4}


@pytest.mark.parametrize(
    ("case", "changes", "gain"),
    [
        # a lighter vehicle given URIS's gains is what the check is for
        ("URIS surge, kp", {}, "kp"),
        ("5 kg, kp", {"physics__mass": 5.0, "physics__added_mass__x": 2.5, **weighs(5.0)}, "kp"),
        ("2 kg, kp", {"physics__mass": 2.0, "physics__added_mass__x": 1.0, **weighs(2.0)}, "kp"),
        ("URIS surge, ki", {KP_X: 150.0}, "ki"),
        ("a weak kp, ki", {KP_X: 10.0}, "ki"),
    ],
)
def test_the_velocity_gain_bounds_are_where_the_sampled_loop_starts_to_oscillate(
    uris: VehicleProfile, case: str, changes: dict[str, float], gain: str
) -> None:
    """The surge PI just under and over the bound the profile check names on one gain, the
    others as they are."""
    base = with_updates(uris, **changes)
    key = f"control__velocity__x__{gain}"
    (message,) = [p.message for p in with_updates(base, **{key: 1e6}).problems()]
    bound = bound_in(message, gain)
    under = with_updates(base, **{key: 0.9 * bound})
    assert under.problems() == []
    assert oscillation(under, "x") < 0.8
    over = with_updates(base, **{key: 1.1 * bound})
    assert [p.path for p in over.problems()] == [("control", "velocity", "x", gain)]
    assert oscillation(over, "x") > 0.9


@pytest.mark.parametrize("name", ["uris", "odin"])
@pytest.mark.parametrize("heave", [1.0, 0.15])
def test_the_depth_hold_bound_is_where_it_starts_to_oscillate(name: str, heave: float) -> None:
    """The depth hold's gains scaled to just under and over the bound the check names, on
    the profile's heave loop and on one of a weaker kp (``heave`` times the profile's)."""
    profile = load(name)
    profile = with_updates(
        profile, control__velocity__z__kp=heave * profile.control.velocity["z"].kp
    )
    depth = profile.control.depth
    assert depth is not None and profile.problems() == []

    def scaled(s: float) -> VehicleProfile:
        return with_updates(
            profile, control__depth__kp=s * depth.kp, control__depth__ki=s * depth.ki
        )

    (message,) = [p.message for p in scaled(1e4).problems()]
    s = bound_in(message, "kp") / depth.kp
    assert bound_in(message, "ki") / depth.ki == pytest.approx(s, rel=1e-3)
    assert scaled(0.9 * s).problems() == []
    assert oscillation(scaled(0.9 * s), "z", holding=True) < 0.8
    assert [p.path for p in scaled(1.1 * s).problems()] == [("control", "depth", "kp")]
    assert oscillation(scaled(1.1 * s), "z", holding=True) > 0.9


# --------------------------------------------------------------------------- tank contact


def test_full_thrust_into_wall_stops_at_wall(uris: VehicleProfile) -> None:
    tank = TankGeometry(URIS_TANK)
    vehicle = Vehicle(uris, VehicleStart(position=[1.0, 0.0, 0.6]))
    trim = 0.5 * (uris.physics.buoyancy - uris.physics.weight)  # cancel the net buoyancy
    full = np.array([10.0, 10.0, trim, trim])
    radius = 0.5 * uris.geometry.diameter
    total = 0
    for _ in range(100):
        info = vehicle.step(full, 0.1, tank)
        total += info.collisions
        assert math.hypot(vehicle.eta[0], vehicle.eta[1]) + radius <= 2.25 + 1e-12
    assert total == vehicle.collisions == 1
    assert info.in_contact and info.boundary == "wall"
    assert vehicle.eta[0] == pytest.approx(2.25 - radius)
    assert tank.wall_distance(vehicle.eta, radius) == pytest.approx(0.0, abs=1e-9)
    # Back off and hit it again: a second contact episode.
    for _ in range(20):
        vehicle.step(-full * np.array([1, 1, -1, -1]), 0.1, tank)
    assert not vehicle.in_contact
    for _ in range(60):
        vehicle.step(full, 0.1, tank)
    assert vehicle.collisions == 2


def test_box_floor_and_surface_contain(uris: VehicleProfile) -> None:
    tank = TankGeometry(BoxTank(shape="box", length=3.0, width=2.0, depth=1.0))
    radius = 0.5 * uris.geometry.diameter
    vehicle = Vehicle(uris, VehicleStart(position=[0.0, 0.0, 0.5], yaw_deg=45.0))
    down = np.array([10.0, 10.0, 10.0, 10.0])
    for _ in range(60):
        vehicle.step(down, 0.1, tank)
    assert vehicle.eta[2] == pytest.approx(1.0 - radius)
    assert abs(vehicle.eta[0]) <= 1.5 - radius + 1e-12
    assert abs(vehicle.eta[1]) <= 1.0 - radius + 1e-12
    assert vehicle.collisions == 1  # floor and wall touched in one continuous episode
    for _ in range(60):
        vehicle.step(np.array([0.0, 0.0, -10.0, -10.0]), 0.1, tank)
    assert vehicle.eta[2] == pytest.approx(radius)


def test_tank_geometry() -> None:
    cyl = TankGeometry(URIS_TANK)
    assert cyl.wall_distance([1.0, 0.0, 0.6], 0.175) == pytest.approx(2.25 - 1.0 - 0.175)
    assert cyl.wall_normal([0.0, 2.0, 0.6]) == pytest.approx([0.0, -1.0])
    assert cyl.contains([2.0, 0.0, 0.5]) and not cyl.contains([2.0, 1.5, 0.5])
    assert not cyl.contains([0.0, 0.0, 1.3])
    pos, vel, contact = cyl.contain([3.0, 0.0, 0.6], [0.5, 0.2, 0.0], 0.175)
    assert contact and pos == pytest.approx([2.075, 0.0, 0.6]) and vel == pytest.approx([0, 0.2, 0])
    box = TankGeometry(BoxTank(shape="box", length=4.0, width=2.0, depth=1.0))
    assert box.wall_distance([0.5, 0.8, 0.5], 0.1) == pytest.approx(0.1)
    assert box.wall_normal([0.5, 0.8, 0.5]) == pytest.approx([0.0, -1.0])
    assert box.wall_normal([-1.9, 0.0, 0.5]) == pytest.approx([1.0, 0.0])


def test_a_box_has_four_walls_and_a_cylinder_one() -> None:
    box = TankGeometry(BoxTank(shape="box", length=4.0, width=2.0, depth=1.0))
    walls = box.walls([1.5, -0.6, 0.5], 0.1)  # near the +x and the -y walls: a corner
    assert [w[0] for w in walls] == pytest.approx([0.4, 3.4, 1.5, 0.3])
    assert [w[1:] for w in walls] == [(-1.0, 0.0), (1.0, 0.0), (0.0, -1.0), (0.0, 1.0)]
    assert min(w[0] for w in walls) == pytest.approx(box.wall_distance([1.5, -0.6, 0.5], 0.1))
    assert box.wall_normal([1.5, 0.5, 0.5]) == pytest.approx([-1.0, 0.0])  # a tie: the x wall
    assert box.wall_normal([-1.5, -0.5, 0.5]) == pytest.approx([1.0, 0.0])
    cyl = TankGeometry(URIS_TANK)
    ((d, nx, ny),) = cyl.walls([0.0, 2.0, 0.6], 0.175)
    assert d == pytest.approx(0.075) and (nx, ny) == pytest.approx((0.0, -1.0))


# --------------------------------------------------------------------------- sensors


def make_camera(profile: VehicleProfile, **spec: Any) -> Camera:
    assert profile.sensors.camera is not None
    cam = profile.sensors.camera.model_copy(update={"pixel_noise": 0.0, **spec})
    return Camera(cam, profile.behavior_period, np.random.default_rng(0))


def test_camera_geometry(uris: VehicleProfile) -> None:
    cam = make_camera(uris)
    eta = np.array([0.0, 0.0, 0.6, 0.0])
    ahead = 0.18 + 0.8  # camera offset + URIS following distance
    seen = cam.observe(eta, [ahead, 0.0, 0.6])
    assert seen["target_seen"] == 1.0
    assert 0.1 < seen["f_x"] < 0.4  # the X reward band of 001/002 Table 1
    assert seen["f_y"] == pytest.approx(0.0) and seen["f_z"] == pytest.approx(0.0)
    assert make_camera(uris).observe(eta, [ahead, 0.3, 0.6])["f_y"] > 0.0  # right
    assert make_camera(uris).observe(eta, [ahead, -0.3, 0.6])["f_y"] < 0.0  # left
    assert make_camera(uris).observe(eta, [ahead, 0.0, 0.8])["f_z"] > 0.0  # below
    for hidden in ([-1.0, 0.0, 0.6], [3.5, 0.0, 0.6], [0.5, 1.5, 0.6]):  # behind, far, aside
        miss = make_camera(uris).observe(eta, hidden)
        assert miss == dict.fromkeys(miss, 0.0)
    # Facing +y (yaw 90 deg), the vehicle's right is -x.
    turned = np.array([0.0, 0.0, 0.6, math.pi / 2])
    assert make_camera(uris).observe(turned, [-0.3, ahead, 0.6])["f_y"] > 0.0
    assert make_camera(uris).observe(turned, [0.0, ahead, 0.6])["f_y"] == pytest.approx(0.0)


def test_odin_camera_reference_range(odin: VehicleProfile) -> None:
    f = make_camera(odin).observe([0.0, 0.0, 2.0, 0.0], [0.32 + 2.0, 0.0, 2.0])
    assert f["f_x"] == pytest.approx(0.0)


def test_camera_derivative(uris: VehicleProfile) -> None:
    cam = make_camera(uris)
    eta = [0.0, 0.0, 0.6, 0.0]
    first = cam.observe(eta, [1.5, 0.0, 0.6])
    assert first["df_x"] == 0.0
    second = cam.observe(eta, [1.53, 0.0, 0.6])
    scale = uris.sensors.camera.range_scale  # type: ignore[union-attr]
    assert second["df_x"] == pytest.approx(0.03 / scale / 0.3)
    assert cam.observe(eta, [2.9, 0.0, 0.6])["df_x"] == 1.0  # clipped
    cam.observe(eta, [-1.0, 0.0, 0.6])  # lost: the next derivative restarts at 0
    assert cam.observe(eta, [1.5, 0.0, 0.6])["df_x"] == 0.0


def test_positioning_readings(uris: VehicleProfile) -> None:
    pos = Positioning(uris.sensors.positioning, np.random.default_rng(3))
    eta_m, nu_m = pos.measure([0.5, 0.2, 0.6, 3.14], [0.1, 0.0, 0.0, 0.2])
    r = Positioning.readings(eta_m, nu_m)
    assert list(r) == ["x", "y", "z", "yaw", "u", "v", "w", "r"]
    assert r["x"] == pytest.approx(0.5, abs=0.1) and -math.pi <= r["yaw"] < math.pi
    exact = Positioning(None, np.random.default_rng(3)).measure([1, 2, 3, 0.5], [1, 2, 3, 4])
    assert np.array_equal(exact[0], [1, 2, 3, 0.5]) and np.array_equal(exact[1], [1, 2, 3, 4])


# --------------------------------------------------------------------------- targets


@pytest.mark.parametrize(
    "tank_model", [URIS_TANK, BoxTank(shape="box", length=3.0, width=2.0, depth=1.0)]
)
def test_random_walk_stays_inside(tank_model: CylinderTank | BoxTank) -> None:
    tank = TankGeometry(tank_model)
    motion = RandomWalkMotion(type="random_walk", speed=0.3, turn_std=1.0, margin=0.4)
    mover = TargetMover(
        Target(position=[0.2, 0.1, 0.6], motion=motion), tank, np.random.default_rng(5)
    )
    prev = mover.position
    for _ in range(3000):
        mover.step(0.1)
        p = mover.position
        assert tank.contains(p)
        assert tank.wall_distance(p, 0.0) > 0.4 - 0.03 - 1e-9
        assert np.linalg.norm(p - prev) == pytest.approx(0.03)
        assert p[2] == 0.6
        prev = p


def test_circle_radius_speed_and_sense() -> None:
    tank = TankGeometry(URIS_TANK)
    motion = CircleMotion(type="circle", center=[0.5, 0.0], radius=1.0, speed=0.2, clockwise=True)
    mover = TargetMover(
        Target(position=[1.5, 0.0, 0.6], motion=motion), tank, np.random.default_rng(0)
    )
    prev = mover.position
    for _ in range(100):
        mover.step(0.1)
        p = mover.position
        assert math.hypot(p[0] - 0.5, p[1]) == pytest.approx(1.0, abs=1e-12)
        assert np.linalg.norm(p - prev) == pytest.approx(0.02, rel=1e-3)  # chord ~ arc
        prev = p
    first = TargetMover(
        Target(position=[1.5, 0.0, 0.6], motion=motion), tank, np.random.default_rng(0)
    )
    first.step(0.5)
    assert first.position[1] > 0.0  # clockwise from above: from +x toward +y


def test_circle_from_off_circle_without_jump() -> None:
    tank = TankGeometry(URIS_TANK)
    mover = TargetMover(Target(position=[0.0, 0.0, 0.6]), tank, np.random.default_rng(0))
    mover.set_motion(CircleMotion(type="circle", radius=1.5, speed=0.3))
    prev = mover.position
    for _ in range(250):
        mover.step(0.1)
        assert np.linalg.norm(mover.position - prev) <= 0.03 + 1e-12
        prev = mover.position
    assert math.hypot(prev[0], prev[1]) == pytest.approx(1.5)


def test_circle_is_joined_on_a_spiral() -> None:
    """Off the circle, the target closes the radial gap at a quarter of its speed while it
    goes around (clockwise from above), so it never heads straight at the wall side."""
    tank = TankGeometry(URIS_TANK)
    mover = TargetMover(Target(position=[0.5, 0.0, 0.6]), tank, np.random.default_rng(0))
    mover.set_motion(CircleMotion(type="circle", radius=1.5, speed=0.2, clockwise=True))
    mover.step(0.1)
    p = mover.position
    assert math.hypot(p[0], p[1]) == pytest.approx(0.505)  # 0.25 * 0.02 m radially
    assert math.hypot(p[0] - 0.5, p[1]) == pytest.approx(0.02, rel=0.01)  # at its speed
    assert p[1] > 0.0  # and around, in the circle's sense


@pytest.mark.parametrize("vehicle_angle_deg", [-60.0, -10.0, 10.0, 60.0, 170.0, -170.0])
def test_circle_with_lead_goes_away_from_the_vehicle(vehicle_angle_deg: float) -> None:
    """``lead``: whichever side of the target the vehicle is (by angle about the center),
    the target's angle moves away from it, and it goes on in that sense."""
    tank = TankGeometry(URIS_TANK)
    mover = TargetMover(Target(position=[1.0, 0.0, 0.6]), tank, np.random.default_rng(0))
    mover.set_motion(CircleMotion(type="circle", radius=1.0, speed=0.2, lead=True))
    a = math.radians(vehicle_angle_deg)
    vehicle = np.array([1.5 * math.cos(a), 1.5 * math.sin(a), 0.6, 0.0])

    def gap() -> float:  # the target's angle from the vehicle's, about the center
        p = mover.position
        return abs(math.remainder(math.atan2(p[1], p[0]) - a, 2 * math.pi))

    before = gap()
    mover.step(0.5, vehicle)
    assert gap() > before
    # the sense is kept once decided, wherever the vehicle goes next
    angle = math.atan2(mover.position[1], mover.position[0])
    mover.step(0.5, -vehicle)
    moved = math.remainder(math.atan2(mover.position[1], mover.position[0]) - angle, 2 * math.pi)
    assert moved * -a > 0.0


def test_waypoints() -> None:
    tank = TankGeometry(URIS_TANK)
    points = [[1.0, 0.0, 0.6], [1.0, 1.0, 0.6]]
    once = WaypointMotion(type="waypoints", points=points, speed=0.5, loop=False)
    mover = TargetMover(
        Target(position=[0.0, 0.0, 0.6], motion=once), tank, np.random.default_rng(0)
    )
    for _ in range(20):
        mover.step(0.1)
    assert mover.position == pytest.approx([1.0, 0.0, 0.6])
    for _ in range(100):
        mover.step(0.1)
    assert mover.position == pytest.approx([1.0, 1.0, 0.6])
    outside = WaypointMotion(type="waypoints", points=[[9.0, 0.0, 0.6]], speed=1.0)
    far = TargetMover(
        Target(position=[0.0, 0.0, 0.6], motion=outside), tank, np.random.default_rng(0)
    )
    for _ in range(50):
        far.step(0.1)
        assert tank.contains(far.position)


def approach_path(start: list[float], steps: int, **motion: float) -> np.ndarray:
    """Target positions, one per 0.1 s step, of an approach toward a vehicle at the origin."""
    tank = TankGeometry(URIS_TANK)  # a 4.5 m cylinder: 2.25 m from the center to the wall
    spec = ApproachMotion(type="approach", **motion)
    mover = TargetMover(Target(position=start, motion=spec), tank, np.random.default_rng(0))
    vehicle = np.array([0.0, 0.0, 0.6, 0.0])
    path = []
    for _ in range(steps):
        mover.step(0.1, vehicle)
        assert tank.contains(mover.position)
        path.append(mover.position)
    return np.array(path)


def test_approach_stops_at_its_distance_from_the_vehicle() -> None:
    path = approach_path([1.5, 0.0, 0.6], 200, distance=0.5, speed=0.1)
    gaps = np.hypot(path[:, 0], path[:, 1])
    assert gaps[0] == pytest.approx(1.49)  # 1 cm a step, straight at the vehicle
    assert min(gaps) == pytest.approx(0.5) and gaps[-1] == pytest.approx(0.5)
    assert path[-1, 1] == pytest.approx(0.0) and path[-1, 2] == 0.6


def test_approach_with_retreat_goes_to_and_fro_along_the_line() -> None:
    # 60 s at 0.1 m/s: three legs of 1 m and the first half-metre
    path = approach_path([0.0, 1.0, 0.6], 600, distance=0.5, retreat=1.5, speed=0.1)
    assert path[:, 0] == pytest.approx(0.0) and (path[:, 2] == 0.6).all()  # on the line
    gaps = np.hypot(path[:, 0], path[:, 1])
    steps = np.diff(gaps)
    assert np.abs(steps).max() <= 0.01 + 1e-9
    assert min(gaps) == pytest.approx(0.5) and max(gaps) == pytest.approx(1.5)
    turns = int(np.sum(np.sign(steps[1:]) * np.sign(steps[:-1]) < 0))
    assert turns >= 5  # out and back several times, not stuck at either end


def test_approach_retreat_turns_back_at_the_wall() -> None:
    xs = approach_path([1.0, 0.0, 0.6], 400, distance=0.5, retreat=4.0, speed=0.2)[:, 0]
    assert max(xs) <= 2.25 + 1e-9 and min(xs) == pytest.approx(0.5)
    assert xs[-1] < max(xs)  # it came back from the wall


# --------------------------------------------------------------------------- determinism


def run_mission(seed: int) -> tuple[np.ndarray, np.ndarray]:
    """30 s of URIS following a random-walk target with every noise source on."""
    profile = load("uris")
    rng = np.random.default_rng(seed)
    tank = TankGeometry(URIS_TANK)
    assert profile.sensors.camera is not None
    camera = Camera(profile.sensors.camera.model_copy(update={"dropout": 0.1}), 0.3, rng)
    positioning = Positioning(profile.sensors.positioning, rng)
    motion = RandomWalkMotion(type="random_walk", speed=0.15, turn_std=0.8, margin=0.5)
    target = TargetMover(Target(position=[1.3, 0.0, 0.6], motion=motion), tank, rng)
    vehicle = Vehicle(profile, VehicleStart(position=[0.0, 0.0, 0.6]))
    control = LowLevelControl(profile, hold_depth=0.6)
    poses, frames = [], []
    setpoint = np.zeros(3)
    for step in range(300):
        if step % 3 == 0:
            f = camera.observe(vehicle.eta, target.position)
            frames.append(list(f.values()))
            seen = f["target_seen"] > 0.0
            setpoint = np.array([0.3 * (f["f_x"] - 0.25), 0.0, 0.5 * f["f_y"] if seen else 0.3])
        eta_m, nu_m = positioning.measure(vehicle.eta, vehicle.nu)
        vehicle.step(control.step(setpoint, nu_m, eta_m), 0.1, tank)
        target.step(0.1)
        poses.append(np.concatenate([vehicle.eta, vehicle.nu, target.position]))
    return np.array(poses), np.array(frames)


def test_same_seed_same_trajectory() -> None:
    a_pose, a_frames = run_mission(7)
    b_pose, b_frames = run_mission(7)
    assert np.array_equal(a_pose, b_pose) and np.array_equal(a_frames, b_frames)
    c_pose, _ = run_mission(8)
    assert not np.array_equal(a_pose, c_pose)
    assert a_frames[:, -1].sum() > 10  # the target was seen: the test exercised the camera
