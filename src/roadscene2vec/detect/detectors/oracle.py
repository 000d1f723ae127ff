"""The oracle: a "detector" that returns the generator's ground-truth boxes of each frame.

It separates projection error from detection error: extraction with the oracle is as good as
the bird's-eye projection and the rules allow. Boxes hidden by at least ``max_occlusion`` (a real
detector would not see them), boxes mostly outside the image (truncation above
``max_truncation``: the visible sliver says nothing about where the object stands) and boxes
smaller than ``min_box_px`` are left out. Each detection
carries the ground-truth actor id (``Detections.ids``), so its node gets the actor's id.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from roadscene2vec.detect.boxes_sidecar import BoxRecord, read_boxes
from roadscene2vec.detect.data import keep_box
from roadscene2vec.detect.detections import DETECTION_KINDS, Detections, ImageFrame
from roadscene2vec.errors import SourceFormatError


def image_size_of(folder: Path | None, frame: ImageFrame) -> tuple[int, int]:
    """``(width, height)`` from the clip's camera sidecar, else from the image itself."""
    if folder is not None:
        from roadscene2vec.sources.original import read_sidecar

        camera = read_sidecar(folder, "camera")
        if isinstance(camera, dict):
            size = camera.get("image_size_px") or [camera.get("config", {}).get(k) for k in ("width_px", "height_px")]
            if isinstance(size, list) and len(size) == 2 and all(isinstance(v, int) for v in size):
                return int(size[0]), int(size[1])
    h, w = frame.pixels().shape[:2]
    return int(w), int(h)


class OracleDetector:
    """Ground-truth boxes as detections.

    Args:
        boxes: Frame number -> boxes, for frames held in memory; ``None`` reads each frame's
            ``<clip_folder>/rs2v/boxes.json``.
        image_size_px: ``(width, height)`` for in-memory boxes.
        max_occlusion: Boxes at least this hidden are left out.
        max_truncation: Boxes with more of their projection outside the image are left out.
        min_box_px: Boxes with a side shorter than this are left out [px].
        kinds: Kinds returned.
    """

    name = "oracle"

    def __init__(self, boxes: Mapping[int, Sequence[BoxRecord]] | None = None, *,
                 image_size_px: tuple[int, int] | None = None, max_occlusion: float = 0.5,
                 max_truncation: float = 0.8, min_box_px: float = 4.0, kinds: Sequence[str] = DETECTION_KINDS) -> None:
        self._memory = None if boxes is None else {int(k): tuple(v) for k, v in boxes.items()}
        self._size = image_size_px
        self.max_occlusion = float(max_occlusion)
        self.max_truncation = float(max_truncation)
        self.min_box_px = float(min_box_px)
        self.kinds = tuple(kinds)
        self._cache: dict[Path, tuple[dict[int, tuple[BoxRecord, ...]], tuple[int, int] | None]] = {}

    def _frame_boxes(self, frame: ImageFrame) -> tuple[tuple[BoxRecord, ...], tuple[int, int]]:
        if self._memory is not None:
            size = self._size or image_size_of(None, frame)
            return self._memory.get(frame.frame_index, ()), size
        folder = frame.clip_folder
        if folder is None:
            raise SourceFormatError(f"frame {frame.frame_index}: the oracle needs the clip folder of the frame")
        folder = Path(folder)
        if folder not in self._cache:
            boxes = read_boxes(folder)
            if boxes is None:
                raise SourceFormatError("the oracle detector needs rs2v/boxes.json (generated clips only)", path=folder)
            self._cache = {folder: (boxes, None)}  # one clip at a time: keep memory flat
        boxes, cached = self._cache[folder]
        size = cached if cached is not None else image_size_of(folder, frame)
        self._cache[folder] = (boxes, size)
        if frame.frame_index not in boxes:
            raise SourceFormatError("no ground-truth boxes for this frame", path=folder, frame=frame.frame_index)
        return boxes[frame.frame_index], size

    def detect(self, frames: Sequence[ImageFrame]) -> list[Detections]:
        """Ground-truth boxes of every frame, nearest first."""
        out = []
        for frame in frames:
            records, size = self._frame_boxes(frame)
            kept = [b for b in records if keep_box(b.kind, b.xyxy_px, b.occlusion, kinds=self.kinds,
                                                   min_box_px=self.min_box_px, max_occlusion=self.max_occlusion,
                                                   truncation=b.truncation, max_truncation=self.max_truncation)]
            out.append(Detections(
                boxes_xyxy_px=np.array([b.xyxy_px for b in kept], dtype=np.float32).reshape(-1, 4),
                labels=tuple(b.kind for b in kept),
                scores=np.ones(len(kept), dtype=np.float32),
                image_size_px=size,
                ids=tuple(b.actor_id for b in kept),
            ))
        return out
