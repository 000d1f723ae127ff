"""Refine road users' ground positions by fitting a 3-D box of their kind's size to the 2-D box.

The bottom edge alone fixes the distance poorly far away: with a camera 1.4 m above the road and
a 320 px focal length, one pixel of bottom-edge error at 50 m moves the object by ~5.6 m. The
box's width carries independent evidence about the same distance. :func:`fit_boxes` finds the
footprint centre ``(x, y)`` whose projected 3-D box (typical length, width and height, aligned
with the road) best matches the left, right and bottom edges of the detection in the
least-squares sense (Gauss-Newton, a few steps from the footprint estimate). The top edge is not
used: heights vary within a kind (a van detected as a car) and a wrong height would pull the
distance far off. Boxes cut by the image border, or whose 3-D box reaches behind the camera,
keep their footprint estimate, and so does a fit that contradicts the bottom edge: one that moves
the object by more than ``max_bottom_px`` pixels' worth of bottom-edge error (the distance change
one pixel of the bottom row makes there, ``d² / (f·h)``, plus ``slack_m``). That happens when
the box is not the box of an aligned vehicle of that size: a car crossing the road is two and a
half times wider, and its width says nothing about its distance. Needs the full camera model (:class:`CameraBev`).
"""

from __future__ import annotations

import math

import numpy as np

from roadscene2vec.images.bev_camera import CameraBev

_SIGNS = np.array([[sx, sy, sz] for sx in (-0.5, 0.5) for sy in (-0.5, 0.5) for sz in (0.0, 1.0)])  # [8, 3]


def project_boxes(bev: CameraBev, centres_xy: np.ndarray, sizes: np.ndarray, heading_rad: float) -> np.ndarray:
    """2-D boxes ``[D, 4]`` (xyxy px) of ego-frame 3-D boxes; NaN where a corner is behind the camera.

    Args:
        bev: The camera.
        centres_xy: Footprint centres ``[D, 2]`` [m].
        sizes: ``(length, width, height)`` ``[D, 3]`` [m].
        heading_rad: Heading of every box relative to the ego [rad].
    """
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    local = _SIGNS[None] * sizes[:, None, :]  # [D, 8, 3]
    x = centres_xy[:, None, 0] + c * local[..., 0] - s * local[..., 1]
    y = centres_xy[:, None, 1] + s * local[..., 0] + c * local[..., 1]
    z = local[..., 2]
    sp, cp = math.sin(bev.pitch_rad), math.cos(bev.pitch_rad)
    dx, dy, dz = x - bev.mount_forward_m, y - bev.mount_lateral_m, z - bev.mount_height_m
    xc, yc, zc = -dy, -sp * dx - cp * dz, cp * dx - sp * dz  # camera frame (OpenCV axes)
    with np.errstate(divide="ignore", invalid="ignore"):
        u = bev.fx_px * xc / zc + bev.cx_px
        v = bev.fy_px * yc / zc + bev.cy_px
    behind = (zc <= 0.1).any(axis=1)
    out = np.stack([u.min(axis=1), v.min(axis=1), u.max(axis=1), v.max(axis=1)], axis=1)
    out[behind] = np.nan
    return out


def fit_boxes(boxes_xyxy_px: np.ndarray, image_size_px: tuple[int, int], bev: CameraBev, sizes: np.ndarray,
              initial_xy: np.ndarray, heading_rad: float = 0.0, *, iterations: int = 6,
              max_shift_m: float = 0.5, max_bottom_px: float = 6.0, slack_m: float = 0.3) -> np.ndarray:
    """Least-squares footprint centres ``[D, 2]`` [m] (see the module docstring).

    Args:
        boxes_xyxy_px: Detected boxes ``[D, 4]``.
        image_size_px: ``(width, height)``; boxes with an edge within 1.5 px of the border are
            not refined.
        bev: The camera.
        sizes: ``(length, width, height)`` ``[D, 3]`` [m].
        initial_xy: Starting centres ``[D, 2]`` (the footprint estimate) [m].
        heading_rad: Road heading relative to the ego [rad].
        iterations: Gauss-Newton steps.
        max_shift_m: Largest step as a fraction of the distance (keeps far boxes from running away).
        max_bottom_px: Largest accepted move, in pixels of bottom-edge error.
        slack_m: Added to that move [m].

    Returns:
        Refined centres; a box keeps its initial centre when fewer than three edges are usable or
        the fit does not lower the residual.
    """
    boxes = np.asarray(boxes_xyxy_px, dtype=np.float64).reshape(-1, 4)
    xy = np.asarray(initial_xy, dtype=np.float64).reshape(-1, 2).copy()
    sizes = np.asarray(sizes, dtype=np.float64).reshape(-1, 3)
    w, h = image_size_px
    inside = (boxes[:, 0] > 1.5) & (boxes[:, 2] < w - 2.5) & (boxes[:, 3] < h - 2.5)
    use = np.broadcast_to(np.array([True, False, True, True]), boxes.shape)  # left, top, right, bottom
    ok = inside & np.isfinite(xy).all(axis=1)
    if not ok.any():
        return xy

    def residual(points: np.ndarray) -> np.ndarray:
        r = project_boxes(bev, points, sizes, heading_rad) - boxes
        return np.where(use, r, 0.0)

    start = xy.copy()
    r = residual(xy)
    cost0 = np.nansum(r * r, axis=1)
    eps_m = 0.01
    for _ in range(iterations):
        jac = np.empty((len(xy), 4, 2))
        for k in range(2):
            step = np.zeros(2)
            step[k] = eps_m
            jac[:, :, k] = (residual(xy + step) - residual(xy - step)) / (2 * eps_m)
        jtj = np.einsum("dek,del->dkl", jac, jac) + 1e-9 * np.eye(2)
        jtr = np.einsum("dek,de->dk", jac, np.nan_to_num(r))
        delta = -np.linalg.solve(jtj, jtr[..., None])[..., 0]
        limit = max_shift_m * np.maximum(np.abs(xy[:, :1]), 1.0)
        delta = np.clip(delta, -limit, limit)
        delta[~ok | ~np.isfinite(delta).all(axis=1)] = 0.0
        xy = xy + delta
        r = residual(xy)
    cost = np.nansum(r * r, axis=1)
    depth = np.maximum(start[:, 0] - sizes[:, 0] / 2 - bev.mount_forward_m, 1.0)
    per_px = depth * depth / (bev.fy_px * bev.mount_height_m)  # distance change of one bottom-row pixel
    consistent = np.abs(xy[:, 0] - start[:, 0]) <= max_bottom_px * per_px + slack_m
    better = ok & np.isfinite(cost) & (cost <= cost0) & np.isfinite(xy).all(axis=1) & consistent
    return np.where(better[:, None], xy, start)
