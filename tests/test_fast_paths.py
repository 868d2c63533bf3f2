"""The fast paths of the hot loop give exactly (bit for bit) what the plain code gives.

Each test holds a fast path against the straightforward formulation it replaced: the CSV
cell text, the CSV line, the positioning noise drawn in one call, the lazily computed
control force. (The compiled SONQL sweep is held to autograd in ``test_learning.py``.)
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np
import yaml

from missionkit.mission.base import wrap_angle
from missionkit.mission.models import VehicleStart
from missionkit.mission.profile import PositioningSpec, VehicleProfile
from missionkit.profiles import builtin_profile_path
from missionkit.sim import LowLevelControl, Vehicle
from missionkit.sim.sensors import Positioning
from missionkit.telemetry import RunDirectory, _cell


def plain_cell(v: object) -> object:
    """The cell formatter the fast path stands in for."""
    if v is None:
        return ""
    if isinstance(v, bool):
        return int(v)
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(round(v, 6))
    return v


def tricky_floats() -> list[float]:
    rng = np.random.default_rng(0)
    values = [0.0, -0.0, 1.0, -1.0, 2.0, 100.0, 0.5, 1e-4, -1e-4, 1e-5, 5e-7, 4.9999e-7]
    values += [0.00009999995, 0.00010000005, 123456.0000005, 1.0000005, 7.9999999e9, 8e9]
    values += [2.0**33, 1e16, 1e22, 5e-324, math.inf, -math.inf, math.nan]
    values += [float(np.nextafter(v, d)) for v in values[:20] for d in (math.inf, -math.inf)]
    values += (rng.choice([-1, 1], 3000) * 10.0 ** rng.uniform(-8, 11, 3000)).tolist()
    values += ((rng.integers(-(10**9), 10**9, 3000) + 0.5) / 1e6).tolist()  # ties at 1e-7
    values += rng.integers(0, 2**63, 3000, dtype=np.int64).view(np.float64).tolist()
    return values


def test_cell_text_is_repr_of_round() -> None:
    for v in tricky_floats() * 2:  # twice: the second pass reads the cache
        assert _cell(v) == str(plain_cell(v)), v
    for v in (None, True, False, 3, "learning", np.float64(0.25), np.float32(0.5)):
        assert _cell(v) == str(plain_cell(v))


def test_csv_lines_are_what_csv_writer_writes(tmp_path: Path) -> None:
    columns = [f"c{i}" for i in range(8)]
    run = RunDirectory.create(tmp_path / "run", columns, {"mission.yaml": "mission"})
    expected = io.StringIO()
    writer = csv.writer(expected)
    writer.writerow(columns)
    rng = np.random.default_rng(1)
    atoms: list[object] = ["learn_yaw", "a,b", 'say "hi"', "two\nlines", "cr\rx", "", None]
    atoms += [True, False, 7, 0.5, math.nan, -0.0, 1e-5, np.float64(0.1)]
    for _ in range(500):
        row = [
            atoms[int(rng.integers(len(atoms)))] if rng.random() < 0.9 else None for _ in columns
        ]
        run.row(row)
        writer.writerow([plain_cell(v) for v in row])
    run.close()
    assert (tmp_path / "run" / "telemetry.csv").read_bytes() == expected.getvalue().encode()


def test_positioning_noise_in_one_call_is_the_three_normal_calls() -> None:
    spec = PositioningSpec(position_noise=0.01, yaw_noise=0.02, velocity_noise=0.005)
    for noises in ((0.01, 0.02, 0.005), (0.0, 0.02, 0.0), (0.01, 0.0, 0.005)):
        pos = Positioning(spec, np.random.default_rng(7))
        pos.position_noise, pos.yaw_noise, pos.velocity_noise = noises
        ref = np.random.default_rng(7)
        eta, nu = np.array([0.3, -1.2, 0.6, 3.1]), np.array([0.2, -0.01, 0.03, 0.4])
        for _ in range(50):
            eta_m, nu_m = pos.measure(eta, nu)
            e, n = eta.copy(), nu.copy()
            if noises[0] > 0.0:
                e[:3] += ref.normal(0.0, noises[0], 3)
            if noises[1] > 0.0:
                e[3] += ref.normal(0.0, noises[1])
            e[3] = wrap_angle(float(e[3]))
            if noises[2] > 0.0:
                n += ref.normal(0.0, noises[2], 4)
            assert eta_m.tolist() == e.tolist() and nu_m.tolist() == n.tolist()


def test_control_force_is_the_allocation_of_the_last_thrusts() -> None:
    profile = VehicleProfile.model_validate(
        yaml.safe_load(builtin_profile_path("uris").read_text())
    )
    control = LowLevelControl(profile, hold_depth=0.6)
    vehicle = Vehicle(profile, VehicleStart(position=[0.0, 0.0, 0.6]))
    assert control.tau.tolist() == [0.0, 0.0, 0.0, 0.0]
    for k in range(30):
        thrusts = control.step([0.3, 0.0, 0.5 * (-1) ** k], vehicle.nu, vehicle.eta)
        assert np.array_equal(control.tau, control.allocator.matrix @ thrusts)
        vehicle.step(thrusts, profile.control_period)
    control.reset()
    assert control.tau.tolist() == [0.0, 0.0, 0.0, 0.0]
