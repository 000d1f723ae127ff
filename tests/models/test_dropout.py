"""The node-embedding dropout (models.gnn.dropout) has dropout's law and gradient."""

from __future__ import annotations

import math

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from roadscene2vec.models.gnn.dropout import drop_probability, dropout


@settings(max_examples=40, deadline=None)
@given(rows=st.integers(1, 50), cols=st.integers(1, 20), p=st.floats(0.01, 0.95), seed=st.integers(0, 2**31 - 1))
def test_every_element_is_dropped_or_scaled(rows, cols, p, seed):
    torch.manual_seed(seed)
    x = torch.randn(rows, cols) + 3.0  # no zeros in x: a zero out is a dropped element
    y = dropout(x, p, True)
    dropped = y == 0
    assert torch.equal(y[~dropped], x[~dropped] * (1.0 / (1.0 - drop_probability(p))))


@given(p=st.floats(0.0, 1.0))
def test_the_drop_probability_is_within_one_in_65536_of_p_and_never_below(p):
    assert p <= drop_probability(p) < p + 1 / 65536 + 1e-12


@pytest.mark.parametrize("p", [0.1, 0.5, 0.8])
def test_the_kept_fraction_is_one_minus_p_at_every_position(p):
    torch.manual_seed(0)
    n = 1_000_000
    kept = (dropout(torch.ones(n), p, True) != 0).view(-1, 4)  # the 4 numbers of one 64-bit draw side by side
    for lane in range(4):
        m = kept.shape[0]
        sd = math.sqrt(m * p * (1 - p))  # binomial
        assert abs(int(kept[:, lane].sum()) - m * (1 - p)) < 6 * sd, (lane, int(kept[:, lane].sum()), m * (1 - p))
    # neighbours are independent: both kept as often as (1 - p)^2 says
    both = int((kept[:, 0] & kept[:, 1]).sum())
    q = (1 - p) ** 2
    assert abs(both - kept.shape[0] * q) < 6 * math.sqrt(kept.shape[0] * q * (1 - q))
    # and in expectation the output equals the input
    torch.manual_seed(1)
    sd_mean = math.sqrt(p / ((1 - p) * n))
    assert abs(float(dropout(torch.ones(n), p, True).mean()) - 1.0) < 6 * sd_mean


def test_the_gradient_is_the_mask_times_the_scale():
    torch.manual_seed(3)
    x = (torch.rand(200, 16) + 1.0).requires_grad_()
    y = dropout(x, 0.25, True)
    upstream = torch.randn(200, 16)
    y.backward(upstream)
    expected = torch.where(y != 0, upstream / 0.75, torch.zeros(()))  # 0.25 is k / 65536 exactly
    assert torch.allclose(x.grad, expected)


def test_a_seeded_run_repeats_its_masks():
    x = torch.randn(64, 8)
    torch.manual_seed(7)
    first = dropout(x, 0.3, True)
    torch.manual_seed(7)
    assert torch.equal(first, dropout(x, 0.3, True))


def test_evaluation_and_zero_probability_return_the_input():
    x = torch.randn(5, 4)
    assert dropout(x, 0.5, False) is x
    assert dropout(x, 0.0, True) is x
    assert torch.equal(dropout(x, 1.0, True), torch.zeros_like(x))


@pytest.mark.parametrize("p", [-0.1, 1.5, float("nan")])
def test_a_probability_outside_zero_one_is_refused(p):
    with pytest.raises(ValueError, match=r"dropout probability: expected a number in \[0, 1\]"):
        dropout(torch.ones(3), p, True)
