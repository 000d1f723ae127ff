"""``summary.md``/``summary.json``/``results.csv`` from result records: the paper's table layout, mean ± std."""

from __future__ import annotations

import csv

import pytest
from experiment_helpers import store_config, write_yaml

from roadscene2vec.experiment.loader import load_experiment_config
from roadscene2vec.experiment.results import mean_std, write_summaries


def _result(model, dataset, split, auc, acc, kind="fit", **cell):
    metrics = {"test": {"roc_auc": auc, "accuracy": acc, "mcc": None, "confusion": [[1, 0], [0, 1]]},
               "validation": {"roc_auc": 0.5}}
    if kind == "transfer":
        metrics = {"original": {"roc_auc": auc, "accuracy": acc}, "transfer": {"roc_auc": auc - 0.1, "accuracy": acc - 0.2}}
    return {"run_id": f"risk/{dataset}/store/{model}/split-{split}", "kind": kind, "split": split, "seed": split,
            "cell": {"task": "risk", "dataset": dataset, "variant": "store", "model": model, **cell},
            "metrics": metrics, "durations_s": {"total": 2.0 + split}, "selection": {"best_epoch": 3}}


def test_tables_have_mean_and_std_in_the_papers_layout(tmp_path, stores):
    file = load_experiment_config(write_yaml(tmp_path / "e.yaml", store_config(stores)))
    results = [_result("mrgcn", "a", i, auc, 0.9) for i, auc in enumerate((0.9, 0.8))]
    results += [_result("mrgin", "a", 0, 0.7, 0.6), _result("mrgcn", "b", 0, 0.6, 0.5)]
    results += [_result("mrgcn", "a", i, 0.9, 0.9, kind="transfer", target_dataset="b", target_variant="store")
                for i in range(2)]
    failure = {"run_id": "risk/b/store/mrgin/split-0", "error": "ConfigError: boom"}
    summary = write_summaries(tmp_path, file, results, [failure], total=9)
    text = (tmp_path / "summary.md").read_text()
    assert "| Metric | Dataset | mrgcn | mrgin |" in text
    assert "| AUC | a | 0.8500 ± 0.0707 | 0.7000 ± 0.0000 (n=1) |" in text
    assert "| Accuracy | b | 0.5000 ± 0.0000 (n=1) | – |" in text
    assert "| MCC | a | – | – |" in text  # undefined everywhere
    assert "| risk | a/store → b/store | Accuracy | 0.9000 ± 0.0000 / 0.7000 ± 0.0000 |" in text
    assert "boom" in text and "Runs: 6 of 9 finished, 1 failed." in text
    stats = summary["tables"]["risk"]["rows"]["roc_auc"]["a"]["mrgcn"]
    assert stats == pytest.approx({"mean": 0.85, "std": 0.0707107, "n": 2})
    with open(tmp_path / "results.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 6 and {"test_roc_auc", "validation_roc_auc", "transfer_accuracy"} <= set(rows[0])


def test_mean_std_ignores_undefined_values():
    assert mean_std([float("nan"), 1.0]) == {"mean": 1.0, "std": 0.0, "n": 1}
    assert mean_std([]) == {"mean": None, "std": None, "n": 0}
