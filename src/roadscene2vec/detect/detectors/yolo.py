"""Ultralytics YOLO behind the detector interface (optional extra ``yolo``).

``ultralytics`` is not a dependency: it bundles no weights (a model file must be given) and it
pulls the GUI build of OpenCV, which clashes with the headless one roadscene2vec uses. Install it
in its own environment, or accept the clash, with ``pip install 'roadscene2vec[yolo]'``.
Class names come from the model (``result.names``) and are mapped with
:mod:`roadscene2vec.detect.coco`, so COCO-trained YOLO models keep all road users.

Only ONNX model files are read (run by onnxruntime): ultralytics' ``.pt`` files are Python
pickles, and loading one can run arbitrary code, which roadscene2vec never does. Export a
``.pt`` you trust to ONNX once (``yolo export model=yolov8n.pt format=onnx``).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from roadscene2vec.detect.coco import kind_from_name
from roadscene2vec.detect.detections import Detections, ImageFrame, sort_and_filter
from roadscene2vec.errors import SourceFormatError, require_module


def _array(value) -> np.ndarray:
    """A torch tensor or array-like -> numpy."""
    if hasattr(value, "cpu"):
        value = value.cpu()
    if hasattr(value, "numpy"):
        return np.asarray(value.numpy())
    return np.asarray(value)


class YoloDetector:
    """A YOLO model file run through ultralytics.

    Args:
        weights: ``.onnx`` model file (exported by ultralytics).
        score_threshold: Minimum confidence.
        device: ``"cpu"``, ``"cuda"``, ``"cuda:N"`` (``"auto"`` lets ultralytics choose).
        batch_size: Images per call.

    Raises:
        MissingExtraError: ultralytics is not installed.
        SourceFormatError: The model file does not exist, or is not ONNX (a pickled ``.pt``).
    """

    def __init__(self, weights: str | Path, *, score_threshold: float = 0.5, device: str = "cpu",
                 batch_size: int = 8) -> None:
        path = Path(weights)
        if path.suffix.lower() != ".onnx":
            raise SourceFormatError(
                f"expected an ONNX model file (.onnx), found {path.suffix or 'no suffix'!r}: ultralytics .pt files "
                "are pickles, which can run code when loaded and are never read here; export the model once on a "
                "machine you trust with `yolo export model=FILE.pt format=onnx` and pass the .onnx file", path=path)
        ultralytics = require_module("ultralytics", "yolo")
        if not path.is_file():
            raise SourceFormatError("no such YOLO model file (ultralytics cannot download one here)", path=path)
        self.model = ultralytics.YOLO(str(path))
        self.name = f"yolo:{path.name}"
        self.score_threshold = float(score_threshold)
        self.device = None if device == "auto" else device
        self.batch_size = int(batch_size)

    def detect_images(self, images: Sequence[np.ndarray]) -> list[Detections]:
        """Detections of BGR images (ultralytics reads numpy input as BGR)."""
        out: list[Detections] = []
        for start in range(0, len(images), self.batch_size):
            chunk = list(images[start:start + self.batch_size])
            results = self.model.predict(chunk, conf=self.score_threshold, device=self.device, verbose=False)
            for image, result in zip(chunk, results, strict=True):
                h, w = image.shape[:2]
                names = result.names
                boxes = result.boxes
                classes = _array(boxes.cls).astype(np.int64).reshape(-1)
                kinds = [kind_from_name(names[int(c)]) for c in classes.tolist()]
                masks = None
                if getattr(result, "masks", None) is not None:
                    masks = _resize_masks(_array(result.masks.data) > 0.5, w, h)
                out.append(sort_and_filter(_array(boxes.xyxy).reshape(-1, 4), kinds, _array(boxes.conf),
                                           (w, h), self.score_threshold, masks))
        return out

    def detect(self, frames: Sequence[ImageFrame]) -> list[Detections]:
        """Detections of every frame."""
        return self.detect_images([f.pixels() for f in frames])


def _resize_masks(masks: np.ndarray, width: int, height: int) -> np.ndarray:
    """``[D, h, w]`` bool masks at the model's resolution -> ``[D, height, width]``."""
    import cv2

    if masks.shape[1:] == (height, width):
        return masks
    return np.stack([cv2.resize(m.astype(np.uint8), (width, height), interpolation=cv2.INTER_NEAREST) > 0
                     for m in masks]) if len(masks) else np.zeros((0, height, width), dtype=bool)
