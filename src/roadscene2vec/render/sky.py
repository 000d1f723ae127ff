"""The backdrop of a dash-cam frame: sky and grass gradients split at the horizon, plus a distant
tree line fixed to world azimuth (it slides sideways when the ego turns, as far scenery does).

The tree line depends on the heading only through the azimuth-table row of each image column,
so :func:`sky_layer` keeps the last few finished backdrops keyed by those rows: an ego driving
straight (or turning by less than a table step) reuses the frame before's pixels exactly.
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from functools import lru_cache

import cv2
import numpy as np

from roadscene2vec.render import palette
from roadscene2vec.render.camera import CameraModel

# Tree-line profile: elevation [rad] of its top as a sum of sines of the world azimuth.
_HILLS = ((2, 0.006, 0.4), (5, 0.004, 1.3), (11, 0.002, 2.1))
_TREES = ((17, 0.003, 0.7), (41, 0.002, 2.9), (97, 0.0015, 1.1), (211, 0.001, 0.2))


def _lerp(a: tuple[int, int, int], b: tuple[int, int, int], t: np.ndarray) -> np.ndarray:
    a_, b_ = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return a_ + (b_ - a_) * t[..., None]


@lru_cache(maxsize=16)
def backdrop(camera: CameraModel) -> np.ndarray:
    """Return the sky/ground gradient for ``camera`` (cached; read-only).

    Each row's colour follows the elevation of its viewing ray (with the camera pitch): the sky
    brightens towards the horizon; below it the grass fades to haze with the distance at which
    the ray meets the ground.

    Returns:
        ``[H, W, 3]`` uint8 BGR.
    """
    f = camera.fx_px
    _, cy = camera.principal_point_px
    t = (np.arange(camera.height_px) - cy) / f
    s, c = math.sin(camera.pitch_rad), math.cos(camera.pitch_rad)
    # Ray through (cx, v) in the ego frame: forward = c - s t, up = -c t - s.
    elevation = np.arctan2(-c * t - s, c - s * t)
    sky = _lerp(palette.SKY_HORIZON, palette.SKY_ZENITH, np.clip(elevation / 0.7, 0.0, 1.0) ** 0.6)
    below = np.maximum(-elevation, 1e-6)
    ground_m = camera.mount_height_m / np.tan(below)
    ground = _lerp(palette.GRASS_NEAR, palette.GRASS_FAR, np.clip(ground_m / 250.0, 0.0, 1.0) ** 0.45)
    rows = np.where((elevation > 0)[:, None], sky, ground)
    image = np.repeat(np.clip(np.rint(rows), 0, 255).astype(np.uint8)[:, None, :], camera.width_px, axis=1)
    image.setflags(write=False)
    return image


_LUT_SIZE = 8192


@lru_cache(maxsize=1)
def _tree_lut() -> tuple[np.ndarray, np.ndarray]:
    """Elevations [rad] of the hill and tree tops sampled over the full circle of azimuths."""
    azimuth = np.arange(_LUT_SIZE) * (2 * math.pi / _LUT_SIZE)
    out = []
    for terms, base in ((_HILLS, 0.004), (_TREES, 0.003)):
        profile = np.full_like(azimuth, base)
        for k, amplitude, phase in terms:
            profile += amplitude * (1.0 + np.sin(k * azimuth + phase))
        out.append(profile)
    return out[0], out[1]


@lru_cache(maxsize=16)
def _column_angles(camera: CameraModel) -> np.ndarray:
    cx, _ = camera.principal_point_px
    return np.arctan2(cx - np.arange(camera.width_px), camera.fx_px)


def _profile_index(camera: CameraModel, heading_rad: float) -> np.ndarray:
    """Tree-line table row ``[W]`` (int64) of each image column for a camera heading [rad]."""
    azimuth = (heading_rad + _column_angles(camera)) % (2 * math.pi)
    return (azimuth * (_LUT_SIZE / (2 * math.pi))).astype(np.int64) % _LUT_SIZE


def _paint_treeline(image: np.ndarray, camera: CameraModel, index: np.ndarray) -> None:
    f = camera.fx_px
    horizon = camera.horizon_row_px
    scale = f / math.cos(camera.pitch_rad)
    width = camera.width_px
    # One polygon per layer: the profile along the top, closed half a pixel below the horizon.
    base = (horizon + 0.5) * 16
    for lut, colour in zip(_tree_lut(), (palette.TREES_FAR, palette.TREES), strict=True):
        top = horizon - scale * lut[index]  # small angles: tan(e) ~ e
        outline = np.empty((width + 2, 2), dtype=np.int32)
        outline[:width, 0] = np.arange(width) * 16
        outline[:width, 1] = np.rint(top * 16)
        outline[width:] = [[(width - 1) * 16, base], [0, base]]
        cv2.fillPoly(image, [outline], colour, cv2.LINE_8, 4)


def draw_treeline(image: np.ndarray, camera: CameraModel, heading_rad: float) -> None:
    """Paint hills and a tree line just above the horizon of ``image`` (in place)."""
    _paint_treeline(image, camera, _profile_index(camera, heading_rad))


_SKY_CACHE: OrderedDict[tuple[CameraModel, bytes], np.ndarray] = OrderedDict()
_SKY_CACHE_SIZE = 8
_SKY_LOCK = threading.Lock()  # Dask runs producers in threads


def sky_layer(camera: CameraModel, heading_rad: float) -> np.ndarray:
    """Return the backdrop with the tree line for a camera heading (cached; read-only).

    The same pixels as ``draw_treeline`` on a copy of :func:`backdrop`; the last
    ``_SKY_CACHE_SIZE`` results are kept, keyed by the camera and the table rows of the columns.

    Args:
        camera: The camera (intrinsics, pitch, mount height).
        heading_rad: Heading of the ego carrying it [rad].

    Returns:
        ``[H, W, 3]`` uint8 BGR, read-only: copy it before drawing on it.
    """
    index = _profile_index(camera, heading_rad)
    key = (camera, index.tobytes())
    with _SKY_LOCK:
        hit = _SKY_CACHE.get(key)
        if hit is not None:
            _SKY_CACHE.move_to_end(key)
            return hit
    image = backdrop(camera).copy()
    _paint_treeline(image, camera, index)
    image.setflags(write=False)
    with _SKY_LOCK:
        _SKY_CACHE[key] = image
        if len(_SKY_CACHE) > _SKY_CACHE_SIZE:
            _SKY_CACHE.popitem(last=False)
    return image
