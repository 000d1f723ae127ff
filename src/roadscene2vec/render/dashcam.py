"""The synthetic dash-cam: a frame's state drawn through a :class:`CameraModel` with OpenCV.

Paint order (painter's algorithm): sky and grass backdrop, tree line, ground polygons by layer
(sidewalks, junctions, asphalt, kerbs, markings, zebra stripes, then actor shadows), then the
3-D objects far to near (:mod:`.scene3d`). Everything is clipped against the near plane in 3-D
before projection, so geometry behind the camera never wraps around. The ego itself is not drawn.
The output depends only on the inputs: same frame, road and camera -> identical bytes.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from roadscene2vec.errors import ValidationError
from roadscene2vec.render import palette
from roadscene2vec.render.boxes import GroundTruthBox, ground_truth_boxes
from roadscene2vec.render.camera import CameraModel
from roadscene2vec.render.clipping import SHIFT_BITS, View, project_polygons
from roadscene2vec.render.road import ASPHALT, GroundPolygons, prepared
from roadscene2vec.render.scene3d import SUN, Assembly, assemble, scene_objects
from roadscene2vec.render.sky import sky_layer
from roadscene2vec.types import Frame
from roadscene2vec.types.road import RoadMap

#: Shadow length per metre of object height (sun elevation of :data:`scene3d.SUN`).
_SHADOW = -SUN[:2] / SUN[2]


@dataclass(frozen=True, slots=True, eq=False)
class CameraRender:
    """One dash-cam image and its ground truth.

    Attributes:
        image: ``[H, W, 3]`` uint8 BGR (OpenCV channel order).
        boxes: Ground-truth boxes of the actors, lights and signs at least partly in view,
            nearest first (:mod:`.boxes`).
    """

    image: np.ndarray
    boxes: tuple[GroundTruthBox, ...]


def _visible_ground(ground: GroundPolygons, view: View) -> np.ndarray:
    if len(ground.starts) == 0:
        return np.zeros(0, dtype=np.int64)
    cam = view.ground_to_camera(ground.centres_m)
    r = ground.radii_m
    camera = view.camera
    half = math.atan2(max(view.cx_px, camera.width_px - 1 - view.cx_px) + 1.0, view.focal_px)
    c, s = math.cos(half), math.sin(half)
    keep = (cam[:, 2] + r > camera.near_m) & (cam[:, 2] - r < camera.far_m)
    keep &= (cam[:, 0] * c - cam[:, 2] * s <= r) & (-cam[:, 0] * c - cam[:, 2] * s <= r)
    return np.flatnonzero(keep)


def _shadows(assembly: Assembly) -> list[np.ndarray]:
    """Ground shadows ``[4, 2]`` [m] of the actors: the footprint, grown and pushed away from the sun."""
    actors = [o for o in assembly.objects if o.kind not in ("traffic_light", "sign")]
    if not actors:
        return []
    lo = np.array([o.mesh.label_box.min(axis=0) for o in actors])
    hi = np.array([o.mesh.label_box.max(axis=0) for o in actors])
    heading = np.array([o.heading_rad for o in actors])
    centre = np.array([o.position_m[:2] for o in actors])
    grow = 0.1
    local = np.stack([
        np.stack([lo[:, 0] - grow, lo[:, 1] - grow], 1), np.stack([hi[:, 0] + grow, lo[:, 1] - grow], 1),
        np.stack([hi[:, 0] + grow, hi[:, 1] + grow], 1), np.stack([lo[:, 0] - grow, hi[:, 1] + grow], 1),
    ], axis=1)
    c, s = np.cos(heading)[:, None], np.sin(heading)[:, None]
    world = np.stack([c * local[..., 0] - s * local[..., 1], s * local[..., 0] + c * local[..., 1]], axis=2)
    # Only the lower body's shadow shows beside a vehicle; a full-height one would look like a carpet.
    push = _SHADOW[None, :] * (np.minimum(hi[:, 2], 1.2) * 0.3)[:, None]
    return list(world + (centre + push)[:, None, :])


def fill_ground(image: np.ndarray, polygons: Sequence[np.ndarray | None], colours: Sequence[tuple[int, int, int]],
                smooth: Sequence[bool], groups: Sequence[int]) -> None:
    """Fill projected ground polygons in order (painter's order).

    Args:
        image: ``[H, W, 3]`` uint8 BGR, painted in place.
        polygons: Fixed-point ``[M, 2]`` int32 pixels (``shift=SHIFT_BITS``) per polygon, or ``None``.
        colours: BGR per polygon.
        smooth: Anti-alias the polygon's edges.
        groups: Fill group per polygon (:attr:`GroundPolygons.groups`): a run of consecutive
            polygons with the same group ``>= 0``, colour and edge type goes in one OpenCV call.
            Their interiors are disjoint, so this gives the pixels of filling them one by one.
    """
    pending: list[np.ndarray] = []
    pending_key: tuple[tuple[int, int, int], int, int] | None = None

    def flush() -> None:
        if pending and pending_key is not None:
            cv2.fillPoly(image, pending, pending_key[0], pending_key[1], SHIFT_BITS)
            pending.clear()

    for points, colour, aa, group in zip(polygons, colours, smooth, groups, strict=True):
        if points is None:
            continue
        # Area layers tile each other: anti-aliasing them would show seams at chunk joins.
        line = cv2.LINE_AA if aa else cv2.LINE_8
        if group >= 0:
            key = (colour, line, group)
            if pending_key != key:
                flush()
                pending_key = key
            pending.append(points)
        else:
            flush()
            cv2.fillPoly(image, [points], colour, line, SHIFT_BITS)
    flush()


def draw_ground(image: np.ndarray, ground: GroundPolygons, view: View, shadows: list[np.ndarray]) -> None:
    """Paint the road polygons and ``shadows`` (world ``[K, 2]`` polygons [m]) onto ``image``."""
    keep = _visible_ground(ground, view)
    vertices, starts, counts = ground.select(keep)
    colours = [tuple(c) for c in ground.colours[keep].tolist()]
    smooth = (ground.layers[keep] > ASPHALT).tolist()
    groups = ground.groups[keep].tolist()
    if shadows:
        shadow_counts = np.array([len(p) for p in shadows])
        vertices = np.concatenate([vertices, *shadows])
        starts = np.concatenate([starts, counts.sum() + np.cumsum(shadow_counts) - shadow_counts])
        counts = np.concatenate([counts, shadow_counts])
        colours += [palette.SHADOW] * len(shadows)
        smooth += [True] * len(shadows)
        groups += [-1] * len(shadows)
    projected = project_polygons(view, view.ground_to_camera(vertices), starts.astype(np.int64),
                                 counts.astype(np.int64))
    fill_ground(image, projected, colours, smooth, groups)


def render_camera(frame: Frame, road: RoadMap, camera: CameraModel, *, min_visible_px: int = 20) -> CameraRender:
    """Render the dash-cam view of ``frame`` and its ground-truth boxes.

    Args:
        frame: The scene; the camera rides on ``frame.ego``.
        road: Road geometry (the plane ``z = 0``).
        camera: Intrinsics and mount.
        min_visible_px: Objects with fewer pixels inside the image (before occlusion) get no box.

    Returns:
        The image ``[H, W, 3]`` uint8 BGR and the boxes, nearest first.
    """
    if not isinstance(frame, Frame):
        raise ValidationError(f"frame: expected a Frame, found {type(frame).__name__}")
    if not isinstance(camera, CameraModel):
        raise ValidationError(f"camera: expected a CameraModel, found {type(camera).__name__}")
    if not isinstance(road, RoadMap):
        raise ValidationError(f"road: expected a RoadMap, found {type(road).__name__}")
    if isinstance(min_visible_px, bool) or not isinstance(min_visible_px, int) or min_visible_px < 1:
        raise ValidationError(f"min_visible_px: expected an integer >= 1, found {min_visible_px!r}")
    view = View.of(camera, frame.ego)
    image = sky_layer(camera, frame.ego.heading_rad).copy()
    assembly = assemble(scene_objects(frame), view)
    draw_ground(image, prepared(road), view, _shadows(assembly))
    for points, colour in zip(assembly.polygons, assembly.colours, strict=True):
        cv2.fillConvexPoly(image, points, colour, cv2.LINE_AA, SHIFT_BITS)
    return CameraRender(image=image, boxes=ground_truth_boxes(assembly, view, min_visible_px))
