"""The original tool's bird's-eye-view projection, reproduced from its ``bev.json`` parameters.

Construction (roadscene2vec-behaviour.md §4.2-4.3), for an image of ``width × height`` pixels with
``C = cropped_height`` (rows between the horizon and the bottom edge) and an odd ``proj_ratio`` p:

1. The image is thought of as padded with ``C`` rows on top, so original row ``r`` is padded row
   ``r + C``; the road band (horizon to bottom) spans padded rows ``height .. height + C``.
2. Source quadrilateral (padded pixels): bottom-left ``(0, H+C)``, bottom-right ``(W, H+C)``,
   top-left ``(0, H)``, top-right ``(W, H)``.
3. Destination: the bottom edge squeezed to ``[int(W·⌊p/2⌋/p), int(W·⌈p/2⌉/p)]`` at the same row,
   the top corners unchanged. ``M`` is the perspective transform source → destination.
4. A pixel ``(x, y)`` maps to warped ``(x', y') = M·(x, y + C)`` and to feet
   ``(x'·xscale, y'·yscale)``; feet grow to the right and *downwards* (towards the camera).
5. Objects are placed at the bottom-centre of their box; the ego at ``(W/2, H)``.

This module keeps the original's units (feet) and axis directions exactly, so images calibrated
for the original give the same numbers; :meth:`OriginalBev.ground_offset_m` converts a pixel into
our ego frame (metres, ``x`` ahead, ``y`` to the left) for everything else.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from roadscene2vec.errors import ConfigError, SourceFormatError
from roadscene2vec.util.atomic import write_json

FOOT_M = 0.3048
_KEYS = ("width", "height", "cropped_height", "horizon_height", "proj_ratio", "xscale", "yscale")


@dataclass(frozen=True, slots=True)
class OriginalBev:
    """Parameters of the original ``bev.json`` (pixels and feet per warped pixel).

    Attributes:
        width: Image width [px].
        height: Image height [px].
        cropped_height: Rows from the horizon to the bottom edge [px].
        horizon_height: Horizon row in the top-padded image; the original always writes ``height``.
        proj_ratio: Odd integer >= 3 controlling the V-shaped squeeze of the bottom edge.
        xscale: Feet per warped pixel, horizontally [ft/px].
        yscale: Feet per warped pixel, vertically [ft/px].
    """

    width: int
    height: int
    cropped_height: int
    horizon_height: int
    proj_ratio: int
    xscale: float
    yscale: float

    def __post_init__(self) -> None:
        for name in ("width", "height", "cropped_height", "horizon_height", "proj_ratio"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value <= 0:
                raise ConfigError(f"bev.{name}: expected a positive integer, found {value!r}")
        if self.cropped_height > self.height:
            raise ConfigError(
                f"bev.cropped_height: expected at most height ({self.height}), found {self.cropped_height}"
            )
        if self.proj_ratio < 3 or self.proj_ratio % 2 == 0:
            raise ConfigError(f"bev.proj_ratio: expected an odd integer >= 3, found {self.proj_ratio}")
        for name in ("xscale", "yscale"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
                raise ConfigError(f"bev.{name}: expected a positive number [ft/px], found {value!r}")

    # --- construction -------------------------------------------------------------------------
    def source_quad(self) -> np.ndarray:
        """Source corners in padded pixels, ``[4, 2]`` float32 (bl, br, tl, tr)."""
        w, h, c = self.width, self.height, self.cropped_height
        return np.array([[0, h + c], [w, h + c], [0, h], [w, h]], dtype=np.float32)

    def destination_quad(self) -> np.ndarray:
        """Destination corners in warped pixels, ``[4, 2]`` float32 (bl, br, tl, tr)."""
        w, h, c, p = self.width, self.height, self.cropped_height, self.proj_ratio
        left = int(w * (p // 2) / p)
        right = int(w * (p // 2 + 1) / p)
        return np.array([[left, h + c], [right, h + c], [0, h], [w, h]], dtype=np.float32)

    def matrix(self) -> np.ndarray:
        """Perspective transform ``M`` (padded pixels → warped pixels), ``[3, 3]`` float64."""
        import cv2

        return cv2.getPerspectiveTransform(self.source_quad(), self.destination_quad())

    # --- mapping --------------------------------------------------------------------------------
    def warp_pixels(self, pixels: np.ndarray) -> np.ndarray:
        """Original-image pixels ``[P, 2]`` → warped pixels ``[P, 2]`` (steps 1 and 4)."""
        pts = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
        padded = np.column_stack([pts[:, 0], pts[:, 1] + self.cropped_height, np.ones(len(pts))])
        warped = padded @ self.matrix().T
        return warped[:, :2] / warped[:, 2:3]

    def pixels_to_feet(self, pixels: np.ndarray) -> np.ndarray:
        """Original-image pixels ``[P, 2]`` → the original's BEV feet ``[P, 2]`` (x right, y down)."""
        warped = self.warp_pixels(pixels)
        return warped * np.array([self.xscale, self.yscale])

    def ego_feet(self) -> np.ndarray:
        """The ego's BEV position in feet, ``[2]`` (bottom-centre pixel of the image)."""
        return self.pixels_to_feet(np.array([[self.width / 2.0, float(self.height)]]))[0]

    def ground_offset_m(self, pixels: np.ndarray) -> np.ndarray:
        """Pixels ``[P, 2]`` → ground offsets from the ego ``[P, 2]`` in metres, ego frame.

        ``x`` is ahead of the ego and ``y`` to its left (so the original's ``rel_location_y``,
        negative ahead, becomes positive ``x``).
        """
        rel_ft = self.pixels_to_feet(pixels) - self.ego_feet()
        return np.column_stack([-rel_ft[:, 1], -rel_ft[:, 0]]) * FOOT_M

    # --- files ----------------------------------------------------------------------------------
    def to_json(self) -> dict:
        """The original ``bev.json`` dictionary."""
        return asdict(self)

    def save(self, path: str | Path) -> None:
        """Write ``bev.json`` atomically."""
        write_json(path, self.to_json())

    @classmethod
    def from_json(cls, data: dict, *, path: str | Path | None = None) -> OriginalBev:
        """Build from a ``bev.json`` dictionary; errors name the file and the key."""
        if not isinstance(data, dict):
            raise SourceFormatError(f"expected a JSON object, found {type(data).__name__}", path=path)
        missing = [k for k in _KEYS if k not in data]
        if missing:
            raise SourceFormatError(f"missing keys {missing}; expected all of {list(_KEYS)}", path=path)
        unknown = sorted(set(data) - set(_KEYS) - {"mode"})
        if unknown:
            raise SourceFormatError(f"unknown keys {unknown}; expected only {list(_KEYS)}", path=path)
        try:
            return cls(**{k: data[k] for k in _KEYS})
        except ConfigError as exc:
            raise SourceFormatError(str(exc), path=path) from exc

    @classmethod
    def load(cls, path: str | Path) -> OriginalBev:
        """Read a ``bev.json`` file."""
        path = Path(path)
        try:
            data = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise SourceFormatError(f"cannot read BEV parameters: {exc}", path=path) from exc
        return cls.from_json(data, path=path)
