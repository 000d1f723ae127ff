"""Fixtures of the experiment tests: two small learnable scene-graph stores (``tests/train/train_synthetic.py``)."""

from __future__ import annotations

from pathlib import Path

import pytest
from experiment_helpers import write_store


@pytest.fixture(scope="session")
def stores(tmp_path_factory) -> dict[str, Path]:
    """Two stores of the same kind (``a``: 60 clips, ``b``: 40 clips), half risky."""
    root = tmp_path_factory.mktemp("experiment-stores")
    return {"a": write_store(root / "a", 60, seed=0), "b": write_store(root / "b", 40, seed=5, sha="d" * 64)}
