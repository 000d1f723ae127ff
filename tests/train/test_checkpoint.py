"""Checkpoints: safetensors + JSON, identical outputs after a round trip, no pickle, clear refusals."""

from __future__ import annotations

import json

import pytest
import torch

from fixtures.store_synthetic import NODE_KINDS, RELATIONS
from roadscene2vec.errors import SchemaVersionError
from roadscene2vec.models import build_model
from roadscene2vec.store import FeatureSpec
from roadscene2vec.train import checkpoint as ckpt
from roadscene2vec.train.config import load_train_config


def _meta(model_kwargs, **extra):
    return ckpt.CheckpointMeta(
        model_name="mrgcn", model_kwargs=model_kwargs, task="sequence_classification",
        feature_spec=FeatureSpec.one_hot(NODE_KINDS).to_json(), relations=list(RELATIONS),
        training=load_train_config().config.to_dict(), **extra,
    )


def _model():
    kwargs = dict(num_node_features=len(NODE_KINDS), num_relations=len(RELATIONS), hidden_dims=[16, 16],
                  lstm_input_dim=8, lstm_hidden_dim=8, temporal="lstm_attn")
    torch.manual_seed(0)
    return build_model("mrgcn", **kwargs), kwargs


def test_round_trip_gives_identical_outputs(tmp_path, risk_data):
    model, kwargs = _model()
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-3)
    batch = risk_data.collate(risk_data.items[:8])
    loss = torch.nn.functional.cross_entropy(model(batch.x, batch.edge_index, batch.edge_type, batch.batch,
                                                   batch.frame_clip, batch.num_clips).logits, batch.y_clip)
    loss.backward()
    optimizer.step()
    model.eval()
    path = ckpt.save_checkpoint(tmp_path / "ck", model, _meta(kwargs, metrics={"test": {"roc_auc": 0.9}}),
                                optimizer=optimizer, state={"epoch": 3})
    assert sorted(p.name for p in path.iterdir()) == ["checkpoint.json", "model.safetensors", "optimizer.safetensors", "state.json"]
    loaded, meta = ckpt.load_checkpoint(path)
    args = (batch.x, batch.edge_index, batch.edge_type, batch.batch, batch.frame_clip, batch.num_clips)
    with torch.no_grad():
        assert torch.equal(model(*args).logits, loaded(*args).logits)
    assert meta.metrics["test"]["roc_auc"] == 0.9 and meta.model_kwargs == kwargs
    fresh = torch.optim.Adam(loaded.parameters(), lr=1e-3)
    state = ckpt.load_training_state(path, fresh)
    assert state == {"epoch": 3}
    before, after = optimizer.state_dict(), fresh.state_dict()
    assert before["param_groups"] == after["param_groups"]
    for pid, entry in before["state"].items():
        for name, value in entry.items():
            assert torch.equal(torch.as_tensor(value), torch.as_tensor(after["state"][pid][name])), (pid, name)


def test_loading_never_unpickles(tmp_path, monkeypatch):
    model, kwargs = _model()
    path = ckpt.save_checkpoint(tmp_path / "ck", model, _meta(kwargs))

    def boom(*args, **kwargs):
        raise AssertionError("torch.load must not be called")

    monkeypatch.setattr(torch, "load", boom)
    import pickle

    monkeypatch.setattr(pickle, "load", boom)
    monkeypatch.setattr(pickle, "loads", boom)
    ckpt.load_checkpoint(path)


def test_corrupt_or_foreign_checkpoints_are_refused(tmp_path):
    model, kwargs = _model()
    path = ckpt.save_checkpoint(tmp_path / "ck", model, _meta(kwargs))
    data = json.loads((path / "checkpoint.json").read_text())
    (path / "checkpoint.json").write_text(json.dumps({**data, "schema_version": 99}))
    with pytest.raises(SchemaVersionError, match="schema version 99"):
        ckpt.load_checkpoint(path)
    (path / "checkpoint.json").write_text(json.dumps(data))
    with open(path / "model.safetensors", "r+b") as handle:
        handle.seek(-4, 2)
        handle.write(b"\x00\x01\x02\x03")
    with pytest.raises(ckpt.CheckpointError, match="does not match the hash"):
        ckpt.load_checkpoint(path)
    with pytest.raises(ckpt.CheckpointError, match="not found"):
        ckpt.read_meta(tmp_path / "nothing")


def test_mismatched_feature_spec_is_refused_with_differences():
    model, kwargs = _model()
    meta = _meta(kwargs)
    ckpt.check_compatible(meta, FeatureSpec.one_hot(NODE_KINDS), RELATIONS)  # same: fine
    with pytest.raises(ckpt.FeatureSpecMismatchError) as info:
        ckpt.check_compatible(meta, FeatureSpec.with_kinematics(NODE_KINDS), RELATIONS, store="/data/other")
    text = str(info.value)
    assert "/data/other" in text and "kinematic columns" in text and "re-extract" in text
    with pytest.raises(ckpt.FeatureSpecMismatchError, match="relations: expected"):
        ckpt.check_compatible(meta, FeatureSpec.one_hot(NODE_KINDS), tuple(reversed(RELATIONS)))
    with pytest.raises(ckpt.FeatureSpecMismatchError, match="node_kinds"):
        ckpt.check_compatible(meta, FeatureSpec.one_hot(tuple(reversed(NODE_KINDS))), RELATIONS)
