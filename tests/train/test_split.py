"""Splits: stratified, disjoint, deterministic; k-fold covers every clip once; downsampling."""

from __future__ import annotations

import numpy as np
import pytest

from roadscene2vec.train.split import class_weights, downsample_majority, kfold_splits, stratified_split


def _labels(n_pos=30, n_neg=70, seed=0):
    y = np.array([1] * n_pos + [0] * n_neg)
    return np.random.default_rng(seed).permutation(y)


def test_stratified_split_is_disjoint_stratified_and_deterministic():
    y = _labels()
    split = stratified_split(y, val_fraction=0.2, test_fraction=0.2, seed=1)
    parts = [set(split.train), set(split.val), set(split.test)]
    assert sum(map(len, parts)) == len(y) and not (parts[0] & parts[1] or parts[0] & parts[2] or parts[1] & parts[2])
    assert split.sizes() == {"train": 60, "val": 20, "test": 20}
    assert y[split.val].mean() == pytest.approx(0.3) and y[split.test].mean() == pytest.approx(0.3)
    again = stratified_split(y, val_fraction=0.2, test_fraction=0.2, seed=1)
    assert np.array_equal(split.val, again.val)
    other = stratified_split(y, val_fraction=0.2, test_fraction=0.2, seed=2)
    assert not np.array_equal(split.val, other.val)


def test_no_test_part_and_tiny_class_fallback():
    y = _labels()
    split = stratified_split(y, val_fraction=0.25, test_fraction=0.0, seed=0)
    assert len(split.test) == 0 and len(split.val) == 25
    y = np.array([1] + [0] * 9)
    with pytest.warns(UserWarning, match="without stratification"):
        stratified_split(y, val_fraction=0.2, test_fraction=0.2, seed=0)


def test_kfold_covers_each_clip_once():
    y = _labels()
    folds = kfold_splits(y, n_folds=5, val_fraction=0.2, seed=0)
    tests = np.concatenate([f.test for f in folds])
    assert sorted(tests.tolist()) == list(range(len(y)))
    for fold in folds:
        assert not set(fold.test) & (set(fold.train) | set(fold.val))
        assert y[fold.test].mean() == pytest.approx(0.3)
    with pytest.raises(ValueError, match="smallest class"):
        kfold_splits(np.array([1, 0, 0, 0]), n_folds=2, val_fraction=0.2, seed=0)


def test_downsampling_without_replacement_keeps_minority():
    y = _labels(10, 40)
    idx = np.arange(len(y))
    kept = downsample_majority(idx, y, seed=0)
    assert len(kept) == 20 and len(set(kept.tolist())) == 20
    assert y[kept].sum() == 10
    # Positives as the majority: the *majority* is reduced (the original reduced class 0 always).
    y2 = 1 - y
    kept2 = downsample_majority(idx, y2, seed=0)
    assert (y2[kept2] == 0).sum() == 10 and len(kept2) == 20


def test_class_weights_balanced_and_single_class():
    assert class_weights(np.array([0, 0, 0, 1])).tolist() == pytest.approx([4 / 6, 2.0])
    assert class_weights(np.array([0, 0])).tolist() == [1.0, 1.0]
