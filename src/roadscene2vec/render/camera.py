"""The dash-cam model: an ideal pinhole camera rigidly mounted on the ego.

The model is exact and has no distortion, so anything derived from it (the ground homography used
for bird's-eye projections, the ground-truth boxes) matches the rendered pixels exactly.

Frames used here:

* **world**: right-handed, ``x`` east, ``y`` north, ``z`` up [m]. The road surface is the plane
  ``z = 0`` (the renderers assume a flat world).
* **ego**: origin at the ego's box centre on the ground (``Actor.position_m``), ``x`` forward
  along ``heading_rad``, ``y`` to the left, ``z`` up [m]. The ego's own pitch and roll are not
  applied to the camera, so the camera's height and pitch above the road never change.
* **camera** (OpenCV): ``x`` right, ``y`` down, ``z`` forward (the optical axis) [m].
* **pixels** (OpenCV): ``u`` right, ``v`` down; the centre of the top-left pixel is ``(0, 0)``, so
  the default principal point ``((W - 1) / 2, (H - 1) / 2)`` is the exact image centre.

Projection: ``u = fx * x / z + cx`` and ``v = fy * y / z + cy`` with ``fx = fy = focal_px``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from roadscene2vec.errors import ValidationError
from roadscene2vec.types import Actor

#: Version of the camera sidecar written by :meth:`CameraModel.to_json`.
CAMERA_JSON_VERSION = 1


def _check_finite(name: str, value: Any, allow_none: bool = False) -> None:
    if value is None and allow_none:
        return
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValidationError(f"CameraModel.{name}: expected a finite number, found {value!r}")


@dataclass(frozen=True, slots=True)
class CameraModel:
    """Pinhole camera on the ego (no distortion, square pixels).

    Attributes:
        width_px: Image width [px].
        height_px: Image height [px].
        hfov_deg: Horizontal field of view [deg], in (0, 180); gives the focal length unless
            ``focal_px`` is set.
        focal_px: Focal length [px] (``fx = fy``); overrides ``hfov_deg`` when set.
        cx_px: Principal point column [px]; default ``(width_px - 1) / 2``.
        cy_px: Principal point row [px]; default ``(height_px - 1) / 2``.
        mount_height_m: Height of the optical centre above the ground [m].
        mount_forward_m: Position ahead of the ego box centre along its heading [m].
        mount_lateral_m: Position to the ego's left [m].
        pitch_rad: Downward tilt of the optical axis [rad]; positive looks down.
        near_m: Near clipping distance along the optical axis [m].
        far_m: Draw distance [m]; objects farther from the camera are not drawn.
    """

    width_px: int = 640
    height_px: int = 360
    hfov_deg: float = 90.0
    focal_px: float | None = None
    cx_px: float | None = None
    cy_px: float | None = None
    mount_height_m: float = 1.4
    mount_forward_m: float = 0.8
    mount_lateral_m: float = 0.0
    pitch_rad: float = 0.0
    near_m: float = 0.3
    far_m: float = 150.0

    def __post_init__(self) -> None:
        for name in ("width_px", "height_px"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not 16 <= value <= 8192:
                raise ValidationError(f"CameraModel.{name}: expected an integer in [16, 8192], found {value!r}")
        for name in ("hfov_deg", "mount_height_m", "mount_forward_m", "mount_lateral_m", "pitch_rad",
                     "near_m", "far_m"):
            _check_finite(name, getattr(self, name))
        for name in ("focal_px", "cx_px", "cy_px"):
            _check_finite(name, getattr(self, name), allow_none=True)
        if not 1.0 <= self.hfov_deg <= 170.0:
            raise ValidationError(f"CameraModel.hfov_deg: expected a value in [1, 170], found {self.hfov_deg!r}")
        if self.focal_px is not None and self.focal_px <= 0:
            raise ValidationError(f"CameraModel.focal_px: expected > 0 or None, found {self.focal_px!r}")
        if self.mount_height_m <= 0:
            raise ValidationError(
                f"CameraModel.mount_height_m: expected > 0 (camera above the road), found {self.mount_height_m!r}"
            )
        if not abs(self.pitch_rad) < math.radians(80):
            raise ValidationError(f"CameraModel.pitch_rad: expected |pitch| < 80 deg, found {self.pitch_rad!r}")
        if self.near_m <= 0:
            raise ValidationError(f"CameraModel.near_m: expected > 0, found {self.near_m!r}")
        if self.far_m <= self.near_m:
            raise ValidationError(
                f"CameraModel.far_m: expected > near_m ({self.near_m}), found {self.far_m!r}"
            )

    # ----------------------------------------------------------------------------- intrinsics
    @property
    def fx_px(self) -> float:
        """Focal length [px]."""
        if self.focal_px is not None:
            return float(self.focal_px)
        return (self.width_px / 2.0) / math.tan(math.radians(self.hfov_deg) / 2.0)

    @property
    def principal_point_px(self) -> tuple[float, float]:
        """``(cx, cy)`` [px]."""
        cx = (self.width_px - 1) / 2.0 if self.cx_px is None else float(self.cx_px)
        cy = (self.height_px - 1) / 2.0 if self.cy_px is None else float(self.cy_px)
        return cx, cy

    @property
    def horizon_row_px(self) -> float:
        """Image row [px] of the horizon (the vanishing line of the ground plane)."""
        return self.principal_point_px[1] - self.fx_px * math.tan(self.pitch_rad)

    def intrinsics(self) -> np.ndarray:
        """Return the intrinsic matrix ``K``.

        Returns:
            ``[3, 3]`` float64 ``[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]``.
        """
        f = self.fx_px
        cx, cy = self.principal_point_px
        return np.array([[f, 0.0, cx], [0.0, f, cy], [0.0, 0.0, 1.0]])

    # ----------------------------------------------------------------------------- extrinsics
    def ego_to_camera(self) -> np.ndarray:
        """Return the rigid transform from the ego frame to the camera frame.

        Returns:
            ``[4, 4]`` float64 ``T`` with ``p_camera = T @ [x_ego, y_ego, z_ego, 1]``.
        """
        s, c = math.sin(self.pitch_rad), math.cos(self.pitch_rad)
        # Rows are the camera axes written in the ego frame (x fwd, y left, z up).
        rotation = np.array([
            [0.0, -1.0, 0.0],   # camera x: to the right
            [-s, 0.0, -c],      # camera y: down, tilted with the pitch
            [c, 0.0, -s],       # camera z: forward, tilted down by the pitch
        ])
        centre = np.array([self.mount_forward_m, self.mount_lateral_m, self.mount_height_m])
        out = np.eye(4)
        out[:3, :3] = rotation
        out[:3, 3] = -rotation @ centre
        return out

    def world_to_camera(self, ego: Actor) -> np.ndarray:
        """Return the transform from the world frame to the camera frame for this ego pose.

        Args:
            ego: The vehicle carrying the camera (position and heading are used).

        Returns:
            ``[4, 4]`` float64 ``T`` with ``p_camera = T @ [x, y, z, 1]`` (world [m]).
        """
        c, s = math.cos(ego.heading_rad), math.sin(ego.heading_rad)
        x, y, z = ego.position_m
        world_to_ego = np.array([
            [c, s, 0.0, -(c * x + s * y)],
            [-s, c, 0.0, s * x - c * y],
            [0.0, 0.0, 1.0, -z],
            [0.0, 0.0, 0.0, 1.0],
        ])
        return self.ego_to_camera() @ world_to_ego

    def position_world_m(self, ego: Actor) -> np.ndarray:
        """Return the optical centre ``[3]`` [m] in the world frame."""
        c, s = math.cos(ego.heading_rad), math.sin(ego.heading_rad)
        fwd, left = self.mount_forward_m, self.mount_lateral_m
        x, y, z = ego.position_m
        return np.array([x + c * fwd - s * left, y + s * fwd + c * left, z + self.mount_height_m])

    # ----------------------------------------------------------------------------- projection
    def project(self, ego: Actor, points_world_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Project world points into the image.

        Args:
            ego: Pose of the vehicle carrying the camera.
            points_world_m: ``[P, 3]`` points [m], world frame.

        Returns:
            ``(pixels, depth_m)``: ``[P, 2]`` float64 ``(u, v)`` [px] and ``[P]`` depth along the
            optical axis [m]. Points with ``depth_m <= 0`` (at or behind the camera) get NaN
            pixels; points in front of the camera but outside the image get their true
            (out-of-range) coordinates.
        """
        points = np.asarray(points_world_m, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != 3:
            raise ValidationError(f"points_world_m: expected shape [P, 3], found {points.shape}")
        transform = self.world_to_camera(ego)
        cam = points @ transform[:3, :3].T + transform[:3, 3]
        depth = cam[:, 2]
        f = self.fx_px
        cx, cy = self.principal_point_px
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = np.where(depth > 0, 1.0 / depth, np.nan)
        pixels = np.stack([f * cam[:, 0] * inv + cx, f * cam[:, 1] * inv + cy], axis=1)
        return pixels, depth

    def ground_homography(self) -> np.ndarray:
        """Return the homography from the ego-frame ground plane to the image.

        Exact for the renders of this package: the road is the plane ``z = 0`` of the ego frame.
        Invert it (``np.linalg.inv``) to map pixels below the horizon back to the ground.

        Returns:
            ``[3, 3]`` float64 ``H`` with ``[u, v, 1] ~ H @ [x_ego, y_ego, 1]`` ([m] -> [px]).
        """
        transform = self.ego_to_camera()
        columns = np.stack([transform[:3, 0], transform[:3, 1], transform[:3, 3]], axis=1)
        return self.intrinsics() @ columns

    # ----------------------------------------------------------------------------- JSON
    def to_json(self) -> dict[str, Any]:
        """Return the camera sidecar: configuration, intrinsics, ego->camera extrinsics, image size."""
        cx, cy = self.principal_point_px
        return {
            "version": CAMERA_JSON_VERSION,
            "model": "pinhole",
            "distortion": [0.0, 0.0, 0.0, 0.0, 0.0],
            "image_size_px": [self.width_px, self.height_px],
            "intrinsics": self.intrinsics().tolist(),
            "ego_to_camera": self.ego_to_camera().tolist(),
            "fx_px": self.fx_px,
            "fy_px": self.fx_px,
            "cx_px": cx,
            "cy_px": cy,
            "frames": {
                "ego": "origin at the ego box centre on the ground; x forward, y left, z up [m]",
                "camera": "OpenCV: x right, y down, z forward [m]",
                "pixels": "OpenCV: the centre of the top-left pixel is (0, 0)",
            },
            "config": {f.name: getattr(self, f.name) for f in fields(self)},
        }

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> CameraModel:
        """Rebuild a camera from :meth:`to_json` output (only the ``config`` block is read).

        Raises:
            ValidationError: The data is not a camera sidecar or has unknown configuration keys.
        """
        if not isinstance(data, dict) or not isinstance(data.get("config"), dict):
            raise ValidationError("CameraModel.from_json: expected a dict with a 'config' mapping")
        version = data.get("version", CAMERA_JSON_VERSION)
        if version != CAMERA_JSON_VERSION:
            raise ValidationError(
                f"CameraModel.from_json: expected version {CAMERA_JSON_VERSION}, found {version!r}"
            )
        config = dict(data["config"])
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(config) - known)
        if unknown:
            raise ValidationError(
                f"CameraModel.from_json: unknown config keys {unknown}; expected a subset of {sorted(known)}"
            )
        return cls(**config)
