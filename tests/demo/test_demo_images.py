"""The demo's image step: oracle image extraction vs ground truth, with one visualizer picture."""

from __future__ import annotations

import json
from pathlib import Path

import cv2

from fixtures.images_synthetic import traffic_frames, write_generated_clip
from roadscene2vec.demo.images import image_fidelity
from roadscene2vec.demo.report import _image_rows


def test_image_step_measures_the_oracle_path_and_draws_the_chosen_frame(tmp_path):
    data = tmp_path / "data"
    write_generated_clip(data, 1, traffic_frames(num_frames=4, seed=5, num_vehicles=5))
    write_generated_clip(data, 2, traffic_frames(num_frames=3, seed=6, num_vehicles=4))
    (data / "3_highway").mkdir()  # a clip without images is left out, not an error
    out = tmp_path / "images"
    figures = image_fidelity(data, ["1_highway", "2_highway", "3_highway"], out, every=1, picture_at=("2_highway", 1))
    assert figures["clips"] == 2 and figures["frames"] == 7
    assert figures["node_recall"] == 1.0 and figures["edge_f1"] > 0.95  # hand-built straight road: near exact
    saved = json.loads((out / "fidelity_oracle.json").read_text())
    assert saved["clips"] == ["1_highway", "2_highway"] and saved["edges"]["all"]["f1"] == figures["edge_f1"]
    picture = Path(figures["picture"])
    assert picture.name == "visualizer_2_highway_1.png"
    assert cv2.imread(str(picture)).shape == (724, 1284, 3)
    section = "\n".join(_image_rows(figures, tmp_path))
    assert "relation-edge F1" in section and "images/visualizer_2_highway_1.png" in section
    busiest = image_fidelity(data, ["1_highway", "2_highway"], tmp_path / "again", every=2)["picture"]
    assert Path(busiest).is_file() and Path(busiest).name.startswith("visualizer_")


def test_image_step_without_images_returns_nothing(tmp_path):
    (tmp_path / "data" / "1_highway").mkdir(parents=True)
    assert image_fidelity(tmp_path / "data", ["1_highway"], tmp_path / "out") == {}
