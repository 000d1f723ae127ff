"""SceneGraphDataset: tensors equal the stored graphs, label policies, feature-spec checks."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from fixtures.store_synthetic import NODE_KINDS, RELATIONS, synthetic_clips
from roadscene2vec.errors import ConfigError
from roadscene2vec.store import ClipRecord, ExtractedClip, FeatureSpec, SceneGraphStore
from roadscene2vec.tensorize import SceneGraphDataset
from roadscene2vec.types import Labels
from roadscene2vec.types.graph import FrameGraph, GraphBatch


def _clip(number: int, labels: Labels) -> ExtractedClip:
    f0 = FrameGraph(10, ("ego", "car", "road"), [0, 1, 5], {"x_ego_m": [0, 5, np.nan], "y_ego_m": [0, -1, np.nan]},
                    [[1, 0, 1], [0, 2, 2]], [4, 0, 0])  # fmt: skip
    f1 = FrameGraph(11, ("ego", "road"), [0, 5], {"x_ego_m": [0, np.nan], "y_ego_m": [0, np.nan]}, [[0], [1]], [0])
    record = ClipRecord(f"{number}_t", number, "t", 2, 0.1, labels, False, "/p", {})
    return ExtractedClip(record, GraphBatch.from_frame_graphs([f0, f1]), np.array([0.0, 0.1]))


def test_known_clip_tensors(write_store):
    root = write_store([_clip(1, Labels(risk_mean=4.5, risk_count=2))])
    ds = SceneGraphDataset(root)
    assert len(ds) == 1 and ds.num_relations == len(RELATIONS) and ds.num_features == len(NODE_KINDS)
    item = ds[0]
    item.validate()
    assert item.clip_id == "1_t" and item.num_frames == 2
    assert item.x.argmax(1).tolist() == [0, 1, 5, 0, 5]
    assert item.edge_index.tolist() == [[1, 0, 1, 3], [0, 2, 2, 4]]  # frame 1 rows shifted by 3
    assert item.edge_type.tolist() == [4, 0, 0, 0]
    assert item.node_ptr.tolist() == [0, 3, 5] and item.edge_ptr.tolist() == [0, 3, 4]
    assert item.pos.tolist() == [[0, 0], [5, -1], [0, 0], [0, 0], [0, 0]]
    assert item.pos_mask.tolist() == [True, True, False, True, False]
    assert (item.y_clip, item.risk_mean, item.collision, item.collision_frame) == (1, 4.5, -1, -1)
    assert item.y_frame.tolist() == [1, 1]
    frame1 = item.frame(1)
    assert frame1.edge_index.tolist() == [[0], [1]] and frame1.num_nodes == 2


def test_tensors_match_store_for_many_parts(write_store):
    clips = synthetic_clips(7, num_frames=6, num_cars=4)
    root = write_store(clips, chunk=3)
    spec = FeatureSpec.with_kinematics(NODE_KINDS)
    ds = SceneGraphDataset(root, spec, unrated="safe")
    assert len(ds) == 7 and ds.excluded == {}
    store = SceneGraphStore(root)
    for clip_id in reversed(ds.clip_ids):  # out of order: parts load on demand
        item = ds.get(clip_id)
        item.validate()
        graphs = store.graphs(clip_id)
        assert torch.equal(item.x, torch.from_numpy(spec.build(graphs.node_kind, graphs.node_values)))
        for t, frame in enumerate(graphs.to_frame_graphs()):
            data = item.frame(t)
            assert torch.equal(data.edge_index, torch.from_numpy(frame.edge_index))
            assert torch.equal(data.edge_type, torch.from_numpy(frame.edge_type))


def test_unrated_policy_and_counts(write_store):
    clips = [_clip(1, Labels(risk_mean=2.0, risk_count=1)), _clip(2, Labels()), _clip(3, Labels())]
    root = write_store(clips)
    ds = SceneGraphDataset(root)
    assert ds.clip_ids == ["1_t"] and ds.excluded == {"2_t": "unrated", "3_t": "unrated"}
    assert ds.exclusion_counts() == {"unrated": 2}
    with pytest.raises(KeyError, match="unrated"):
        ds.get("2_t")
    assert SceneGraphDataset(root, unrated="risky").clip_labels().tolist() == [0, 1, 1]
    subset = SceneGraphDataset(root, clip_ids=["3_t", "1_t"], unrated="safe")
    assert subset.clip_ids == ["3_t", "1_t"] and subset[0].clip_id == "3_t"
    with pytest.raises(ConfigError, match="not in the store"):
        SceneGraphDataset(root, clip_ids=["9_t"])


def test_horizon_labels_from_the_store(write_store):
    labels = Labels(risk_mean=1.0, risk_count=1, collision=True, collision_frame=11)
    root = write_store([_clip(1, labels), _clip(2, Labels(collision=False))])
    ds = SceneGraphDataset(root, task="collision", frame_label_mode="horizon", horizon_s=0.05)
    assert [ds.get(c).y_frame.tolist() for c in ds.clip_ids] == [[0, 1], [0, 0]]
    assert ds.get("2_t").y_clip == -1  # unrated, but the horizon task does not need the risk label


def test_feature_spec_checks(write_store):
    root = write_store([_clip(1, Labels(risk_mean=4.0, risk_count=1))])
    with pytest.raises(ConfigError, match="node kinds"):
        SceneGraphDataset(root, FeatureSpec.one_hot(("car", "ego")))
    ds = SceneGraphDataset(root)
    assert ds.feature_spec == SceneGraphStore(root).feature_spec
    ds.check_feature_spec(FeatureSpec.one_hot(NODE_KINDS))
    with pytest.raises(ConfigError, match="kinematic columns"):
        ds.check_feature_spec(FeatureSpec.with_kinematics(NODE_KINDS))


def test_transform_and_memory(write_store):
    root = write_store([_clip(1, Labels(risk_mean=4.0, risk_count=1))])
    ds = SceneGraphDataset(root, transform=lambda c: c.with_features(c.x * 2))
    assert ds[0].x.max().item() == 2.0
    assert ds.preload().memory_bytes() > 0
    assert ds[0].x.max().item() == 2.0  # the cache holds untransformed tensors


def test_collision_clips_end_at_the_collision_frame_when_asked(write_store):
    labels = Labels(risk_mean=5.0, risk_count=1, collision=True, collision_frame=10)
    root = write_store([_clip(1, labels), _clip(2, Labels(risk_mean=1.0, risk_count=1, collision=False))])
    kept = SceneGraphDataset(root, task="collision", frame_label_mode="horizon", horizon_s=0.05)
    cut = SceneGraphDataset(root, task="collision", frame_label_mode="horizon", horizon_s=0.05, after_collision="drop")
    assert kept.get("1_t").num_frames == 2 and kept.get("1_t").y_frame.tolist() == [1, 1]
    item = cut.get("1_t")
    item.validate()
    assert item.num_frames == 1 and item.frame_index.tolist() == [10] and item.y_frame.tolist() == [1]
    assert item.x.shape[0] == 3 and int(item.edge_index.max()) < 3  # frame 11's nodes and edges are gone
    assert cut.get("2_t").num_frames == 2  # clips without a collision keep every frame


def test_collision_prediction_drops_frames_after_the_crash_by_default():
    from roadscene2vec.train.config import load_train_config

    assert load_train_config(None, ["task=collision_prediction"]).config.after_collision == "drop"
    assert load_train_config(None).config.after_collision == "keep"
    forced = load_train_config(None, ["task=collision_prediction", "data.after_collision=keep"]).config
    assert forced.after_collision == "keep"
