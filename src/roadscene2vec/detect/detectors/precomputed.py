"""Detections read from a COCO-style JSON file (run any detector elsewhere, extract here).

Format (COCO's, with an optional ``score`` per annotation)::

    {"images": [{"id": 1, "file_name": "3_highway/raw_images/00000012.jpg", "width": 640, "height": 360}],
     "annotations": [{"image_id": 1, "category_id": 3, "bbox": [x, y, w, h], "score": 0.91}],
     "categories": [{"id": 3, "name": "car"}]}

``bbox`` is COCO's ``[x_min, y_min, width, height]`` [px]. Category names may be COCO names or
our detection kinds; they are mapped with :func:`roadscene2vec.detect.coco.kind_from_name` and
unmapped categories are dropped. A frame is matched to the image entry whose ``file_name`` is
the longest trailing part of the frame's path (so ``00000012.jpg`` works for a single clip and
``3_highway/raw_images/00000012.jpg`` for a whole dataset); a frame with no entry, or two
equally good entries, is an error rather than a silent "no detections".
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path, PurePosixPath

import numpy as np

from roadscene2vec.detect.coco import kind_from_name
from roadscene2vec.detect.detections import Detections, ImageFrame, sort_and_filter
from roadscene2vec.errors import SourceFormatError


def _number(value, where: str, path: Path) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise SourceFormatError(f"{where}: expected a number, found {value!r}", path=path)
    return float(value)


class PrecomputedDetector:
    """Serves the detections of a COCO-style JSON file.

    Args:
        path: The JSON file.
        score_threshold: Annotations with a lower ``score`` are dropped (missing score = 1).

    Raises:
        SourceFormatError: The file is not COCO-style JSON (the message names the entry).
    """

    def __init__(self, path: str | Path, *, score_threshold: float = 0.0) -> None:
        self.path = Path(path)
        self.name = f"precomputed:{self.path.name}"
        self.score_threshold = float(score_threshold)
        try:
            data = json.loads(self.path.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise SourceFormatError(f"cannot read detections: {exc}", path=self.path) from exc
        if not isinstance(data, dict) or not all(isinstance(data.get(k), list) for k in ("images", "annotations")):
            raise SourceFormatError("expected a COCO-style object with 'images' and 'annotations' lists", path=self.path)
        kinds = {}
        for i, cat in enumerate(data.get("categories") or []):
            if not isinstance(cat, dict) or "id" not in cat or "name" not in cat:
                raise SourceFormatError(f"categories[{i}]: expected an object with 'id' and 'name'", path=self.path)
            kinds[cat["id"]] = kind_from_name(str(cat["name"]))
        self._images: dict[object, tuple[PurePosixPath, int, int]] = {}
        for i, image in enumerate(data["images"]):
            if not isinstance(image, dict) or "id" not in image or "file_name" not in image:
                raise SourceFormatError(f"images[{i}]: expected an object with 'id' and 'file_name'", path=self.path)
            size = (int(_number(image.get("width", 0), f"images[{i}].width", self.path)),
                    int(_number(image.get("height", 0), f"images[{i}].height", self.path)))
            self._images[image["id"]] = (PurePosixPath(str(image["file_name"]).replace("\\", "/")), *size)
        self._boxes: dict[object, list[tuple[list[float], str | None, float]]] = {k: [] for k in self._images}
        for i, ann in enumerate(data["annotations"]):
            where = f"annotations[{i}]"
            if not isinstance(ann, dict) or ann.get("image_id") not in self._images:
                raise SourceFormatError(f"{where}: expected an object whose image_id is listed in images", path=self.path)
            bbox = ann.get("bbox")
            if not isinstance(bbox, list) or len(bbox) != 4:
                raise SourceFormatError(f"{where}.bbox: expected [x, y, width, height]", path=self.path)
            x, y, w, h = (_number(v, f"{where}.bbox", self.path) for v in bbox)
            if w < 0 or h < 0:
                raise SourceFormatError(f"{where}.bbox: negative width or height", path=self.path)
            if ann.get("category_id") not in kinds:
                raise SourceFormatError(f"{where}.category_id: {ann.get('category_id')!r} is not in categories",
                                        path=self.path)
            score = _number(ann.get("score", 1.0), f"{where}.score", self.path)
            self._boxes[ann["image_id"]].append(([x, y, x + w, y + h], kinds[ann["category_id"]], score))

    def _match(self, frame: ImageFrame) -> object:
        if frame.path is None:
            raise SourceFormatError(f"frame {frame.frame_index}: precomputed detections need the image path",
                                    path=self.path)
        parts = PurePosixPath(Path(frame.path).as_posix()).parts
        best, best_len, tie = None, 0, False
        for key, (name, _, _) in self._images.items():
            n = len(name.parts)
            if n <= len(parts) and tuple(parts[-n:]) == name.parts:
                if n > best_len:
                    best, best_len, tie = key, n, False
                elif n == best_len:
                    tie = True
        if best is None:
            raise SourceFormatError(f"no image entry for {frame.path}", path=self.path, frame=frame.frame_index)
        if tie:
            raise SourceFormatError(f"several image entries match {frame.path}; give file_name with its clip folder",
                                    path=self.path, frame=frame.frame_index)
        return best

    def detect(self, frames: Sequence[ImageFrame]) -> list[Detections]:
        """The file's detections of every frame."""
        out = []
        for frame in frames:
            key = self._match(frame)
            _, width, height = self._images[key]
            if not (width and height):
                height, width = frame.pixels().shape[:2]
            rows = self._boxes[key]
            boxes = np.array([r[0] for r in rows], dtype=np.float32).reshape(-1, 4)
            out.append(sort_and_filter(boxes, [r[1] for r in rows], np.array([r[2] for r in rows]),
                                       (width, height), self.score_threshold))
        return out
