"""Fixtures of the model tests (the helpers live in ``models_synthetic``)."""

from __future__ import annotations

import pytest
import torch
from models_synthetic import NUM_FEATURES, NUM_RELATIONS, make_clip


@pytest.fixture
def generator() -> torch.Generator:
    return torch.Generator().manual_seed(1234)


@pytest.fixture
def clips(generator):
    """Three clips of different lengths."""
    return [make_clip(generator, n) for n in (4, 2, 3)]


@pytest.fixture
def small_kwargs():
    """Constructor arguments of a small, quick model for the synthetic data."""
    return dict(
        num_node_features=NUM_FEATURES,
        num_relations=NUM_RELATIONS,
        hidden_dims=(8, 6),
        lstm_input_dim=7,
        lstm_hidden_dim=5,
    )
