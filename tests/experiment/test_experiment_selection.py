"""The test split never influences selection: other test labels, same selected epoch and validation metrics."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from experiment_helpers import FAST

from roadscene2vec.experiment.config import PaperProtocol
from roadscene2vec.experiment.execute import run_fit
from roadscene2vec.experiment.protocol import make_splits
from roadscene2vec.train.config import load_train_config
from roadscene2vec.train.data import load_clip_data

pytestmark = pytest.mark.torch


def test_shuffled_test_labels_leave_selection_unchanged(stores, tmp_path):
    config = load_train_config(None, [*FAST, "training.epochs=5", "training.patience=2", "training.monitor=val_auc",
                                      "seed=3"]).config
    data = load_clip_data(stores["a"], config)
    labels = dict(zip(data.clip_ids, data.clip_labels.tolist(), strict=True))
    split = make_splits(labels, PaperProtocol(splits=1, seed=3), name="a")[0]
    test = set(split.test)
    rng = np.random.default_rng(0)
    flipped = rng.permutation([1 - data.items[i].y_clip for i, c in enumerate(data.clip_ids) if c in test])
    it = iter(flipped)
    items = [replace(item, y_clip=int(next(it))) if c in test else item for item, c in zip(data.items, data.clip_ids, strict=True)]
    shuffled = replace(data, items=items, clip_labels=np.array([item.y_clip for item in items]))
    assert any(a.y_clip != b.y_clip for a, b in zip(data.items, items, strict=True))

    first = run_fit(config, data, split, tmp_path / "original")
    second = run_fit(config, shuffled, split, tmp_path / "shuffled")
    assert second["selection"] == first["selection"]
    assert second["history"] == first["history"]
    assert second["metrics"]["validation"] == first["metrics"]["validation"]
    assert second["metrics"]["test"]["loss"] != first["metrics"]["test"]["loss"]  # the test labels did change
