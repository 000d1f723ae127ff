"""fit / cross_validate on synthetic clips: the MRGCN learns, selection uses validation only."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest

from roadscene2vec.train.config import load_train_config
from roadscene2vec.train.fit import cross_validate, fit

FAST = [
    "model.hidden_dims=[32,32]", "model.lstm_input_dim=16", "model.lstm_hidden_dim=16",
    "training.learning_rate=5e-3", "data.batch_size=16", "training.patience=null",
    "logging.tensorboard=false",
]


def _config(*extra):
    return load_train_config(None, [*FAST, *extra]).config


def test_mrgcn_learns_risk(tmp_path, risk_data):
    start = time.perf_counter()
    result = fit(_config("training.epochs=8", "training.monitor=val_auc", "logging.tensorboard=true"),
                 output_dir=tmp_path / "run", data=risk_data)
    elapsed = time.perf_counter() - start
    assert result.val_metrics["roc_auc"] > 0.9, result.history
    assert result.test_metrics is not None and result.test_metrics["n"] == len(result.split.test)
    # selection was on validation: the best epoch is the one with the best validation AUC
    best = max(result.history, key=lambda r: r["val_auc"])
    assert result.best_epoch == best["epoch"] and result.monitor == "val_auc"
    out = result.output_dir
    for name in ("config.yaml", "split.json", "best/model.safetensors", "best/checkpoint.json",
                 "best/config.yaml", "last/optimizer.safetensors", "last/state.json",
                 "report/metrics.json", "report/roc.png", "report/pr.png", "report/confusion.png",
                 "report/report.md", "report/config.yaml", "logs/csv/train/metrics.csv"):
        assert (out / name).is_file(), name
    assert list((out / "logs" / "tensorboard").rglob("events.out.tfevents*"))
    meta = json.loads((out / "best" / "checkpoint.json").read_text())
    assert meta["metrics"]["test"]["n"] == len(result.split.test) and meta["epoch"] == result.best_epoch
    assert set(meta["split"]["test"]).isdisjoint(meta["split"]["train"])
    print(f"risk fit: {elapsed:.1f} s, val AUC {result.val_metrics['roc_auc']:.3f}")


def test_fit_is_deterministic_and_resumable(tmp_path, risk_data):
    cfg = _config("training.epochs=2")
    a = fit(cfg, output_dir=tmp_path / "a", data=risk_data, write_report_files=False)
    b = fit(cfg, output_dir=tmp_path / "b", data=risk_data, write_report_files=False)
    assert np.allclose(a.val_predictions.prob, b.val_predictions.prob)
    more = _config("training.epochs=3")
    resumed = fit(more, output_dir=tmp_path / "a", data=risk_data, resume=True, write_report_files=False)
    assert [r["epoch"] for r in resumed.history] == [1, 2, 3]
    assert any("resumed after epoch 2" in n for n in resumed.notes)
    from roadscene2vec.errors import ConfigError

    with pytest.raises(ConfigError, match="cannot resume"):
        fit(_config("training.epochs=3", "training.learning_rate=1e-2"), output_dir=tmp_path / "a",
            data=risk_data, resume=True)


def test_early_stopping(tmp_path, risk_data):
    cfg = _config("training.epochs=30", "training.patience=1", "training.min_delta=10")
    result = fit(cfg, output_dir=tmp_path / "run", data=risk_data, write_report_files=False)
    assert result.stopped_early and result.epochs_run == 2 and result.best_epoch == 1


def test_downsampling_and_class_weights(tmp_path):
    from fixtures.train_synthetic import write_store
    from roadscene2vec.train.data import load_clip_data

    data = load_clip_data(write_store(tmp_path / "store", 60, seed=3, risky_share=0.2), _config())
    result = fit(_config("training.epochs=1", "data.downsample=true"), output_dir=tmp_path / "r", data=data,
                 write_report_files=False)
    assert result.class_weights == pytest.approx([1.0, 1.0])  # balanced after downsampling
    weighted = fit(_config("training.epochs=1"), output_dir=tmp_path / "w", data=data, write_report_files=False)
    assert weighted.class_weights[1] > 1.5 > weighted.class_weights[0]


def test_kfold_reports_per_fold_and_pooled(tmp_path, risk_data):
    cfg = _config("training.epochs=2", "training.n_folds=3")
    result = cross_validate(cfg, output_dir=tmp_path / "cv", data=risk_data)
    assert len(result.folds) == 3
    pooled_ids = sorted(result.pooled_predictions.clip_ids)
    assert pooled_ids == sorted(risk_data.clip_ids) and result.pooled["n"] == len(risk_data)
    assert set(result.mean) >= {"roc_auc", "accuracy", "mcc"}
    report = json.loads((tmp_path / "cv" / "report" / "metrics.json").read_text())
    assert len(report["folds"]) == 3 and report["metrics"]["pooled"]["n"] == len(risk_data)
    assert (tmp_path / "cv" / "fold-2" / "best" / "model.safetensors").is_file()
    assert "## Folds" in (tmp_path / "cv" / "report" / "report.md").read_text()


def test_collision_prediction_reports_lead_time(tmp_path, frame_data):
    cfg = _config("task=collision_prediction", "data.frame_labels=horizon", "data.horizon_s=0.3", "training.epochs=3")
    result = fit(cfg, output_dir=tmp_path / "coll", data=frame_data)
    lead = result.test_metrics["lead_time"]
    assert lead["n_collision_clips"] > 0 and result.test_metrics["level"] == "frame"
    assert result.test_metrics["n"] == int(sum(len(frame_data.frame_labels[i]) for i in result.split.test))


def test_graph_classification_uses_frame_labels(tmp_path, frame_data):
    cfg = _config("task=graph_classification", "training.epochs=2")
    assert cfg.temporal_head == "none"
    result = fit(cfg, output_dir=tmp_path / "graph", data=frame_data, write_report_files=False)
    assert result.val_metrics["level"] == "frame"


def test_interrupt_keeps_last_epoch_and_resumes(tmp_path, risk_data, monkeypatch):
    """Ctrl+C in epoch 2: KeyboardInterrupt (not Lightning's sys.exit), SIGINT restored, resumable."""
    import importlib
    import signal

    import lightning as L

    fit_module = importlib.import_module("roadscene2vec.train.fit")  # the module; `train.fit` is the function

    class CtrlC(L.Callback):
        def on_train_epoch_start(self, trainer, module):
            if trainer.current_epoch == 1:
                raise KeyboardInterrupt

    make = fit_module._trainer

    def trainer_with_ctrl_c(*args, **kwargs):
        trainer = make(*args, **kwargs)
        trainer.callbacks.append(CtrlC())
        return trainer

    monkeypatch.setattr(fit_module, "_trainer", trainer_with_ctrl_c)
    before = signal.getsignal(signal.SIGINT)
    with pytest.raises(KeyboardInterrupt):
        fit(_config("training.epochs=3"), output_dir=tmp_path / "run", data=risk_data, write_report_files=False)
    assert signal.getsignal(signal.SIGINT) is before
    assert json.loads((tmp_path / "run" / "last" / "state.json").read_text())["loop"]["epoch"] == 1
    monkeypatch.setattr(fit_module, "_trainer", make)
    resumed = fit(_config("training.epochs=3"), output_dir=tmp_path / "run", data=risk_data, resume=True,
                  write_report_files=False)
    assert [r["epoch"] for r in resumed.history] == [1, 2, 3]
