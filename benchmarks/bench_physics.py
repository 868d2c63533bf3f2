"""Physics steps per second for URIS and ODIN, side by side (not a test).

    .venv/bin/python benchmarks/bench_physics.py [--seconds SIM_S] [--repeat N]

Each vehicle runs closed loop in its tank (the 4.5 m URIS tank for both) with a turning
surge setpoint so the hull reaches the wall: physics alone (``Vehicle.step``), and the
physics plus the low-level control (``LowLevelControl.step`` every control period). Writes
``benchmarks/out/physics_steps.png``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import yaml

from missionkit.mission.models import CylinderTank, VehicleStart
from missionkit.mission.profile import VehicleProfile
from missionkit.profiles import builtin_profile_path
from missionkit.sim import LowLevelControl, TankGeometry, Vehicle

OUT = Path(__file__).parent / "out" / "physics_steps.png"


def load(name: str) -> VehicleProfile:
    return VehicleProfile.model_validate(yaml.safe_load(builtin_profile_path(name).read_text()))


def bench(name: str, sim_seconds: float, repeat: int) -> dict[str, float]:
    profile = load(name)
    tank = TankGeometry(CylinderTank(shape="cylinder", diameter=4.5, depth=1.2))
    period = profile.control_period
    periods = round(sim_seconds / period)
    per_period = max(1, round(period / profile.physics.dt))
    setpoint = np.zeros(len(profile.dofs))
    setpoint[profile.dofs.index("x")] = profile.max_velocity["x"]
    setpoint[profile.dofs.index("yaw")] = 0.2 * profile.max_velocity["yaw"]

    # Record a closed-loop thrust sequence once, then time the physics replaying it.
    vehicle = Vehicle(profile, VehicleStart(position=[0.0, 0.0, 0.6]))
    control = LowLevelControl(profile, hold_depth=0.6)
    thrusts = []
    for _ in range(periods):
        t = control.step(setpoint, vehicle.nu, vehicle.eta)
        thrusts.append(t)
        vehicle.step(t, period, tank)

    best_physics = best_loop = float("inf")
    for _ in range(repeat):
        vehicle = Vehicle(profile, VehicleStart(position=[0.0, 0.0, 0.6]))
        start = time.perf_counter()
        for t in thrusts:
            vehicle.step(t, period, tank)
        best_physics = min(best_physics, time.perf_counter() - start)

        vehicle = Vehicle(profile, VehicleStart(position=[0.0, 0.0, 0.6]))
        control = LowLevelControl(profile, hold_depth=0.6)
        start = time.perf_counter()
        for _ in range(periods):
            vehicle.step(control.step(setpoint, vehicle.nu, vehicle.eta), period, tank)
        best_loop = min(best_loop, time.perf_counter() - start)

    steps = periods * per_period
    return {
        "physics_steps_per_s": steps / best_physics,
        "loop_steps_per_s": steps / best_loop,
        "loop_real_time_factor": periods * period / best_loop,
        "collisions": float(vehicle.collisions),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=120.0, help="simulated seconds per run")
    parser.add_argument("--repeat", type=int, default=3, help="runs per vehicle (best is kept)")
    args = parser.parse_args()

    results = {name: bench(name, args.seconds, args.repeat) for name in ("uris", "odin")}
    print(f"{'':34s}{'uris':>12s}{'odin':>12s}")
    for key, label in (
        ("physics_steps_per_s", "physics steps/s (Vehicle.step)"),
        ("loop_steps_per_s", "physics steps/s (+ control)"),
        ("loop_real_time_factor", "x real time (physics + control)"),
        ("collisions", "collisions in the run"),
    ):
        row = "".join(f"{results[n][key]:12,.0f}" for n in ("uris", "odin"))
        print(f"{label:34s}{row}")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    OUT.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    names = ["uris", "odin"]
    x = np.arange(len(names))
    ax.bar(x - 0.2, [results[n]["physics_steps_per_s"] for n in names], 0.4, label="physics")
    ax.bar(x + 0.2, [results[n]["loop_steps_per_s"] for n in names], 0.4, label="+ control")
    ax.set_xticks(x, [n.upper() for n in names])
    ax.set_ylabel("physics steps per second")
    ax.set_title("missionkit.sim throughput")
    ax.legend()
    fig.tight_layout()
    fig.savefig(OUT, dpi=120)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
