"""Read a bird's-eye-view description: the original ``bev.json`` or a camera model.

Accepted JSON files (``--bev``):

* the original tool's ``bev.json`` (``width``, ``height``, ``cropped_height``, ``horizon_height``,
  ``proj_ratio``, ``xscale``, ``yscale``; optionally ``"mode": "original"``) -> :class:`OriginalBev`;
* the generator's camera sidecar ``<clip>/rs2v/camera.json`` (``CameraModel.to_json``, recognised
  by its ``config`` block) -> :class:`CameraBev`;
* ``{"mode": "camera", "fx_px": .., "fy_px": .., "cx_px": .., "cy_px": .., "mount_height_m": ..,
  "pitch_rad": .., "mount_forward_m": .., "mount_lateral_m": ..}`` (the :class:`CameraBev`
  fields; ``fy_px`` defaults to ``fx_px``), optionally with ``width_px``/``height_px``;
* a clip folder, whose ``rs2v/camera.json`` is read.

Both classes offer ``ground_offset_m(pixels [P, 2]) -> [P, 2]`` (ego frame, metres, NaN where a
pixel does not see the ground).
"""

from __future__ import annotations

import json
from dataclasses import fields
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from roadscene2vec.errors import ConfigError, SourceFormatError
from roadscene2vec.images.bev_camera import CameraBev
from roadscene2vec.images.bev_original import OriginalBev


@runtime_checkable
class GroundProjection(Protocol):
    """Anything that maps image pixels to ground offsets from the ego."""

    def ground_offset_m(self, pixels: np.ndarray) -> np.ndarray:
        """Pixels ``[P, 2]`` -> ego-frame ground points ``[P, 2]`` [m] (``x`` ahead, ``y`` left)."""
        ...


def camera_bev_from_json(data: dict[str, Any], *, path: Path | None = None) -> CameraBev:
    """A :class:`CameraBev` from a camera sidecar or a ``{"mode": "camera", ...}`` object."""
    try:
        if isinstance(data.get("config"), dict):
            from roadscene2vec.render import CameraModel

            return CameraBev.from_camera_model(CameraModel.from_json(data))
        names = {f.name for f in fields(CameraBev)}
        values = {k: v for k, v in data.items() if k in names}
        if "fy_px" not in values and "fx_px" in values:
            values["fy_px"] = values["fx_px"]
        missing = sorted({"fx_px", "cx_px", "cy_px", "mount_height_m"} - set(values))
        if missing:
            raise SourceFormatError(f"camera mode: missing keys {missing}", path=path)
        unknown = sorted(set(data) - names - {"mode", "width_px", "height_px", "version"})
        if unknown:
            raise SourceFormatError(f"camera mode: unknown keys {unknown}; expected a subset of {sorted(names)}",
                                    path=path)
        return CameraBev(**values)
    except (ConfigError, ValueError, TypeError) as exc:
        if isinstance(exc, SourceFormatError):
            raise
        raise SourceFormatError(str(exc), path=path) from exc


def bev_from_json(data: Any, *, path: Path | None = None) -> OriginalBev | CameraBev:
    """The projection described by a decoded JSON object (see the module docstring)."""
    if not isinstance(data, dict):
        raise SourceFormatError(f"expected a JSON object, found {type(data).__name__}", path=path)
    mode = data.get("mode")
    if mode == "camera" or (mode is None and isinstance(data.get("config"), dict)):
        return camera_bev_from_json(data, path=path)
    if mode not in (None, "original"):
        raise SourceFormatError(f"mode: expected 'original' or 'camera', found {mode!r}", path=path, key="mode")
    return OriginalBev.from_json({k: v for k, v in data.items() if k != "mode"}, path=path)


def load_bev(path: str | Path) -> OriginalBev | CameraBev:
    """Read a BEV file or a clip folder's camera sidecar.

    Raises:
        SourceFormatError: Missing or malformed file (the message names the file and key).
    """
    path = Path(path)
    if path.is_dir():
        path = path / "rs2v" / "camera.json"
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise SourceFormatError(f"cannot read BEV parameters: {exc}", path=path) from exc
    return bev_from_json(data, path=path)
