"""Detection quality on held-out images: precision and recall at IoU 0.5, by kind."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence

import numpy as np

from roadscene2vec.detect.box_matching import iou_matrix
from roadscene2vec.detect.data import DetectorSample
from roadscene2vec.detect.detections import Detections


def _iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return iou_matrix(a, b)


def detection_scores(samples: Sequence[DetectorSample], detections: Sequence[Detections],
                     iou_threshold: float = 0.5) -> dict[str, dict[str, float]]:
    """Per kind and ``"all"``: precision, recall and counts (a hit needs IoU >= threshold and the same kind).

    Matching is greedy by decreasing score, one detection per ground-truth box.
    """
    tp: Counter[str] = Counter()
    gt: Counter[str] = Counter()
    pred: Counter[str] = Counter()
    for sample, det in zip(samples, detections, strict=True):
        gt.update(sample.labels)
        pred.update(det.labels)
        if not len(det) or not sample.labels:
            continue
        iou = _iou(det.boxes_xyxy_px, sample.boxes_xyxy_px)
        taken = np.zeros(len(sample.labels), dtype=bool)
        for d in np.argsort(-det.scores, kind="stable").tolist():
            same = np.array([k == det.labels[d] for k in sample.labels]) & ~taken
            scores = np.where(same, iou[d], -1.0)
            g = int(np.argmax(scores))
            if scores[g] >= iou_threshold:
                taken[g] = True
                tp[det.labels[d]] += 1
    out = {}
    for kind in sorted(set(gt) | set(pred)):
        out[kind] = {"precision": tp[kind] / pred[kind] if pred[kind] else float("nan"),
                     "recall": tp[kind] / gt[kind] if gt[kind] else float("nan"),
                     "boxes": float(gt[kind])}
    total_tp, total_gt, total_pred = sum(tp.values()), sum(gt.values()), sum(pred.values())
    out["all"] = {"precision": total_tp / total_pred if total_pred else float("nan"),
                  "recall": total_tp / total_gt if total_gt else float("nan"), "boxes": float(total_gt)}
    return out


def best_threshold(samples: Sequence[DetectorSample], detections: Sequence[Detections],
                   candidates: Sequence[float] = (0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9)) -> tuple[float, float]:
    """The score threshold with the highest detection F1 (all kinds pooled) and that F1.

    ``detections`` must have been made with a threshold at most ``min(candidates)``.
    """
    best = (0.5, -1.0)
    for threshold in candidates:
        kept = [d.select(d.scores >= threshold) for d in detections]
        row = detection_scores(samples, kept)["all"]
        p, r = row["precision"], row["recall"]
        f1 = 2 * p * r / (p + r) if p == p and r == r and p + r > 0 else 0.0
        if f1 > best[1] + 1e-9:
            best = (float(threshold), float(f1))
    return best
