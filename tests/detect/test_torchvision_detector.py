"""The torchvision detector: our safetensors+JSON files, torchvision .pth state dicts, training."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from fixtures.images_synthetic import render, traffic_frames
from roadscene2vec.detect.data import DetectorSample, _sample
from roadscene2vec.detect.detections import DETECTION_KINDS, ImageFrame
from roadscene2vec.detect.detectors import (
    DetectorOptions,
    InferenceOptions,
    ModelSpec,
    build_detector,
    build_model,
    load_detector,
    save_detector,
)
from roadscene2vec.detect.detectors.torchvision_detector import guess_arch
from roadscene2vec.detect.training import DetectorTrainConfig, learning_rate_at, train_detector
from roadscene2vec.errors import ConfigError, SourceFormatError
from roadscene2vec.render import CameraModel

pytestmark = pytest.mark.torch
TINY = CameraModel(width_px=160, height_px=96, hfov_deg=90)
NAMES = ("__background__", *DETECTION_KINDS)


@pytest.fixture(scope="module")
def tiny_samples():
    frames = [f for seed in range(2) for f in traffic_frames(num_frames=2, seed=seed, num_vehicles=5)]
    rendered = render(frames, TINY)
    return [_sample(image, boxes, DETECTION_KINDS, 3.0, 0.5) for image, boxes in rendered]


def tiny_config(**kw):
    values = dict(steps=10, batch_size=2, min_size_px=96, max_size_px=160, learning_rate=1e-3, warmup_steps=2,
                  anchor_sizes_px=(8, 16, 32, 64))
    values.update(kw)
    return DetectorTrainConfig(**values)


@pytest.mark.slow
def test_training_reduces_the_loss(tiny_samples):
    assert sum(len(s.labels) for s in tiny_samples) >= 8
    result = train_detector(tiny_samples, tiny_config(steps=10))
    losses = np.array(result.losses)
    assert len(losses) == 10 and np.isfinite(losses).all()
    assert losses[-3:].mean() < 0.7 * losses[:3].mean(), losses


def test_saved_detector_loads_and_gives_the_same_boxes(tmp_path, tiny_samples):
    torch.manual_seed(0)
    spec = tiny_config().model_spec()
    model = build_model(spec).eval()
    path = save_detector(model, spec, tmp_path / "det" / "detector.json", training={"losses": [1.0]})
    assert path.is_file() and path.with_suffix(".safetensors").is_file()
    options = InferenceOptions(score_threshold=0.0, batch_size=2, cross_kind_iou=None)
    loaded = load_detector(tmp_path / "det", options=options)
    assert loaded.spec == spec and loaded.name.startswith("rs2v:")
    images = [s.image for s in tiny_samples[:3]]
    with torch.inference_mode():
        direct = model([torch.from_numpy(np.ascontiguousarray(i[:, :, ::-1].transpose(2, 0, 1))).float() / 255
                        for i in images])
    batched = loaded.detect([ImageFrame(k, image=i) for k, i in enumerate(images)])
    single = load_detector(path, options=InferenceOptions(score_threshold=0.0, batch_size=1, cross_kind_iou=None)
                           ).detect_images(images)
    for out, b, s in zip(direct, batched, single, strict=True):
        keep = [NAMES[int(i)] for i in out["labels"]]
        assert len(b) == len(keep) == len(s)
        np.testing.assert_allclose(np.sort(b.scores), np.sort(out["scores"].numpy()), rtol=1e-4, atol=1e-5)
        np.testing.assert_allclose(b.scores, s.scores, rtol=1e-4, atol=1e-5)


def test_torchvision_state_dict_loads_with_coco_labels(tmp_path):
    spec = ModelSpec(arch="fasterrcnn_mobilenet_v3_large_320_fpn", class_names=("bg",) + ("x",) * 90,
                     anchor_sizes_px=None)
    model = build_model(spec)
    path = tmp_path / "fasterrcnn_mobilenet_v3_large_320_fpn-907ea3f9.pth"
    torch.save(model.state_dict(), path)
    assert guess_arch(path) == "fasterrcnn_mobilenet_v3_large_320_fpn"
    det = build_detector(str(path), DetectorOptions(score_threshold=0.3))
    assert det.name == "torchvision:fasterrcnn_mobilenet_v3_large_320_fpn"
    assert det.kinds[3] == "car" and det.kinds[1] == "pedestrian" and det.kinds[5] is None  # airplane
    (out,) = det.detect([ImageFrame(0, image=np.zeros((96, 160, 3), np.uint8))])
    assert out.image_size_px == (160, 96)
    wrapped = tmp_path / "fasterrcnn_mobilenet_v3_large_320_fpn_wrapped.pth"
    torch.save({"model": model.state_dict(), "epoch": 3}, wrapped)
    assert build_detector(str(wrapped)).spec.num_classes == 91


def test_foreign_files_are_refused(tmp_path):
    pickled = tmp_path / "fasterrcnn_resnet50_fpn_coco.pth"
    torch.save(torch.nn.Linear(2, 2), pickled)  # a whole pickled module: weights_only refuses it
    with pytest.raises(SourceFormatError, match="weights_only"):
        load_detector(pickled)
    unknown = tmp_path / "weights.pth"
    torch.save({}, unknown)
    with pytest.raises(ConfigError, match="architecture"):
        load_detector(unknown)
    other = tmp_path / "maskrcnn_resnet50_fpn_x.pth"
    torch.save({"roi_heads.box_predictor.cls_score.weight": torch.zeros(91, 4)}, other)
    with pytest.raises(SourceFormatError, match="do not fit"):
        load_detector(other)


def test_config_checks_and_schedule():
    with pytest.raises(ConfigError, match="steps"):
        DetectorTrainConfig(steps=0)
    with pytest.raises(ConfigError, match="arch"):
        ModelSpec(arch="yolo", class_names=NAMES)
    with pytest.raises(ConfigError, match="MobileNet"):
        ModelSpec(arch="fasterrcnn_resnet50_fpn", class_names=NAMES)
    config = DetectorTrainConfig(steps=100, warmup_steps=10, learning_rate=1.0)
    assert learning_rate_at(0, config) == pytest.approx(0.1)
    assert learning_rate_at(10, config) == pytest.approx(1.0)
    assert learning_rate_at(99, config) == pytest.approx(0.05, abs=0.01)
    with pytest.raises(ConfigError, match="not in class_names"):
        train_detector([DetectorSample(np.zeros((8, 8, 3), np.uint8), np.zeros((1, 4), np.float32), ("dog",))],
                       DetectorTrainConfig(steps=1))


def test_threshold_recommendation_is_used_unless_overridden(tmp_path):
    import json

    from roadscene2vec.detect.detections import Detections
    from roadscene2vec.detect.evaluation import best_threshold

    truth = [DetectorSample(np.zeros((20, 20, 3), np.uint8), np.array([[2, 2, 10, 10]], np.float32), ("car",))]
    found = [Detections(np.array([[2, 2, 10, 10], [12, 12, 18, 18]], np.float32), ("car", "car"), [0.95, 0.6],
                        (20, 20))]
    assert best_threshold(truth, found) == (0.7, 1.0)  # 0.7 drops the false positive (0.6)
    spec = tiny_config().model_spec()
    path = save_detector(build_model(spec), spec, tmp_path / "detector.json", training={"recommended_score_threshold": 0.8})
    assert build_detector(str(path)).options.score_threshold == 0.8
    assert build_detector(str(path), DetectorOptions(score_threshold=0.3)).options.score_threshold == 0.3
    data = json.loads(path.read_text())
    data["training"] = {}
    path.write_text(json.dumps(data))
    assert build_detector(str(path)).options.score_threshold == 0.5


class _FixedOutput(torch.nn.Module):
    """Returns the same raw detections for every image (as torchvision's detectors do: per class NMS only)."""

    def __init__(self, boxes, labels, scores):
        super().__init__()
        self.out = {"boxes": torch.tensor(boxes, dtype=torch.float32), "labels": torch.tensor(labels),
                    "scores": torch.tensor(scores)}

    def forward(self, images):
        return [dict(self.out) for _ in images]


def test_one_vehicle_detected_as_two_kinds_is_kept_once():
    from roadscene2vec.detect.detectors.torchvision_detector import TorchvisionDetector

    car, truck, bicycle, pedestrian = (NAMES.index(k) for k in ("car", "truck", "bicycle", "pedestrian"))
    boxes = [[10, 10, 60, 50], [12, 11, 61, 52],  # one vehicle: car 0.9 and truck 0.7
             [100, 10, 120, 40], [101, 8, 121, 40],  # a cyclist: bicycle and person, both real
             [70, 10, 90, 30]]  # another car
    model = _FixedOutput(boxes, [car, truck, bicycle, pedestrian, car], [0.9, 0.7, 0.8, 0.85, 0.6])
    spec = tiny_config().model_spec()
    image = np.zeros((96, 160, 3), dtype=np.uint8)
    merged = TorchvisionDetector(model, spec, [None, *NAMES[1:]], InferenceOptions(0.5), "t").detect_images([image])[0]
    assert sorted(merged.labels) == ["bicycle", "car", "car", "pedestrian"]
    assert 0.7 not in np.round(merged.scores, 3).tolist()
    kept_all = TorchvisionDetector(model, spec, [None, *NAMES[1:]], InferenceOptions(0.5, cross_kind_iou=None),
                                   "t").detect_images([image])[0]
    assert sorted(kept_all.labels) == ["bicycle", "car", "car", "pedestrian", "truck"]
    with pytest.raises(ConfigError, match="cross_kind_iou"):
        InferenceOptions(0.5, cross_kind_iou=0.0)
