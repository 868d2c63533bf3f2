"""Simulated sensors: the forward camera's target detector and the tank positioning system."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from missionkit.mission.base import wrap_angle
from missionkit.mission.profile import (
    CAMERA_VARIABLES,
    CameraSpec,
    PositioningSpec,
    camera_eye,
)

FloatArray = npt.NDArray[np.float64]

_UNSEEN: dict[str, float] = dict.fromkeys(CAMERA_VARIABLES, 0.0)


def _clip1(a: float) -> float:
    return -1.0 if a < -1.0 else (1.0 if a > 1.0 else a)


class Camera:
    """A forward camera with color-segmentation target detection (Tables I/II of 000).

    The target's position relative to the camera, in the body frame, is coded as
    ``f_x = (range - range_ref) / range_scale`` (positive: farther than the reference),
    ``f_y = bearing / (fov_h / 2)`` (positive: to the right) and
    ``f_z = elevation / (fov_v / 2)`` (positive: below, z being down), each clipped to
    [-1, 1] after Gaussian pixel noise. ``df_*`` are Euler derivatives over one behavior
    period, so :meth:`observe` must be called exactly once per behavior period, clipped to
    [-1, 1] as well (an assumption: the papers give the derivative as a network input in
    the state's range, not its bound).
    """

    def __init__(self, spec: CameraSpec, behavior_period: float, rng: np.random.Generator) -> None:
        self.rng = rng
        self.period = float(behavior_period)
        self.half_fov_h = 0.5 * math.radians(float(spec.fov_h_deg))
        self.half_fov_v = 0.5 * math.radians(float(spec.fov_v_deg))
        self.min_range = float(spec.min_range)
        self.max_range = float(spec.max_range)
        self.range_ref = float(spec.range_ref)
        self.range_scale = float(spec.range_scale)
        self.noise = float(spec.pixel_noise)
        self.dropout = float(spec.dropout)
        self.offset = tuple(float(a) for a in spec.offset)
        self._prev: tuple[float, float, float] | None = None

    def reset(self) -> None:
        """Forget the previous frame (the next derivative is 0)."""
        self._prev = None

    def relative(
        self, eta: Sequence[float] | FloatArray, target_position: Sequence[float] | FloatArray
    ) -> tuple[float, float, float]:
        """Target position in the camera's body-aligned frame (x forward, y right, z down)."""
        x, y, z, psi = np.asarray(eta, dtype=np.float64)[:4].tolist()
        tx, ty, tz = np.asarray(target_position, dtype=np.float64)[:3].tolist()
        c, s = math.cos(psi), math.sin(psi)
        ex, ey, ez = camera_eye(self.offset, x, y, z, c, s)
        dx, dy, dz = tx - ex, ty - ey, tz - ez
        return dx * c + dy * s, dy * c - dx * s, dz

    def detects(self, xb: float, yb: float, zb: float) -> bool:
        """Geometric visibility: in front, inside the field of view and the range window."""
        if xb <= 0.0:
            return False
        d = math.sqrt(xb * xb + yb * yb + zb * zb)
        if not self.min_range <= d <= self.max_range:
            return False
        if abs(math.atan2(yb, xb)) > self.half_fov_h:
            return False
        return abs(math.atan2(zb, math.hypot(xb, yb))) <= self.half_fov_v

    def observe(
        self, eta: Sequence[float] | FloatArray, target_position: Sequence[float] | FloatArray
    ) -> dict[str, float]:
        """This frame's readings: f_x, f_y, f_z, df_x, df_y, df_z, target_seen."""
        xb, yb, zb = self.relative(eta, target_position)
        seen = self.detects(xb, yb, zb)
        if seen and self.dropout > 0.0 and self.rng.random() < self.dropout:
            seen = False
        if not seen:
            self._prev = None
            return dict(_UNSEEN)
        d = math.sqrt(xb * xb + yb * yb + zb * zb)
        f = [
            (d - self.range_ref) / self.range_scale,
            math.atan2(yb, xb) / self.half_fov_h,
            math.atan2(zb, math.hypot(xb, yb)) / self.half_fov_v,
        ]
        if self.noise > 0.0:
            f = [
                a + n for a, n in zip(f, self.rng.normal(0.0, self.noise, 3).tolist(), strict=True)
            ]
        fx, fy, fz = (_clip1(a) for a in f)
        if self._prev is None:
            dfx = dfy = dfz = 0.0
        else:
            px, py, pz = self._prev
            dfx = _clip1((fx - px) / self.period)
            dfy = _clip1((fy - py) / self.period)
            dfz = _clip1((fz - pz) / self.period)
        self._prev = (fx, fy, fz)
        return {
            "f_x": fx,
            "f_y": fy,
            "f_z": fz,
            "df_x": dfx,
            "df_y": dfy,
            "df_z": dfz,
            "target_seen": 1.0,
        }


class Positioning:
    """The tank's vision-based positioning (001 paper, Fig. 8): pose and velocity with noise.

    With no spec (the profile has no positioning sensor) the measurement is exact, so the
    low-level control can still be fed from it.
    """

    def __init__(self, spec: PositioningSpec | None, rng: np.random.Generator) -> None:
        self.rng = rng
        self.position_noise = 0.0 if spec is None else float(spec.position_noise)
        self.yaw_noise = 0.0 if spec is None else float(spec.yaw_noise)
        self.velocity_noise = 0.0 if spec is None else float(spec.velocity_noise)

    def measure(
        self, eta: Sequence[float] | FloatArray, nu: Sequence[float] | FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """(eta_meas, nu_meas): new arrays, yaw wrapped to [-pi, pi).

        The noise is ``normal(0, position_noise, 3)``, ``normal(0, yaw_noise)`` and
        ``normal(0, velocity_noise, 4)``, in this order (a zero noise draws nothing), drawn
        as one ``standard_normal`` call: the generator's normal is ``loc + scale * z`` of
        its standard normals, so this is the same numbers for a third of the calls.
        """
        x, y, z, yaw = np.asarray(eta, dtype=np.float64).tolist()
        u, v, w, r = np.asarray(nu, dtype=np.float64).tolist()
        pn, yn, vn = self.position_noise, self.yaw_noise, self.velocity_noise
        draws = 3 * (pn > 0.0) + (yn > 0.0) + 4 * (vn > 0.0)
        if draws:
            noise = iter(self.rng.standard_normal(draws).tolist())
            if pn > 0.0:
                x += 0.0 + pn * next(noise)
                y += 0.0 + pn * next(noise)
                z += 0.0 + pn * next(noise)
            if yn > 0.0:
                yaw += 0.0 + yn * next(noise)
            if vn > 0.0:
                u += 0.0 + vn * next(noise)
                v += 0.0 + vn * next(noise)
                w += 0.0 + vn * next(noise)
                r += 0.0 + vn * next(noise)
        return np.array((x, y, z, wrap_angle(yaw))), np.array((u, v, w, r))

    @staticmethod
    def readings(
        eta_meas: Sequence[float] | FloatArray, nu_meas: Sequence[float] | FloatArray
    ) -> dict[str, float]:
        """The positioning variables of measured arrays (no new noise); yaw in radians.

        ``wall_distance`` is not included: it needs the tank (TankGeometry.wall_distance).
        """
        x, y, z, yaw = np.asarray(eta_meas, dtype=np.float64)[:4].tolist()
        u, v, w, r = np.asarray(nu_meas, dtype=np.float64)[:4].tolist()
        return {"x": x, "y": y, "z": z, "yaw": yaw, "u": u, "v": v, "w": w, "r": r}
