"""Fixtures: small learnable scene-graph stores (see ``train_synthetic.py``) and their clip data."""

from __future__ import annotations

import pytest

from fixtures.train_synthetic import write_store
from roadscene2vec.train.config import load_train_config
from roadscene2vec.train.data import load_clip_data


@pytest.fixture(scope="session")
def risk_store(tmp_path_factory):
    return write_store(tmp_path_factory.mktemp("stores") / "risk", 120, seed=0)


@pytest.fixture(scope="session")
def other_store(tmp_path_factory):
    """Another dataset of the same kind (transfer-learning target)."""
    return write_store(tmp_path_factory.mktemp("stores") / "other", 60, seed=7, sha="c" * 64)


@pytest.fixture(scope="session")
def risk_data(risk_store):
    return load_clip_data(risk_store, load_train_config().config)


@pytest.fixture(scope="session")
def frame_data(risk_store):
    config = load_train_config(None, ["task=collision_prediction", "data.frame_labels=horizon", "data.horizon_s=0.3"]).config
    return load_clip_data(risk_store, config)
