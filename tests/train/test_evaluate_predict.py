"""evaluate_checkpoint (same store and transfer) and predict (store and raw dataset)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from fixtures.store_synthetic import NODE_KINDS
from fixtures.train_synthetic import write_store
from roadscene2vec.store import FeatureSpec
from roadscene2vec.train.checkpoint import FeatureSpecMismatchError
from roadscene2vec.train.config import load_train_config
from roadscene2vec.train.evaluate import evaluate_checkpoint, transfer_table
from roadscene2vec.train.fit import fit
from roadscene2vec.train.predict import predict

FAST = ["model.hidden_dims=[16,16]", "model.lstm_input_dim=8", "model.lstm_hidden_dim=8",
        "training.learning_rate=5e-3", "data.batch_size=16", "logging.tensorboard=false"]


@pytest.fixture(scope="module")
def trained(tmp_path_factory, risk_store, risk_data):
    # unequal class weights: the loss evaluate reports must use the training run's weights
    cfg = load_train_config(None, [*FAST, "training.epochs=3", "data.class_weights=[0.7,1.6]"]).config
    return fit(cfg, output_dir=tmp_path_factory.mktemp("runs") / "risk", data=risk_data)


def test_evaluate_on_training_store_reproduces_test_metrics(trained, risk_store, tmp_path):
    report = evaluate_checkpoint(trained.best_checkpoint, risk_store, output_dir=tmp_path / "ev")
    assert report.same_store and report.part == "test"
    assert report.metrics["n"] == trained.test_metrics["n"]
    assert report.metrics["roc_auc"] == pytest.approx(trained.test_metrics["roc_auc"])
    # the loss too: both with the training run's class weights (side by side in transfer tables)
    assert trained.class_weights == pytest.approx([0.7, 1.6])
    assert report.metrics["loss"] == pytest.approx(trained.test_metrics["loss"], rel=1e-5)
    assert (tmp_path / "ev" / "roc.png").is_file() and (tmp_path / "ev" / "config.yaml").is_file()


def test_transfer_to_another_store_reports_side_by_side(trained, other_store, tmp_path):
    report = evaluate_checkpoint(trained.best_checkpoint, other_store, output_dir=tmp_path / "tr")
    assert not report.same_store and report.part == "all" and report.metrics["n"] == 60
    rows = {r["metric"]: r for r in report.transfer}
    assert rows["roc_auc"]["original"] == trained.test_metrics["roc_auc"]
    assert rows["roc_auc"]["transfer"] == report.metrics["roc_auc"]
    md = (tmp_path / "tr" / "report.md").read_text()
    assert "| metric | original | transfer | change |" in md
    saved = json.loads((tmp_path / "tr" / "metrics.json").read_text())
    assert saved["transfer"] and saved["same_store"] is False
    from roadscene2vec.errors import ConfigError

    with pytest.raises(ConfigError, match="not the store"):
        evaluate_checkpoint(trained.best_checkpoint, other_store, part="test")


def test_store_with_other_features_is_refused(trained, tmp_path):
    store = write_store(tmp_path / "kin", 10, spec=FeatureSpec.with_kinematics(NODE_KINDS))
    with pytest.raises(FeatureSpecMismatchError, match="kinematic columns"):
        evaluate_checkpoint(trained.best_checkpoint, store)
    with pytest.raises(FeatureSpecMismatchError):
        predict(trained.best_checkpoint, store)


def test_predict_on_store_matches_evaluation(trained, risk_store):
    predictions, notes = predict(trained.best_checkpoint, risk_store, batch_size=7)
    assert len(predictions) == 120 and not notes
    by_id = {p.clip_id: p.risk_prob for p in predictions}
    test = trained.test_predictions
    assert np.allclose([by_id[c] for c in test.clip_ids], test.prob, atol=1e-6)
    assert all(p.frame_prob is None for p in predictions)


def test_transfer_table_handles_missing_values():
    rows = transfer_table({"roc_auc": 0.9, "accuracy": 0.8}, {"roc_auc": None, "accuracy": 0.7, "mcc": 0.1})
    by = {r["metric"]: r for r in rows}
    assert by["accuracy"]["change"] == pytest.approx(-0.1)
    assert by["roc_auc"]["change"] is None and by["mcc"]["original"] is None
