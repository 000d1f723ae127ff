"""Detections, the precomputed-JSON detector, the oracle and the detector factory."""

from __future__ import annotations

import json
import sys
import types

import numpy as np
import pytest

from roadscene2vec.detect.boxes_sidecar import parse_boxes, read_boxes
from roadscene2vec.detect.detections import Detections, ImageFrame, sort_and_filter
from roadscene2vec.detect.detectors import (
    DetectorOptions,
    OracleDetector,
    PrecomputedDetector,
    build_detector,
)
from roadscene2vec.errors import ConfigError, MissingExtraError, SourceFormatError, ValidationError


def test_detections_validate_shapes_and_labels():
    with pytest.raises(ValidationError, match="labels"):
        Detections(np.zeros((1, 4)), ("car", "bus"), np.ones(1), (10, 10))
    with pytest.raises(ValidationError, match="expected labels"):
        Detections(np.zeros((1, 4)), ("dog",), np.ones(1), (10, 10))
    with pytest.raises(ValidationError, match="x_max"):
        Detections(np.array([[5, 0, 1, 3]]), ("car",), np.ones(1), (10, 10))
    d = Detections(np.array([[0, 0, 4, 6], [2, 2, 8, 9]]), ("car", "bus"), [0.9, 0.4], (10, 10))
    assert d.bottom_centres_px().tolist() == [[2.0, 6.0], [5.0, 9.0]]
    assert d.select(np.array([False, True])).labels == ("bus",)


def test_sort_and_filter_drops_unmapped_and_low_scores_and_sorts():
    boxes = np.array([[0, 0, 1, 1], [0, 0, 2, 2], [0, 0, 3, 3], [0, 0, 4, 4]], dtype=float)
    d = sort_and_filter(boxes, ["car", None, "bus", "truck"], np.array([0.6, 0.99, 0.9, 0.2]), (8, 8), 0.5)
    assert d.labels == ("bus", "car")
    assert d.scores.tolist() == pytest.approx([0.9, 0.6])
    assert d.boxes_xyxy_px[0].tolist() == [0, 0, 3, 3]


def _coco(tmp_path, images, annotations, categories=None):
    path = tmp_path / "dets.json"
    path.write_text(json.dumps({
        "images": images, "annotations": annotations,
        "categories": categories or [{"id": 3, "name": "car"}, {"id": 1, "name": "person"}, {"id": 18, "name": "dog"}],
    }))
    return path


def test_precomputed_matches_frames_by_trailing_path(tmp_path):
    path = _coco(tmp_path, [
        {"id": 1, "file_name": "1_a/raw_images/00000001.jpg", "width": 640, "height": 360},
        {"id": 2, "file_name": "2_b/raw_images/00000001.jpg", "width": 640, "height": 360},
    ], [
        {"image_id": 1, "category_id": 3, "bbox": [10, 20, 30, 40], "score": 0.8},
        {"image_id": 1, "category_id": 18, "bbox": [0, 0, 5, 5], "score": 0.99},  # dog: dropped
        {"image_id": 2, "category_id": 1, "bbox": [1, 2, 3, 4]},  # no score: 1.0
    ])
    det = PrecomputedDetector(path, score_threshold=0.5)
    a, b = det.detect([ImageFrame(1, tmp_path / "data" / "1_a" / "raw_images" / "00000001.jpg"),
                       ImageFrame(1, tmp_path / "data" / "2_b" / "raw_images" / "00000001.jpg")])
    assert a.labels == ("car",) and a.boxes_xyxy_px[0].tolist() == [10, 20, 40, 60] and a.image_size_px == (640, 360)
    assert b.labels == ("pedestrian",) and b.scores.tolist() == [1.0]


def test_precomputed_refuses_ambiguous_or_missing_frames(tmp_path):
    path = _coco(tmp_path, [{"id": 1, "file_name": "00000001.jpg"}, {"id": 2, "file_name": "00000001.jpg"},
                            {"id": 3, "file_name": "a/00000002.jpg"}], [])
    det = PrecomputedDetector(path)
    with pytest.raises(SourceFormatError, match="several image entries"):
        det.detect([ImageFrame(1, tmp_path / "x" / "00000001.jpg")])
    with pytest.raises(SourceFormatError, match="no image entry"):
        det.detect([ImageFrame(2, tmp_path / "b" / "00000002.jpg")])


def test_precomputed_reports_bad_entries(tmp_path):
    bad = _coco(tmp_path, [{"id": 1, "file_name": "f.jpg"}], [{"image_id": 1, "category_id": 3, "bbox": [1, 2, 3]}])
    with pytest.raises(SourceFormatError, match=r"annotations\[0\].bbox"):
        PrecomputedDetector(bad)
    orphan = _coco(tmp_path, [{"id": 1, "file_name": "f.jpg"}], [{"image_id": 9, "category_id": 3, "bbox": [1, 2, 3, 4]}])
    with pytest.raises(SourceFormatError, match="image_id"):
        PrecomputedDetector(orphan)


def _box(actor, kind, xyxy, occ=0.0, trunc=0.0):
    return {"actor_id": actor, "kind": kind, "xyxy_px": list(xyxy), "occlusion": occ, "truncation": trunc,
            "distance_m": 10.0}


def test_boxes_sidecar_layouts_agree():
    boxes = [_box("v1", "car", (1, 2, 30, 40))]
    a = parse_boxes({"frames": {"3": boxes}, "camera": "x"}, None)
    b = parse_boxes({"3": boxes}, None)
    c = parse_boxes({"frames": [{"frame": 3, "boxes": boxes}]}, None)
    assert a == b == c and a[3][0].actor_id == "v1" and a[3][0].xyxy_px == (1, 2, 30, 40)
    with pytest.raises(SourceFormatError, match="xyxy_px"):
        parse_boxes({"frames": {"3": [{"kind": "car", "xyxy_px": [1, 2]}]}}, None)


def test_oracle_reads_the_sidecar_and_leaves_out_hidden_tiny_and_cut_boxes(tmp_path):
    clip = tmp_path / "1_x"
    (clip / "rs2v").mkdir(parents=True)
    (clip / "rs2v" / "boxes.json").write_text(json.dumps({"frames": {"0": [
        _box("v1", "car", (100, 100, 140, 130)),
        _box("v2", "car", (10, 10, 12, 12)),  # 2 px: too small
        _box("v3", "bus", (200, 100, 260, 150), occ=0.7),  # hidden
        _box("v4", "truck", (600, 100, 639, 200), trunc=0.95),  # almost all outside the image
        _box("tl", "traffic_light", (300, 50, 306, 70)),
    ]}}))
    (clip / "rs2v" / "camera.json").write_text(json.dumps({"image_size_px": [640, 360]}))
    (out,) = OracleDetector().detect([ImageFrame(0, clip_folder=clip)])
    assert out.ids == ("v1", "tl") and out.labels == ("car", "traffic_light")
    assert out.image_size_px == (640, 360) and out.scores.tolist() == [1.0, 1.0]
    with pytest.raises(SourceFormatError, match="no ground-truth boxes"):
        OracleDetector().detect([ImageFrame(5, clip_folder=clip)])
    assert read_boxes(tmp_path) is None


def test_factory_names(tmp_path):
    assert isinstance(build_detector("oracle"), OracleDetector)
    path = _coco(tmp_path, [{"id": 1, "file_name": "f.jpg"}], [])
    assert isinstance(build_detector(f"precomputed:{path}"), PrecomputedDetector)
    with pytest.raises(ConfigError, match="neither oracle"):
        build_detector(str(tmp_path / "nothing.json"))
    with pytest.raises(ConfigError, match="cannot be downloaded"):
        build_detector("torchvision:fasterrcnn_mobilenet_v3_large_320_fpn")


def test_yolo_needs_its_extra(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "ultralytics", None)  # import fails like an absent package
    with pytest.raises(MissingExtraError, match=r"roadscene2vec\[yolo\]"):
        build_detector(f"yolo:{tmp_path / 'm.onnx'}")


def test_yolo_refuses_pickled_model_files(monkeypatch, tmp_path):
    loaded = []
    monkeypatch.setitem(sys.modules, "ultralytics", types.SimpleNamespace(YOLO=loaded.append))
    model = tmp_path / "yolov8n.pt"
    model.write_bytes(b"x")
    with pytest.raises(SourceFormatError, match=r"ONNX.*pickles.*format=onnx"):
        build_detector(f"yolo:{model}")
    assert not loaded  # refused before ultralytics saw the file


def test_yolo_results_are_mapped(monkeypatch, tmp_path):
    class Boxes:
        xyxy = np.array([[1, 2, 10, 20], [5, 5, 9, 9], [0, 0, 3, 3]], dtype=np.float32)
        cls = np.array([2, 16, 9])  # car, dog, traffic light (contiguous COCO ids)
        conf = np.array([0.9, 0.95, 0.6])

    class Result:
        names = {2: "car", 16: "dog", 9: "traffic light"}
        boxes = Boxes()
        masks = None

    class FakeYolo:
        def __init__(self, path):
            self.path = path

        def predict(self, images, conf, device, verbose):
            assert all(i.dtype == np.uint8 for i in images) and conf == 0.5
            return [Result() for _ in images]

    monkeypatch.setitem(sys.modules, "ultralytics", types.SimpleNamespace(YOLO=FakeYolo))
    model = tmp_path / "m.onnx"
    model.write_bytes(b"x")
    det = build_detector(f"yolo:{model}", DetectorOptions(score_threshold=0.5))
    (out,) = det.detect([ImageFrame(0, image=np.zeros((30, 40, 3), np.uint8))])
    assert out.labels == ("car", "traffic_light") and out.image_size_px == (40, 30)
