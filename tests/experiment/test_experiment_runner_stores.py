"""``rs2v experiment`` end to end on two existing stores (no simulator): runs, transfer, outputs, resume."""

from __future__ import annotations

import csv
import json

import pytest
from experiment_helpers import store_config, write_yaml
from typer.testing import CliRunner

from roadscene2vec.cli.main import app

pytestmark = pytest.mark.torch


@pytest.fixture(scope="module")
def experiment(tmp_path_factory, stores):
    root = tmp_path_factory.mktemp("experiment")
    tree = store_config(stores, transfer=[{"train": "a/store", "test": "b/store"}])
    config = write_yaml(root / "exp.yaml", tree)
    out = root / "out"
    result = CliRunner().invoke(app, ["experiment", str(config), "--out", str(out)])
    assert result.exit_code == 0, result.output
    return config, out, result.output


def test_every_run_writes_its_result_and_the_tables(experiment):
    _, out, output = experiment
    results = sorted(out.glob("runs/**/result.json"))
    transfers = sorted(out.glob("transfer/**/result.json"))
    assert len(results) == 8 and len(transfers) == 4  # 2 datasets x 2 models x 2 splits; 2 models x 2 splits
    assert "12 run(s) done now, 0 reused, 0 failed, of 12" in output
    assert "done risk/a/store/mrgcn/split-0: test AUC" in output
    one = json.loads(results[0].read_text())
    assert one["status"] == "ok" and one["metrics"]["test"]["num_clips"] > 0
    assert {"train_config", "inputs", "versions", "seed", "selection", "durations_s", "split_sha256"} <= set(one)
    assert one["inputs"]["store_sha256"] and one["versions"]["torch"] and one["train_config"]["training"]["epochs"] == 3
    assert (results[0].parent / "best" / "model.safetensors").is_file()
    with open(out / "results.csv", newline="") as handle:
        assert len(list(csv.DictReader(handle))) == 12
    summary = (out / "summary.md").read_text()
    assert "| Metric | Dataset | mrgcn | mrgin |" in summary and " ± " in summary
    assert "| AUC | a |" in summary and "| AUC | b |" in summary and "a/store → b/store" in summary
    assert json.loads((out / "summary.json").read_text())["status"]["done"] == 12
    assert (out / "plots" / "bars-risk.png").stat().st_size > 0
    assert len(list((out / "plots" / "roc").glob("*.png"))) == 4 + 2


def test_splits_are_shared_by_the_models_and_carved_from_training(experiment):
    _, out, _ = experiment
    for split in (0, 1):
        parts = [json.loads((out / "runs" / "risk" / "a" / "store" / m / f"split-{split}" / "split.json").read_text())
                 for m in ("mrgcn", "mrgin")]
        assert parts[0] == parts[1]
        assert not set(parts[0]["val"]) & set(parts[0]["test"]) and not set(parts[0]["train"]) & set(parts[0]["val"])
        assert len(parts[0]["test"]) == 18  # 30 % of 60
    saved = json.loads((out / "splits" / "a" / "risky.json").read_text())
    assert [s["test"] for s in saved["splits"]] != [saved["splits"][0]["test"]] * 2  # split i uses seed + i
    transfer = json.loads(next(out.glob("transfer/risk/mrgcn/**/split-0/result.json")).read_text())
    source = json.loads((out / "runs/risk/a/store/mrgcn/split-0/result.json").read_text())
    assert transfer["metrics"]["original"] == source["metrics"]["test"]
    assert transfer["metrics"]["transfer"]["num_clips"] == 40  # all of b


def test_rerun_repeats_nothing(experiment):
    config, out, _ = experiment
    before = {p: p.stat().st_mtime_ns for p in out.glob("**/result.json")}
    result = CliRunner().invoke(app, ["experiment", str(config), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "0 run(s) done now, 12 reused" in result.output
    assert {p: p.stat().st_mtime_ns for p in out.glob("**/result.json")} == before
