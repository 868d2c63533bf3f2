"""The benchmarks still run (a short variant; their figures are not checked here)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_bench_runner_runs_and_breaks_a_step_down() -> None:
    script = str(ROOT / "benchmarks" / "bench_runner.py")
    options = ["--quick", "--repeat", "1", "--max-sim-time", "10", "--json"]
    done = subprocess.run(
        [sys.executable, script, "uris_follow", *options],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
    )
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    entry = result["uris_follow"]
    for key in ("out=None", "out=dir"):
        run = entry["runs"][key]
        assert run["sim_s"] >= 10.0 and run["steps"] > 0 and run["rtf"] > 0
        assert run["sweeps"] > 0  # learning was on
    components = entry["breakdown"]["components"]
    assert "  SONQL._sweep" in components and "5 vehicle: Vehicle.step" in components
    assert result["learner"]["sweep_us"] > 0
