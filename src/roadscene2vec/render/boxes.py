"""Ground-truth 2-D boxes from the same 3-D boxes that are drawn, with truncation and occlusion.

* **Box** (``xyxy_px``): the bounds of the projected labelled 3-D box (the actor's ``size_m``
  box; a traffic light's housing; a sign's plate) after near-plane clipping, clipped to the image
  ``[0, W - 1] x [0, H - 1]`` (pixel centres at integers, as in :mod:`.camera`).
* **Truncation**: ``1 - area(projected box inside the image) / area(projected box)``, exact
  polygon areas. For boxes cut by the near plane the projected box is the projection of the
  part in front of it.
* **Occlusion**: an id buffer at full resolution is painted in the renderer's painter's order
  with the convex hull of every solid part of every object (car body and cabin, each limb of a
  pedestrian, a bike's wheels and its rider, light poles...). ``occlusion = 1 - visible / full``,
  where ``full`` counts the pixels of the object's own labelled parts inside the image and
  ``visible`` those still carrying its id. Accuracy: pixel level, the same rasteriser as the
  image (OpenCV counts the pixels an edge passes through, so an occluder's outline reaches about
  one pixel further than the exact polygon: ~2-3 % for a 40 px wide object); a hull fills the
  gaps of a part (between a bicycle's spokes), so occlusion by such parts is slightly
  overestimated; the painter's order can be wrong for interpenetrating objects (a collision).
* **Listing**: an object is listed when at least ``min_visible_px`` pixels of it lie inside the
  image, whatever hides them, so fully hidden objects stay listed with ``occlusion == 1``. A box
  with ``occlusion >= OCCLUDED_FRACTION`` is *occluded* (``is_occluded``); a detector should
  usually be trained without those.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from roadscene2vec.render.clipping import SHIFT_BITS, View, clip_polygon, inside_flags
from roadscene2vec.render.mesh import FACES
from roadscene2vec.render.scene3d import Assembly

#: Boxes with at least this occlusion are marked occluded.
OCCLUDED_FRACTION = 0.5
_FACE_INDEX = np.array(list(FACES.values()))


@dataclass(frozen=True, slots=True)
class GroundTruthBox:
    """The 2-D box of one object in a camera image.

    Attributes:
        actor_id: Actor, light or sign id.
        kind: ``ActorKind`` value, or ``"traffic_light"`` / ``"sign"``.
        xyxy_px: ``(x_min, y_min, x_max, y_max)`` [px] of the in-image part of the projected 3-D
            box (pixel centres at integers).
        occlusion: Fraction [0, 1] of the object's in-image area hidden by nearer objects.
        truncation: Fraction [0, 1] of the projected box's area outside the image.
        distance_m: Distance from the optical centre to the 3-D box centre [m].
        subtype: The light's state or the sign's kind (``""`` for actors).
    """

    actor_id: str
    kind: str
    xyxy_px: tuple[float, float, float, float]
    occlusion: float
    truncation: float
    distance_m: float
    subtype: str = ""

    @property
    def is_occluded(self) -> bool:
        """True when at least :data:`OCCLUDED_FRACTION` of the object is hidden."""
        return self.occlusion >= OCCLUDED_FRACTION

    def to_json(self) -> dict[str, Any]:
        """Return a JSON-compatible record (floats rounded to 1/1000)."""
        return {
            "actor_id": self.actor_id,
            "kind": self.kind,
            "subtype": self.subtype,
            "xyxy_px": [round(v, 3) for v in self.xyxy_px],
            "occlusion": round(self.occlusion, 4),
            "truncation": round(self.truncation, 4),
            "occluded": self.is_occluded,
            "distance_m": round(self.distance_m, 3),
        }


def _clipped_vertices(corners: np.ndarray, planes: np.ndarray) -> np.ndarray:
    """Vertices ``[M, 3]`` of a convex hexahedron clipped by ``planes`` (camera frame)."""
    pieces = [clip_polygon(corners[face], planes) for face in _FACE_INDEX]
    return np.concatenate(pieces) if pieces else corners[:0]


def _hulls(view: View, corners_cam: np.ndarray) -> list[np.ndarray | None]:
    """Convex hulls ``[M, 1, 2]`` (int32 fixed point) of the projections of hexahedra ``[S, 8, 3]``."""
    if len(corners_cam) == 0:
        return []
    project = view.project_fixed
    flat = corners_cam.reshape(-1, 3)
    trivial = inside_flags(flat, view.planes).reshape(-1, 8 * len(view.planes)).all(axis=1)
    safe = flat.copy()
    np.maximum(safe[:, 2], view.camera.near_m, out=safe[:, 2])
    projected = project(safe).reshape(-1, 8, 2)
    hulls: list[np.ndarray | None] = []
    for index, ok in enumerate(trivial.tolist()):
        if ok:
            hulls.append(cv2.convexHull(projected[index]))
            continue
        points = _clipped_vertices(corners_cam[index], view.planes)
        hulls.append(cv2.convexHull(project(points)) if len(points) >= 3 else None)
    return hulls


def _area(poly: np.ndarray) -> float:
    return float(cv2.contourArea(poly.astype(np.float32)))


def _image_planes(width: int, height: int) -> np.ndarray:
    return np.array([[1.0, 0, 0, 0], [-1.0, 0, 0, width - 1], [0, 1.0, 0, 0], [0, -1.0, 0, height - 1]])


def ground_truth_boxes(assembly: Assembly, view: View, min_visible_px: int) -> tuple[GroundTruthBox, ...]:
    """Compute the boxes of every listed object of ``assembly`` (see the module docstring).

    Args:
        assembly: The painted objects (:func:`scene3d.assemble`).
        view: The view they were painted with.
        min_visible_px: Minimum in-image pixel count of an object for it to be listed.

    Returns:
        Boxes, nearest first.
    """
    camera = view.camera
    width, height = camera.width_px, camera.height_px
    n = len(assembly.objects)
    if n == 0:
        return ()
    dtype = np.uint8 if n < 255 else np.uint16
    occluder = int(np.iinfo(dtype).max)
    ids = np.zeros((height, width), dtype=dtype)
    own: list[list[np.ndarray]] = [[] for _ in range(n)]
    bounds = [[1 << 30, 1 << 30, -(1 << 30), -(1 << 30)] for _ in range(n)]
    hulls = _hulls(view, assembly.part_corners_cam)
    for hull, owner, label in zip(hulls, assembly.part_object.tolist(), assembly.part_label.tolist(), strict=True):
        if hull is None:
            continue
        cv2.fillConvexPoly(ids, hull, owner + 1 if label else occluder, cv2.LINE_8, SHIFT_BITS)
        if label:
            own[owner].append(hull)
            x, y, w, h = cv2.boundingRect(hull)
            b = bounds[owner]
            b[0], b[1], b[2], b[3] = min(b[0], x), min(b[1], y), max(b[2], x + w), max(b[3], y + h)

    # Labelled 3-D boxes: one vectorised projection; only boxes cut by a plane or by the image
    # border need polygon work.
    corners = assembly.label_corners_cam
    trivial = inside_flags(corners.reshape(-1, 3), view.planes).reshape(n, -1).all(axis=1)
    safe = corners.reshape(-1, 3).copy()
    np.maximum(safe[:, 2], camera.near_m, out=safe[:, 2])
    pixels = view.project_float(safe).reshape(n, 8, 2)
    lo_all, hi_all = pixels.min(axis=1), pixels.max(axis=1)
    in_image = (trivial & (lo_all[:, 0] >= 0) & (lo_all[:, 1] >= 0) & (hi_all[:, 0] <= width - 1)
                & (hi_all[:, 1] <= height - 1)).tolist()
    image_planes = _image_planes(width, height)
    unit = 1 << SHIFT_BITS
    boxes = []
    for index, obj in enumerate(assembly.objects):
        if not own[index]:
            continue
        if in_image[index]:
            xyxy = (*lo_all[index].tolist(), *hi_all[index].tolist())
            truncation = 0.0
        else:
            found = _truncated(pixels[index] if trivial[index] else None, corners[index], view, image_planes)
            if found is None:
                continue
            xyxy, truncation = found
        b = bounds[index]
        x0, y0 = max(b[0] // unit, 0), max(b[1] // unit, 0)
        x1, y1 = min(-(-b[2] // unit) + 1, width), min(-(-b[3] // unit) + 1, height)
        if x1 <= x0 or y1 <= y0:
            continue
        mask = np.zeros((y1 - y0, x1 - x0), dtype=np.uint8)
        offset = np.array([x0 * unit, y0 * unit], dtype=np.int32)
        for part in own[index]:
            cv2.fillConvexPoly(mask, part - offset, 1, cv2.LINE_8, SHIFT_BITS)
        full = cv2.countNonZero(mask)
        if full < min_visible_px:
            continue
        visible = int(np.count_nonzero(ids[y0:y1, x0:x1] == index + 1))
        boxes.append(GroundTruthBox(
            actor_id=obj.object_id,
            kind=obj.kind,
            xyxy_px=xyxy,
            occlusion=min(max(1.0 - visible / full, 0.0), 1.0),
            truncation=truncation,
            distance_m=float(assembly.distance_m[index]),
            subtype=obj.subtype,
        ))
    boxes.sort(key=lambda box: (box.distance_m, box.actor_id))
    return tuple(boxes)


def _truncated(pixels: np.ndarray | None, corners_cam: np.ndarray, view: View,
               image_planes: np.ndarray) -> tuple[tuple[float, float, float, float], float] | None:
    """Box and truncation of a labelled box crossing the image border or a clip plane."""
    if pixels is None:
        points = _clipped_vertices(corners_cam, view.planes)
        if len(points) < 3:
            return None
        pixels = view.project_float(points)
    hull = cv2.convexHull(pixels.astype(np.float32)).reshape(-1, 2).astype(np.float64)
    total = _area(hull)
    inside = clip_polygon(np.column_stack([hull, np.zeros(len(hull))]), image_planes)[:, :2]
    if len(inside) < 3 or total <= 0.0:
        return None
    # Clipping is exact up to rounding: clamp so the box never leaves the image by 1e-13 px.
    limit = image_planes[[1, 3], 3]  # (W - 1, H - 1)
    lo, hi = np.clip(inside.min(axis=0), 0.0, limit), np.clip(inside.max(axis=0), 0.0, limit)
    truncation = min(max(1.0 - _area(inside) / total, 0.0), 1.0)
    return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])), truncation
