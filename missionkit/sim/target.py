"""The target's motion: the papers moved it by hand around the tank; these stand in for that."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from missionkit.mission.models import (
    ApproachMotion,
    CircleMotion,
    RandomWalkMotion,
    StaticMotion,
    Target,
    TargetMotion,
    WaypointMotion,
)
from missionkit.sim.world import TankGeometry

FloatArray = npt.NDArray[np.float64]

#: A target off its circle joins it on a spiral, this fraction of its speed radial: straight
#: at the circle it could run into a vehicle that has its back to the wall.
_JOIN_RADIAL = 0.25


class TargetMover:
    """Moves the target point, always inside the tank, all randomness from ``rng``.

    - static: stays put.
    - circle: horizontal circle at the target's depth. ``clockwise`` is as seen from above
      the tank (looking down +z), i.e. the angle grows from +x toward +y, the sense a
      positive yaw rate turns the vehicle. A target off the circle joins it on a spiral at
      ``speed`` (no jump; a quarter of it radial), then circles around the center. With
      ``lead`` the sense is the one that takes the target's angle about the center away from
      the vehicle's, decided at the motion's first step: a target circling into a vehicle
      with its back to the wall pins it there, and no policy can follow that.
    - waypoints: straight legs at ``speed`` from the current position; after the last
      point it starts over (``loop``) or stops there.
    - random_walk: horizontal, at constant depth and ``speed``; the heading diffuses with
      ``turn_std`` rad per sqrt(s) and reflects off the boundary ``margin`` inside the wall.
    - approach: horizontally toward the vehicle at ``speed`` until ``distance`` from it
      (with ``retreat``: then away until ``retreat`` from it, and back, and so on).

    A motion that leaves the tank (a circle larger than the tank, a way-point outside) is
    clamped to the tank's boundary.
    """

    def __init__(self, target: Target, tank: TankGeometry, rng: np.random.Generator) -> None:
        self.tank = tank
        self.rng = rng
        p = tank.clamp_point(target.position)
        self._x, self._y, self._z = float(p[0]), float(p[1]), float(p[2])
        self.motion: TargetMotion = StaticMotion(type="static")
        self.set_motion(target.motion)

    @property
    def position(self) -> FloatArray:
        """[x, y, z] in the tank frame (a new array)."""
        return np.array([self._x, self._y, self._z])

    def set_motion(self, motion: TargetMotion) -> None:
        """Switch to a new motion from wherever the target is now."""
        self.motion = motion
        self._retreating = False
        if isinstance(motion, CircleMotion):
            self._lead_pending = motion.lead
            self._cx, self._cy = float(motion.center[0]), float(motion.center[1])
            self._radius = float(motion.radius)
            dx, dy = self._x - self._cx, self._y - self._cy
            self._angle = math.atan2(dy, dx) if (dx or dy) else 0.0
            self._omega = (1.0 if motion.clockwise else -1.0) * float(motion.speed) / self._radius
        elif isinstance(motion, WaypointMotion):
            self._points = [
                tuple(float(a) for a in self.tank.clamp_point(p)) for p in motion.points
            ]
            self._leg = 0
            self._done = False
        elif isinstance(motion, RandomWalkMotion):
            self._heading = float(self.rng.uniform(-math.pi, math.pi))
            # a cylinder's half length and width are its radius
            half = min(self.tank.half_length, self.tank.half_width)
            self._margin = min(float(motion.margin), 0.9 * half)

    def step(self, dt: float, vehicle: FloatArray | None = None) -> None:
        """Advance the target by ``dt`` seconds (``vehicle``: its position, for approach)."""
        m = self.motion
        if isinstance(m, ApproachMotion):
            if vehicle is not None:
                self._step_approach(m, dt, float(vehicle[0]), float(vehicle[1]))
        elif isinstance(m, CircleMotion):
            if self._lead_pending and vehicle is not None:
                self._lead_away(float(vehicle[0]), float(vehicle[1]))
            self._step_circle(m, dt)
        elif isinstance(m, WaypointMotion):
            self._step_waypoints(m, dt)
        elif isinstance(m, RandomWalkMotion):
            self._step_random_walk(m, dt)
        self._x, self._y, self._z = self.tank.clamp_xyz(self._x, self._y, self._z)

    def _step_approach(self, m: ApproachMotion, dt: float, vx: float, vy: float) -> None:
        dx, dy = vx - self._x, vy - self._y
        d = math.hypot(dx, dy)
        if self._retreating and m.retreat is not None:
            gap = float(m.retreat) - d
            if gap > 0.0 and d > 0.0:
                step = min(gap, float(m.speed) * dt)
                self._x, self._y, _ = self.tank.clamp_xyz(
                    self._x - step * dx / d, self._y - step * dy / d, self._z
                )
                # Far enough, or held (or deflected) by the wall: come back.
                gained = math.hypot(vx - self._x, vy - self._y) - d
                self._retreating = gap > step and gained > 0.5 * step
            else:
                self._retreating = False
            return
        gap = d - float(m.distance)
        if gap > 0.0:
            k = min(gap, float(m.speed) * dt) / (gap + float(m.distance))
            self._x += k * dx
            self._y += k * dy
        self._retreating = m.retreat is not None and gap <= float(m.speed) * dt

    def _lead_away(self, vx: float, vy: float) -> None:
        self._lead_pending = False
        ahead = math.remainder(self._angle - math.atan2(vy - self._cy, vx - self._cx), math.tau)
        if ahead != 0.0:
            self._omega = math.copysign(self._omega, ahead)

    def _step_circle(self, m: CircleMotion, dt: float) -> None:
        rho = math.hypot(self._x - self._cx, self._y - self._cy)
        gap = self._radius - rho
        if abs(gap) > 1e-9:
            ds = float(m.speed) * dt
            move = min(abs(gap), _JOIN_RADIAL * ds)
            rho += math.copysign(move, gap)
            if rho > 1e-9:
                self._angle += math.copysign(math.sqrt(ds * ds - move * move) / rho, self._omega)
        else:
            self._angle += self._omega * dt
            rho = self._radius
        self._x = self._cx + rho * math.cos(self._angle)
        self._y = self._cy + rho * math.sin(self._angle)

    def _step_waypoints(self, m: WaypointMotion, dt: float) -> None:
        remaining = float(m.speed) * dt
        idle_legs = 0
        while remaining > 0.0 and not self._done and idle_legs <= len(self._points):
            gx, gy, gz = self._points[self._leg]
            dx, dy, dz = gx - self._x, gy - self._y, gz - self._z
            d = math.sqrt(dx * dx + dy * dy + dz * dz)
            if d <= remaining:
                self._x, self._y, self._z = gx, gy, gz
                remaining -= d
                idle_legs = idle_legs + 1 if d == 0.0 else 0
                self._leg += 1
                if self._leg == len(self._points):
                    if m.loop:
                        self._leg = 0
                    else:
                        self._leg -= 1
                        self._done = True
            else:
                k = remaining / d
                self._x += k * dx
                self._y += k * dy
                self._z += k * dz
                remaining = 0.0

    def _step_random_walk(self, m: RandomWalkMotion, dt: float) -> None:
        if m.turn_std > 0.0:
            self._heading += float(m.turn_std) * math.sqrt(dt) * float(self.rng.standard_normal())
        step = float(m.speed) * dt
        nx = self._x + step * math.cos(self._heading)
        ny = self._y + step * math.sin(self._heading)
        point = (nx, ny, self._z)
        if self.tank.wall_distance(point, 0.0) < self._margin:
            n = self.tank.wall_normal(point)
            hx, hy = math.cos(self._heading), math.sin(self._heading)
            dot = hx * float(n[0]) + hy * float(n[1])
            if dot < 0.0:
                self._heading = math.atan2(
                    hy - 2.0 * dot * float(n[1]), hx - 2.0 * dot * float(n[0])
                )
                nx = self._x + step * math.cos(self._heading)
                ny = self._y + step * math.sin(self._heading)
        self._x, self._y = nx, ny
