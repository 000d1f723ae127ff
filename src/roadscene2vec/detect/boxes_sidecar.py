"""Ground-truth boxes of a generated clip: ``<clip>/rs2v/boxes.json``.

The generator writes, per frame, the renderer's :class:`~roadscene2vec.render.GroundTruthBox`
records (``GroundTruthBox.to_json``). Accepted layouts (the frame number as a string key)::

    {"frames": {"<frame>": [box, ...], ...}, ...}     # with other top-level keys ignored
    {"<frame>": [box, ...], ...}
    {"frames": [{"frame": <frame>, "boxes": [box, ...]}, ...]}

A box needs ``kind`` and ``xyxy_px``; ``actor_id``, ``occlusion``, ``truncation`` and
``distance_m`` are optional (0 / ``""`` when absent).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from roadscene2vec.errors import SourceFormatError

BOXES_SIDECAR = "boxes"


@dataclass(frozen=True, slots=True)
class BoxRecord:
    """One ground-truth box as read back from the sidecar.

    Attributes:
        actor_id: Actor, light or sign id.
        kind: Detection kind (``"car"`` ... ``"traffic_light"``, ``"sign"``).
        xyxy_px: ``(x_min, y_min, x_max, y_max)`` [px].
        occlusion: Hidden fraction [0, 1].
        truncation: Fraction outside the image [0, 1].
        distance_m: Distance from the camera [m].
    """

    actor_id: str
    kind: str
    xyxy_px: tuple[float, float, float, float]
    occlusion: float = 0.0
    truncation: float = 0.0
    distance_m: float = math.nan


def _box(where: str, path: Path, item: Any) -> BoxRecord:
    if not isinstance(item, dict) or "kind" not in item or "xyxy_px" not in item:
        raise SourceFormatError(f"{where}: expected an object with 'kind' and 'xyxy_px'", path=path)
    xyxy = item["xyxy_px"]
    if not isinstance(xyxy, list | tuple) or len(xyxy) != 4 or not all(isinstance(v, int | float) for v in xyxy):
        raise SourceFormatError(f"{where}.xyxy_px: expected 4 numbers, found {xyxy!r}", path=path)
    kind = item["kind"]
    if not isinstance(kind, str):
        raise SourceFormatError(f"{where}.kind: expected a string, found {kind!r}", path=path)
    if kind == "light":
        kind = "traffic_light"
    distance = item.get("distance_m")
    return BoxRecord(
        actor_id=str(item.get("actor_id", "")),
        kind=kind,
        xyxy_px=tuple(float(v) for v in xyxy),  # type: ignore[arg-type]
        occlusion=float(item.get("occlusion") or 0.0),
        truncation=float(item.get("truncation") or 0.0),
        distance_m=math.nan if distance is None else float(distance),
    )


def parse_boxes(data: Any, path: Path) -> dict[int, tuple[BoxRecord, ...]]:
    """Frame number -> boxes of a decoded boxes sidecar (see the module docstring)."""
    frames: Any = data.get("frames", data) if isinstance(data, dict) else data
    pairs: list[tuple[Any, Any]]
    if isinstance(frames, dict):
        pairs = [(k, v) for k, v in frames.items() if str(k).lstrip("-").isdigit()]
    elif isinstance(frames, list):
        pairs = []
        for i, entry in enumerate(frames):
            if not isinstance(entry, dict) or "frame" not in entry or "boxes" not in entry:
                raise SourceFormatError(f"frames[{i}]: expected an object with 'frame' and 'boxes'", path=path)
            pairs.append((entry["frame"], entry["boxes"]))
    else:
        raise SourceFormatError("expected a JSON object of frames", path=path)
    out: dict[int, tuple[BoxRecord, ...]] = {}
    for key, boxes in pairs:
        frame = int(key)
        if not isinstance(boxes, list):
            raise SourceFormatError(f"frame {frame}: expected a list of boxes", path=path)
        out[frame] = tuple(_box(f"frames[{frame}][{i}]", path, b) for i, b in enumerate(boxes))
    return dict(sorted(out.items()))


def read_boxes(clip_folder: str | Path) -> dict[int, tuple[BoxRecord, ...]] | None:
    """The ground-truth boxes of a clip folder, or ``None`` when it has no boxes sidecar."""
    from roadscene2vec.sources.original import read_sidecar
    from roadscene2vec.sources.original.sidecar import sidecar_path

    folder = Path(clip_folder)
    data = read_sidecar(folder, BOXES_SIDECAR)
    if data is None:
        return None
    return parse_boxes(data, sidecar_path(folder, BOXES_SIDECAR))
