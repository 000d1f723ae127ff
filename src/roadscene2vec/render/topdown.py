"""Bird's-eye render: an ego-centred map of the road and every road user, drawn with OpenCV.

Pixel mapping (``ego_up=True``): the ego's box centre is at pixel ``((W - 1) / 2, (H - 1) / 2)``
(pixel centres at integers), its heading points up, and a point ``d`` metres ahead lies
``d / metres_per_px`` rows above the centre. With ``ego_up=False`` north is up and east right.
"""

from __future__ import annotations

import math
from functools import lru_cache

import cv2
import numpy as np

from roadscene2vec.errors import ValidationError
from roadscene2vec.render import palette
from roadscene2vec.render.clipping import SHIFT_BITS
from roadscene2vec.render.dashcam import fill_ground
from roadscene2vec.render.road import ASPHALT, prepared
from roadscene2vec.types import Actor, ActorKind, Frame
from roadscene2vec.types.road import RoadMap

_SCALE = float(1 << SHIFT_BITS)
GRASS = (70, 128, 82)
EGO_OUTLINE = (255, 255, 0)
EGO_FILL = (230, 200, 40)
OUTLINE = (20, 20, 20)
WINDSCREEN = (60, 50, 40)


def _transform(frame: Frame, size_px: tuple[int, int], metres_per_px: float, ego_up: bool) -> np.ndarray:
    """Affine ``[2, 3]`` world (x, y) [m] -> fixed-point pixels."""
    ex, ey, _ = frame.ego.position_m
    cx, cy = (size_px[0] - 1) / 2.0, (size_px[1] - 1) / 2.0
    k = _SCALE / metres_per_px
    if ego_up:
        # Ego forward -> up (-v), ego left -> left (-u).
        c, s = math.cos(frame.ego.heading_rad), math.sin(frame.ego.heading_rad)
        rot = np.array([[s, -c], [-c, -s]])
    else:
        rot = np.array([[1.0, 0.0], [0.0, -1.0]])
    linear = rot * k
    offset = np.array([cx * _SCALE, cy * _SCALE]) - linear @ np.array([ex, ey])
    return np.concatenate([linear, offset[:, None]], axis=1)


@lru_cache(maxsize=8)
def _background(width: int, height: int) -> np.ndarray:
    # Filling from a cached image is several times faster than broadcasting a colour.
    image = np.empty((height, width, 3), dtype=np.uint8)
    image[:] = GRASS
    image.setflags(write=False)
    return image


def _apply(affine: np.ndarray, xy: np.ndarray) -> np.ndarray:
    return np.rint(xy @ affine[:, :2].T + affine[:, 2]).astype(np.int32)


def _draw_actors(image: np.ndarray, affine: np.ndarray, actors: list[Actor], metres_per_px: float) -> None:
    """Draw ``actors`` (the last one is the ego, outlined in cyan)."""
    size = np.array([a.size_m for a in actors])
    heading = np.array([a.heading_rad for a in actors])
    centre = np.array([a.xy_m for a in actors])
    hl, hw = size[:, 0] / 2, size[:, 1] / 2
    # A windscreen band near the front shows which way a vehicle points.
    w0 = hl - np.minimum(0.3 * size[:, 0], 1.4)
    w1, ww = w0 - 0.6, 0.4 * size[:, 1]
    local = np.stack([
        np.stack([hl, hw], 1), np.stack([hl, -hw], 1), np.stack([-hl, -hw], 1), np.stack([-hl, hw], 1),
        np.stack([w0, ww], 1), np.stack([w1, ww], 1), np.stack([w1, -ww], 1), np.stack([w0, -ww], 1),
    ], axis=1)
    c, s = np.cos(heading)[:, None], np.sin(heading)[:, None]
    world = np.stack([c * local[..., 0] - s * local[..., 1], s * local[..., 0] + c * local[..., 1]], axis=2)
    pixels = _apply(affine, (world + centre[:, None, :]).reshape(-1, 2)).reshape(-1, 8, 2)
    radius_px = np.maximum(np.maximum(hw, 0.25) / metres_per_px, 2.5) * _SCALE
    last = len(actors) - 1
    for index, actor in enumerate(actors):
        colour = EGO_FILL if index == last else palette.kind_colour(actor.actor_id, actor.kind)
        if actor.kind is ActorKind.PEDESTRIAN:
            point = tuple(_apply(affine, centre[index:index + 1])[0].tolist())
            radius = int(round(float(radius_px[index])))
            cv2.circle(image, point, radius, colour, -1, cv2.LINE_AA, SHIFT_BITS)
            cv2.circle(image, point, radius, OUTLINE, 1, cv2.LINE_AA, SHIFT_BITS)
            continue
        body = pixels[index, :4]
        cv2.fillConvexPoly(image, body, colour, cv2.LINE_AA, SHIFT_BITS)
        cv2.polylines(image, [body], True, EGO_OUTLINE if index == last else OUTLINE, 2 if index == last else 1,
                      cv2.LINE_AA, SHIFT_BITS)
        if actor.kind in (ActorKind.CAR, ActorKind.TRUCK, ActorKind.BUS):
            cv2.fillConvexPoly(image, pixels[index, 4:], WINDSCREEN, cv2.LINE_AA, SHIFT_BITS)


def render_topdown(
    frame: Frame,
    road: RoadMap,
    *,
    size_px: tuple[int, int] = (320, 320),
    metres_per_px: float = 0.25,
    ego_up: bool = True,
) -> np.ndarray:
    """Render an ego-centred bird's-eye view.

    Args:
        frame: The scene.
        road: Road geometry.
        size_px: ``(width, height)`` of the image [px].
        metres_per_px: Ground resolution [m/px].
        ego_up: Rotate so the ego's heading points up; else north up.

    Returns:
        ``[H, W, 3]`` uint8 BGR.
    """
    if not isinstance(frame, Frame):
        raise ValidationError(f"frame: expected a Frame, found {type(frame).__name__}")
    if not isinstance(road, RoadMap):
        raise ValidationError(f"road: expected a RoadMap, found {type(road).__name__}")
    if (not isinstance(size_px, tuple | list) or len(size_px) != 2
            or not all(isinstance(v, int) and not isinstance(v, bool) and 8 <= v <= 8192 for v in size_px)):
        raise ValidationError(f"size_px: expected (width, height) integers in [8, 8192], found {size_px!r}")
    if not (isinstance(metres_per_px, int | float) and math.isfinite(metres_per_px) and metres_per_px > 0):
        raise ValidationError(f"metres_per_px: expected a positive number, found {metres_per_px!r}")
    width, height = int(size_px[0]), int(size_px[1])
    image = _background(width, height).copy()
    affine = _transform(frame, (width, height), float(metres_per_px), ego_up)

    ground = prepared(road)
    reach = math.hypot(width, height) / 2 * metres_per_px
    distance = np.linalg.norm(ground.centres_m - np.asarray(frame.ego.xy_m), axis=1) - ground.radii_m
    keep = np.flatnonzero(distance < reach)
    vertices, starts, counts = ground.select(keep)
    pixels = _apply(affine, vertices)
    polygons = [pixels[a:a + n] for a, n in zip(starts.tolist(), counts.tolist(), strict=True)]
    fill_ground(image, polygons, [tuple(c) for c in ground.colours[keep].tolist()],
                (ground.layers[keep] > ASPHALT).tolist(), ground.groups[keep].tolist())

    ex, ey = frame.ego.xy_m

    def near(xy: tuple[float, ...]) -> bool:
        # Far-away items are skipped: OpenCV's fixed-point drawing overflows far off the image.
        return math.hypot(xy[0] - ex, xy[1] - ey) < reach + 30.0

    for light in (li for li in frame.lights if near(li.position_m)):
        centre = tuple(_apply(affine, np.array([light.position_m[:2]]))[0].tolist())
        radius = int(round(max(0.6 / metres_per_px, 2.5) * _SCALE))
        cv2.circle(image, centre, radius, palette.light_state_colour(light.state), -1, cv2.LINE_AA, SHIFT_BITS)
        cv2.circle(image, centre, radius, OUTLINE, 1, cv2.LINE_AA, SHIFT_BITS)
    for sign in (si for si in frame.signs if near(si.position_m)):
        centre = tuple(_apply(affine, np.array([sign.position_m[:2]]))[0].tolist())
        radius = int(round(max(0.4 / metres_per_px, 2.0) * _SCALE))
        cv2.circle(image, centre, radius, (40, 36, 200), -1, cv2.LINE_AA, SHIFT_BITS)
    _draw_actors(image, affine, [a for a in frame.actors if near(a.position_m)] + [frame.ego], metres_per_px)
    return image
