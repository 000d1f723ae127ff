"""Helpers of the experiment tests: experiment YAML trees over small stores (a unique module name: the
test folders share one import namespace)."""

from __future__ import annotations

from pathlib import Path

import yaml

from fixtures.train_synthetic import write_store

__all__ = ["FAST", "REPO", "TRAIN_RISK", "store_config", "write_store", "write_yaml"]

REPO = Path(__file__).parents[2]
TRAIN_RISK = REPO / "configs" / "train-risk.yaml"
#: Small, fast training settings for every test run.
FAST = ["model.hidden_dims=[16,16]", "model.lstm_input_dim=8", "model.lstm_hidden_dim=8",
        "training.learning_rate=5e-3", "data.batch_size=16", "logging.tensorboard=false", "logging.csv=false"]


def store_config(stores: dict[str, Path], **sections) -> dict:
    """An experiment tree over the ``stores`` fixture: mrgcn and mrgin, 2 paper splits, 3 epochs."""
    tree = {
        "name": "stores",
        "datasets": {name: {"store": str(path)} for name, path in stores.items()},
        "models": {"mrgcn": {"train_config": str(TRAIN_RISK)},
                   "mrgin": {"train_config": str(TRAIN_RISK), "overrides": ["model.name=mrgin"]}},
        "tasks": {"risk": {}},
        "protocol": {"kind": "paper", "splits": 2, "test_fraction": 0.3, "val_fraction": 0.2, "seed": 0},
        "overrides": [*FAST, "training.epochs=3", "training.patience=null"],
    }
    tree.update(sections)
    return tree


def write_yaml(path: Path, tree: dict) -> Path:
    """``tree`` as YAML at ``path``."""
    path.write_text(yaml.safe_dump(tree, sort_keys=False), encoding="utf-8")
    return path
