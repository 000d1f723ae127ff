"""End-to-end: ``rs2v train`` / ``evaluate`` / ``predict`` on small generated stores and a raw dataset."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from fixtures.train_synthetic import write_store
from roadscene2vec.cli.main import app

runner = CliRunner()
FAST = ["model.hidden_dims=[16,16]", "model.lstm_input_dim=8", "model.lstm_hidden_dim=8",
        "training.learning_rate=5e-3", "data.batch_size=16", "logging.tensorboard=false"]


@pytest.fixture(scope="module")
def stores(tmp_path_factory):
    root = tmp_path_factory.mktemp("cli")
    return write_store(root / "a", 80, seed=0), write_store(root / "b", 40, seed=5, sha="d" * 64)


@pytest.fixture(scope="module")
def run(stores, tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "risk"
    config = Path(__file__).parents[2] / "configs" / "train-risk.yaml"
    result = runner.invoke(app, ["train", "--store", str(stores[0]), "--config", str(config), "--out", str(out),
                                 "--json", *FAST, "training.epochs=2", f"data.transfer_store={stores[1]}"])
    assert result.exit_code == 0, result.output
    return out, json.loads(result.stdout)


def test_train_writes_run_and_prints_summary(run):
    out, summary = run
    assert summary["best_epoch"] in (1, 2) and "test" in summary["metrics"]
    assert summary["metrics"]["transfer"]["n"] == 40 and (out / "transfer" / "report.md").is_file()
    assert (out / "best" / "model.safetensors").is_file() and (out / "report" / "report.md").is_file()
    assert not list(out.rglob("*.ckpt")) and not list(out.rglob("*.pt"))  # no pickled checkpoints


def test_train_refuses_existing_run_and_bad_config(run, stores, tmp_path):
    out, _ = run
    again = runner.invoke(app, ["train", "--store", str(stores[0]), "--out", str(out)])
    assert again.exit_code == 2 and "--resume" in again.stderr
    bad = runner.invoke(app, ["train", "--store", str(stores[0]), "--out", str(tmp_path / "x"), "training.epochz=3"])
    assert bad.exit_code == 2 and "training.epochz" in bad.stderr and "epochs" in bad.stderr
    nostore = runner.invoke(app, ["train", "--out", str(tmp_path / "y")])
    assert nostore.exit_code == 2 and "--store" in nostore.stderr


def test_train_accepts_original_config_and_cross_validates(stores, tmp_path):
    original = tmp_path / "graph_learning_config.yaml"
    original.write_text(
        "model_configuration:\n  model: mrgcn\n  num_layers: 1\n  hidden_dim: 8\n  device: cuda\n"
        "  lstm_input_dim: 8\n  lstm_output_dim: 8\n"
        "training_configuration:\n  task_type: sequence_classification\n  n_fold: 2\n  epochs: 1\n"
        "  batch_size: 16\n  learning_rate: 0.005\nwandb_configuration:\n  entity: ''\n  project: ''\n"
    )
    result = runner.invoke(app, ["train", "--store", str(stores[0]), "--config", str(original),
                                 "--out", str(tmp_path / "cv"), "--json", "logging.tensorboard=false"])
    assert result.exit_code == 0, result.output
    assert "device" in result.stderr and "CPU" in result.stderr
    summary = json.loads(result.stdout)
    assert summary["metrics"]["pooled"]["n"] == 80 and len(summary["best_epochs"]) == 2


def test_evaluate_transfer_side_by_side(run, stores, tmp_path):
    out, summary = run
    result = runner.invoke(app, ["evaluate", "--checkpoint", str(out), "--store", str(stores[1]),
                                 "--out", str(tmp_path / "tr")])
    assert result.exit_code == 0, result.output
    assert "original (training test)" in result.stdout and "this store (all)" in result.stdout
    as_json = runner.invoke(app, ["evaluate", "--checkpoint", str(out / "best"), "--store", str(stores[0]), "--json"])
    payload = json.loads(as_json.stdout)
    assert payload["same_store"] and payload["part"] == "test"
    assert payload["metrics"]["roc_auc"] == pytest.approx(summary["metrics"]["test"]["roc_auc"])
    assert (tmp_path / "tr" / "confusion.png").is_file()


def test_evaluate_refuses_other_features(run, tmp_path):
    from fixtures.store_synthetic import NODE_KINDS
    from roadscene2vec.store import FeatureSpec

    store = write_store(tmp_path / "kin", 10, spec=FeatureSpec.with_kinematics(NODE_KINDS))
    result = runner.invoke(app, ["evaluate", "--checkpoint", str(run[0]), "--store", str(store)])
    assert result.exit_code == 1 and "kinematic columns" in result.stderr


def test_predict_on_store(run, stores, tmp_path):
    result = runner.invoke(app, ["predict", "--checkpoint", str(run[0]), "--input", str(stores[1]),
                                 "--out", str(tmp_path / "p.jsonl")])
    assert result.exit_code == 0, result.output
    lines = [json.loads(x) for x in (tmp_path / "p.jsonl").read_text().splitlines()]
    assert len(lines) == 40 and all(0 <= x["risk_prob"] <= 1 for x in lines)
    assert "P(risky)" in result.stdout


def _raw_dataset(root: Path) -> Path:
    from roadscene2vec.sources import write_clip
    from roadscene2vec.types import Actor, ActorKind, Clip, Frame, Labels

    for number in range(8):
        risky = number % 2 == 0
        frames = []
        for i in range(6):
            ego = Actor("ego", ActorKind.CAR, (2.0 * i, 0.0, 0.0), 0.0, (20.0, 0.0, 0.0))
            gap = (12.0 - 2.0 * i) if risky else 30.0
            car = Actor("7", ActorKind.CAR, (2.0 * i + gap, 0.0 if risky else 3.5, 0.0), 0.0, (15.0, 0.0, 0.0))
            frames.append(Frame(i, 0.1 * i, ego, (car,)))
        labels = Labels(4.0 if risky else 2.0, 1, collision=risky, collision_frame=5 if risky else None)
        write_clip(Clip(f"{number}_gen", tuple(frames), 0.1, labels), root)
    return root


def test_predict_extracts_raw_dataset_on_the_fly(tmp_path):
    """Train on a store extracted from a raw dataset, then predict on the raw dataset itself."""
    from roadscene2vec.extract import load_extraction_config
    from roadscene2vec.store import ExtractionInfo, FeatureSpec
    from roadscene2vec.train.checkpoint import CheckpointMeta
    from roadscene2vec.train.predict import extract_to_store

    dataset = _raw_dataset(tmp_path / "raw")
    config = load_extraction_config()
    stub = CheckpointMeta(model_name="mrgcn", model_kwargs={}, task="collision_prediction",
                          feature_spec=FeatureSpec.one_hot(config.node_kinds).to_json(), relations=list(config.relations),
                          extraction=ExtractionInfo.from_config(config).to_json())
    store, notes = extract_to_store(dataset, stub, tmp_path / "store")
    assert not notes
    out = tmp_path / "run"
    result = runner.invoke(app, ["train", "--store", str(store), "--out", str(out), *FAST, "training.epochs=1",
                                 "task=collision_prediction", "data.frame_labels=horizon", "data.horizon_s=0.2",
                                 "data.val_fraction=0.25", "data.test_fraction=0.25"])
    assert result.exit_code == 0, result.output
    raw = runner.invoke(app, ["predict", "--checkpoint", str(out), "--input", str(dataset), "--json"])
    stored = runner.invoke(app, ["predict", "--checkpoint", str(out), "--input", str(store), "--json"])
    assert raw.exit_code == 0, raw.output
    a = [json.loads(x) for x in raw.stdout.splitlines()]
    b = [json.loads(x) for x in stored.stdout.splitlines()]
    assert len(a) == 8 and [x["clip_id"] for x in a] == [x["clip_id"] for x in b]
    assert all(x["frame_prob"] == pytest.approx(y["frame_prob"], abs=1e-6) for x, y in zip(a, b, strict=True))


def test_on_the_fly_store_records_each_clips_folder(tmp_path):
    """Each clip of an on-the-fly store names its own folder (not the dataset root)."""
    from roadscene2vec.extract import load_extraction_config
    from roadscene2vec.store import ExtractionInfo, FeatureSpec, SceneGraphStore
    from roadscene2vec.train.checkpoint import CheckpointMeta
    from roadscene2vec.train.predict import extract_to_store

    dataset = _raw_dataset(tmp_path / "raw")
    (dataset / "3_gen" / "scene_raw").rename(dataset / "3_gen" / "moved")  # one bad clip
    config = load_extraction_config()
    meta = CheckpointMeta(model_name="mrgcn", model_kwargs={}, task="sequence_classification",
                          feature_spec=FeatureSpec.one_hot(config.node_kinds).to_json(), relations=list(config.relations),
                          extraction=ExtractionInfo.from_config(config).to_json())
    store, notes = extract_to_store(dataset, meta, tmp_path / "store", chunk_clips=3)
    assert len(notes) == 1 and notes[0].startswith("skipped 3_gen")
    opened = SceneGraphStore(store)
    assert opened.manifest.counts()["parts"] == 3  # 7 clips, 3 per part
    paths = {c: r.source_path for c, r in opened.records().items()}
    assert len(paths) == 7 and "3_gen" not in paths
    assert all(Path(p) == (dataset / c).resolve() for c, p in paths.items())
