"""Report files and loggers (CSV/TensorBoard by default, W&B offline without login, never required)."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from roadscene2vec.train.config import load_train_config
from roadscene2vec.train.logging import build_loggers, flatten
from roadscene2vec.train.predictions import Predictions, score_predictions
from roadscene2vec.train.report import write_report


def _pred(labels, prob):
    n = len(labels)
    return Predictions(task="sequence_classification", per_frame=False, clip_ids=[f"{i}_c" for i in range(n)],
                       prob=np.asarray(prob, float), target=np.asarray(labels), frame_clip=np.arange(n),
                       frame_index=np.zeros(n, int), collision_frame=-np.ones(n, int), loss=0.5)


def test_write_report_files_and_markdown(tmp_path):
    pred = _pred([0, 0, 1, 1, 1], [0.1, 0.6, 0.7, 0.9, 0.4])
    metrics = score_predictions(pred)
    files = write_report(tmp_path / "r", sections={"validation": metrics, "test": metrics}, predictions=pred,
                         config_yaml="task: x\n", notes=["a note"])
    for name in ("metrics", "roc", "pr", "confusion", "report", "config", "predictions"):
        assert files[name].is_file() and files[name].stat().st_size > 0, name
    data = json.loads(files["metrics"].read_text())
    assert data["metrics"]["test"]["roc_auc"] == pytest.approx(metrics["roc_auc"])
    assert len(data["curves"]["roc"]["fpr"]) >= 2
    md = files["report"].read_text()
    assert "| roc_auc |" in md and "![roc](roc.png)" in md and "- a note" in md
    assert files["roc"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_report_on_one_class_split_has_placeholders_not_errors(tmp_path):
    pred = _pred([0, 0, 0], [0.1, 0.6, 0.2])
    files = write_report(tmp_path / "r", sections={"test": score_predictions(pred)}, predictions=pred)
    data = json.loads(files["metrics"].read_text())
    assert data["metrics"]["test"]["roc_auc"] is None and data["curves"]["roc"] is None
    assert files["roc"].is_file() and "n/a" in files["report"].read_text()


def test_default_loggers_and_missing_wandb(tmp_path, monkeypatch):
    cfg = load_train_config(None, ["logging.wandb.mode=offline"]).config
    monkeypatch.setitem(sys.modules, "wandb", None)  # import wandb -> ImportError
    loggers, notes = build_loggers(cfg.logging, tmp_path, hyperparams=cfg.to_dict())
    assert [type(x).__name__ for x in loggers] == ["CSVLogger", "TensorBoardLogger"]
    assert notes and "wandb package is not installed" in notes[0]
    assert flatten({"a": {"b": [1, 2]}, "c": 3}) == {"a.b": "[1, 2]", "c": 3}


@pytest.mark.slow
def test_wandb_offline_needs_no_login(tmp_path, monkeypatch, risk_data):
    pytest.importorskip("wandb")
    from roadscene2vec.train.fit import fit

    for key in ("WANDB_API_KEY", "WANDB_MODE"):
        monkeypatch.delenv(key, raising=False)
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    cfg = load_train_config(None, ["model.hidden_dims=[8]", "model.lstm_input_dim=8", "model.lstm_hidden_dim=8",
                                   "training.epochs=1", "logging.wandb.mode=offline", "logging.tensorboard=false"]).config
    fit(cfg, output_dir=tmp_path / "run", data=risk_data, write_report_files=False)
    runs = list((tmp_path / "run" / "logs" / "wandb").rglob("offline-run-*"))
    assert runs, "expected an offline W&B run folder"
