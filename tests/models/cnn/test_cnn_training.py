"""ResNet-50 and CNN+LSTM through the project's trainer (fit, checkpoints, test metrics)."""

from __future__ import annotations

import numpy as np
import pytest

from fixtures.images_synthetic import traffic_frames, write_generated_clip

pytestmark = [pytest.mark.torch, pytest.mark.slow]


@pytest.fixture(scope="module")
def image_data(tmp_path_factory):
    from roadscene2vec.detect.recipe import clip_folders
    from roadscene2vec.images.preprocess import PreprocessConfig, preprocess_dataset

    root = tmp_path_factory.mktemp("clips")
    for k in range(4):
        write_generated_clip(root, k, traffic_frames(num_frames=3, seed=k, num_vehicles=2 + k),
                             risk_mean=4.0 if k % 2 else 2.0)
    out = root.parent / "pre"
    preprocess_dataset(clip_folders(root), out, PreprocessConfig(width_px=32, height_px=18))
    return out, None


@pytest.mark.parametrize("model, task", [("cnn_lstm", "sequence_classification"), ("resnet50", "collision_prediction")])
def test_baseline_trains_and_evaluates_with_the_trainer(image_data, tmp_path, model, task):
    import roadscene2vec.models.cnn  # noqa: F401  (registers the baselines)
    from roadscene2vec.train import TrainConfig
    from roadscene2vec.train.checkpoint import load_checkpoint
    from roadscene2vec.train.fit import fit
    from roadscene2vec.train.image_dataset import load_image_clip_data
    from roadscene2vec.train.split import Split

    root, _ = image_data
    per_frame = task != "sequence_classification"
    config = TrainConfig.model_validate({"task": task, "model": {"name": model}, "data": {"batch_size": 2},
                                         "training": {"epochs": 1}, "logging": {"tensorboard": False}})
    data = load_image_clip_data(root, config)
    everything = np.arange(len(data))
    result = fit(config, data=data, split=Split(everything, everything, everything), output_dir=tmp_path / "run")
    assert np.isfinite(result.test_predictions.loss)
    assert len(result.test_predictions.prob) == (12 if per_frame else 4)
    reloaded, meta = load_checkpoint(tmp_path / "run" / "best")
    assert type(reloaded).__name__ == ("CNNLSTM" if model == "cnn_lstm" else "ResNet50Baseline")
    assert meta.task == task
