"""The image baselines (ResNet-50, CNN+LSTM) through ``rs2v train`` / ``evaluate`` / ``predict``.

Tiny datasets from :mod:`image_synthetic` (bright frames = risky clips that collide at their last
frame, dark frames = safe), preprocessed with ``rs2v preprocess`` at 32×32.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch
from typer.testing import CliRunner

from fixtures.image_synthetic import preprocess, write_clips
from fixtures.train_synthetic import write_store
from roadscene2vec.cli.main import app

pytestmark = pytest.mark.torch

runner = CliRunner()
CONFIGS = Path(__file__).parents[2] / "configs"
QUIET = ["logging.tensorboard=false", "logging.csv=false"]


@pytest.fixture(scope="module")
def datasets(tmp_path_factory):
    """Preprocessed datasets: ``train`` (12 clips), ``other`` (6 new clips), ``gray`` and ``narrow`` (16×32)."""
    root = tmp_path_factory.mktemp("image-baselines")
    write_clips(root / "clips", 12, seed=0)
    write_clips(root / "other-clips", 6, seed=5)
    return {
        "train": preprocess(root / "clips", root / "pre", "--size", "32x32"),
        "other": preprocess(root / "other-clips", root / "pre-other", "--size", "32x32"),
        "gray": preprocess(root / "clips", root / "pre-gray", "--size", "32x32", "--color", "gray"),
        "narrow": preprocess(root / "clips", root / "pre-narrow", "--size", "16x32"),
    }


def _train(store: Path, config: str, out: Path, *overrides: str, resume: bool = False) -> dict:
    args = ["train", "--store", str(store), "--config", str(CONFIGS / config), "--out", str(out), "--json",
            *QUIET, *overrides]
    result = runner.invoke(app, args + (["--resume"] if resume else []))
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)


def _evaluate(run: Path, store: Path, *extra: str) -> dict:
    result = runner.invoke(app, ["evaluate", "--checkpoint", str(run), "--store", str(store), "--json", *extra])
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)


def _assert_safe_checkpoint(run: Path) -> dict:
    best = run / "best"
    assert (best / "model.safetensors").is_file() and (best / "checkpoint.json").is_file()
    assert (run / "report" / "report.md").is_file() and (run / "report" / "metrics.json").is_file()
    pickled = [p for p in run.rglob("*") if p.suffix in (".pt", ".pth", ".ckpt", ".pkl", ".pickle")]
    assert not pickled
    return json.loads((best / "checkpoint.json").read_text())


@pytest.fixture(scope="module")
def cnn_lstm_run(datasets, tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "cnn-lstm"
    summary = _train(datasets["train"], "train-risk-cnn-lstm.yaml", out, "training.epochs=1")
    return out, summary


def test_collate_normalises_with_imagenet_statistics(datasets):
    from roadscene2vec.train.image_dataset import ImageClipDataset

    dataset = ImageClipDataset(datasets["train"])
    batch = dataset.collate(dataset.items[:2])
    raw = dataset.items[1].frames[2].float() / 255.0  # [3, 32, 32]
    for c, (mean, std) in enumerate(zip((0.485, 0.456, 0.406), (0.229, 0.224, 0.225), strict=True)):
        assert torch.allclose(batch.x[1, 2, c], (raw[c] - mean) / std, atol=1e-6)
    # dark (safe) frames are well below the ImageNet mean, bright (risky) ones above it
    assert float(batch.x[0].mean()) < -0.5 < 0.5 < float(batch.x[1].mean())


@pytest.mark.slow
def test_cnn_lstm_risk_trains_evaluates_and_resumes(cnn_lstm_run, datasets):
    out, summary = cnn_lstm_run
    meta = _assert_safe_checkpoint(out)
    assert meta["model_name"] == "cnn_lstm" and meta["model_kwargs"]["num_node_features"] == 3
    assert meta["feature_spec"] == {"kind": "image-tensors", "channels": 3, "height_px": 32, "width_px": 32,
                                    "color": "rgb", "normalisation": "imagenet"}
    assert meta["split"]["store"] == str(datasets["train"].resolve())
    assert summary["epochs_run"] == 1 and set(summary["metrics"]) == {"validation", "test"}

    same = _evaluate(out, datasets["train"])
    assert same["part"] == "test" and same["same_store"] is True
    assert same["metrics"]["n"] == len(meta["split"]["test"])
    other = _evaluate(out, datasets["other"])
    assert other["part"] == "all" and other["same_store"] is False and other["metrics"]["n"] == 6
    assert {row["metric"] for row in other["transfer"]} >= {"roc_auc", "accuracy"}

    resumed = _train(datasets["train"], "train-risk-cnn-lstm.yaml", out, "training.epochs=2", resume=True)
    assert resumed["epochs_run"] == 2
    state = json.loads((out / "last" / "state.json").read_text())
    assert state["loop"]["epoch"] == 2 and [h["epoch"] for h in state["loop"]["history"]] == [1, 2]


@pytest.mark.slow
def test_resnet50_risk_trains_and_evaluates(datasets, tmp_path):
    out = tmp_path / "resnet50"
    summary = _train(datasets["train"], "train-risk-resnet50.yaml", out, "training.epochs=1",
                     "model.lstm_input_dim=32", "model.lstm_hidden_dim=16")
    meta = _assert_safe_checkpoint(out)
    assert meta["model_name"] == "resnet50" and meta["task"] == "sequence_classification"
    assert np.isfinite(summary["metrics"]["test"]["loss"])
    assert _evaluate(out, datasets["train"])["part"] == "test"
    assert _evaluate(out, datasets["other"], "--part", "all")["metrics"]["n"] == 6


@pytest.mark.slow
def test_cnn_lstm_collision_is_per_frame_and_causal(datasets, tmp_path):
    from roadscene2vec.train.checkpoint import load_checkpoint
    from roadscene2vec.train.image_dataset import ImageClipDataset

    out = tmp_path / "collision"
    summary = _train(datasets["train"], "train-collision-cnn-lstm.yaml", out, "training.epochs=1",
                     "data.horizon_s=0.15")
    meta = _assert_safe_checkpoint(out)
    assert meta["model_kwargs"]["temporal"] == "lstm_seq"
    test = summary["metrics"]["test"]
    assert test["n"] == 4 * len(meta["split"]["test"])  # one target per frame
    report = _evaluate(out, datasets["other"])
    assert report["metrics"]["n"] == 24 and report["metrics"]["lead_time"]["n_collision_clips"] == 3

    # frame t's logits depend on frames 0..t only (the original ran every frame alone)
    model, _ = load_checkpoint(out / "best")
    dataset = ImageClipDataset(datasets["other"], task="collision", frame_label_mode="horizon", horizon_s=0.15)
    batch = dataset.collate(dataset.items[:2])
    with torch.no_grad():
        before = model(batch.x, lengths=batch.lengths).logits
        changed = batch.x.clone()
        changed[0, 2:] = torch.randn_like(changed[0, 2:]) * 2.0
        after = model(changed, lengths=batch.lengths).logits
        lonely = model(batch.x[:, 3:4].contiguous(), lengths=torch.ones(2, dtype=torch.long)).logits
    assert torch.allclose(before[:2], after[:2], atol=1e-6)  # frames 0, 1 of clip 0
    assert not torch.allclose(before[2:4], after[2:4])  # frames 2, 3 of clip 0
    assert torch.allclose(before[4:], after[4:], atol=1e-6)  # clip 1 untouched
    assert not torch.allclose(before[3], lonely[0], atol=1e-4)  # frame 3 sees its past

    predicted = runner.invoke(app, ["predict", "--checkpoint", str(out), "--input", str(datasets["other"]), "--json"])
    assert predicted.exit_code == 0, predicted.output
    lines = [json.loads(line) for line in predicted.stdout.splitlines()]
    assert [p["clip_id"] for p in lines] == [f"{k}_synthetic" for k in range(6)]
    assert all(p["frame_index"] == [0, 1, 2, 3] and len(p["frame_prob"]) == 4 for p in lines)


@pytest.mark.slow
def test_grayscale_frames_train_and_predict(datasets, tmp_path):
    out = tmp_path / "gray"
    _train(datasets["gray"], "train-risk-cnn-lstm.yaml", out, "training.epochs=1")
    meta = _assert_safe_checkpoint(out)
    assert meta["model_kwargs"]["num_node_features"] == 1 and meta["feature_spec"]["channels"] == 1
    predicted = runner.invoke(app, ["predict", "--checkpoint", str(out), "--input", str(datasets["gray"]), "--json"])
    assert predicted.exit_code == 0, predicted.output
    probs = [json.loads(line)["risk_prob"] for line in predicted.stdout.splitlines()]
    assert len(probs) == 12 and all(0.0 <= p <= 1.0 for p in probs)


@pytest.mark.slow
def test_mismatched_data_is_refused(cnn_lstm_run, datasets, tmp_path):
    out, _ = cnn_lstm_run
    gray = runner.invoke(app, ["evaluate", "--checkpoint", str(out), "--store", str(datasets["gray"])])
    assert gray.exit_code == 1
    assert "channels: expected 3, found 1" in gray.stderr and "--size 32x32 --color rgb" in gray.stderr
    narrow = runner.invoke(app, ["evaluate", "--checkpoint", str(out), "--store", str(datasets["narrow"])])
    assert narrow.exit_code == 1 and "width_px: expected 32, found 16" in narrow.stderr
    wrong_part = runner.invoke(app, ["evaluate", "--checkpoint", str(out), "--store", str(datasets["other"]),
                                     "--part", "test"])
    assert wrong_part.exit_code == 1 and "not the store this checkpoint was trained on" in wrong_part.stderr

    graphs = write_store(tmp_path / "graphs", 12, seed=0)
    on_graphs = runner.invoke(app, ["evaluate", "--checkpoint", str(out), "--store", str(graphs)])
    assert on_graphs.exit_code == 1
    assert "trained on image-tensors and cannot read scene-graphs" in on_graphs.stderr
    assert "rs2v preprocess" in on_graphs.stderr
    predict_graphs = runner.invoke(app, ["predict", "--checkpoint", str(out), "--input", str(graphs)])
    assert predict_graphs.exit_code == 1 and "not scene graphs" in predict_graphs.stderr

    image_model = runner.invoke(app, ["train", "--store", str(graphs), "--config",
                                      str(CONFIGS / "train-risk-cnn-lstm.yaml"), "--out", str(tmp_path / "a")])
    assert image_model.exit_code == 1 and "'cnn_lstm' reads image-tensors" in image_model.stderr
    graph_model = runner.invoke(app, ["train", "--store", str(datasets["train"]), "--config",
                                      str(CONFIGS / "train-risk.yaml"), "--out", str(tmp_path / "b")])
    assert graph_model.exit_code == 1 and "'mrgcn' reads scene-graphs" in graph_model.stderr


def test_graph_checkpoint_refuses_image_data(datasets):
    from fixtures.store_synthetic import NODE_KINDS, RELATIONS
    from roadscene2vec.store import FeatureSpec
    from roadscene2vec.train.checkpoint import CheckpointMeta, FeatureSpecMismatchError, check_compatible
    from roadscene2vec.train.image_dataset import ImageClipDataset

    graph_meta = CheckpointMeta(model_name="mrgcn", model_kwargs={}, task="sequence_classification",
                                feature_spec=FeatureSpec.one_hot(NODE_KINDS).to_json(), relations=list(RELATIONS))
    image_spec = ImageClipDataset(datasets["narrow"]).feature_spec()
    with pytest.raises(FeatureSpecMismatchError, match="trained on scene-graphs and cannot read image-tensors"):
        check_compatible(graph_meta, image_spec, (), store="pre")
    check_compatible(graph_meta, FeatureSpec.one_hot(NODE_KINDS), RELATIONS)  # graphs still pass
    with pytest.raises(FeatureSpecMismatchError, match="relations"):  # and keep their own check
        check_compatible(graph_meta, FeatureSpec.one_hot(NODE_KINDS), RELATIONS[:-1])


@pytest.mark.slow
def test_cnn_lstm_learns_bright_versus_dark_clips(tmp_path):
    clips = tmp_path / "clips"
    write_clips(clips, 24, seed=11)
    write_clips(tmp_path / "held-out", 10, seed=12)
    data = preprocess(clips, tmp_path / "pre", "--size", "32x32")
    held_out = preprocess(tmp_path / "held-out", tmp_path / "pre-held-out", "--size", "32x32")
    out = tmp_path / "run"
    summary = _train(data, "train-risk-cnn-lstm.yaml", out, "training.epochs=6", "data.val_fraction=0.25",
                     "data.test_fraction=0.25", "data.batch_size=4")
    history = json.loads((out / "last" / "state.json").read_text())["loop"]["history"]
    validation = summary["metrics"]["validation"]
    # learned, not lucky: the loss falls far below chance (ln 2 = 0.69) and its first epoch
    assert validation["loss"] < 0.4 and validation["loss"] < 0.6 * history[0]["val_loss"]
    assert validation["roc_auc"] >= 0.9 and validation["accuracy"] >= 0.9
    held = _evaluate(out, held_out)["metrics"]
    assert held["n"] == 10 and held["roc_auc"] >= 0.9 and held["accuracy"] >= 0.9


def test_frame_stride_is_refused_for_image_data(datasets, tmp_path):
    result = runner.invoke(app, ["train", "--store", str(datasets["train"]), "--config",
                                 str(CONFIGS / "train-risk-cnn-lstm.yaml"), "--out", str(tmp_path / "run"),
                                 *QUIET, "data.frame_stride=2"])
    assert result.exit_code != 0
    assert "data.frame_stride" in result.output and "found 2" in result.output
    assert not (tmp_path / "run" / "best").exists()
