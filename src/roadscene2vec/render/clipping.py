"""Polygon clipping in camera coordinates and fixed-point projection for OpenCV drawing.

Geometry behind the camera has no meaningful projection (``z <= 0`` flips through infinity), so
every polygon is clipped in 3-D against the near plane before it is projected. It is also clipped
against four *guard* planes through the optical centre that correspond to image lines several
image sizes outside the picture: this changes nothing inside the image (the projection is
one-to-one in front of the camera) but bounds the pixel coordinates handed to OpenCV, whose
fixed-point rasteriser overflows beyond +-32,768 px.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from roadscene2vec.render.camera import CameraModel
from roadscene2vec.types import Actor

#: Sub-pixel bits passed to OpenCV's ``shift`` argument (1/16 px precision).
SHIFT_BITS = 4
_SCALE = float(1 << SHIFT_BITS)


#: Pixel magnitude below which OpenCV's fixed-point rasteriser is exact (its limit is 2**15).
_SAFE_PX = 30000.0


def _guard_px(camera: CameraModel) -> float:
    # Wide guard band: few polygons need clipping, and |pixel| stays below OpenCV's limit.
    size = max(camera.width_px, camera.height_px)
    return float(min(8 * size, _SAFE_PX - size))


def clip_planes(camera: CameraModel) -> np.ndarray:
    """Return the near plane and the four guard planes of ``camera``.

    Returns:
        ``[5, 4]`` float64 planes ``(a, b, c, d)``; a camera-frame point ``p`` is inside when
        ``a * x + b * y + c * z + d >= 0``.
    """
    f = camera.fx_px
    cx, cy = camera.principal_point_px
    w, h = camera.width_px, camera.height_px
    guard = _guard_px(camera)
    return np.array([
        [0.0, 0.0, 1.0, -camera.near_m],          # z >= near
        [f, 0.0, cx + guard, 0.0],                # u >= -guard
        [-f, 0.0, (w - 1 + guard) - cx, 0.0],     # u <= w - 1 + guard
        [0.0, f, cy + guard, 0.0],                # v >= -guard
        [0.0, -f, (h - 1 + guard) - cy, 0.0],     # v <= h - 1 + guard
    ])


def clip_polygon(polygon: np.ndarray, planes: np.ndarray) -> np.ndarray:
    """Clip a planar polygon against half-spaces (Sutherland-Hodgman).

    Works for concave polygons too; the result may then contain zero-width bridges along a clip
    plane, which fill as nothing. Plain Python on purpose: for the handful of vertices of a road
    piece it is about three times faster than the equivalent numpy code.

    Args:
        polygon: ``[N, 3]`` vertices in order, camera frame [m].
        planes: ``[K, 4]`` half-spaces as in :func:`clip_planes`.

    Returns:
        ``[M, 3]`` float64 clipped vertices; ``M == 0`` when nothing is inside.
    """
    points = polygon.tolist()
    for a, b, c, d in planes.tolist():
        dist = [a * x + b * y + c * z + d for x, y, z in points]
        if min(dist) >= 0.0:
            continue
        if max(dist) < 0.0:
            return np.zeros((0, 3))
        out = []
        count = len(points)
        for i in range(count):
            p, dp = points[i], dist[i]
            j = i + 1 if i + 1 < count else 0
            dq = dist[j]
            if dp >= 0.0:
                out.append(p)
            if (dp >= 0.0) != (dq >= 0.0):
                q = points[j]
                t = dp / (dp - dq)
                out.append([p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1]), p[2] + t * (q[2] - p[2])])
        points = out
    return np.array(points, dtype=np.float64).reshape(-1, 3)


def inside_flags(points_cam: np.ndarray, planes: np.ndarray) -> np.ndarray:
    """Return ``[P, K]`` booleans: point ``p`` is inside plane ``k``."""
    return points_cam @ planes[:, :3].T + planes[:, 3] >= 0.0


@dataclass(frozen=True, slots=True, eq=False)
class View:
    """A camera at one ego pose, with everything the renderers need precomputed.

    Attributes:
        camera: The camera model.
        rotation: ``[3, 3]`` world -> camera rotation.
        translation: ``[3]`` world -> camera translation [m].
        centre_world_m: ``[3]`` optical centre in the world frame [m].
        heading_rad: Heading of the ego [rad].
        focal_px: Focal length [px].
        cx_px: Principal point column [px].
        cy_px: Principal point row [px].
        planes: ``[5, 4]`` clip planes (:func:`clip_planes`).
        guard_fixed: Fixed-point pixel magnitude below which OpenCV draws correctly.
    """

    camera: CameraModel
    rotation: np.ndarray
    translation: np.ndarray
    centre_world_m: np.ndarray
    heading_rad: float
    focal_px: float
    cx_px: float
    cy_px: float
    planes: np.ndarray
    guard_fixed: int

    @classmethod
    def of(cls, camera: CameraModel, ego: Actor) -> View:
        """Build the view of ``camera`` mounted on ``ego``."""
        transform = camera.world_to_camera(ego)
        cx, cy = camera.principal_point_px
        return cls(
            camera=camera,
            rotation=transform[:3, :3].copy(),
            translation=transform[:3, 3].copy(),
            centre_world_m=camera.position_world_m(ego),
            heading_rad=float(ego.heading_rad),
            focal_px=camera.fx_px,
            cx_px=cx,
            cy_px=cy,
            planes=clip_planes(camera),
            guard_fixed=int(_SAFE_PX * _SCALE),
        )

    def to_camera(self, points_world_m: np.ndarray) -> np.ndarray:
        """Map ``[P, 3]`` world points to ``[P, 3]`` camera-frame points [m]."""
        return points_world_m @ self.rotation.T + self.translation

    def ground_to_camera(self, xy_world_m: np.ndarray) -> np.ndarray:
        """Map ``[P, 2]`` ground points (``z = 0``) to ``[P, 3]`` camera-frame points [m]."""
        return xy_world_m @ self.rotation[:, :2].T + self.translation

    def project_fixed(self, points_cam: np.ndarray) -> np.ndarray:
        """Project points with ``z > 0`` to ``[P, 2]`` int32 pixels scaled by ``2**SHIFT_BITS``."""
        inv = (self.focal_px * _SCALE) / points_cam[:, 2]
        out = np.empty((len(points_cam), 2), dtype=np.float64)
        np.multiply(points_cam[:, 0], inv, out=out[:, 0])
        np.multiply(points_cam[:, 1], inv, out=out[:, 1])
        out[:, 0] += self.cx_px * _SCALE
        out[:, 1] += self.cy_px * _SCALE
        return np.rint(out).astype(np.int32)

    def project_float(self, points_cam: np.ndarray) -> np.ndarray:
        """Project points with ``z > 0`` to ``[P, 2]`` float pixels [px]."""
        inv = self.focal_px / points_cam[:, 2]
        return np.stack([points_cam[:, 0] * inv + self.cx_px, points_cam[:, 1] * inv + self.cy_px], axis=1)


def project_polygons(
    view: View,
    vertices_cam: np.ndarray,
    starts: np.ndarray,
    counts: np.ndarray,
    select: np.ndarray | None = None,
) -> list[np.ndarray | None]:
    """Clip and project polygons stored back to back.

    Polygons wholly inside every plane (the usual case) are projected in one vectorised pass;
    those crossing a plane are clipped against the near plane together (:func:`clip_near_many`),
    and only a piece then still reaching past a guard plane goes through :func:`clip_polygon`.

    Args:
        view: The camera view.
        vertices_cam: ``[V, 3]`` vertices of all polygons, camera frame [m].
        starts: ``[P]`` index of each polygon's first vertex; polygons are contiguous
            (``starts[i + 1] == starts[i] + counts[i]``).
        counts: ``[P]`` vertex count of each polygon (>= 3).
        select: Indices of the polygons wanted, in the order wanted; all when ``None``.

    Returns:
        One entry per selected polygon: ``[M, 2]`` int32 fixed-point pixels (``shift=SHIFT_BITS``),
        or ``None`` when nothing of it lies in front of the camera.
    """
    if len(starts) == 0:
        return []
    flags = inside_flags(vertices_cam, view.planes)
    all_in = np.asarray(np.logical_and.reduceat(flags, starts, axis=0).all(axis=1))
    any_in = np.asarray(np.logical_or.reduceat(flags, starts, axis=0).all(axis=1))
    safe = vertices_cam.copy()
    # Vertices behind the near plane belong to polygons that are clipped below; clamp them so
    # the vectorised projection divides by a positive depth.
    np.maximum(safe[:, 2], view.camera.near_m, out=safe[:, 2])
    fixed = view.project_fixed(safe)
    if select is None:
        select = np.arange(len(starts))
    sel_starts, sel_counts = starts[select], counts[select]
    trivial, visible = all_in[select], any_in[select]
    crossing = np.flatnonzero(visible & ~trivial)
    clipped = _clip_project_many(view, vertices_cam, sel_starts[crossing], sel_counts[crossing])
    out: list[np.ndarray | None] = []
    pending = iter(clipped)
    for start, count, inside, seen in zip(sel_starts.tolist(), sel_counts.tolist(), trivial.tolist(),
                                          visible.tolist(), strict=True):
        if inside:
            out.append(fixed[start:start + count])
        elif not seen:
            out.append(None)
        else:
            out.append(next(pending))
    return out


def clip_near_many(vertices_cam: np.ndarray, starts: np.ndarray, counts: np.ndarray,
                   near_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Clip many polygons against the near plane ``z >= near_m`` at once (Sutherland-Hodgman).

    The vectorised form of :func:`clip_polygon` with the near plane alone: the same vertices
    in the same order, bit for bit (the same arithmetic, element by element).

    Args:
        vertices_cam: ``[V, 3]`` vertices, camera frame [m].
        starts: ``[P]`` first vertex of each polygon to clip.
        counts: ``[P]`` vertex count of each polygon (>= 1).
        near_m: Near-plane distance [m].

    Returns:
        ``(vertices [V', 3], counts [P])``: the clipped polygons back to back (a polygon wholly
        behind the plane gets count 0).
    """
    if len(starts) == 0:
        return np.zeros((0, 3)), np.zeros(0, dtype=np.int64)
    total = int(counts.sum())
    first = np.cumsum(counts) - counts  # of each polygon in the gathered order
    index = np.repeat(starts - first, counts) + np.arange(total)
    following = index + 1
    last = first + counts - 1
    following[last] = starts
    p, q = vertices_cam[index], vertices_cam[following]
    dp, dq = p[:, 2] - near_m, q[:, 2] - near_m
    keep = dp >= 0.0
    cross = keep != (dq >= 0.0)
    emitted = keep.astype(np.int64) + cross
    offsets = np.cumsum(emitted) - emitted
    out = np.empty((int(emitted.sum()), 3))
    out[offsets[keep]] = p[keep]
    t = (dp[cross] / (dp[cross] - dq[cross]))[:, None]  # dp, dq differ in sign: no zero division
    pc, qc = p[cross], q[cross]
    out[offsets[cross] + keep[cross]] = pc + t * (qc - pc)
    return out, np.add.reduceat(emitted, first)


def _clip_project_many(view: View, vertices_cam: np.ndarray, starts: np.ndarray,
                       counts: np.ndarray) -> list[np.ndarray | None]:
    """:func:`_clip_project` of many polygons: one vectorised near-plane clip and projection."""
    if len(starts) == 0:
        return []
    # Nearly always only the near plane cuts (a road piece under the ego): clip against it alone
    # and check the guard band on the projected pixels; the full clip is the rare fallback.
    clipped, new_counts = clip_near_many(vertices_cam, starts, counts, view.camera.near_m)
    pixels = view.project_fixed(clipped)
    first = np.cumsum(new_counts) - new_counts
    drawable = new_counts >= 3
    within = np.zeros(len(new_counts), dtype=bool)
    if drawable.any():
        # Segments from one drawable polygon to the next may take in a degenerate one between:
        # that only sends a polygon to the exact fallback below.
        reach = np.maximum.reduceat(np.abs(pixels).max(axis=1), first[drawable])
        within[drawable] = reach < view.guard_fixed
    out: list[np.ndarray | None] = []
    for start, count, ok, keep in zip(first.tolist(), new_counts.tolist(), within.tolist(), drawable.tolist(),
                                      strict=True):
        if not keep:
            out.append(None)
        elif ok:
            out.append(pixels[start:start + count])
        else:  # rare: a piece reaching far outside the image needs the guard planes too
            rest = clip_polygon(clipped[start:start + count], view.planes[1:])
            out.append(view.project_fixed(rest) if len(rest) >= 3 else None)
    return out

