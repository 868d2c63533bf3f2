"""The tank's geometry: clearances, wall normals and containment of the hull.

Tank frame (fixed): origin at the tank's center on the water surface, x/y horizontal,
z positive down, so the water fills ``0 <= z <= depth``.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from missionkit.mission.models import BoxTank, CylinderTank

FloatArray = npt.NDArray[np.float64]

#: A hull this close to a boundary (m) is in contact with it, so a vehicle pressed
#: against a wall stays in one contact episode instead of flickering in and out.
CONTACT_TOLERANCE = 1e-6

WALL, FLOOR, SURFACE = "wall", "floor", "surface"


def nearest(walls: Sequence[tuple[float, float, float]]) -> tuple[float, float, float]:
    """The nearest of :meth:`TankGeometry.walls` (the first at a tie: a box's x walls)."""
    return min(walls, key=_clearance)


_clearance = operator.itemgetter(0)


class TankGeometry:
    """A cylinder or box of water, built from the mission's tank model.

    Plain floats are copied out of the pydantic model so the physics loop never touches it.
    """

    def __init__(self, tank: CylinderTank | BoxTank) -> None:
        self.shape: str = tank.shape
        self.depth: float = float(tank.depth)
        if isinstance(tank, CylinderTank):
            self.radius: float = 0.5 * float(tank.diameter)
            self.half_length: float = self.radius
            self.half_width: float = self.radius
        else:
            self.radius = 0.0
            self.half_length = 0.5 * float(tank.length)
            self.half_width = 0.5 * float(tank.width)
        self._cylinder = self.shape == "cylinder"

    # ------------------------------------------------------------------ queries

    def walls(
        self, position: Sequence[float] | FloatArray, hull_radius: float
    ) -> tuple[tuple[float, float, float], ...]:
        """Each side wall as (clearance from the hull (m; < 0 if overlapping), normal into
        the tank): a cylinder's one, a box's four (+x, -x, +y, -y), so that a corner is seen
        as two. At the exact center of a cylinder every wall is equally near; its normal is
        +x there (any would do, and a repulsion there is inactive anyway)."""
        x, y = float(position[0]), float(position[1])
        if self._cylinder:
            rho = math.hypot(x, y)
            nx, ny = (1.0, 0.0) if rho == 0.0 else (-x / rho, -y / rho)
            return ((self.radius - rho - hull_radius, nx, ny),)
        hx, hy, r = self.half_length, self.half_width, hull_radius
        return (
            ((hx - x) - r, -1.0, 0.0),
            ((hx + x) - r, 1.0, 0.0),
            ((hy - y) - r, 0.0, -1.0),
            ((hy + y) - r, 0.0, 1.0),
        )

    def wall_distance(self, position: Sequence[float] | FloatArray, hull_radius: float) -> float:
        """Horizontal clearance from the hull to the nearest side wall (m; < 0 if overlapping)."""
        return nearest(self.walls(position, hull_radius))[0]

    def wall_normal(self, position: Sequence[float] | FloatArray) -> FloatArray:
        """Unit horizontal vector from the nearest wall into the tank."""
        return np.array(nearest(self.walls(position, 0.0))[1:])

    def contains(self, point: Sequence[float] | FloatArray, margin: float = 0.0) -> bool:
        """Whether a point lies in the water, at least ``margin`` from every boundary."""
        x, y, z = float(point[0]), float(point[1]), float(point[2])
        if z < margin or z > self.depth - margin:
            return False
        if self._cylinder:
            return math.hypot(x, y) <= self.radius - margin
        return abs(x) <= self.half_length - margin and abs(y) <= self.half_width - margin

    # ------------------------------------------------------------------ containment

    def limits(self, hull_radius: float) -> tuple[float, float, float, float]:
        """Where the hull's center may be: (a, b, z_min, z_max).

        For a cylinder ``a == b`` is the largest radius of the center; for a box they are the
        half extents along x and y left to the center. Raises if the hull does not fit.
        """
        if self._cylinder:
            a = self.radius - hull_radius
            b = a
        else:
            a = self.half_length - hull_radius
            b = self.half_width - hull_radius
        zmin, zmax = hull_radius, self.depth - hull_radius
        if a <= 0.0 or b <= 0.0 or zmax <= zmin:
            raise ValueError(f"a hull of radius {hull_radius} m does not fit in the tank")
        return a, b, zmin, zmax

    def contain_xyz(
        self,
        x: float,
        y: float,
        z: float,
        vx: float,
        vy: float,
        vz: float,
        hull_radius: float,
    ) -> tuple[float, float, float, float, float, float, str | None]:
        """Float version of :meth:`contain` for the physics loop (no arrays allocated).

        Returns the corrected position and tank-frame velocity and the boundary touched
        ("wall", "floor", "surface") or None.
        """
        a, b, zmin, zmax = self.limits(hull_radius)
        tol = CONTACT_TOLERANCE
        touched: str | None = None
        if self._cylinder:
            rho = math.hypot(x, y)
            if rho >= a - tol:
                touched = WALL
                nx, ny = x / rho, y / rho  # outward; rho > 0 because a > tol
                if rho > a:
                    x, y = nx * a, ny * a
                v_out = vx * nx + vy * ny
                if v_out > 0.0:
                    vx -= v_out * nx
                    vy -= v_out * ny
        else:
            hit_x, x, vx = _clamp_axis(x, vx, a, tol)
            hit_y, y, vy = _clamp_axis(y, vy, b, tol)
            if hit_x or hit_y:
                touched = WALL
        if z >= zmax - tol:
            touched = touched or FLOOR
            if z > zmax:
                z = zmax
            if vz > 0.0:
                vz = 0.0
        elif z <= zmin + tol:
            touched = touched or SURFACE
            if z < zmin:
                z = zmin
            if vz < 0.0:
                vz = 0.0
        return x, y, z, vx, vy, vz, touched

    def contain(
        self,
        position: Sequence[float] | FloatArray,
        velocity_tank: Sequence[float] | FloatArray,
        hull_radius: float,
    ) -> tuple[FloatArray, FloatArray, bool]:
        """Keep a spherical hull in the water: (position, velocity, in contact).

        A hull that would cross a wall, the floor or the surface is placed on the boundary
        and its velocity component into that boundary is zeroed (no bounce).
        """
        x, y, z, vx, vy, vz, touched = self.contain_xyz(
            float(position[0]),
            float(position[1]),
            float(position[2]),
            float(velocity_tank[0]),
            float(velocity_tank[1]),
            float(velocity_tank[2]),
            hull_radius,
        )
        return np.array([x, y, z]), np.array([vx, vy, vz]), touched is not None

    def clamp_point(self, point: Sequence[float] | FloatArray, margin: float = 0.0) -> FloatArray:
        """The nearest point at least ``margin`` inside the tank (for targets)."""
        return np.array(self.clamp_xyz(float(point[0]), float(point[1]), float(point[2]), margin))

    def clamp_xyz(
        self, x: float, y: float, z: float, margin: float = 0.0
    ) -> tuple[float, float, float]:
        """Float version of :meth:`clamp_point` (no array allocated)."""
        a, b, zmin, zmax = self.limits(margin) if margin > 0.0 else self._point_limits()
        if self._cylinder:
            rho = math.hypot(x, y)
            if rho > a:
                x, y = x * a / rho, y * a / rho
        else:
            x = min(max(x, -a), a)
            y = min(max(y, -b), b)
        z = min(max(z, zmin), zmax)
        return x, y, z

    def _point_limits(self) -> tuple[float, float, float, float]:
        if self._cylinder:
            return self.radius, self.radius, 0.0, self.depth
        return self.half_length, self.half_width, 0.0, self.depth


def _clamp_axis(p: float, v: float, limit: float, tol: float) -> tuple[bool, float, float]:
    """One axis of a box: (touching, position kept within +-limit, velocity not outward)."""
    if abs(p) < limit - tol:
        return False, p, v
    if abs(p) > limit:
        p = math.copysign(limit, p)
    return True, p, (0.0 if v * p > 0.0 else v)
