"""Streaming collision prediction equals the batch path, frame by frame."""

from __future__ import annotations

import pytest
import torch
from models_synthetic import collate, make_clip

from roadscene2vec.errors import ValidationError
from roadscene2vec.models import StreamingPredictor, build_model


@pytest.mark.parametrize(
    ("name", "temporal", "pooling"),
    [
        ("mrgcn", "lstm_seq", "sagpool"),
        ("mrgcn", "lstm_seq", "topk"),
        ("mrgcn", "lstm_seq", "none"),
        ("mrgin", "lstm_seq", "sagpool"),
        ("mrgcn", "none", "sagpool"),
        ("mrgin", "none", "topk"),
    ],
)
def test_streaming_equals_the_batch_path(name, temporal, pooling, generator, small_kwargs):
    torch.manual_seed(0)
    model = build_model(name, temporal=temporal, pooling=pooling, **small_kwargs)
    clips = [make_clip(generator, 6), make_clip(generator, 4)]
    model.eval()
    with torch.no_grad():
        batch_probs = model(*collate(clips).args()).probabilities()[:, 1].tolist()
    predictor = StreamingPredictor(model)
    streamed = []
    for clip in clips:
        predictor.reset()
        streamed += [predictor.step(*frame) for frame in clip]
    assert predictor.frames_seen == 4
    assert streamed == pytest.approx(batch_probs, abs=1e-6)


def test_reset_starts_a_new_clip(generator, small_kwargs):
    torch.manual_seed(0)
    predictor = StreamingPredictor(build_model("mrgcn", temporal="lstm_seq", **small_kwargs))
    clip = make_clip(generator, 3)
    first = [predictor.step(*f) for f in clip]
    carried_on = [predictor.step(*f) for f in clip]
    predictor.reset()
    again = [predictor.step(*f) for f in clip]
    assert again == first
    assert carried_on != first  # the state carries over without reset


def test_streaming_uses_eval_mode_and_does_not_track_gradients(generator, small_kwargs):
    torch.manual_seed(0)
    model = build_model("mrgcn", temporal="lstm_seq", dropout=0.5, **small_kwargs).train()
    predictor = StreamingPredictor(model)
    assert not model.training
    frame = make_clip(generator, 1)[0]
    model.train()  # switched back by someone: the predictor still runs deterministically
    assert predictor.step(*frame) == (predictor.reset() or predictor.step(*frame))
    assert predictor.step_logits(*frame).requires_grad is False


@pytest.mark.parametrize("temporal", ["lstm_attn", "mean", "lstm_last", "lstm_sum"])
def test_non_causal_heads_are_refused(temporal, small_kwargs):
    model = build_model("mrgcn", temporal=temporal, **small_kwargs)
    with pytest.raises(
        ValidationError,
        match=rf"streaming needs a causal head, one of \['lstm_seq', 'none'\]; found '{temporal}'",
    ):
        StreamingPredictor(model)


def test_bad_arguments_are_refused(small_kwargs, generator):
    model = build_model("mrgcn", temporal="lstm_seq", **small_kwargs)
    with pytest.raises(ValidationError, match=r"positive_class: expected a class index in 0..1, found 2"):
        StreamingPredictor(model, positive_class=2)
    with pytest.raises(ValidationError, match="model: expected a SpatioTemporalModel"):
        StreamingPredictor(torch.nn.Linear(2, 2))
    x, edge_index, edge_type = make_clip(generator, 1)[0]
    with pytest.raises(ValidationError, match="edge_type: expected relation ids"):
        StreamingPredictor(model).step(x, edge_index, edge_type + 100)
