"""Preprogrammed behaviors: the generic AUV behaviors of the 000 paper (§I) and URIS's
wall avoidance, teleoperation and target recovery (001 §4.1).

A vehicle is *holonomic* here when it controls sway (``y`` in ``profile.dofs``, as ODIN):
it moves toward a point directly. Otherwise (URIS) it turns toward the point and surges
when roughly facing it. Frames and signs are those of :mod:`missionkit.behaviors.base`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TypeVar

import numpy as np
from pydantic import BaseModel

from missionkit.behaviors.base import (
    Behavior,
    FloatArray,
    Observation,
    derive_seed,
    rule_activation,
    target_seen,
    to_body,
    wrap_angle,
)
from missionkit.coordination import Response
from missionkit.mission import models
from missionkit.mission.profile import VehicleProfile

__all__ = [
    "Hover",
    "Navigation",
    "Recovery",
    "Repulsion",
    "Stroll",
    "Teleoperation",
    "Transit",
]

SpecT = TypeVar("SpecT", bound=BaseModel)


class Repulsion(Behavior[models.RepulsionBehavior]):
    """Wall avoidance: pushes along the wall normal, more urgently as the wall nears.

    Activation is 0 from ``influence_distance`` out, 1 from ``safety_distance`` in, linear
    between. The push is the wall normal (into the tank) in the body frame, times ``gain``:
    surge from its x component and, where the vehicle controls sway, sway from its y
    component. A wall straight behind gives a pure forward push (the Fig. 20 test). On a
    vehicle that controls heave, with ``vertical``, the surface and the floor repel it too.

    A vehicle without sway cannot push sideways, yet it drifts sideways after turning at
    speed (URIS did, into the wall, in a run with a surge-only push). It also turns its
    nose toward the normal, at ``gain * activation * |y|``: the turn grows with the
    urgency, and it goes the way the vehicle already turns (``nu[3]``; the short way when
    it does not), so a lower behavior's spin, such as a recovery's, is sped up rather than
    cancelled (a turn always the short way held a recovering URIS along the wall, each
    cancelling the other's turn).

    With ``lookahead`` it repels from where the present velocity takes the vehicle in that
    time, wall by wall: a vehicle without sway slides on after it turns, and in a box's
    corner, turning away from one wall, URIS slid into the other.
    """

    Spec = models.RepulsionBehavior

    def step(self, obs: Observation) -> Response:
        distance, nx, ny = self._wall(obs)
        a = self.spec.activation_at(distance)
        vertical = self._vertical(obs)
        if a == 0.0 and vertical is None:
            return Response.inactive(self.n_dofs)
        g = self.spec.gain
        push: dict[str, float] = {}
        if a > 0.0:
            bx, by = to_body(float(obs.eta[3]), nx, ny)
            if "y" in self.index:
                push = {"x": g * bx, "y": g * by}
            else:
                r = float(obs.nu[3])
                push = {"x": g * bx, "yaw": math.copysign(g * a * by, r if r * by < 0.0 else by)}
        if vertical is not None:
            a_v, down = vertical
            # Each push counts in proportion to its own urgency.
            push = {k: v * a / max(a, a_v) for k, v in push.items()}
            push["z"] = g * down * a_v / max(a, a_v)
            a = max(a, a_v)
        return Response(a, self.action(push))

    def _wall(self, obs: Observation) -> tuple[float, float, float]:
        """(clearance, normal into the tank) of the wall to repel from: the nearest, or
        with ``lookahead`` the nearest at the end of it, each wall's clearance shrunk by
        what the present velocity takes off it."""
        tau = self.spec.lookahead
        if tau == 0.0 or not obs.walls:
            normal = obs.wall_normal
            return obs.readings["wall_distance"], float(normal[0]), float(normal[1])
        c, s = math.cos(float(obs.eta[3])), math.sin(float(obs.eta[3]))
        u, v = float(obs.nu[0]), float(obs.nu[1])
        vx, vy = c * u - s * v, s * u + c * v  # tank frame
        return min((d - tau * max(0.0, -(vx * nx + vy * ny)), nx, ny) for d, nx, ny in obs.walls)

    def _vertical(self, obs: Observation) -> tuple[float, float] | None:
        """(activation, +1 down / -1 up) away from the surface or floor, with ``vertical``
        on a vehicle that controls heave; None when both are far."""
        if not self.spec.vertical or "z" not in self.index:
            return None
        surface, floor = obs.readings["surface_distance"], obs.readings["floor_distance"]
        if self.spec.lookahead:
            w = self.spec.lookahead * float(obs.nu[2])  # heave (+ down) over the lookahead
            surface, floor = surface + min(w, 0.0), floor - max(w, 0.0)
        a = self.spec.activation_at(min(surface, floor))
        return (a, 1.0 if surface < floor else -1.0) if a > 0.0 else None


class Teleoperation(Behavior[models.TeleoperationBehavior]):
    """The operator's command, fully active while there is one (DOFs not controlled ignored)."""

    Spec = models.TeleoperationBehavior

    def step(self, obs: Observation) -> Response:
        if obs.teleop is None:
            return Response.inactive(self.n_dofs)
        return Response(1.0, self.action(obs.teleop))


class Recovery(Behavior[models.RecoveryBehavior]):
    """Searches for a lost target: yaws at ``yaw_rate``, surges at ``surge`` and, with
    ``heave_amplitude > 0``, sweeps vertically (``A sin(2 pi t / heave_period)``, ODIN's
    "moves horizontally and vertically").

    With ``complement_of: X`` the activation is ``1 - a_X`` of the same step (000 §IV-A:
    "contrary to that of the tracking"), else its ``activation.when`` rule. With
    ``toward_last_seen`` it spins toward the side of the image the target left by, which
    finds a target that just slipped out of view in a few steps instead of a full turn.
    With ``back_off > 0``, a target lost while nearer than the camera's reference range
    (f_x < 0: it got too close to be seen) is first looked for by reversing straight.
    """

    Spec = models.RecoveryBehavior

    def __init__(
        self, name: str, spec: models.RecoveryBehavior, profile: VehicleProfile, seed: int = 0
    ) -> None:
        super().__init__(name, spec, profile, seed)
        # Kept across tasks: where the target was last seen is still true after a task ends.
        self._last_side = 0.0
        self._last_close = False
        self._lost_for = 0.0

    def _remember(self, readings: Mapping[str, float], dt: float) -> None:
        if target_seen(readings):
            f_y = readings.get("f_y", 0.0)
            self._last_side = math.copysign(1.0, f_y) if f_y != 0.0 else self._last_side
            self._last_close = readings.get("f_x", 0.0) < 0.0
            self._lost_for = 0.0
        else:
            self._lost_for += dt

    def _search(self, t: float) -> dict[str, float]:
        s = self.spec
        if s.back_off > 0.0 and self._last_close and self._lost_for <= s.back_off_time:
            return {"x": -s.back_off}
        spin = s.yaw_rate
        if s.toward_last_seen and self._last_side:
            spin = abs(spin) * self._last_side
        heave = 0.0
        if s.heave_amplitude > 0.0:
            heave = s.heave_amplitude * math.sin(2.0 * math.pi * t / s.heave_period)
        return {"yaw": spin, "x": s.surge, "z": heave}

    @property
    def depends_on(self) -> tuple[str, ...]:
        c = self.spec.complement_of
        return () if c is None else (c,)

    def step(self, obs: Observation) -> Response:
        self._remember(obs.readings, obs.dt)
        c = self.spec.complement_of
        if c is None:
            a = rule_activation(self.spec.activation.when, obs.readings)
        else:
            peer = self._peers.get(c)
            if peer is None:
                raise RuntimeError(
                    f"recovery '{self.name}' needs the response of '{c}' of this step first"
                )
            a = 1.0 - peer.activation
        if a == 0.0:
            return Response.inactive(self.n_dofs)
        return Response(a, self.action(self._search(obs.t)))


class _Guided(Behavior[SpecT]):
    """Shared go-to-a-point control of transit, hover, stroll and navigation."""

    def __init__(self, name: str, spec: SpecT, profile: VehicleProfile, seed: int = 0) -> None:
        super().__init__(name, spec, profile, seed)
        self._holonomic = "y" in self.index
        self._use_z = "z" in self.index
        top = profile.max_velocity
        # steer (non-holonomic): the surge action allowed per metre to the goal, and the
        # speed (m/s) from which the course over the ground is steered, not the heading
        self._surge_per_m = 0.5 * top["yaw"] / top["x"] if "yaw" in top and "x" in top else 0.0
        self._moving = 0.1 * top.get("x", 0.0)

    def distance(self, eta: FloatArray, goal: FloatArray) -> float:
        """Distance to ``goal`` over the axes the vehicle controls (z only if it heaves)."""
        dx, dy = float(goal[0] - eta[0]), float(goal[1] - eta[1])
        dz = float(goal[2] - eta[2]) if self._use_z else 0.0
        return math.sqrt(dx * dx + dy * dy + dz * dz)

    def steer(
        self, obs: Observation, goal: FloatArray, speed: float, slow_within: float
    ) -> FloatArray:
        """An action toward ``goal`` at ``speed``, slowing linearly inside ``slow_within``.

        Non-holonomic, it steers the course over the ground, not the heading: a sphere
        without a keel keeps sliding the way it went when it turns (URIS's sway damping
        takes ~8 s to stop it), and aimed by its heading alone it orbits the goal for ever.
        ``beta`` is the goal's bearing from the course (from the heading while the vehicle
        is nearly still), positive to starboard. Yaw ``4 beta / pi``, clipped (full rate
        from 45 degrees; faded inside ``slow_within`` so it does not spin on the spot),
        surge ``cos beta`` when the goal is ahead, none when it is behind, and no faster
        than its tightest turn can still reach the goal: the circle it turns on (radius
        surge / yaw rate) must fit the one tangent to its way through the goal, radius
        d / (2 sin beta), which holds at every bearing up to a surge of yaw_max d / 2 (of
        the yaw rate it may use: less inside ``slow_within``).
        """
        eta = obs.eta
        dist = self.distance(eta, goal)
        if dist == 0.0:
            return np.zeros(self.n_dofs)
        bx, by = to_body(float(eta[3]), float(goal[0] - eta[0]), float(goal[1] - eta[1]))
        m = speed * min(1.0, dist / slow_within) / dist
        dz = float(goal[2] - eta[2]) if self._use_z else 0.0
        if self._holonomic:
            return self.action({"x": m * bx, "y": m * by, "z": m * dz})
        beta = math.atan2(by, bx)
        u, v = float(obs.nu[0]), float(obs.nu[1])
        if math.hypot(u, v) > self._moving:
            beta = wrap_angle(beta - math.atan2(v, u))
        h = math.hypot(bx, by)
        turn = min(1.0, h / slow_within)  # the share of its yaw rate it may use
        yaw = max(-1.0, min(1.0, 4.0 * beta / math.pi)) * turn
        surge = min(m * h * max(0.0, math.cos(beta)), self._surge_per_m * turn * h)
        return self.action({"x": surge, "z": m * dz, "yaw": yaw})


class Transit(_Guided[models.TransitBehavior]):
    """Goes to ``goal`` at ``speed``, slowing down inside ``tolerance``."""

    Spec = models.TransitBehavior

    def __init__(
        self, name: str, spec: models.TransitBehavior, profile: VehicleProfile, seed: int = 0
    ) -> None:
        super().__init__(name, spec, profile, seed)
        self._goal = np.asarray(spec.goal, dtype=np.float64)
        self._arrived = False

    def reset(self) -> None:
        self._arrived = False

    @property
    def done(self) -> bool:
        return self._arrived

    def step(self, obs: Observation) -> Response:
        s = self.spec
        self._arrived = self.distance(obs.eta, self._goal) < s.tolerance
        a = rule_activation(s.activation.when, obs.readings)
        if a == 0.0:
            return Response.inactive(self.n_dofs)
        return Response(a, self.steer(obs, self._goal, s.speed, s.tolerance))


class Hover(_Guided[models.HoverBehavior]):
    """Holds ``position`` (or where the vehicle was at its first step after reset): steers
    its course over the ground to it as the other guided behaviors do, slowing within
    ``1 / gain`` m of it."""

    Spec = models.HoverBehavior

    def __init__(
        self, name: str, spec: models.HoverBehavior, profile: VehicleProfile, seed: int = 0
    ) -> None:
        super().__init__(name, spec, profile, seed)
        self.hold: FloatArray | None = None
        self.reset()

    def reset(self) -> None:
        p = self.spec.position
        self.hold = None if p is None else np.asarray(p, dtype=np.float64)

    def step(self, obs: Observation) -> Response:
        if self.hold is None:
            self.hold = np.array(obs.eta[:3], dtype=np.float64)
        a = rule_activation(self.spec.activation.when, obs.readings)
        if a == 0.0:
            return Response.inactive(self.n_dofs)
        return Response(a, self.steer(obs, self.hold, 1.0, 1.0 / self.spec.gain))


class Stroll(_Guided[models.StrollBehavior]):
    """Wanders: heads in a random direction, a new one every ``turn_interval`` seconds.

    The headings come from a generator seeded by the layer (reproducible per seed).
    """

    Spec = models.StrollBehavior

    def __init__(
        self, name: str, spec: models.StrollBehavior, profile: VehicleProfile, seed: int = 0
    ) -> None:
        super().__init__(name, spec, profile, seed)
        self.rng = np.random.default_rng(derive_seed(seed, name))
        self.heading = 0.0
        self._next_turn: float | None = None

    def reset(self) -> None:
        self._next_turn = None

    def step(self, obs: Observation) -> Response:
        if self._next_turn is None or obs.t >= self._next_turn:
            self.heading = wrap_angle(float(self.rng.uniform(-math.pi, math.pi)))
            self._next_turn = obs.t + self.spec.turn_interval
        a = rule_activation(self.spec.activation.when, obs.readings)
        if a == 0.0:
            return Response.inactive(self.n_dofs)
        # A point 1 m ahead along the heading, at the current depth.
        goal = np.array(
            [obs.eta[0] + math.cos(self.heading), obs.eta[1] + math.sin(self.heading), obs.eta[2]]
        )
        return Response(a, self.steer(obs, goal, self.spec.speed, 1.0))


class Navigation(_Guided[models.NavigationBehavior]):
    """Transit through ``waypoints`` in order, the next one once within ``tolerance``;
    with ``loop`` it starts over after the last, else it stays at the last."""

    Spec = models.NavigationBehavior

    def __init__(
        self, name: str, spec: models.NavigationBehavior, profile: VehicleProfile, seed: int = 0
    ) -> None:
        super().__init__(name, spec, profile, seed)
        self._points = [np.asarray(p, dtype=np.float64) for p in spec.waypoints]
        self.waypoint = 0
        self.finished = False

    def reset(self) -> None:
        self.waypoint = 0
        self.finished = False

    @property
    def done(self) -> bool:
        return self.finished

    def step(self, obs: Observation) -> Response:
        s = self.spec
        if not self.finished and self.distance(obs.eta, self._points[self.waypoint]) < s.tolerance:
            if self.waypoint + 1 < len(self._points):
                self.waypoint += 1
            elif s.loop:
                self.waypoint = 0
            else:
                self.finished = True
        a = rule_activation(self.spec.activation.when, obs.readings)
        if a == 0.0:
            return Response.inactive(self.n_dofs)
        return Response(a, self.steer(obs, self._points[self.waypoint], s.speed, s.tolerance))
