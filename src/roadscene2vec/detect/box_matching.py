"""Box matching: intersection over union of image boxes, and greedy detection-to-truth matching.

Its own module because tracking (:mod:`roadscene2vec.images.tracking`), detector evaluation
(:mod:`.evaluation`) and the fidelity report (:mod:`roadscene2vec.fidelity.report`) all need it,
and fidelity itself runs the tracking.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from roadscene2vec.detect.boxes_sidecar import BoxRecord
from roadscene2vec.detect.detections import Detections

__all__ = ["iou_matrix", "match_boxes"]


def iou_matrix(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Intersection over union of boxes ``a [N, 4]`` and ``b [M, 4]`` (xyxy) -> ``[N, M]``."""
    a = np.asarray(a, dtype=np.float64).reshape(-1, 1, 4)
    b = np.asarray(b, dtype=np.float64).reshape(1, -1, 4)
    w = np.clip(np.minimum(a[..., 2], b[..., 2]) - np.maximum(a[..., 0], b[..., 0]), 0, None)
    h = np.clip(np.minimum(a[..., 3], b[..., 3]) - np.maximum(a[..., 1], b[..., 1]), 0, None)
    inter = w * h
    area = lambda x: (x[..., 2] - x[..., 0]) * (x[..., 3] - x[..., 1])  # noqa: E731
    union = area(a) + area(b) - inter
    return np.where(union > 0, inter / np.maximum(union, 1e-12), 0.0)


def match_boxes(detections: Detections, truth: Sequence[BoxRecord], threshold: float = 0.5) -> np.ndarray:
    """Index into ``truth`` of each detection's match (-1 = none), greedy by decreasing score."""
    out = np.full(len(detections), -1, dtype=np.int64)
    if len(detections) == 0 or not truth:
        return out
    iou = iou_matrix(detections.boxes_xyxy_px, np.array([t.xyxy_px for t in truth]))
    taken = np.zeros(len(truth), dtype=bool)
    for d in np.argsort(-detections.scores, kind="stable").tolist():
        scores = np.where(taken, -1.0, iou[d])
        g = int(np.argmax(scores))
        if scores[g] >= threshold:
            out[d], taken[g] = g, True
    return out
