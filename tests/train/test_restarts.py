"""training.restarts: several initialisations on one split, the best on validation kept, tested once."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from roadscene2vec.errors import ConfigError
from roadscene2vec.train.config import load_train_config
from roadscene2vec.train.fit import RESTART_SEED_STEP, fit, pick_restart, restart_configs

FAST = [
    "model.hidden_dims=[16,16]", "model.lstm_input_dim=8", "model.lstm_hidden_dim=8",
    "training.learning_rate=5e-3", "data.batch_size=16", "training.patience=null",
    "logging.tensorboard=false",
]


def _config(*extra):
    return load_train_config(None, [*FAST, *extra]).config


def test_restart_seeds_start_at_the_run_seed():
    configs = restart_configs(_config("seed=4", "training.restarts=3"))
    assert [c.seed for c in configs] == [4, 4 + RESTART_SEED_STEP, 4 + 2 * RESTART_SEED_STEP]
    assert all(c.training.restarts == 1 for c in configs)
    assert [c.seed for c in restart_configs(_config("seed=4"))] == [4]


def test_pick_restart_by_monitor_direction_with_nan_last(tmp_path, risk_data):
    base = fit(_config("training.epochs=1"), output_dir=tmp_path / "one", data=risk_data, write_report_files=False)
    losses = [replace(base, monitor="val_loss", best_score=s) for s in (0.5, math.nan, 0.3, 0.3)]
    assert pick_restart(losses) == 2  # lowest loss; the tie keeps the earlier restart
    aucs = [replace(base, monitor="val_auc", best_score=s) for s in (0.7, 0.9, math.nan)]
    assert pick_restart(aucs) == 1
    assert pick_restart([replace(base, best_score=math.nan)] * 2) == 0


def test_restarts_keep_the_best_validation_run_and_test_it_once(tmp_path, risk_data):
    config = _config("training.epochs=2", "training.restarts=3", "training.monitor=val_auc")
    result = fit(config, output_dir=tmp_path / "run", data=risk_data)
    restarts = [json.loads((tmp_path / "run" / "restarts" / f"restart-{r}" / "best" / "checkpoint.json").read_text())
                for r in range(3)]
    # every restart is trained with its test part withheld
    assert all(m["split"]["test"] == [] and "test" not in m["metrics"] for m in restarts)
    scores = [m["metrics"]["validation"]["roc_auc"] for m in restarts]
    meta = json.loads((tmp_path / "run" / "best" / "checkpoint.json").read_text())
    chosen = meta["extra"]["restart"]["index"]
    assert scores[chosen] == pytest.approx(max(scores))
    assert meta["metrics"]["test"]["n"] == len(result.split.test) > 0
    assert meta["split"]["test"] and set(meta["split"]["test"]).isdisjoint(meta["split"]["train"])
    assert meta["training"]["training"]["restarts"] == 3 and meta["training"]["seed"] == config.seed
    assert result.test_metrics == meta["metrics"]["test"]
    assert any(f"restart {chosen} of 3 selected" in n for n in result.notes)
    assert (tmp_path / "run" / "report" / "metrics.json").is_file()
    # restart 0 is the run without restarts
    single = fit(_config("training.epochs=2", "training.monitor=val_auc"), output_dir=tmp_path / "single",
                 data=risk_data, split=result.split, write_report_files=False)
    assert single.val_metrics["roc_auc"] == pytest.approx(scores[0])


def test_restarts_leave_selection_blind_to_test_labels(tmp_path, risk_data):
    config = _config("training.epochs=2", "training.restarts=2")
    first = fit(config, output_dir=tmp_path / "a", data=risk_data, write_report_files=False)
    test = set(first.split.test.tolist())
    items = [replace(it, y_clip=1 - it.y_clip) if i in test else it for i, it in enumerate(risk_data.items)]
    flipped = replace(risk_data, items=items, clip_labels=np.array([it.y_clip for it in items]))
    second = fit(config, output_dir=tmp_path / "b", data=flipped, split=first.split, write_report_files=False)
    assert second.best_epoch == first.best_epoch and second.history == first.history
    assert second.notes[-1] == first.notes[-1]  # same restart chosen on the same validation scores


def test_restarts_refuse_ddp():
    with pytest.raises(ConfigError, match="restarts"):
        _config("training.restarts=2", "training.strategy=ddp", "training.devices=2")
