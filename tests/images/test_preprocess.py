"""rs2v preprocess: clip folders -> safetensors frame tensors + labels; the torch dataset over them."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from typer.testing import CliRunner

from fixtures.images_synthetic import traffic_frames, write_generated_clip
from roadscene2vec.cli.main import app
from roadscene2vec.errors import ConfigError, SourceFormatError
from roadscene2vec.images.preprocess import PreprocessConfig, frame_tensor, read_clip_tensors, read_manifest
from roadscene2vec.train.image_dataset import (
    ImageClipDataset,
    collate_image_clips,
    is_image_dataset,
    normalisation,
)

pytestmark = pytest.mark.torch


@pytest.fixture(scope="module")
def dataset_root(tmp_path_factory):
    root = tmp_path_factory.mktemp("images")
    write_generated_clip(root, 1, traffic_frames(num_frames=6, seed=1, num_vehicles=3), risk_mean=4.0)
    write_generated_clip(root, 2, traffic_frames(num_frames=5, seed=2, num_vehicles=3), risk_mean=2.0)
    write_generated_clip(root, 3, traffic_frames(num_frames=4, seed=3, num_vehicles=3), risk_mean=None)
    write_generated_clip(root, 4, traffic_frames(num_frames=4, seed=4, num_vehicles=3), risk_mean=2.0, collision=None)
    return root


def test_frame_tensor_sizes_and_colour_orders():
    image = np.zeros((36, 64, 3), np.uint8)
    image[..., 0] = 10  # blue in BGR
    image[..., 2] = 200  # red
    rgb = frame_tensor(image, PreprocessConfig(width_px=32, height_px=18, color="rgb"))
    bgr = frame_tensor(image, PreprocessConfig(width_px=32, height_px=18, color="bgr"))
    gray = frame_tensor(image, PreprocessConfig(width_px=32, height_px=18, color="gray"))
    assert rgb.shape == (3, 18, 32) and rgb[0, 0, 0] == 200 and bgr[0, 0, 0] == 10
    assert gray.shape == (1, 18, 32) and 60 < gray[0, 0, 0] < 70  # 0.299 R + 0.114 B
    with pytest.raises(ConfigError, match="color"):
        PreprocessConfig(color="Greyscale")


def test_cli_writes_tensors_and_labels(dataset_root, tmp_path):
    out = tmp_path / "pre"
    result = CliRunner().invoke(app, ["preprocess", "--input", str(dataset_root), "--out", str(out), "--size", "32x18",
                                      "--color", "gray", "--frames-limit", "3"])
    assert result.exit_code == 0, result.output
    manifest = read_manifest(out)
    assert manifest["clips"] == ["1_highway", "2_highway", "3_highway", "4_highway"] and manifest["channels"] == 1
    tensors, labels = read_clip_tensors(out, "1_highway")
    # 6 frames, at most 3: step 2 -> positions 0, 2, 4
    assert tensors["frames"].shape == (3, 1, 18, 32) and tensors["frames"].dtype == np.uint8
    assert tensors["frame_index"].tolist() == [0, 2, 4] == labels["frame_index"]
    assert tensors["timestamp_s"] == pytest.approx([0.0, 0.2, 0.4])
    assert labels["risky"] is True and labels["risk_mean"] == 4.0
    assert is_image_dataset(out) and not is_image_dataset(dataset_root)
    bad = CliRunner().invoke(app, ["preprocess", "--input", str(dataset_root), "--out", str(out), "--size", "32"])
    assert bad.exit_code != 0


def test_dataset_labels_padding_and_normalisation(dataset_root, tmp_path):
    from roadscene2vec.detect.recipe import clip_folders
    from roadscene2vec.images.preprocess import preprocess_dataset

    out = tmp_path / "pre"
    preprocess_dataset(clip_folders(dataset_root), out, PreprocessConfig(width_px=32, height_px=18))
    risk = ImageClipDataset(out)
    assert [it.clip_id for it in risk.items] == ["1_highway", "2_highway", "4_highway"]
    assert risk.excluded == {"3_highway": "no usable label"}  # unrated
    assert [it.y_clip for it in risk.items] == [1, 0, 0]
    batch = collate_image_clips(risk.items[:2])
    assert batch.x.shape == (2, 6, 3, 18, 32) and batch.lengths.tolist() == [6, 5]
    assert batch.frame_clip.tolist() == [0] * 6 + [1] * 5 and batch.y_frame.tolist() == [1] * 6 + [0] * 5
    assert torch.all(batch.x[1, 5] == 0)  # padding
    mean, std = normalisation(3)
    raw = risk.items[0].frames[0].float() / 255
    assert torch.allclose(batch.x[0, 0], (raw - mean) / std)
    assert batch.edge_index is None and batch.num_clips == 2 and batch.num_graphs == 11
    unrated_safe = ImageClipDataset(out, unrated="safe")
    assert len(unrated_safe) == 4 and unrated_safe.items[2].y_clip == 0
    horizon = ImageClipDataset(out, task="collision", frame_label_mode="horizon")
    # collision known (no collision) for clips 1-3, unknown for clip 4
    assert [it.clip_id for it in horizon.items] == ["1_highway", "2_highway", "3_highway"]
    assert all(int(it.y_frame.sum()) == 0 for it in horizon.items)
    with pytest.raises(SourceFormatError):
        ImageClipDataset(dataset_root)


def test_crop_keeps_the_region_before_resizing():
    from roadscene2vec.images.preprocess import crop_image

    image = np.zeros((40, 80, 3), np.uint8)
    image[10:30, 20:60] = 255  # a white block in the middle, black elsewhere
    region = (0.25, 0.25, 0.75, 0.75)
    assert crop_image(image, region).shape == (20, 40, 3) and crop_image(image, region).min() == 255
    cropped = frame_tensor(image, PreprocessConfig(width_px=16, height_px=8, color="rgb", crop=region))
    assert cropped.shape == (3, 8, 16) and cropped.min() == 255
    assert frame_tensor(image, PreprocessConfig(width_px=16, height_px=8, color="rgb")).min() == 0
    assert crop_image(image, (0.0, 0.0, 0.001, 0.001)).shape == (1, 1, 3)  # at least one pixel
    for bad in [(0.5, 0.0, 0.4, 1.0), (0.0, 0.0, 1.2, 1.0), (0.0, 0.0, 1.0), ("a", 0, 1, 1)]:
        with pytest.raises(ConfigError, match="crop"):
            PreprocessConfig(crop=bad)  # type: ignore[arg-type]


def test_cli_crop_is_recorded_and_checked_by_checkpoints(dataset_root, tmp_path):
    from roadscene2vec.train.checkpoint import _tensor_remedy

    out = tmp_path / "road"
    result = CliRunner().invoke(app, ["preprocess", "-i", str(dataset_root), "-o", str(out), "--size", "16x8",
                                      "--crop", "0.25,0.35,0.75,0.75"])
    assert result.exit_code == 0, result.output
    assert read_manifest(out)["config"]["crop"] == [0.25, 0.35, 0.75, 0.75]
    spec = ImageClipDataset(out).feature_spec().to_json()
    assert spec["crop"] == [0.25, 0.35, 0.75, 0.75] and "--crop 0.25,0.35,0.75,0.75" in _tensor_remedy(spec)
    whole = tmp_path / "whole"
    assert CliRunner().invoke(app, ["preprocess", "-i", str(dataset_root), "-o", str(whole), "--size", "16x8"]).exit_code == 0
    assert "crop" not in read_manifest(whole)["config"] and "crop" not in ImageClipDataset(whole).feature_spec().to_json()
    bad = CliRunner().invoke(app, ["preprocess", "-i", str(dataset_root), "-o", str(tmp_path / "x"), "--crop", "0.5,0,0.2,1"])
    assert bad.exit_code == 2 and "--crop" in bad.output
