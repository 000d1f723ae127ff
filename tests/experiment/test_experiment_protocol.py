"""The protocol's splits: paired across runs, stratified, validation carved from the training part only."""

from __future__ import annotations

import numpy as np
import pytest

from roadscene2vec.errors import ConfigError
from roadscene2vec.experiment.config import KFoldProtocol, PaperProtocol
from roadscene2vec.experiment.protocol import make_splits, split_indices

LABELS = {f"{i}_clip": int(i % 3 == 0) for i in range(100)}


def test_paper_splits_are_deterministic_stratified_and_disjoint():
    protocol = PaperProtocol(splits=5, test_fraction=0.3, val_fraction=0.15, seed=4)
    splits = make_splits(LABELS, protocol, name="d")
    assert splits == make_splits(LABELS, protocol, name="d")  # same clips for every model and variant
    assert len({s.test for s in splits}) == 5  # split i uses seed + i
    for s in splits:
        parts = [set(s.train), set(s.val), set(s.test)]
        assert not (parts[0] & parts[1] or parts[0] & parts[2] or parts[1] & parts[2])
        assert set().union(*parts) == set(LABELS)
        assert len(s.test) == 30 and len(s.val) == round(0.15 * 70)  # 15 % of the training part
        rate = np.mean([LABELS[c] for c in s.test])
        assert abs(rate - np.mean(list(LABELS.values()))) < 0.05


def test_kfold_tests_every_clip_once():
    splits = make_splits(LABELS, KFoldProtocol(folds=4, val_fraction=0.2, seed=1), name="d")
    tested = [c for s in splits for c in s.test]
    assert sorted(tested) == sorted(LABELS)
    assert all(not set(s.val) & set(s.test) for s in splits)


def test_one_class_or_too_few_clips_is_a_clear_error():
    with pytest.raises(ConfigError, match="both classes"):
        make_splits({"a": 0, "b": 0, "c": 0}, PaperProtocol(), name="d")
    with pytest.raises(ConfigError, match="dataset 'd'"):
        make_splits({"a": 0, "b": 1, "c": 0}, KFoldProtocol(folds=3), name="d")


def test_split_indices_map_ids_onto_the_runs_data():
    split = make_splits(LABELS, PaperProtocol(splits=1), name="d")[0]
    data_ids = [c for c in reversed(LABELS) if c != split.test[0]]  # another order, one test clip missing
    indices, notes = split_indices(data_ids, split)
    assert [data_ids[i] for i in indices.train] == sorted(split.train, key=data_ids.index)
    assert len(indices.test) == len(split.test) - 1 and "1 test clip" in notes[0]
