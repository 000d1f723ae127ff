"""ClipGraphs.take_frames / every and data.frame_stride: thinned clips keep their frames exactly."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from fixtures.store_synthetic import NODE_KINDS, synthetic_clips
from roadscene2vec.errors import SceneGraphError
from roadscene2vec.store import FeatureSpec
from roadscene2vec.tensorize import FrameStride, SceneGraphDataset


@pytest.fixture(scope="module")
def clips_root(tmp_path_factory):
    from fixtures.store_synthetic import RELATION_COLORS, RELATIONS
    from roadscene2vec.store import ExtractionInfo, StoreWriter

    root = tmp_path_factory.mktemp("stride") / "store"
    info = ExtractionInfo(config={"ego_kind": "ego"}, sha256="c" * 64, rules="default", node_kinds=NODE_KINDS,
                          relations=RELATIONS, relation_colors=RELATION_COLORS)
    with StoreWriter.open(root, extraction=info, feature_spec=FeatureSpec.one_hot(NODE_KINDS)) as writer:
        writer.write(synthetic_clips(3, num_frames=9, num_cars=3))
    return root


def _same_frame(a, b) -> None:
    for name in ("x", "edge_index", "edge_type", "pos", "pos_mask", "y"):
        assert torch.equal(getattr(a, name), getattr(b, name)), name
    assert a.num_nodes == b.num_nodes


def test_every_third_frame_known_positions(clips_root):
    item = SceneGraphDataset(clips_root, unrated="safe")[0]
    thin = item.every(3)
    thin.validate()
    assert thin.num_frames == 3 and thin.frame_index.tolist() == item.frame_index[[0, 3, 6]].tolist()
    assert torch.equal(thin.timestamp_s, item.timestamp_s[[0, 3, 6]])
    for new_t, old_t in enumerate((0, 3, 6)):
        _same_frame(thin.frame(new_t), item.frame(old_t))
    assert (thin.y_clip, thin.collision_frame, thin.risk_mean) == (item.y_clip, item.collision_frame, item.risk_mean) or (
        np.isnan(thin.risk_mean) and np.isnan(item.risk_mean))


@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_take_frames_equals_the_source_frames(clips_root, data):
    item = SceneGraphDataset(clips_root, unrated="safe")[data.draw(st.integers(0, 2))]
    keep = sorted(data.draw(st.sets(st.integers(0, item.num_frames - 1), min_size=1)))
    thin = item.take_frames(np.asarray(keep))
    thin.validate()
    assert thin.num_frames == len(keep)
    for new_t, old_t in enumerate(keep):
        _same_frame(thin.frame(new_t), item.frame(old_t))


def test_stride_one_is_identity_and_bad_positions_raise(clips_root):
    item = SceneGraphDataset(clips_root, unrated="safe")[0]
    assert item.every(1) is item
    with pytest.raises(SceneGraphError, match="frame positions"):
        item.take_frames(np.array([2, 1]))
    with pytest.raises(SceneGraphError, match="frame positions"):
        item.take_frames(np.array([0, item.num_frames]))
    with pytest.raises(SceneGraphError, match="stride"):
        item.every(0)


def test_dataset_transform_and_train_config_stride(clips_root):
    from roadscene2vec.train.config import validate_config
    from roadscene2vec.train.data import load_clip_data

    full = SceneGraphDataset(clips_root, unrated="safe")
    thin = SceneGraphDataset(clips_root, unrated="safe", transform=FrameStride(4))
    assert [c.num_frames for c in thin] == [len(range(0, c.num_frames, 4)) for c in full]
    config = validate_config({"task": "sequence_classification", "data": {"frame_stride": 4}}, "test")
    data = load_clip_data(clips_root, config)
    assert all(item.num_frames == 3 for item in data.items)  # 9 frames -> 0, 4, 8
    with pytest.raises(Exception, match="frame_stride"):
        validate_config({"task": "sequence_classification", "data": {"frame_stride": 0}}, "test")
