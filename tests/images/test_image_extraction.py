"""Image extraction end to end: with the oracle detector it reproduces the ground-truth graphs."""

from __future__ import annotations

import numpy as np
import pytest

from fixtures.images_synthetic import render, traffic_frames, write_generated_clip
from roadscene2vec.detect.boxes_sidecar import parse_boxes
from roadscene2vec.detect.detections import ImageFrame
from roadscene2vec.detect.detectors import OracleDetector
from roadscene2vec.extract import GraphExtractor, load_extraction_config
from roadscene2vec.fidelity.report import FidelityFrame, FidelityReport, evaluate_frames
from roadscene2vec.images.bev_camera import CameraBev
from roadscene2vec.images.bev_loader import load_bev
from roadscene2vec.images.pipeline import ImageSource, read_image_clip, run_image_clip
from roadscene2vec.render import CameraModel


@pytest.fixture(scope="module")
def extractor():
    return GraphExtractor(load_extraction_config())


def _fidelity_items(frames, rendered):
    items = []
    for frame, (_, boxes) in zip(frames, rendered, strict=True):
        records = parse_boxes({"frames": {"0": [b.to_json() for b in boxes]}}, None)[0]
        dets = OracleDetector({0: records}, image_size_px=(640, 360)).detect([ImageFrame(0)])[0]
        items.append(FidelityFrame(frame, records, dets))
    return items


def test_oracle_extraction_reproduces_the_ground_truth_graphs(extractor):
    frames = traffic_frames(num_frames=3, seed=4, num_vehicles=7)
    items = _fidelity_items(frames, render(frames))
    bev = CameraBev.from_camera_model(CameraModel())
    report = evaluate_frames(items, bev, extractor, FidelityReport("oracle"))
    nodes = report.node_scores()["all"]
    edges = report.edge_scores()["all"]
    assert report.frames == 3 and nodes[2] >= 15
    assert nodes[0] == 1.0 and nodes[1] == 1.0
    assert edges[0] >= 0.95 and edges[1] >= 0.95, report.edge_scores()
    errors = [e for band in report.position_errors_m.values() for e in band]
    assert max(errors) < 0.5


def test_fidelity_counts_a_wrong_kind_and_a_false_positive(extractor):
    frames = traffic_frames(num_frames=1, seed=1, num_vehicles=3)
    items = _fidelity_items(frames, render(frames))
    d = items[0].detections
    labels = list(d.labels)
    labels[0] = "bus" if labels[0] != "bus" else "car"
    boxes = np.vstack([d.boxes_xyxy_px, [[5, 300, 40, 340]]])
    from roadscene2vec.detect.detections import Detections

    wrong = Detections(boxes, (*labels, "car"), np.ones(len(labels) + 1), d.image_size_px)
    report = evaluate_frames([type(items[0])(items[0].truth, items[0].boxes, wrong)],
                             CameraBev.from_camera_model(CameraModel()), extractor, FidelityReport("x"))
    scores = report.node_scores()["all"]
    assert scores[0] == pytest.approx((len(labels) - 1) / (len(labels) + 1))
    assert scores[1] == pytest.approx((len(labels) - 1) / len(labels))


def test_clip_folder_pipeline_and_store_reader(tmp_path, extractor):
    frames = traffic_frames(num_frames=3, seed=2, num_vehicles=4)
    folder = write_generated_clip(tmp_path, 1, frames)
    bev = load_bev(folder)
    assert isinstance(bev, CameraBev)
    result = run_image_clip(folder, OracleDetector(), bev, extractor)
    assert result.graphs is not None and result.graphs.num_frames == 3
    ids = set(result.graphs.node_ids)
    visible = {f"{a.kind.value}_{a.actor_id}" for a in frames[0].actors}
    assert ids & visible and "ego" in ids
    assert set(result.seconds) == {"detect", "project", "graphs"}
    clip = read_image_clip(folder, ImageSource("oracle"))
    assert clip.clip_id == "1_highway" and clip.num_frames == 3 and clip.labels.risk_mean == 4.0
    assert clip.frames[0].ego.position_m == (0.0, 0.0, 0.0)
    graphs = extractor.extract_clip(clip)
    assert graphs.num_frames == 3 and set(graphs.node_ids) == ids


def test_store_pipeline_extracts_image_clips(tmp_path):
    """What ``rs2v extract --source images`` runs: the store pipeline with the image reader."""
    from functools import partial

    from roadscene2vec.ingest import ExtractOptions, extract_dataset
    from roadscene2vec.store import SceneGraphStore

    root = tmp_path / "data"
    write_generated_clip(root, 1, traffic_frames(num_frames=2, seed=7, num_vehicles=3))
    write_generated_clip(root, 2, traffic_frames(num_frames=3, seed=8, num_vehicles=3))
    config = load_extraction_config()
    reader = partial(read_image_clip, source=ImageSource("oracle", frames_limit=config.frames_limit))
    report = extract_dataset(root, tmp_path / "store", config, ExtractOptions(), work_kwargs={"read_clip": reader})
    assert report.written == 2 and report.frames == 5 and not report.skipped
    assert SceneGraphStore(tmp_path / "store").manifest.counts()["clips"] == 2


def test_edge_scores_split_the_ego_edges_from_the_others():
    from roadscene2vec.fidelity.report import PAIR_GROUPS, FidelityReport

    report = FidelityReport("d")
    truth = {("car_1", "Near", "ego"), ("ego", "Visible", "car_2"), ("ego", "isIn", "lane+0"),
             ("car_1", "Near", "car_2"), ("car_2", "Visible", "car_3")}
    pred = {("car_1", "Near", "ego"), ("ego", "isIn", "lane+0"), ("car_1", "Near", "car_2"), ("car_3", "Near", "car_2")}
    report.add_edges(truth, pred)
    scores = report.edge_scores()
    own_lane, ego, others = (scores[g] for g in PAIR_GROUPS)
    assert own_lane == pytest.approx((1.0, 1.0, 1.0, 1))
    assert ego == pytest.approx((1.0, 0.5, 2 / 3, 2))  # 1 of 2 ego edges found, no false one
    assert others == pytest.approx((0.5, 0.5, 0.5, 2))
    assert scores["all"][3] == own_lane[3] + ego[3] + others[3] == 5
    assert set(report.to_json()["edges"]) >= set(PAIR_GROUPS)


def test_lane_accuracy_counts_the_absolute_ego_lane_and_the_lane_count():
    from roadscene2vec.fidelity.report import FidelityReport

    report = FidelityReport("d", frames=4)
    report.add_lanes(1, 1, 3, 3)  # right
    report.add_lanes(1, 0, 3, 3)  # one lane off (relative names would not show it)
    report.add_lanes(2, 2, 4, 3)  # right lane, one lane missed
    report.add_lanes(-1, -1, 0, 0)  # no lane in the reference: not a right ego lane
    lanes = report.to_json()["lanes"]
    assert lanes == {"ego_lane_from_left_accuracy": 0.5, "lane_count_accuracy": 0.75}
