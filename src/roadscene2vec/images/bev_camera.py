"""Bird's-eye-view projection from a calibrated pinhole camera on flat ground.

For a camera at height ``h`` [m] above the road, ``mount_forward_m``/``mount_lateral_m`` from the
ego's box centre, pitched down by ``θ`` [rad], with intrinsics ``K``, a ground point ``(X, Y)`` in
the ego frame (``X`` ahead, ``Y`` left, metres) maps to the pixel ``u ~ K·A·(X, Y, 1)`` where

    A = [[ 0,     -1,  l            ],
         [-sin θ,  0,  h cos θ + f sin θ],
         [ cos θ,  0,  h sin θ − f cos θ]]

(``f`` = forward offset, ``l`` = lateral offset; OpenCV camera axes: x right, y down, z forward).
The ground homography ``H = K·A`` is exact for the project's own renders (same pinhole model,
flat road) and its inverse maps a box's bottom-centre pixel back to the ground.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from roadscene2vec.errors import ConfigError


@dataclass(frozen=True, slots=True)
class CameraBev:
    """Ground-plane homography of a pinhole camera.

    Attributes:
        fx_px: Focal length along x [px].
        fy_px: Focal length along y [px].
        cx_px: Principal point x [px].
        cy_px: Principal point y [px].
        mount_height_m: Camera height above the road [m].
        pitch_rad: Downward pitch [rad].
        mount_forward_m: Camera position ahead of the ego box centre [m].
        mount_lateral_m: Camera position to the left of the ego box centre [m].
    """

    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float
    mount_height_m: float
    pitch_rad: float = 0.0
    mount_forward_m: float = 0.0
    mount_lateral_m: float = 0.0

    def __post_init__(self) -> None:
        for name in ("fx_px", "fy_px", "mount_height_m"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ConfigError(f"camera.{name}: expected a positive number, found {value!r}")
        for name in ("cx_px", "cy_px", "pitch_rad", "mount_forward_m", "mount_lateral_m"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value)):
                raise ConfigError(f"camera.{name}: expected a finite number, found {value!r}")
        if not -math.pi / 2 < self.pitch_rad < math.pi / 2:
            raise ConfigError(f"camera.pitch_rad: expected a value in (-pi/2, pi/2), found {self.pitch_rad}")

    @classmethod
    def from_camera_model(cls, camera) -> CameraBev:
        """Build from a :class:`roadscene2vec.render.CameraModel` (the generator's camera)."""
        k = np.asarray(camera.intrinsics(), dtype=np.float64)
        return cls(
            fx_px=float(k[0, 0]),
            fy_px=float(k[1, 1]),
            cx_px=float(k[0, 2]),
            cy_px=float(k[1, 2]),
            mount_height_m=float(camera.mount_height_m),
            pitch_rad=float(camera.pitch_rad),
            mount_forward_m=float(camera.mount_forward_m),
            mount_lateral_m=float(getattr(camera, "mount_lateral_m", 0.0)),
        )

    def intrinsics(self) -> np.ndarray:
        """``K``, ``[3, 3]``."""
        return np.array([[self.fx_px, 0, self.cx_px], [0, self.fy_px, self.cy_px], [0, 0, 1.0]])

    def ground_to_image(self) -> np.ndarray:
        """Homography ``H`` mapping ground ``(X, Y, 1)`` [m, ego frame] to pixels, ``[3, 3]``."""
        s, c = math.sin(self.pitch_rad), math.cos(self.pitch_rad)
        h, f, lat = self.mount_height_m, self.mount_forward_m, self.mount_lateral_m
        a = np.array([[0.0, -1.0, lat], [-s, 0.0, h * c + f * s], [c, 0.0, h * s - f * c]])
        return self.intrinsics() @ a

    def horizon_row_px(self) -> float:
        """Image row of the horizon (ground points infinitely far ahead) [px]."""
        return self.cy_px - self.fy_px * math.tan(self.pitch_rad)

    def project_ground(self, ground_m: np.ndarray) -> np.ndarray:
        """Ground points ``[P, 2]`` (ego frame, m) → pixels ``[P, 2]``; NaN behind the camera."""
        pts = np.asarray(ground_m, dtype=np.float64).reshape(-1, 2)
        hom = np.column_stack([pts, np.ones(len(pts))]) @ self.ground_to_image().T
        out = hom[:, :2] / hom[:, 2:3]
        out[hom[:, 2] <= 1e-9] = np.nan
        return out

    def ground_offset_m(self, pixels: np.ndarray) -> np.ndarray:
        """Pixels ``[P, 2]`` → ground points ``[P, 2]`` (ego frame, m); NaN at/above the horizon."""
        pts = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
        inv = np.linalg.inv(self.ground_to_image())
        hom = np.column_stack([pts, np.ones(len(pts))]) @ inv.T
        out = hom[:, :2] / hom[:, 2:3]
        # A pixel maps to the ground in front of the camera only below the horizon row.
        out[pts[:, 1] <= self.horizon_row_px() + 1e-9] = np.nan
        return out
