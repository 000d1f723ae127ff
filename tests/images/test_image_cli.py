"""The image commands end to end on tiny generated data: calibrate-bev, fidelity, visualize, train-detector."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
from typer.testing import CliRunner

from fixtures.images_synthetic import LANE_M, straight_road, traffic_frames, write_generated_clip
from roadscene2vec.cli.main import app
from roadscene2vec.images.bev_camera import CameraBev
from roadscene2vec.images.bev_loader import load_bev
from roadscene2vec.images.bev_original import OriginalBev
from roadscene2vec.render import CameraModel, render_camera
from roadscene2vec.types import Actor, ActorKind, Frame

runner = CliRunner()
FT = 0.3048


def _run(*args):
    return runner.invoke(app, [str(a) for a in args], catch_exceptions=False)


def _text(result) -> str:
    """The output with Rich's boxes removed and whitespace collapsed (messages wrap in boxes)."""
    return " ".join(result.output.replace("│", " ").replace("╭", " ").replace("╰", " ").split())


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    root = tmp_path_factory.mktemp("generated")
    write_generated_clip(root, 1, traffic_frames(num_frames=3, seed=5, num_vehicles=5))
    write_generated_clip(root, 2, traffic_frames(num_frames=2, seed=6, num_vehicles=4))
    return root


def _segment(bev: CameraBev, a, b) -> str:
    return ",".join(f"{v:.2f}" for v in bev.project_ground(np.array([a, b])).ravel())


def test_calibrate_bev_writes_a_valid_file_and_a_preview(tmp_path):
    camera = CameraModel()
    ego = Actor("ego", ActorKind.CAR, (0.0, 0.0, 0.0), 0.0)
    image = tmp_path / "road.png"
    cv2.imwrite(str(image), render_camera(Frame(0, 0.0, ego), straight_road(), camera).image)
    bev = CameraBev.from_camera_model(camera)
    half = LANE_M / 2
    out, preview = tmp_path / "bev.json", tmp_path / "preview.png"
    result = _run("calibrate-bev", image, "--left", _segment(bev, (8, half), (40, half)),
                  "--right", _segment(bev, (8, -half), (40, -half)),
                  "--dash", _segment(bev, (10 + 10 * FT, -half), (10, -half)),
                  "--lane-width-ft", LANE_M / FT, "--out", out, "--preview", preview)
    assert result.exit_code == 0, result.output
    calibrated = load_bev(out)
    assert isinstance(calibrated, OriginalBev) and calibrated.width == 640 and calibrated.height == 360
    # distances on the ground come out right
    pts = calibrated.ground_offset_m(bev.project_ground(np.array([[15.0, 0.0], [30.0, 0.0], [15.0, 3.66]])))
    assert pts[1, 0] - pts[0, 0] == pytest.approx(15.0, rel=0.1)
    assert pts[2, 1] - pts[0, 1] == pytest.approx(3.66, rel=0.1)
    assert cv2.imread(str(preview)).shape == (360, 1286, 3)


def test_calibrate_bev_without_points_or_display_says_what_to_pass(tmp_path, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    image = tmp_path / "x.png"
    cv2.imwrite(str(image), np.zeros((36, 64, 3), np.uint8))
    result = _run("calibrate-bev", image)
    assert result.exit_code == 2 and "--left, --right and --dash" in _text(result)
    partial = runner.invoke(app, ["calibrate-bev", str(image), "--left", "1,2,3,4"])
    assert partial.exit_code != 0 and "missing --right, --dash" in _text(partial)
    bad = runner.invoke(app, ["calibrate-bev", str(image), "--left", "1,2,3"])
    assert bad.exit_code != 0 and "x1,y1,x2,y2" in _text(bad)


def test_fidelity_prints_its_tables_and_writes_json(dataset, tmp_path):
    out = tmp_path / "fidelity.json"
    result = _run("fidelity", "--input", dataset, "--detector", "oracle", "--json", out)
    assert result.exit_code == 0, result.output
    for title in ("nodes", "relation edges", "position error"):
        assert title in result.output
    report = json.loads(out.read_text())["reports"][0]
    assert report["detector"] == "oracle" and report["frames"] == 5
    assert report["nodes"]["all"]["recall"] == 1.0 and report["edges"]["all"]["f1"] > 0.95


def test_visualize_writes_pictures_and_an_animation(dataset, tmp_path):
    folder = dataset / "1_highway"
    result = _run("visualize", folder, "--detector", "oracle", "--out", tmp_path / "pics", "--gif", tmp_path / "clip.gif")
    assert result.exit_code == 0, result.output
    pictures = sorted((tmp_path / "pics").glob("*.png"))
    assert [p.name for p in pictures] == ["00000000.png", "00000001.png", "00000002.png"]
    picture = cv2.imread(str(pictures[0]))
    assert picture.shape == (724, 1284, 3) and picture.std() > 20
    from PIL import Image

    with Image.open(tmp_path / "clip.gif") as gif:
        assert gif.n_frames == 3


@pytest.mark.slow
def test_train_detector_cli(tmp_path):
    out = tmp_path / "det"
    result = _run("train-detector", "--examples", 5, "--val-fraction", 0.2, "--steps", 2, "--batch-size", 2,
                  "--out", out, "--checkpoint-every", 1)
    assert result.exit_code == 0, result.output
    meta = json.loads((out / "detector.json").read_text())
    assert meta["format"] == "roadscene2vec.detector" and len(meta["training"]["losses"]) == 2
    assert meta["training"]["held_out_images"] == 1 and "all" in meta["training"]["held_out"]
    assert (out / "detector.safetensors").is_file()
    again = _run("train-detector", "--examples", 3, "--val-fraction", 0.0, "--steps", 1, "--batch-size", 1,
                 "--out", tmp_path / "again", "--init", out / "detector.json")
    assert again.exit_code == 0, again.output
    assert json.loads((tmp_path / "again" / "detector.json").read_text())["training"]["init"].endswith("detector.json")
    empty = _run("train-detector", "--out", tmp_path / "none")
    assert empty.exit_code == 2 and "no training data" in _text(empty)


@pytest.mark.slow
def test_a_trained_detector_runs_through_fidelity_visualize_and_extract(dataset, tmp_path):
    # The wiring with a learned detector (a few steps: its boxes are poor, the commands must not care).
    det = tmp_path / "det"
    trained = _run("train-detector", "--examples", 4, "--val-fraction", 0.25, "--steps", 3, "--batch-size", 2,
                   "--out", det)
    assert trained.exit_code == 0, trained.output
    out = tmp_path / "fidelity.json"
    result = _run("fidelity", "--input", dataset, "--detector", "oracle", "--detector", det, "--json", out)
    assert result.exit_code == 0, result.output
    reports = json.loads(out.read_text())["reports"]
    assert [r["detector"] for r in reports] == ["oracle", "det"] and reports[1]["frames"] == 5
    assert reports[1]["nodes"]["all"]["count"] == reports[0]["nodes"]["all"]["count"]  # same reference graphs
    pictures = _run("visualize", dataset / "2_highway", "--detector", det, "--out", tmp_path / "pics")
    assert pictures.exit_code == 0, pictures.output
    assert len(list((tmp_path / "pics").glob("*.png"))) == 2
    store = tmp_path / "store"
    extracted = _run("extract", "--input", dataset, "--output", store, "--source", "images", "--detector", det)
    assert extracted.exit_code == 0, extracted.output
    manifest = json.loads((store / "manifest.json").read_text())
    (source,) = manifest["sources"]
    assert source["kind"] == "images" and source["detector"] == str(det.resolve())
    from roadscene2vec.store import SceneGraphStore

    assert sorted(SceneGraphStore(store).clip_ids) == ["1_highway", "2_highway"]
