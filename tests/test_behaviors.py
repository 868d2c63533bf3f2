"""Behaviors in hand-made situations, the learning protocol, the layer and the registry."""

from __future__ import annotations

import dataclasses
import importlib.metadata
import math
import sys
import time
import types
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pytest
import torch
import yaml
from pydantic import BaseModel, ValidationError

from missionkit.behaviors import BehaviorLayer, Observation, registry
from missionkit.behaviors.base import Behavior, derive_seed, wrap_angle
from missionkit.behaviors.learned import LearnedBehavior, RewardFunction
from missionkit.behaviors.preprogrammed import (
    Hover,
    Navigation,
    Recovery,
    Repulsion,
    Stroll,
    Teleoperation,
    Transit,
)
from missionkit.coordination import Response
from missionkit.mission import models
from missionkit.mission.profile import VehicleProfile
from missionkit.profiles import builtin_profile_path

torch.set_num_threads(1)

ROOT = Path(__file__).resolve().parents[1]


def profile(name: str) -> VehicleProfile:
    return VehicleProfile.model_validate(yaml.safe_load(builtin_profile_path(name).read_text()))


URIS = profile("uris")  # dofs x, z, yaw: non-holonomic
ODIN = profile("odin")  # dofs x, y, z, yaw: holonomic
assert URIS.dofs == ["x", "z", "yaw"] and ODIN.dofs == ["x", "y", "z", "yaw"]


def obs(
    t: float = 0.0,
    eta: tuple[float, float, float, float] = (0.0, 0.0, 0.6, 0.0),
    normal: tuple[float, float] = (1.0, 0.0),
    teleop: Mapping[str, float] | None = None,
    nu: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0),
    **readings: float,
) -> Observation:
    base = {"wall_distance": 2.0, "target_seen": 0.0, "f_x": 0.0, "df_x": 0.0}
    base.update(readings)
    return Observation(
        t=t,
        readings=base,
        eta=np.array(eta, dtype=float),
        nu=np.array(nu, dtype=float),
        wall_normal=np.array(normal, dtype=float),
        teleop=teleop,
        dt=0.3,
    )


def vec(r: Response, expected: list[float], a: float | None = None) -> None:
    np.testing.assert_allclose(r.action, expected, atol=1e-12)
    if a is not None:
        assert r.activation == pytest.approx(a)


def load_mission(name: str) -> models.Mission:
    return models.Mission.model_validate(yaml.safe_load((ROOT / "missions" / name).read_text()))


# --------------------------------------------------------------------------- repulsion

WALL = models.RepulsionBehavior(type="repulsion", safety_distance=0.25, influence_distance=0.6)


@pytest.mark.parametrize(
    ("d", "a"), [(1.0, 0.0), (0.6, 0.0), (0.425, 0.5), (0.25, 1.0), (0.1, 1.0)]
)
def test_repulsion_activation(d: float, a: float) -> None:
    r = Repulsion("w", WALL, URIS).step(obs(wall_distance=d))
    assert r.activation == pytest.approx(a)
    if a == 0.0:
        vec(r, [0.0, 0.0, 0.0])


def test_repulsion_wall_behind_pushes_forward() -> None:
    # Fig. 20: facing +x with the wall behind (the normal into the tank points +x).
    vec(Repulsion("w", WALL, URIS).step(obs(wall_distance=0.1)), [1.0, 0.0, 0.0], a=1.0)
    # Same situation facing +y (psi = 90 deg), wall at -y: still a forward push.
    r = Repulsion("w", WALL, URIS).step(
        obs(eta=(0.0, -1.9, 0.6, math.pi / 2), normal=(0.0, 1.0), wall_distance=0.1)
    )
    vec(r, [1.0, 0.0, 0.0])
    gain = WALL.model_copy(update={"gain": 0.5})
    vec(Repulsion("w", gain, ODIN).step(obs(wall_distance=0.1)), [0.5, 0.0, 0.0, 0.0])


def test_repulsion_wall_ahead_and_at_the_side() -> None:
    # Wall ahead: back off.
    r = Repulsion("w", WALL, URIS).step(obs(normal=(-1.0, 0.0), wall_distance=0.3))
    assert r.action[0] < 0 and r.action[2] == pytest.approx(0.0)
    # Wall on the left (port, -y) -> normal +y: ODIN sways right, URIS turns right
    # (the short way toward the normal) in proportion to the activation.
    left = obs(normal=(0.0, 1.0), wall_distance=0.1)
    vec(Repulsion("w", WALL, ODIN).step(left), [0.0, 1.0, 0.0, 0.0])
    vec(Repulsion("w", WALL, URIS).step(left), [0.0, 0.0, 1.0])
    mid = obs(normal=(0.0, 1.0), wall_distance=0.425)
    vec(Repulsion("w", WALL, URIS).step(mid), [0.0, 0.0, 0.5], a=0.5)
    # Already turning left (r < 0): it keeps turning that way, the long way round.
    spinning = Observation(
        t=0.0,
        readings=left.readings,
        eta=left.eta,
        nu=np.array([0.0, 0.0, 0.0, -0.3]),
        wall_normal=left.wall_normal,
    )
    vec(Repulsion("w", WALL, URIS).step(spinning), [0.0, 0.0, -1.0])
    # Wall behind-left: surge by the x component, turn by the y one.
    h = math.sqrt(0.5)
    diag = obs(normal=(h, h), wall_distance=0.1)
    vec(Repulsion("w", WALL, URIS).step(diag), [h, 0.0, h])


def test_repulsion_with_lookahead_repels_from_where_the_velocity_takes_it() -> None:
    ahead = WALL.model_copy(update={"lookahead": 1.0})
    walls = ((0.7, -1.0, 0.0), (3.0, 1.0, 0.0))  # 0.7 m ahead (+x), beyond the 0.6 m reach

    def moving(u: float, v: float = 0.0, psi: float = 0.0) -> Observation:
        o = obs(eta=(0.0, 0.0, 0.6, psi), nu=(u, v, 0.0, 0.0), wall_distance=0.7)
        return dataclasses.replace(o, wall_normal=np.array([-1.0, 0.0]), walls=walls)

    here = WALL.model_copy(update={"lookahead": 0.0})
    assert Repulsion("w", here, URIS).step(moving(0.3)).activation == 0.0  # where it is
    # at 0.3 m/s toward the wall, in 1 s it is 0.4 m from it: (0.6 - 0.4) / (0.6 - 0.25)
    r = Repulsion("w", ahead, URIS).step(moving(0.3))
    assert r.activation == pytest.approx(0.2 / 0.35) and r.action[0] < 0.0  # it backs off
    assert Repulsion("w", ahead, URIS).step(moving(-0.3)).activation == 0.0  # going away
    # sliding sideways into it (facing +y, sway v < 0 is toward +x): the slide counts too
    r = Repulsion("w", ahead, URIS).step(moving(0.0, -0.3, math.pi / 2))
    assert r.activation == pytest.approx(0.2 / 0.35)
    # in a corner the wall it will be nearest to is the one repelled from, not the nearest
    corner = ((0.5, -1.0, 0.0), (0.7, 0.0, -1.0))  # +x 0.5 m away, +y 0.7 m, going +y
    r = Repulsion("w", ahead, URIS).step(
        dataclasses.replace(moving(0.4, 0.0, math.pi / 2), walls=corner)
    )
    assert r.activation == pytest.approx((0.6 - 0.3) / 0.35) and r.action[0] < 0.0


# --------------------------------------------------------------------------- teleop, recovery

TELEOP = models.TeleoperationBehavior(type="teleoperation")


def test_teleoperation_on_and_off() -> None:
    b = Teleoperation("op", TELEOP, URIS)
    vec(b.step(obs(teleop={"x": -0.5, "y": 0.3, "yaw": 0.8})), [-0.5, 0.0, 0.8], a=1.0)
    vec(b.step(obs(teleop=None)), [0.0, 0.0, 0.0], a=0.0)


def test_recovery_complements_its_peer() -> None:
    spec = models.RecoveryBehavior(type="recovery", complement_of="follow", yaw_rate=0.5)
    b = Recovery("rec", spec, URIS)
    assert b.depends_on == ("follow",)
    peers: dict[str, Response] = {}
    b.bind(peers)
    for a_follow, expected in ((1.0, 0.0), (0.0, 1.0), (0.3, 0.7)):
        peers["follow"] = Response(a_follow, [0.2, 0.0, 0.1])
        r = b.step(obs())
        assert r.activation == pytest.approx(expected)
        vec(r, [0.0, 0.0, 0.5] if expected else [0.0, 0.0, 0.0])
    peers.clear()
    with pytest.raises(RuntimeError, match="follow"):
        b.step(obs())


def test_recovery_rule_and_vertical_sweep() -> None:
    spec = models.RecoveryBehavior(
        type="recovery", yaw_rate=0.4, heave_amplitude=0.3, heave_period=8.0
    )
    b = Recovery("rec", spec, ODIN)
    vec(b.step(obs(t=2.0, target_seen=0.0)), [0.0, 0.0, 0.3, 0.4], a=1.0)  # sin(pi/2)
    vec(b.step(obs(t=6.0, target_seen=0.0)), [0.0, 0.0, -0.3, 0.4])
    assert b.step(obs(target_seen=1.0)).activation == 0.0


# --------------------------------------------------------------------------- guided


def transit(goal: list[float], **kw: Any) -> models.TransitBehavior:
    return models.TransitBehavior(type="transit", goal=goal, **kw)


def test_transit_non_holonomic_turns_toward_the_goal() -> None:
    # Facing +x; body y is starboard, so a goal at -y is to the left: turn left (yaw < 0).
    left = Transit("go", transit([0.0, -1.0, 0.6]), URIS).step(obs())
    vec(left, [0.0, 0.0, -1.0], a=1.0)
    right = Transit("go", transit([0.5, 1.0, 0.6]), URIS).step(obs())
    assert right.action[2] > 0 and right.action[0] > 0
    ahead = Transit("go", transit([2.0, 0.0, 0.6], speed=0.6), URIS).step(obs())
    vec(ahead, [0.6, 0.0, 0.0])
    behind = Transit("go", transit([-2.0, 0.0, 0.6]), URIS).step(obs(eta=(0, 0, 0.6, 0.1)))
    assert behind.action[0] == 0.0 and abs(behind.action[2]) == pytest.approx(1.0)
    # Close to the goal it slows down: no faster than its tightest turn can still reach it,
    # a surge of yaw_max d / 2 of the yaw rate it may use (half of it, halfway into the
    # tolerance): 0.1 m from the goal, 0.0125 m/s.
    near = Transit("go", transit([0.1, 0.0, 0.6], speed=0.6, tolerance=0.2), URIS).step(obs())
    top = URIS.max_velocity
    vec(near, [0.5 * (0.5 * top["yaw"]) * 0.1 / top["x"], 0.0, 0.0])
    # Sliding to starboard as fast as it surges, its course is 45 degrees to starboard of
    # its heading: a goal dead ahead by the heading lies 45 degrees to port of the course.
    sliding = obs(nu=(0.1, 0.1, 0.0, 0.0))
    turn = np.array([0.6 * math.cos(math.pi / 4), 0.0, -1.0])  # full yaw rate to port
    to_goal = Transit("go", transit([2.0, 0.0, 0.6]), URIS).step(sliding)
    vec(to_goal, list(turn / np.linalg.norm(turn)))  # an action is at most of norm 1
    # Heading matters: facing +y (psi = 90 deg) the goal at +x is to the left.
    facing_y = Transit("go", transit([2.0, 0.0, 0.6]), URIS).step(
        obs(eta=(0.0, 0.0, 0.6, math.pi / 2))
    )
    assert facing_y.action[2] < 0


def test_a_reversing_vehicle_steers_its_course_the_short_way() -> None:
    """Backing up (its course astern, at pi), a goal to port lies to starboard of the
    course: a yaw to starboard swings the stern toward it. The bearing to the course,
    -3 pi / 2 unwrapped, is +pi / 2 wrapped (unwrapped, it would turn the wrong way)."""
    backing = obs(nu=(-0.1, 0.0, 0.0, 0.0))
    to_port = Transit("go", transit([0.0, -1.0, 0.6]), URIS).step(backing)
    assert to_port.action[2] == pytest.approx(1.0)
    assert to_port.action[0] == pytest.approx(0.0, abs=1e-12)  # abeam of the course


@pytest.mark.parametrize(
    ("a", "wrapped"),
    [(0.0, 0.0), (math.pi, -math.pi), (-math.pi, -math.pi), (3 * math.pi / 2, -math.pi / 2)],
)
def test_angles_wrap_to_minus_pi_pi(a: float, wrapped: float) -> None:
    assert wrap_angle(a) == pytest.approx(wrapped)
    assert wrap_angle(a + 4 * math.pi) == pytest.approx(wrapped)


def test_transit_holonomic_moves_directly() -> None:
    vec(Transit("go", transit([0.0, -1.0, 0.6]), ODIN).step(obs()), [0.0, -0.6, 0.0, 0.0])
    vec(Transit("go", transit([0.0, 0.0, 1.6]), ODIN).step(obs()), [0.0, 0.0, 0.6, 0.0])


def test_hover_holds_the_start_or_given_position() -> None:
    spec = models.HoverBehavior(type="hover")
    b = Hover("hold", spec, ODIN)
    vec(b.step(obs(eta=(1.0, 1.0, 0.6, 0.0))), [0.0, 0.0, 0.0, 0.0], a=1.0)
    vec(b.step(obs(eta=(1.5, 1.0, 0.6, 0.0))), [-0.5, 0.0, 0.0, 0.0])
    b.reset()  # a new hold position at the next step
    vec(b.step(obs(eta=(1.5, 1.0, 0.6, 0.0))), [0.0, 0.0, 0.0, 0.0])
    fixed = Hover("hold", models.HoverBehavior(type="hover", position=[0, 0, 0.6], gain=2.0), ODIN)
    vec(fixed.step(obs(eta=(0.0, 0.2, 0.6, 0.0))), [0.0, -0.4, 0.0, 0.0])
    vec(fixed.step(obs(eta=(0.0, 3.0, 0.6, 0.0))), [0.0, -1.0, 0.0, 0.0])  # capped


def test_stroll_is_seeded_and_turns_on_schedule() -> None:
    spec = models.StrollBehavior(type="stroll", speed=0.4, turn_interval=5.0)

    def headings(name: str, seed: int) -> list[float]:
        b = Stroll(name, spec, ODIN, seed)
        out = []
        for i in range(12):  # 0 .. 11 s: turns at 0, 5, 10
            b.step(obs(t=float(i)))
            out.append(b.heading)
        return out

    h = headings("s", 1)
    assert h == headings("s", 1)
    assert h != headings("s", 2) and h != headings("other", 1)
    assert len(set(h[0:5])) == 1 and len(set(h[5:10])) == 1 and h[0] != h[5] != h[10]
    b = Stroll("s", spec, ODIN, 1)
    r = b.step(obs(eta=(0.0, 0.0, 0.6, 0.3)))
    vec(r, [0.4 * math.cos(b.heading - 0.3), 0.4 * math.sin(b.heading - 0.3), 0.0, 0.0])


def test_navigation_advances_and_loops() -> None:
    pts = [[1.0, 0.0, 0.6], [1.0, 1.0, 0.6]]
    spec = models.NavigationBehavior(type="navigation", waypoints=pts, tolerance=0.2, speed=0.5)
    b = Navigation("nav", spec, ODIN)
    vec(b.step(obs()), [0.5, 0.0, 0.0, 0.0])
    assert b.waypoint == 0
    r = b.step(obs(eta=(0.9, 0.0, 0.6, 0.0)))  # within tolerance of the first
    assert b.waypoint == 1
    vec(r, [0.1 / math.hypot(0.1, 1.0) * 0.5, 1.0 / math.hypot(0.1, 1.0) * 0.5, 0.0, 0.0])
    b.step(obs(eta=(1.0, 0.95, 0.6, 0.0)))
    assert b.waypoint == 1 and b.finished  # no loop: stays at the last
    looping = Navigation("nav", spec.model_copy(update={"loop": True}), ODIN)
    looping.step(obs(eta=(1.0, 0.0, 0.6, 0.0)))
    looping.step(obs(eta=(1.0, 1.0, 0.6, 0.0)))
    assert looping.waypoint == 0 and not looping.finished


def test_activation_rules() -> None:
    spec = transit([2.0, 0.0, 0.6], activation=models.Activation(when="target_lost"))
    b = Transit("go", spec, URIS)
    assert b.step(obs(target_seen=1.0)).activation == 0.0
    assert b.step(obs(target_seen=0.0)).activation == 1.0


# --------------------------------------------------------------------------- sonql


def dof_spec(lost: float | None = None, **sonql: Any) -> models.SonqlDof:
    return models.SonqlDof.model_validate(
        {
            "state": ["f_x", "df_x"],
            "reward": {
                "regions": [
                    {"variable": "f_x", "interval": [0.1, 0.4], "reward": 1.0},
                    {"variable": "f_x", "interval": [0.4, 0.5], "reward": 0.0},
                    {"variable": "f_x", "interval": [0.0, 0.1], "reward": 0.0},
                ],
                "default": -1.0,
                "lost": lost,
            },
            "sonql": {"alpha": 0.1, "gamma": 0.9, "epsilon": 0.3, **sonql},
        }
    )


def follower(seed: int = 0, lost: float | None = None, **sonql: Any) -> LearnedBehavior:
    spec = models.SonqlBehavior(type="sonql", dofs={"x": dof_spec(lost, **sonql)})
    return LearnedBehavior("follow", spec, URIS, seed)


def test_reward_regions_first_match() -> None:
    fn = RewardFunction(dof_spec().reward)
    for fx, r in ((0.2, 1.0), (0.45, 0.0), (0.05, 0.0), (0.6, -1.0), (0.4, -1.0), (-0.2, -1.0)):
        assert fn({"f_x": fx}) == r, fx
    spec = models.RewardSpec.model_validate(
        {
            "regions": [
                {"variables": ["f_x", "f_y"], "center": [0.0, 0.0], "radius": 0.2, "reward": 1},
                {"variable": "f_x", "interval": [-0.5, 0.5], "reward": 0},
            ],
            "default": -1,
        }
    )
    fn = RewardFunction(spec)
    assert fn({"f_x": 0.1, "f_y": 0.1}) == 1.0  # inside the circle, first match wins
    assert fn({"f_x": 0.3, "f_y": 0.0}) == 0.0
    assert fn({"f_x": 0.1, "f_y": 0.3}) == 0.0  # outside the circle, inside the interval
    assert fn({"f_x": 0.9, "f_y": 0.0}) == -1.0


def test_sonql_activation_rule() -> None:
    b = follower()
    b.set_mode("x", "learning")
    r = b.step(obs(target_seen=1.0, f_x=0.3))
    assert r.activation == 1.0
    lost = b.step(obs(target_seen=0.0, f_x=0.3))
    assert lost == Response(0.0, [0.0, 0.0, 0.0])
    always = LearnedBehavior(
        "f",
        models.SonqlBehavior(
            type="sonql", activation=models.Activation(when="always"), dofs={"x": dof_spec()}
        ),
        URIS,
    )
    assert always.step(obs(target_seen=0.0)).activation == 1.0
    # ... but a frame without the target is no state of the camera's (it reads 0 there):
    # nothing to learn from, nothing proposed
    always.set_mode("x", "learning")
    u = always.unit("x")
    for seen in (0.0, 0.0, 1.0, 0.0, 1.0, 1.0):
        always.feedback(always.step(obs(target_seen=seen, f_x=0.2)).action)
    assert len(u.learner.database) == 1 and len(u.rewards) == 1  # the last two frames
    assert always.step(obs(target_seen=0.0)) == Response(1.0, [0.0, 0.0, 0.0])
    # a state of other sensors has one whether the target is seen or not
    walls = models.SonqlDof.model_validate(
        {
            "state": ["wall_distance"],
            "reward": {"regions": [{"variable": "wall_distance", "interval": [1, 3], "reward": 1}]},
            "sonql": {"alpha": 0.1, "gamma": 0.9, "epsilon": 0.3},
        }
    )
    keep_off = LearnedBehavior(
        "k",
        models.SonqlBehavior(
            type="sonql", activation=models.Activation(when="always"), dofs={"x": walls}
        ),
        URIS,
    )
    keep_off.set_mode("x", "learning")
    for _ in range(3):
        keep_off.feedback(keep_off.step(obs(target_seen=0.0)).action)
    assert len(keep_off.unit("x").learner.database) == 2


def test_learning_uses_the_executed_action() -> None:
    b = follower()
    b.set_mode("x", "learning")
    u = b.unit("x")
    db = u.learner.database
    b.step(obs(target_seen=1.0, f_x=0.6, df_x=0.0))
    b.feedback(np.array([0.37, 0.0, 0.2]))  # the coordinated action, not the proposal
    assert u.reward is None and len(db) == 0
    b.step(obs(target_seen=1.0, f_x=0.3, df_x=-0.3))
    assert len(db) == 1 and u.iterations == 1
    np.testing.assert_allclose(db.matrix[0], [0.6, 0.0, 0.37, 1.0, 0.3, -0.3])
    assert u.reward == 1.0 and u.mean_reward == 1.0
    assert u.learner.sweeps > 0  # learn() ran
    # No feedback after a step: nothing to learn from at the next one.
    b.step(obs(target_seen=1.0, f_x=0.2, df_x=0.0))
    assert len(db) == 1 and u.reward == 1.0
    # The target lost at t: no sample at t + 1, and no reward.
    b.feedback(np.array([0.1, 0.0, 0.0]))
    b.step(obs(target_seen=0.0))
    b.feedback(np.array([0.0, 0.0, 0.0]))
    b.step(obs(target_seen=1.0, f_x=0.2))
    assert len(db) == 1 and u.reward is None


@pytest.mark.parametrize(
    ("mode", "samples"), [("learning", 1), ("adapting", 1), ("greedy", 0), ("idle", 0)]
)
def test_losing_the_target_is_a_sample_with_a_lost_reward(mode: str, samples: int) -> None:
    """(s_t, a_t, lost, s_t): the action after which the target left the view, as if the
    vehicle had stayed where it last saw it."""
    b = follower(lost=-0.5)
    u = b.unit("x")
    db = u.learner.database
    b.set_mode("x", mode)  # type: ignore[arg-type]
    b.step(obs(target_seen=1.0, f_x=0.6, df_x=0.1))
    b.feedback(np.array([-0.4, 0.0, 0.0]))
    b.step(obs(target_seen=0.0))  # lost after a_t = -0.4
    assert len(db) == samples
    if samples:
        np.testing.assert_allclose(db.matrix[0], [0.6, 0.1, -0.4, -0.5, 0.6, 0.1])
    assert u.reward is None and len(u.rewards) == 0  # not a reward of the regions
    b.feedback(np.zeros(3))
    b.step(obs(target_seen=0.0))  # still lost: no state to learn from
    b.feedback(np.zeros(3))
    b.step(obs(target_seen=1.0, f_x=0.3))  # found again: a new episode begins
    assert len(db) == samples
    # Without a lost reward (the papers' protocol), losing the target is no sample.
    b = follower()
    b.set_mode("x", mode)  # type: ignore[arg-type]
    b.step(obs(target_seen=1.0, f_x=0.6))
    b.feedback(np.array([-0.4, 0.0, 0.0]))
    b.step(obs(target_seen=0.0))
    assert len(b.unit("x").learner.database) == 0


def test_idle_outputs_zero_and_greedy_does_not_learn() -> None:
    b = follower()
    u = b.unit("x")
    b.set_mode("x", "idle")
    for fx in (0.6, 0.5, 0.3):
        r = b.step(obs(target_seen=1.0, f_x=fx))
        b.feedback(np.array([0.5, 0.0, 0.0]))
        assert r.activation == 1.0 and r.action[0] == 0.0 and not u.exploratory
    assert len(u.learner.database) == 0 and u.reward == 1.0  # rewards still measured
    b.set_mode("x", "greedy")
    for fx in (0.6, 0.5, 0.3):
        r = b.step(obs(target_seen=1.0, f_x=fx))
        b.feedback(r.action)
        assert r.action[0] == u.learner.greedy_action([fx, 0.0]) and not u.exploratory
    assert len(u.learner.database) == 0 and u.iterations == 0
    with pytest.raises(ValueError, match="mode"):
        b.set_mode("x", "sleep")  # type: ignore[arg-type]


def test_adapting_learns_but_acts_greedily() -> None:
    b = follower()
    u = b.unit("x")
    b.set_mode("x", "adapting")
    fxs = np.linspace(0.7, -0.1, 30)
    for fx in fxs:
        r = b.step(obs(target_seen=1.0, f_x=float(fx)))
        b.feedback(r.action)
        # The proposal is the greedy action of the weights after this step's learning.
        assert r.action[0] == u.learner.greedy_action([fx, 0.0]) and not u.exploratory
    assert u.iterations == len(fxs) - 1 and len(u.learner.database) > 0
    assert u.learner.sweeps > 0


@pytest.mark.parametrize(("adapt_below", "sweeps"), [(0.95, False), (None, True)])
def test_adapting_sweeps_only_while_the_rewards_fall_short(
    adapt_below: float | None, sweeps: bool
) -> None:
    """With every reward 1 (f_x in the band) the default bar is met: samples, no sweeps."""
    b = follower(adapt_below=adapt_below)
    u = b.unit("x")
    b.set_mode("x", "adapting")
    for _ in range(10):
        b.feedback(b.step(obs(target_seen=1.0, f_x=0.3)).action)
    assert u.mean_reward == 1.0 and u.iterations == 9
    assert (u.learner.sweeps > 0) is sweeps


def test_rolling_mean_of_the_last_20_rewards() -> None:
    b = follower()
    u = b.unit("x")
    assert math.isnan(u.mean_reward)
    b.step(obs(target_seen=1.0, f_x=0.9))
    for i in range(30):  # 10 rewards of -1 then 20 of 1
        b.step(obs(target_seen=1.0, f_x=0.9 if i < 10 else 0.2))
        if i == 9:
            assert u.mean_reward == -1.0
    assert u.mean_reward == 1.0 and u.rewards.full and len(u.rewards) == 20
    b.reset()
    assert math.isnan(u.mean_reward)


def test_seeds_are_deterministic_and_per_dof() -> None:
    assert derive_seed(0, "follow", "x") == derive_seed(0, "follow", "x")
    assert derive_seed(0, "follow", "x") != derive_seed(0, "follow", "yaw")
    assert derive_seed(0, "follow", "x") != derive_seed(1, "follow", "x")
    assert follower(seed=3).unit("x").seed == derive_seed(3, "follow", "x")

    def actions(seed: int) -> list[float]:
        b = follower(seed)
        b.set_mode("x", "learning")
        out = []
        for i in range(8):
            r = b.step(obs(target_seen=1.0, f_x=0.1 * i))
            b.feedback(r.action)
            out.append(float(r.action[0]))
        return out

    assert actions(5) == actions(5)
    assert actions(5) != actions(6)


def test_sweeps_per_step_follow_the_behavior_period_unless_set() -> None:
    """Unset, a DOF sweeps 10 times per 0.3 s of its vehicle's period; set, as set."""
    spec = models.SonqlBehavior(type="sonql", dofs={"x": dof_spec()})
    uris = LearnedBehavior("follow", spec, URIS).unit("x").learner.settings
    odin = LearnedBehavior("follow", spec, ODIN).unit("x").learner.settings
    assert (URIS.behavior_period, ODIN.behavior_period) == (0.3, 0.8)
    assert (uris.sweeps_per_step, odin.sweeps_per_step) == (10, 27)
    own = models.SonqlBehavior(type="sonql", dofs={"x": dof_spec(sweeps_per_step=4)})
    assert LearnedBehavior("follow", own, ODIN).unit("x").learner.settings.sweeps_per_step == 4
    # per-sample updates: one sweep a step, whatever the period (every sample once)
    papers = models.SonqlBehavior(type="sonql", dofs={"x": dof_spec(update="per_sample")})
    for profile in (URIS, ODIN):
        got = LearnedBehavior("follow", papers, profile).unit("x").learner.settings
        assert (got.update, got.sweeps_per_step) == ("per_sample", 1)
    assert uris.update == "batch"


def test_learner_swap_and_checkpoint(tmp_path: Path) -> None:
    b = follower(sweeps_per_step=2)
    u = b.unit("x")
    assert u.learner.settings.sweeps_per_step == 2
    b.set_mode("x", "learning")
    for fx in (0.6, 0.5, 0.4, 0.3):
        b.feedback(b.step(obs(target_seen=1.0, f_x=fx)).action)
    path = u.learner.save(tmp_path / "x.pt")
    other = follower(seed=9)
    other.unit("x").load_weights(path)
    assert len(other.unit("x").learner.database) == len(u.learner.database)
    s = np.array([[0.2, 0.0]])
    np.testing.assert_allclose(other.unit("x").learner.q(s, [0.5]), u.learner.q(s, [0.5]))
    from missionkit.learning.sonql import SONQL

    with pytest.raises(ValueError, match="state"):
        other.unit("x").learner = SONQL.from_settings(state_dim=3)
    with pytest.raises(KeyError, match="yaw"):
        other.unit("yaw")


def test_sonql_dof_must_be_controlled() -> None:
    spec = models.SonqlBehavior(type="sonql", dofs={"y": dof_spec()})
    with pytest.raises(ValueError, match="not controlled"):
        LearnedBehavior("follow", spec, URIS)


# --------------------------------------------------------------------------- layer


def test_layer_of_uris_follow() -> None:
    mission = load_mission("uris_follow.yaml")
    layer = BehaviorLayer.from_mission(mission, URIS)
    assert list(layer.units) == ["target_following.x", "target_following.yaw"]
    order = layer.order
    assert order.index("target_recovery") > order.index("target_following")
    layer.reset_episode()
    seen = layer.step(obs(target_seen=1.0, f_x=0.3, f_y=0.0, df_y=0.0))
    assert set(seen) == set(mission.behaviors)
    assert seen["target_following"].activation == 1.0
    assert seen["target_recovery"].activation == 0.0
    layer.feedback(np.zeros(3))
    lost = layer.step(obs(target_seen=0.0, f_y=0.0, df_y=0.0))
    assert lost["target_recovery"].activation == 1.0
    vec(lost["target_recovery"], [0.0, 0.0, 0.5])
    layer.set_mode("target_following.yaw", "learning")
    assert layer.unit("target_following.yaw").mode == "learning"
    with pytest.raises(KeyError, match="did you mean"):
        layer.unit("target_following.yw")
    with pytest.raises(ValueError, match="3 element"):
        layer.feedback(np.zeros(2))
    # Only recovery active: its dependency is still stepped for its activation.
    out = layer.step(obs(target_seen=1.0, f_x=0.3, f_y=0.0, df_y=0.0), ["target_recovery"])
    assert set(out) == {"target_following", "target_recovery"}
    assert out["target_recovery"].activation == 0.0


def test_layer_checkpoints_and_telemetry(tmp_path: Path) -> None:
    mission = load_mission("uris_wall.yaml")
    layer = BehaviorLayer(mission, URIS, seed=4)
    assert layer.learned_dofs() == ["target_following.x", "target_following.yaw"]
    ref = "target_following.yaw"
    assert layer.dof_state_names(ref) == ("f_y", "df_y")
    assert np.isnan(layer.dof_telemetry(ref).state).all()  # before the first step
    layer.set_modes({ref: "learning", "target_following.x": "idle"})
    priority = ["wall_avoidance", "target_following", "target_recovery"]
    for i in range(5):
        out = layer.step(obs(target_seen=1.0, f_x=0.3, f_y=0.075 * i, df_y=0.1), priority)
        layer.feedback(out["target_following"].action)
    st = layer.dof_telemetry(ref)
    np.testing.assert_allclose(st.state, [0.3, 0.1])
    assert layer.dof_reward(ref) == 0.0 and st.reward == 0.0  # 0.2 <= |f_y| < 0.4
    assert st.iterations == 4 and st.epsilon == 0.3 and st.mode == "learning"
    assert layer.dof_telemetry("target_following.x").iterations == 0  # idle
    assert layer.divergence_reason(ref) is None and layer.newly_diverged() == []
    saved = layer.save_weights(tmp_path / "weights")
    assert sorted(p.name for p in saved.values()) == [
        "target_following.x.pt",
        "target_following.yaw.pt",
    ]
    fresh = BehaviorLayer.from_mission(mission, URIS, seed=5)
    assert fresh.load_weights(tmp_path) == layer.learned_dofs()  # a run directory works too
    assert fresh.unit(ref).iterations == 4
    s = np.array([[0.1, 0.0]])
    np.testing.assert_array_equal(
        fresh.unit(ref).learner.q(s, [0.2]), layer.unit(ref).learner.q(s, [0.2])
    )
    with pytest.raises(FileNotFoundError, match=r"target_following\.yaw\.pt"):
        fresh.load_weights(tmp_path / "nothing")
    # A learner that diverges is reported once.
    learner = layer.unit(ref).learner
    learner.diverged, learner.divergence_reason = True, "test"
    assert layer.newly_diverged() == [ref] and layer.newly_diverged() == []
    assert layer.divergence_reason(ref) == "test"


def test_layer_dependency_errors() -> None:
    rec = models.RecoveryBehavior
    cyc = {
        "a": rec(type="recovery", complement_of="b"),
        "b": rec(type="recovery", complement_of="a"),
    }
    with pytest.raises(ValueError, match="cycle: a -> b -> a"):
        BehaviorLayer(cyc, URIS)
    with pytest.raises(ValueError, match="did you mean 'follow'"):
        BehaviorLayer({"follow": TELEOP, "r": rec(type="recovery", complement_of="folow")}, URIS)


# --------------------------------------------------------------------------- registry


class SweepSpec(BaseModel):
    type: Literal["sweep"]
    amplitude: float = 0.5


class Sweep(Behavior[SweepSpec]):
    Spec = SweepSpec

    def step(self, obs: Observation) -> Response:
        return Response(1.0, self.action({"yaw": self.spec.amplitude}))


@pytest.fixture
def fake_plugins(monkeypatch: pytest.MonkeyPatch) -> list[importlib.metadata.EntryPoint]:
    module = types.ModuleType("mk_fake_plugin")
    module.Sweep = Sweep  # type: ignore[attr-defined]
    module.NotABehavior = SweepSpec  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "mk_fake_plugin", module)
    eps: list[importlib.metadata.EntryPoint] = []

    def entry_points(group: str) -> list[importlib.metadata.EntryPoint]:
        return [e for e in eps if e.group == group]

    monkeypatch.setattr(importlib.metadata, "entry_points", entry_points)
    monkeypatch.setattr(registry, "_discovered", None)
    return eps


def ep(name: str, value: str) -> importlib.metadata.EntryPoint:
    return importlib.metadata.EntryPoint(name=name, value=value, group=registry.ENTRY_POINT_GROUP)


def test_builtin_types_match_the_models() -> None:
    assert set(registry.BUILTIN_CLASSES) == set(models.BUILTIN_BEHAVIORS)
    for name, cls in registry.BUILTIN_CLASSES.items():
        assert cls.Spec is models.BUILTIN_BEHAVIORS[name]
    with pytest.raises(ValueError, match="did you mean 'stroll'"):
        registry.behavior_class("strol")


def test_entry_point_plugin(fake_plugins: list[importlib.metadata.EntryPoint]) -> None:
    fake_plugins.append(ep("sweep", "mk_fake_plugin:Sweep"))
    (closed,) = registry.plugin_specs(refresh=True).values()
    assert issubclass(closed, SweepSpec) and registry.behavior_class("sweep") is Sweep
    layer = BehaviorLayer({"scan": closed(type="sweep", amplitude=0.3)}, URIS)
    vec(layer.step(obs())["scan"], [0.0, 0.0, 0.3], a=1.0)
    # SweepSpec is a plain BaseModel, which drops unknown keys: the loader's refuses them
    with pytest.raises(ValidationError, match="amplitud\n  Extra inputs are not permitted"):
        closed(type="sweep", amplitud=0.3)
    assert registry.plugin_specs() == {"sweep": closed}  # one subclass, not one each call


def test_broken_plugin_names_its_entry_point(
    fake_plugins: list[importlib.metadata.EntryPoint],
) -> None:
    fake_plugins.extend(
        [
            ep("sweep", "mk_fake_plugin:Sweep"),
            ep("ghost", "mk_no_such_module:Ghost"),
            ep("spec", "mk_fake_plugin:NotABehavior"),
            ep("wrongname", "mk_fake_plugin:Sweep"),
        ]
    )
    with pytest.raises(registry.PluginError) as info:
        registry.plugin_specs(refresh=True)
    msg = str(info.value)
    assert "'ghost = mk_no_such_module:Ghost'" in msg and "ModuleNotFoundError" in msg
    assert "'spec = mk_fake_plugin:NotABehavior'" in msg and "not a subclass" in msg
    assert "declares type 'sweep', not 'wrongname'" in msg
    assert registry.plugin_specs(strict=False) == {"sweep": registry._closed(SweepSpec)}
    assert len(registry.plugin_errors()) == 3
    assert registry.behavior_class("sweep") is Sweep  # the good one still works
    with pytest.raises(ValueError, match=r"broken plug-ins:\n.*'ghost = mk_no_such_module"):
        registry.behavior_class("ghost")


def test_a_mission_naming_a_broken_plugins_type_is_told_why(
    fake_plugins: list[importlib.metadata.EntryPoint], tmp_path: Path
) -> None:
    """It was told the type is unknown, the plug-in's error left to a warning line (and to
    nothing at all through the Python API)."""
    from missionkit.mission.errors import MissionInvalid
    from missionkit.runner import load

    fake_plugins.append(ep("ghost", "mk_no_such_module:Ghost"))
    text = (ROOT / "missions" / "uris_wall.yaml").read_text(encoding="utf-8")
    mission = tmp_path / "m.yaml"
    mission.write_text(text.replace("type: recovery", "type: ghost", 1), encoding="utf-8")
    with pytest.raises(MissionInvalid) as info:
        load(mission)
    (d,) = info.value.diagnostics
    assert d.path == "behaviors.target_recovery.type"
    assert d.message.startswith("behavior type 'ghost' cannot be used: behavior plug-in ")
    assert "'ghost = mk_no_such_module:Ghost'" in d.message
    assert "ModuleNotFoundError" in d.message
    mission.write_text(text.replace("type: recovery", "type: ghosts", 1), encoding="utf-8")
    with pytest.raises(MissionInvalid, match="unknown behavior type 'ghosts'"):
        load(mission)


class StrollSpec(BaseModel):
    type: Literal["stroll"]


class FakeStroll(Sweep):
    Spec = StrollSpec  # type: ignore[assignment]


def test_a_plugin_cannot_take_a_built_in_or_anothers_type(
    fake_plugins: list[importlib.metadata.EntryPoint], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(sys.modules["mk_fake_plugin"], "Stroll", FakeStroll, raising=False)
    fake_plugins.extend(
        [
            ep("stroll", "mk_fake_plugin:Stroll"),
            ep("sweep", "mk_fake_plugin:Sweep"),
            ep("sweep", "mk_fake_plugin:Sweep"),
        ]
    )
    assert registry.plugin_specs(strict=False) == {"sweep": registry._closed(SweepSpec)}
    errors = registry.plugin_errors()
    assert len(errors) == 2
    assert "'stroll = mk_fake_plugin:Stroll'" in errors[0]
    assert errors[0].endswith("'stroll' is a built-in behavior type")
    assert "type 'sweep' is also provided by" in errors[1]
    assert registry.behavior_class("stroll") is not FakeStroll  # the built-in stays


def test_register(fake_plugins: list[importlib.metadata.EntryPoint]) -> None:
    class OtherSpec(BaseModel):
        type: Literal["other"]

    class Other(Sweep):
        Spec = OtherSpec  # type: ignore[assignment]

    with pytest.raises(ValueError, match="built-in"):
        registry.register("stroll", Other)
    with pytest.raises(ValueError, match="declares type 'other'"):
        registry.register("else", Other)
    registry.register("other", Other)
    try:
        assert registry.behavior_class("other") is Other
        assert registry.plugin_specs(refresh=True) == {"other": registry._closed(OtherSpec)}
    finally:
        registry.unregister("other")


@pytest.mark.parametrize(
    ("mode", "adapt_below", "threaded"),
    [
        ("learning", 0.95, True),
        ("adapting", None, True),
        ("adapting", 0.95, False),  # every reward 1: the bar is met, no sweeps
        ("greedy", 0.95, False),
        ("idle", 0.95, False),
    ],
)
def test_background_learning_sweeps_as_the_mode_does(
    mode: str, adapt_below: float | None, threaded: bool
) -> None:
    """The realtime mode's learning thread learns only where the fast mode would."""
    b = follower(adapt_below=adapt_below)
    u = b.unit("x")
    b.set_mode("x", "adapting")
    for _ in range(10):  # samples in the database, every reward 1
        b.feedback(b.step(obs(target_seen=1.0, f_x=0.3)).action)
    b.set_mode("x", mode)  # type: ignore[arg-type]
    before = u.learner.sweeps
    u.start_background()
    try:
        assert u.learner.background_running is (mode in ("learning", "adapting"))
        # a thread that sweeps is seen at its first sweep (a busy machine may take a
        # while); one that must not is watched for 0.3 s
        deadline = time.perf_counter() + (10.0 if threaded else 0.3)
        while time.perf_counter() < deadline and u.learner.sweeps == before:
            time.sleep(0.01)
    finally:
        u.stop_background()
    assert not u.learner.background_running
    assert (u.learner.sweeps > before) is threaded


def test_the_schema_has_the_installed_plugins_types(
    fake_plugins: list[importlib.metadata.EntryPoint],
) -> None:
    """Editors checked a plug-in's mission against the built-in types only, and flagged it."""
    import json

    from typer.testing import CliRunner

    from missionkit.cli import app

    fake_plugins.append(ep("sweep", "mk_fake_plugin:Sweep"))
    registry.plugin_specs(refresh=True)
    result = CliRunner().invoke(app, ["schema"])
    assert result.exit_code == 0, result.output
    schema = json.loads(result.stdout)
    kinds = {
        d["properties"]["type"].get("const")
        for d in schema["$defs"].values()
        if "type" in d.get("properties", {})
    }
    assert "sweep" in kinds and "stroll" in kinds
    profile = json.loads(CliRunner().invoke(app, ["schema", "--profile"]).stdout)
    assert "sweep" not in json.dumps(profile)
