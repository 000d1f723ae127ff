"""Metrics: known values, one-class robustness, curves and lead time."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from sklearn.metrics import balanced_accuracy_score, f1_score, matthews_corrcoef, roc_auc_score

from roadscene2vec.train.metrics import BinaryMetrics, binary_metrics, lead_times, pr_points, roc_points


def test_metrics_match_sklearn():
    rng = np.random.default_rng(0)
    y = rng.integers(0, 2, 200)
    prob = np.clip(0.3 * y + rng.random(200) * 0.7, 0, 1)
    m = binary_metrics(prob, y, threshold=0.5, loss=0.4)
    pred = (prob >= 0.5).astype(int)
    assert m["roc_auc"] == pytest.approx(roc_auc_score(y, prob))
    assert m["mcc"] == pytest.approx(matthews_corrcoef(y, pred))
    assert m["f1"] == pytest.approx(f1_score(y, pred))
    assert m["balanced_accuracy"] == pytest.approx(balanced_accuracy_score(y, pred))
    (tn, fp), (fn, tp) = m.confusion
    assert m["fpr"] == pytest.approx(fp / (fp + tn)) and m["fnr"] == pytest.approx(fn / (fn + tp))
    assert m["loss"] == 0.4 and not m.undefined
    assert BinaryMetrics.from_json(json.loads(json.dumps(m.to_json()))).values == pytest.approx(m.values)


def test_single_class_split_gives_nan_with_reason_not_an_error():
    m = binary_metrics(np.array([0.2, 0.7, 0.1]), np.array([0, 0, 0]))
    assert m["accuracy"] == pytest.approx(2 / 3)
    for name in ("roc_auc", "recall", "fnr", "balanced_accuracy", "mcc"):
        assert math.isnan(m[name]) and name in m.undefined
    assert m["fpr"] == pytest.approx(1 / 3)
    encoded = json.dumps(m.to_json(), allow_nan=False)
    assert '"roc_auc": null' in encoded
    empty = binary_metrics(np.array([]), np.array([]))
    assert empty.n == 0 and math.isnan(empty["accuracy"])
    assert roc_points(np.array([0.1]), np.array([1])) is None
    assert pr_points(np.array([0.1]), np.array([0])) is None


def test_curves():
    y = np.array([0, 0, 1, 1])
    roc = roc_points(np.array([0.1, 0.4, 0.35, 0.8]), y)
    assert roc["fpr"][0] == 0 and roc["tpr"][-1] == 1
    pr = pr_points(np.array([0.1, 0.4, 0.35, 0.8]), y)
    assert len(pr["precision"]) == len(pr["recall"])


def test_lead_time_rules():
    # clip 0: collision at frame 10, frames 0..10 every 2, alarm from frame 6 on -> lead 4 frames
    # clip 1: collision at 10, alarm at 2 then off -> sustained: missed; first: lead 8 frames
    # clip 2: no collision, one alarm -> false alarm
    idx = np.array([0, 2, 4, 6, 8, 10] * 2 + [0, 2])
    clip = np.array([0] * 6 + [1] * 6 + [2] * 2)
    prob = np.array([0, 0, 0, .9, .9, .9] + [0, .9, 0, 0, 0, 0] + [.1, .8])
    coll = np.array([10, 10, -1])
    sustained = lead_times(prob, clip, idx, coll, 0.1)
    assert sustained.per_clip == [pytest.approx(0.4), None]
    assert sustained.mean_lead_time_s == pytest.approx(0.4) and sustained.alarm_rate == 0.5
    assert sustained.false_alarm_rate == 1.0
    first = lead_times(prob, clip, idx, coll, 0.1, rule="first")
    assert first.per_clip == [pytest.approx(0.4), pytest.approx(0.8)]
    # frames after the collision never count
    late = lead_times(np.array([0.0, 0.9]), np.array([0, 0]), np.array([5, 6]), np.array([5]), 0.1)
    assert late.n_alarms == 0 and math.isnan(late.mean_lead_time_s)
    json.dumps(late.to_json(), allow_nan=False)
