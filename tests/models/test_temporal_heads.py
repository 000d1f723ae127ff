"""Clip layout, attention and the batched temporal heads (one LSTM call for many clips)."""

from __future__ import annotations

import pytest
import torch

from roadscene2vec.errors import ValidationError
from roadscene2vec.models import TEMPORAL_HEADS, ClipLayout, build_temporal_head
from roadscene2vec.models.attention import TemporalAttention

LENGTHS = (4, 1, 3)


def _frames(seed=0, lengths=LENGTHS, dim=6):
    g = torch.Generator().manual_seed(seed)
    frames = torch.randn(sum(lengths), dim, generator=g)
    frame_clip = torch.repeat_interleave(torch.arange(len(lengths)), torch.tensor(lengths))
    return frames, frame_clip


def test_layout_positions_lengths_and_padding():
    frames, frame_clip = _frames()
    layout = ClipLayout.from_frame_clip(frame_clip, 3)
    assert layout.position.tolist() == [0, 1, 2, 3, 0, 0, 1, 2]
    assert layout.lengths.tolist() == list(LENGTHS) and layout.max_length == 4
    padded = layout.pad(frames)
    assert padded.shape == (3, 4, 6)
    assert torch.equal(padded[1, 1:], torch.zeros(3, 6))
    assert torch.equal(layout.unpad(padded), frames)
    assert layout.mask().tolist()[1] == [True, False, False, False]


def test_layout_accepts_clips_in_any_order_if_contiguous():
    layout = ClipLayout.from_frame_clip(torch.tensor([1, 1, 0, 2, 2, 2]), 3)
    assert layout.position.tolist() == [0, 1, 0, 0, 1, 2]
    assert layout.lengths.tolist() == [1, 2, 3]


@pytest.mark.parametrize(
    ("frame_clip", "num_clips", "message"),
    [
        (torch.tensor([0, 1, 0]), 2, "contiguous"),
        (torch.tensor([0, 0, 2]), 3, r"clips \[1\] have none"),
        (torch.tensor([0, 3]), 2, r"clip ids in 0..1, found 0..3"),
        (torch.tensor([0, 0]), 0, "num_clips: expected an integer >= 1, found 0"),
        (torch.tensor([0.0, 0.0]), 1, "frame_clip: expected a non-empty int64 tensor"),
        (torch.zeros(0, dtype=torch.long), 1, "frame_clip: expected a non-empty"),
    ],
)
def test_layout_errors_name_the_problem(frame_clip, num_clips, message):
    with pytest.raises(ValidationError, match=message):
        ClipLayout.from_frame_clip(frame_clip, num_clips)


def test_attention_is_masked_to_each_length_and_normalised():
    torch.manual_seed(0)
    attention = TemporalAttention(5)
    context = torch.randn(2, 4, 5)
    mask = torch.tensor([[True, True, True, True], [True, True, False, False]])
    attended, weights = attention(torch.randn(2, 5), context, mask)
    assert attended.shape == (2, 5)
    torch.testing.assert_close(weights.sum(-1), torch.ones(2))
    assert torch.all(weights[1, 2:] == 0)
    # what sits in the padding must not matter
    query = torch.randn(2, 5)
    padded_garbage = context.clone()
    padded_garbage[1, 2:] = 100.0
    attended1, _ = attention(query, context, mask)
    attended2, _ = attention(query, padded_garbage, mask)
    torch.testing.assert_close(attended1[1], attended2[1])


@pytest.mark.parametrize("kind", TEMPORAL_HEADS)
def test_batched_head_equals_one_clip_at_a_time(kind):
    torch.manual_seed(0)
    head = build_temporal_head(kind, 6, 4).eval()
    frames, frame_clip = _frames()
    together = head(frames, ClipLayout.from_frame_clip(frame_clip, 3))
    alone, weights, start = [], [], 0
    for length in LENGTHS:
        out = head(frames[start : start + length], ClipLayout.single_clip(length))
        alone.append(out.features)
        weights.append(out.weights)
        start += length
    expected = torch.cat(alone)
    torch.testing.assert_close(together.features, expected, atol=1e-6, rtol=1e-5)
    rows = sum(LENGTHS) if head.per_frame else 3
    assert together.features.shape == (rows, 4)
    if kind in ("lstm_attn", "mean"):
        torch.testing.assert_close(together.weights, torch.cat(weights), atol=1e-6, rtol=1e-5)
        sums = torch.zeros(3).index_add_(0, frame_clip, together.weights)
        torch.testing.assert_close(sums, torch.ones(3))
    else:
        assert together.weights is None
    assert (together.clip_features is None) == (kind == "none")


@pytest.mark.parametrize("kind", ["lstm_seq", "none"])
def test_causal_step_equals_the_whole_clip(kind):
    torch.manual_seed(0)
    head = build_temporal_head(kind, 6, 4).eval()
    frames, _ = _frames(lengths=(5,))
    whole = head(frames, ClipLayout.single_clip(5)).features
    state, steps = None, []
    for t in range(5):
        out, state = head.step(frames[t : t + 1], state)
        steps.append(out)
    torch.testing.assert_close(torch.cat(steps), whole, atol=1e-6, rtol=1e-5)


@pytest.mark.parametrize("kind", ["lstm_last", "lstm_sum", "lstm_max", "lstm_attn", "mean"])
def test_non_causal_heads_refuse_step(kind):
    head = build_temporal_head(kind, 6, 4)
    with pytest.raises(ValidationError, match=f"temporal head '{kind}' is not causal"):
        head.step(torch.zeros(1, 6), None)


def test_build_temporal_head_errors():
    with pytest.raises(ValidationError, match=r"temporal: expected one of \['lstm_last'.*found 'gru'"):
        build_temporal_head("gru", 3, 3)
    with pytest.raises(ValidationError, match="lstm_hidden_dim: expected an integer >= 1, found 0"):
        build_temporal_head("lstm_seq", 3, 0)


def test_lstm_max_is_the_unitwise_maximum_of_the_lstm_outputs_over_real_frames():
    torch.manual_seed(0)
    head = build_temporal_head("lstm_max", 6, 4).eval()
    frames, frame_clip = _frames()
    out = head(frames, ClipLayout.from_frame_clip(frame_clip, 3))
    start = 0
    for clip, length in enumerate(LENGTHS):
        outputs, _ = head.lstm(frames[start : start + length].unsqueeze(0))  # [1, T, 4]
        torch.testing.assert_close(out.features[clip], outputs[0].max(dim=0).values, atol=1e-6, rtol=1e-5)
        start += length
    # a clip of one frame whose outputs are all negative keeps them (the zero padding must not win)
    negative = head(frames[4:5], ClipLayout.single_clip(1)).features
    torch.testing.assert_close(out.features[1], negative[0])
