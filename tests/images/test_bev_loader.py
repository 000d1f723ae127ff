"""load_bev: the original bev.json, the generator's camera sidecar and the explicit camera mode."""

from __future__ import annotations

import json

import numpy as np
import pytest

from roadscene2vec.errors import SourceFormatError
from roadscene2vec.images.bev_camera import CameraBev
from roadscene2vec.images.bev_loader import GroundProjection, load_bev
from roadscene2vec.images.bev_original import OriginalBev
from roadscene2vec.render import CameraModel
from roadscene2vec.types import Actor, ActorKind

SHIPPED = {"width": 1280, "height": 720, "cropped_height": 396, "horizon_height": 720,
           "proj_ratio": 53, "xscale": 0.537, "yscale": 0.528}


def _write(tmp_path, name, data):
    path = tmp_path / name
    path.write_text(json.dumps(data))
    return path


def test_original_file_with_or_without_mode(tmp_path):
    a = load_bev(_write(tmp_path, "a.json", SHIPPED))
    b = load_bev(_write(tmp_path, "b.json", {**SHIPPED, "mode": "original"}))
    assert isinstance(a, OriginalBev) and a == b == OriginalBev(**SHIPPED)
    assert isinstance(a, GroundProjection)


def test_camera_sidecar_and_clip_folder_give_the_camera_homography(tmp_path):
    camera = CameraModel(pitch_rad=0.05)
    (tmp_path / "1_x" / "rs2v").mkdir(parents=True)
    _write(tmp_path / "1_x" / "rs2v", "camera.json", camera.to_json())
    bev = load_bev(tmp_path / "1_x")
    assert bev == CameraBev.from_camera_model(camera)
    ground = np.array([[20.0, 1.5], [45.0, -3.0]])
    ego = Actor("ego", ActorKind.CAR, (0.0, 0.0, 0.0), 0.0)
    pixels, _ = camera.project(ego, np.column_stack([ground, np.zeros(2)]))
    assert bev.ground_offset_m(pixels) == pytest.approx(ground, abs=1e-6)


def test_explicit_camera_mode(tmp_path):
    bev = load_bev(_write(tmp_path, "c.json", {"mode": "camera", "fx_px": 320.0, "cx_px": 319.5, "cy_px": 179.5,
                                               "mount_height_m": 1.4, "mount_forward_m": 0.8, "width_px": 640}))
    assert isinstance(bev, CameraBev) and bev.fy_px == 320.0 and bev.pitch_rad == 0.0


@pytest.mark.parametrize("data, message", [
    ({"mode": "camera", "fx_px": 320.0}, "missing keys"),
    ({"mode": "camera", "fx_px": 320.0, "cx_px": 1, "cy_px": 1, "mount_height_m": 1, "zoom": 2}, "unknown keys"),
    ({"mode": "camera", "fx_px": -1.0, "cx_px": 1, "cy_px": 1, "mount_height_m": 1}, "positive"),
    ({"mode": "fisheye"}, "mode"),
    ({**SHIPPED, "proj_ratio": 4}, "odd"),
    ([1, 2], "JSON object"),
])
def test_bad_files_name_the_problem(tmp_path, data, message):
    path = _write(tmp_path, "bad.json", data)
    with pytest.raises(SourceFormatError, match=message) as info:
        load_bev(path)
    assert str(path) in str(info.value)


def test_missing_file(tmp_path):
    with pytest.raises(SourceFormatError, match="cannot read"):
        load_bev(tmp_path / "none.json")
