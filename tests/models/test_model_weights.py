"""Weights files: safetensors round trip, atomic write, clear errors."""

from __future__ import annotations

import pytest
import torch
from models_synthetic import collate

from roadscene2vec.errors import ValidationError
from roadscene2vec.models import build_model, load_weights, read_metadata, save_weights


@pytest.mark.parametrize(
    ("name", "temporal", "pooling"),
    [("mrgcn", "lstm_attn", "sagpool"), ("mrgin", "lstm_seq", "topk"), ("mrgcn", "mean", "none")],
)
def test_round_trip_gives_identical_outputs(tmp_path, clips, small_kwargs, name, temporal, pooling):
    kwargs = dict(small_kwargs, temporal=temporal, pooling=pooling)
    torch.manual_seed(0)
    trained = build_model(name, **kwargs).eval()
    path = save_weights(trained, tmp_path / "nested" / "model.safetensors", metadata={"model": name})
    torch.manual_seed(1)  # a differently initialised copy
    fresh = build_model(name, **kwargs).eval()
    batch = collate(clips)
    with torch.no_grad():
        before = fresh(*batch.args()).logits
        assert not torch.equal(before, trained(*batch.args()).logits)
        assert load_weights(fresh, path) is fresh
        assert torch.equal(fresh(*batch.args()).logits, trained(*batch.args()).logits)
    assert read_metadata(path)["model"] == name
    assert read_metadata(path)["format"] == "roadscene2vec.model-weights"
    assert sorted(p.name for p in path.parent.iterdir()) == ["model.safetensors"]  # no temporaries left


def test_weights_move_between_rgcn_and_fast_rgcn(tmp_path, clips, small_kwargs):
    torch.manual_seed(0)
    model = build_model("mrgcn", **small_kwargs).eval()
    path = save_weights(model, tmp_path / "w.safetensors")
    fast = load_weights(build_model("mrgcn", conv="fast_rgcn", **small_kwargs).eval(), path)
    batch = collate(clips)
    with torch.no_grad():
        torch.testing.assert_close(
            fast(*batch.args()).logits, model(*batch.args()).logits, atol=1e-5, rtol=1e-4
        )


def test_mismatched_models_are_refused_with_the_names(tmp_path, small_kwargs):
    path = save_weights(build_model("mrgcn", **small_kwargs), tmp_path / "w.safetensors")
    with pytest.raises(ValidationError, match=r"missing \[\], unexpected \['temporal.attention"):
        load_weights(build_model("mrgcn", **dict(small_kwargs, temporal="lstm_last")), path)
    with pytest.raises(
        ValidationError,
        match=r"weight shapes do not fit MRGCN: .*convs.1.weight: expected \[5, 8, 9\], found \[5, 8, 6\]",
    ):
        load_weights(build_model("mrgcn", **dict(small_kwargs, hidden_dims=(8, 9))), path, strict=False)
    model = build_model("mrgcn", **dict(small_kwargs, temporal="lstm_last"))
    load_weights(model, path, strict=False)  # the shared parameters load


def test_missing_and_corrupt_files(tmp_path, small_kwargs):
    model = build_model("mrgcn", **small_kwargs)
    with pytest.raises(FileNotFoundError, match="no such weights file"):
        load_weights(model, tmp_path / "absent.safetensors")
    bad = tmp_path / "bad.safetensors"
    bad.write_bytes(b"not a safetensors file at all")
    with pytest.raises(ValidationError, match="not a safetensors weights file"):
        load_weights(model, bad)


def test_a_failed_save_leaves_the_old_file(tmp_path, small_kwargs, monkeypatch):
    model = build_model("mrgcn", **small_kwargs)
    path = save_weights(model, tmp_path / "w.safetensors")
    original = path.read_bytes()

    def broken(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr("roadscene2vec.models.weights.save_file", broken)
    with pytest.raises(RuntimeError, match="disk full"):
        save_weights(model, path)
    assert path.read_bytes() == original
    assert [p.name for p in tmp_path.iterdir()] == ["w.safetensors"]
