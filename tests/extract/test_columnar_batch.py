"""`batch_from_columns` gives `FrameBatch.from_frames`'s batch, field by field, on random clips."""

from __future__ import annotations

import dataclasses

import numpy as np
from hypothesis import given, settings

from fixtures import original_strategies as strategies
from roadscene2vec.errors import SceneGraphError
from roadscene2vec.extract import load_extraction_config
from roadscene2vec.extract.arrays import FrameBatch
from roadscene2vec.extract.columnar import batch_from_columns, select_frames
from roadscene2vec.types.columns import FrameColumns

CONFIGS = [load_extraction_config(rules="default"), load_extraction_config(rules="compat")]


def _same(a, b, path: str = "batch") -> None:
    if dataclasses.is_dataclass(a):
        for field in dataclasses.fields(a):
            _same(getattr(a, field.name), getattr(b, field.name), f"{path}.{field.name}")
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape, (path, a.dtype, b.dtype, a.shape, b.shape)
        assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), path
    else:
        assert a == b, (path, a, b)


@settings(max_examples=150, deadline=None)
@given(clip=strategies.clips())
def test_columnar_batch_equals_the_frame_batch(clip):
    columns = FrameColumns.from_frames(clip.frames)
    for config in CONFIGS:
        try:
            expected = FrameBatch.from_frames(clip.frames, config, clip_id=clip.clip_id)
        except SceneGraphError as exc:
            try:
                batch_from_columns(columns, config, clip_id=clip.clip_id)
            except SceneGraphError as found:
                assert str(found) == str(exc)
                continue
            raise AssertionError("the columnar batch accepted a clip the frame batch refuses") from exc
        found = batch_from_columns(columns, config, clip_id=clip.clip_id)
        # The columnar batch keeps the node names as codes (the frame batch as padded names).
        assert expected.node_code is None and found.node_code is not None and found.padded_node_id is None
        names = np.asarray([*found.node_names, ""], dtype=object)  # code -1: padding
        assert names[found.node_code].tolist() == found.node_id.tolist() == expected.node_id.tolist()
        _same(expected, dataclasses.replace(found, padded_node_id=found.node_id, node_code=None, node_names=()))
    every_other = np.arange(0, clip.num_frames, 2)
    assert select_frames(columns, every_other).to_frames() == tuple(clip.frames[i] for i in every_other)


def test_node_ids_join_kind_and_actor_id_once_per_pair():
    from roadscene2vec.extract.columnar import _node_ids
    from roadscene2vec.util.codes import first_seen_codes

    names = np.asarray(["ego", "car", "truck"], dtype=object)
    ids = np.asarray(["ego", "7", "8", "ego", "7", "7"], dtype=object)
    kinds = np.asarray([0, 1, 2, 0, 1, 2])
    is_ego = np.asarray([True, False, False, True, False, False])
    expected = ["ego", "car_7", "truck_8", "ego", "car_7", "truck_7"]
    for coded in (first_seen_codes(ids), (np.asarray([3, 1, 0, 3, 1, 1]), ["8", "7", "unused", "ego"])):
        # codes in any numbering (kept codes need not be first-seen) and unused distinct ids
        codes, vocabulary = _node_ids(kinds, coded, is_ego, names)
        assert [vocabulary[c] for c in codes] == expected
