"""Binary classification metrics from positive-class probabilities, robust to one-class splits.

Every metric is computed from the confusion matrix at ``threshold`` (prediction = ``prob >=
threshold``) except ROC-AUC and average precision, which use the probabilities. A metric whose
denominator is zero (e.g. recall on a split with no positive clip, AUC with one class) is NaN and
listed in ``undefined`` with the reason; nothing divides by zero. ``to_json`` writes NaN as null.

Definitions (positive class 1 = risky / collision ahead):
    accuracy = (TP+TN)/n; balanced_accuracy = (TPR+TNR)/2; precision = TP/(TP+FP);
    recall = TPR = TP/(TP+FN); FPR = FP/(FP+TN); FNR = FN/(FN+TP); TNR = TN/(TN+FP);
    F1 = 2TP/(2TP+FP+FN); MCC = (TP*TN - FP*FN)/sqrt((TP+FP)(TP+FN)(TN+FP)(TN+FN)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from sklearn.metrics import average_precision_score, precision_recall_curve, roc_auc_score, roc_curve

SCALARS = (
    "accuracy", "balanced_accuracy", "roc_auc", "average_precision", "mcc", "f1",
    "precision", "recall", "fpr", "fnr", "tnr",
)


def _ratio(num: float, den: float) -> float:
    return float(num) / float(den) if den > 0 else math.nan


@dataclass(frozen=True)
class BinaryMetrics:
    """Metrics of one set of predictions.

    Attributes:
        values: Metric name -> value (NaN where undefined), names as in :data:`SCALARS` plus
            ``loss`` when given.
        confusion: ``[[TN, FP], [FN, TP]]`` (rows true class, columns predicted class).
        n: Number of scored items; ``n_pos``/``n_neg`` by true class.
        threshold: Decision threshold on the positive-class probability.
        undefined: Metric name -> why it is NaN.
    """

    values: dict[str, float]
    confusion: list[list[int]]
    n: int
    n_pos: int
    n_neg: int
    threshold: float
    undefined: dict[str, str] = field(default_factory=dict)

    def __getitem__(self, name: str) -> float:
        return self.values[name]

    def to_json(self) -> dict[str, Any]:
        """JSON-compatible dict (NaN -> null; ``undefined`` keeps the reasons)."""
        return {
            **{k: (None if math.isnan(v) else v) for k, v in self.values.items()},
            "confusion": self.confusion,
            "n": self.n, "n_pos": self.n_pos, "n_neg": self.n_neg,
            "threshold": self.threshold,
            "undefined": dict(self.undefined),
        }

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> BinaryMetrics:
        """Inverse of :meth:`to_json` (extra keys, e.g. lead-time ones, become values)."""
        meta = {"confusion", "n", "n_pos", "n_neg", "threshold", "undefined"}
        values = {k: (math.nan if v is None else float(v)) for k, v in data.items()
                  if k not in meta and (v is None or isinstance(v, int | float))}
        return cls(values, data["confusion"], data["n"], data["n_pos"], data["n_neg"],
                   data["threshold"], dict(data.get("undefined", {})))


def binary_metrics(prob: np.ndarray, labels: np.ndarray, *, threshold: float = 0.5,
                   loss: float | None = None) -> BinaryMetrics:
    """All metrics of positive-class probabilities against binary labels.

    Args:
        prob: Positive-class probability per item ``[n]`` (softmax(logits)[:, 1]).
        labels: True label 0/1 per item ``[n]``.
        threshold: Predict positive when ``prob >= threshold``.
        loss: Mean loss to store alongside, if known.

    Returns:
        The metrics; undefined ones are NaN and explained in ``undefined``.

    Raises:
        ValueError: Shapes differ, or labels are not 0/1.
    """
    prob = np.asarray(prob, dtype=np.float64).reshape(-1)
    y = np.asarray(labels).reshape(-1).astype(np.int64)
    if prob.shape != y.shape:
        raise ValueError(f"prob has {prob.shape[0]} items but labels {y.shape[0]}")
    if y.size and not np.isin(y, (0, 1)).all():
        raise ValueError(f"labels must be 0 or 1, found {sorted(set(y.tolist()))[:5]}")
    pred = prob >= threshold
    tp = int(np.sum(pred & (y == 1)))
    tn = int(np.sum(~pred & (y == 0)))
    fp = int(np.sum(pred & (y == 0)))
    fn = int(np.sum(~pred & (y == 1)))
    n_pos, n_neg = tp + fn, tn + fp
    tpr, tnr = _ratio(tp, n_pos), _ratio(tn, n_neg)
    mcc_den = math.sqrt(float(tp + fp) * (tp + fn) * (tn + fp) * (tn + fn))
    values = {
        "accuracy": _ratio(tp + tn, y.size),
        "balanced_accuracy": (tpr + tnr) / 2.0,
        "roc_auc": float(roc_auc_score(y, prob)) if n_pos and n_neg else math.nan,
        "average_precision": float(average_precision_score(y, prob)) if n_pos and n_neg else math.nan,
        "mcc": _ratio(tp * tn - fp * fn, mcc_den),
        "f1": _ratio(2 * tp, 2 * tp + fp + fn),
        "precision": _ratio(tp, tp + fp),
        "recall": tpr,
        "fpr": _ratio(fp, n_neg),
        "fnr": _ratio(fn, n_pos),
        "tnr": tnr,
    }
    if loss is not None:
        values["loss"] = float(loss)
    undefined = {}
    for name, value in values.items():
        if math.isnan(value):
            undefined[name] = _why(name, y.size, n_pos, n_neg, tp + fp)
    return BinaryMetrics(values, [[tn, fp], [fn, tp]], int(y.size), n_pos, n_neg, float(threshold), undefined)


def _why(name: str, n: int, n_pos: int, n_neg: int, n_pred_pos: int) -> str:
    if n == 0:
        return "no items"
    if name in ("roc_auc", "average_precision", "balanced_accuracy"):
        return "needs both classes among the labels"
    if name in ("recall", "fnr"):
        return "no positive labels"
    if name in ("fpr", "tnr"):
        return "no negative labels"
    if name == "precision":
        return "no positive predictions"
    if name == "f1":
        return "no positive labels and no positive predictions"
    if name == "mcc":
        return "a row or column of the confusion matrix is empty"
    return "undefined"


def roc_points(prob: np.ndarray, labels: np.ndarray) -> dict[str, list[float]] | None:
    """ROC curve ``{"fpr", "tpr", "thresholds"}``; ``None`` when only one class is present."""
    y = np.asarray(labels).reshape(-1).astype(np.int64)
    if len(np.unique(y)) < 2:
        return None
    fpr, tpr, thr = roc_curve(y, np.asarray(prob, dtype=np.float64).reshape(-1))
    thr = np.where(np.isfinite(thr), thr, 1.0)
    return {"fpr": fpr.tolist(), "tpr": tpr.tolist(), "thresholds": thr.tolist()}


def pr_points(prob: np.ndarray, labels: np.ndarray) -> dict[str, list[float]] | None:
    """Precision-recall curve ``{"precision", "recall", "thresholds"}``; ``None`` without positives."""
    y = np.asarray(labels).reshape(-1).astype(np.int64)
    if not (y == 1).any():
        return None
    precision, recall, thr = precision_recall_curve(y, np.asarray(prob, dtype=np.float64).reshape(-1))
    return {"precision": precision.tolist(), "recall": recall.tolist(), "thresholds": thr.tolist()}


@dataclass(frozen=True)
class LeadTime:
    """How early collisions were predicted.

    An *alarm* is a frame with ``prob >= threshold``. Only frames up to and including the
    collision frame count. Rule ``"sustained"`` (default): the alarm time is the first frame of the
    run of alarm frames that is still on at the last frame at or before the collision, so an alarm
    that went off again does not count; a clip whose last frame before the collision is not an
    alarm is missed. Rule ``"first"``: the first alarm frame at or before the collision.
    Lead time [s] = (collision frame - alarm frame) * frame period.

    Attributes:
        mean_lead_time_s: Mean over collision clips with an alarm (NaN if none).
        median_lead_time_s: Median over the same clips (NaN if none).
        alarm_rate: Share of collision clips with an alarm (NaN without collision clips).
        false_alarm_rate: Share of clips without a collision that have any alarm frame (NaN if none).
        n_collision_clips: Clips with a known collision frame.
        n_alarms: Collision clips with an alarm.
        per_clip: Lead time [s] per collision clip in clip order, ``None`` when missed.
        rule: ``"sustained"`` or ``"first"``.
    """

    mean_lead_time_s: float
    median_lead_time_s: float
    alarm_rate: float
    false_alarm_rate: float
    n_collision_clips: int
    n_alarms: int
    per_clip: list[float | None]
    rule: str

    def to_json(self) -> dict[str, Any]:
        """JSON-compatible dict (NaN -> null)."""
        def clean(v: float) -> float | None:
            return None if math.isnan(v) else v
        return {
            "mean_lead_time_s": clean(self.mean_lead_time_s),
            "median_lead_time_s": clean(self.median_lead_time_s),
            "alarm_rate": clean(self.alarm_rate),
            "false_alarm_rate": clean(self.false_alarm_rate),
            "n_collision_clips": self.n_collision_clips,
            "n_alarms": self.n_alarms,
            "lead_time_rule": self.rule,
        }


def lead_times(prob: np.ndarray, frame_clip: np.ndarray, frame_index: np.ndarray,
               collision_frame: np.ndarray, frame_period_s: float | np.ndarray, *,
               threshold: float = 0.5, rule: str = "sustained") -> LeadTime:
    """Lead time of the first correct alarm before each collision (see :class:`LeadTime`).

    Args:
        prob: Collision probability per frame ``[G]``.
        frame_clip: Clip position (0..C-1) of each frame ``[G]``.
        frame_index: Source frame number of each frame ``[G]``.
        collision_frame: Source frame number of the collision per clip ``[C]``, ``-1`` for none.
        frame_period_s: Time between consecutive source frames [s], scalar or per clip ``[C]``.
        threshold: Alarm threshold on ``prob``.
        rule: ``"sustained"`` or ``"first"``.

    Raises:
        ValueError: Unknown rule or mismatched shapes.
    """
    if rule not in ("sustained", "first"):
        raise ValueError(f"rule: expected 'sustained' or 'first', found {rule!r}")
    prob = np.asarray(prob, dtype=np.float64).reshape(-1)
    clip = np.asarray(frame_clip, dtype=np.int64).reshape(-1)
    index = np.asarray(frame_index, dtype=np.int64).reshape(-1)
    coll = np.asarray(collision_frame, dtype=np.int64).reshape(-1)
    if not (prob.shape == clip.shape == index.shape):
        raise ValueError(f"prob, frame_clip, frame_index must have one entry per frame, found "
                         f"{prob.shape}, {clip.shape}, {index.shape}")
    period = np.broadcast_to(np.asarray(frame_period_s, dtype=np.float64), coll.shape)
    per_clip: list[float | None] = []
    false_alarms = negatives = 0
    for c in range(coll.shape[0]):
        mask = clip == c
        order = np.argsort(index[mask], kind="stable")
        idx, on = index[mask][order], prob[mask][order] >= threshold
        if coll[c] < 0:
            negatives += 1
            false_alarms += bool(on.any())
            continue
        before = idx <= coll[c]
        idx, on = idx[before], on[before]
        if not on.any() or (rule == "sustained" and not on[-1]):
            per_clip.append(None)
            continue
        if rule == "first":
            start = int(np.argmax(on))
        else:
            off = np.flatnonzero(~on)
            start = int(off[-1]) + 1 if off.size else 0
        per_clip.append(float((coll[c] - idx[start]) * period[c]))
    hits = np.array([v for v in per_clip if v is not None], dtype=np.float64)
    return LeadTime(
        mean_lead_time_s=float(hits.mean()) if hits.size else math.nan,
        median_lead_time_s=float(np.median(hits)) if hits.size else math.nan,
        alarm_rate=_ratio(hits.size, len(per_clip)),
        false_alarm_rate=_ratio(false_alarms, negatives),
        n_collision_clips=len(per_clip),
        n_alarms=int(hits.size),
        per_clip=per_clip,
        rule=rule,
    )
