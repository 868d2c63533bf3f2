"""The simulated tank: vehicle dynamics, low-level control, sensors, tank and target.

The runner owns the loop; each piece is a class with one stepping method, so the loop's
order (sense, decide, control, integrate) stays visible there:

    vehicle.step(control.step(setpoint, nu_meas, eta_meas), control_period, tank, current)
"""

from missionkit.mission.base import wrap_angle
from missionkit.sim.control import (
    DepthController,
    LowLevelControl,
    ThrustAllocator,
    VelocityController,
)
from missionkit.sim.sensors import Camera, Positioning
from missionkit.sim.target import TargetMover
from missionkit.sim.vehicle import DOF_INDEX, SimulationDiverged, StepInfo, Vehicle
from missionkit.sim.world import TankGeometry

__all__ = [
    "DOF_INDEX",
    "Camera",
    "DepthController",
    "LowLevelControl",
    "Positioning",
    "SimulationDiverged",
    "StepInfo",
    "TankGeometry",
    "TargetMover",
    "ThrustAllocator",
    "Vehicle",
    "VelocityController",
    "wrap_angle",
]
