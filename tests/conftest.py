"""Small missions of the tests' own for the runner and ``missionkit run`` tests.

The shipped missions are tuned over time; these stay short (a few hundred steps at most)
and only change when a test changes them.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml

SONQL = {
    "alpha": 0.1,
    "gamma": 0.9,
    "epsilon": 0.3,
    "hidden": [6],
    "database": {"size": 50, "density": 0.1},
}

#: URIS in the 4.5 m tank, 1.4 m behind a static target straight ahead; target following
#: learned (x and yaw) with SONQL, as in uris_follow.yaml but with a task list per test.
BASE_MISSION: dict[str, Any] = {
    "name": "tiny",
    "vehicle": "uris",
    "seed": 0,
    "world": {
        "tank": {"shape": "cylinder", "diameter": 4.5, "depth": 1.2},
        "hold_depth": 0.6,
        "vehicle": {"position": [-0.9, 0.0, 0.6], "yaw_deg": 0.0},
        "target": {"position": [0.5, 0.0, 0.6]},
    },
    "behaviors": {
        "wall_avoidance": {
            "type": "repulsion",
            "safety_distance": 0.25,
            "influence_distance": 0.6,
        },
        "teleoperation": {"type": "teleoperation"},
        "target_following": {
            "type": "sonql",
            "activation": {"when": "target_seen"},
            "dofs": {
                "x": {
                    "state": ["f_x", "df_x"],
                    "action": {"range": [-1.0, 1.0], "resolution": 21},
                    "reward": {
                        "regions": [{"variable": "f_x", "interval": [0.1, 0.4], "reward": 1}],
                        "default": -1,
                    },
                    "sonql": SONQL,
                },
                "yaw": {
                    "state": ["f_y", "df_y"],
                    "action": {"range": [-1.0, 1.0], "resolution": 21},
                    "reward": {
                        "regions": [
                            {"variable": "f_y", "interval": [-0.2, 0.2], "reward": 1},
                            {"variable": "f_y", "interval": [-0.4, 0.4], "reward": 0},
                        ],
                        "default": -1,
                    },
                    "sonql": SONQL,
                },
            },
        },
        "target_recovery": {
            "type": "recovery",
            "complement_of": "target_following",
            "yaw_rate": 0.5,
            "back_off": 0.5,
        },
    },
    "priority": ["wall_avoidance", "teleoperation", "target_following", "target_recovery"],
    "coordinator": {"type": "hybrid", "k": 2},
    "tasks": [
        {
            "name": "learn_yaw",
            "learn": ["target_following.yaw"],
            "idle": ["target_following.x"],
            "until": [{"duration": 4.5}],
        },
        {"name": "hold", "until": [{"duration": 1.5}]},
    ],
}

MissionWriter = Callable[..., Path]

#: A behavior plug-in's module (a spin at yaw rate ``RATE``, replaced by the test), for the
#: tests that write one to disk and edit it.
PLUGIN = """\
from typing import Literal

from pydantic import BaseModel

from missionkit.behaviors.base import Behavior, Observation, Response


class SpinSpec(BaseModel):
    type: Literal["spin"]


class Spin(Behavior[SpinSpec]):
    Spec = SpinSpec

    def step(self, obs: Observation) -> Response:
        return Response(1.0, self.action({"yaw": RATE}))
"""


def _write(
    directory: Path,
    tasks: list[dict[str, Any]] | None = None,
    file: str = "mission.yaml",
    **changes: Any,
) -> Path:
    data = copy.deepcopy(BASE_MISSION)
    if tasks is not None:
        data["tasks"] = copy.deepcopy(tasks)
    data.update(copy.deepcopy(changes))
    path = directory / file
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


@pytest.fixture(scope="session")
def make_mission() -> MissionWriter:
    """``make_mission(directory, tasks=None, file="mission.yaml", **top_level)``: a copy of
    :data:`BASE_MISSION` with those changes, written into ``directory``; its path."""
    return _write


@pytest.fixture
def write_mission(tmp_path: Path) -> MissionWriter:
    """Like :func:`make_mission`, into the test's ``tmp_path``."""

    def write(tasks: list[dict[str, Any]] | None = None, **kw: Any) -> Path:
        return _write(tmp_path, tasks, **kw)

    return write
