"""Bird's-eye-view projections: the original's bev.json construction and the camera homography."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from roadscene2vec.errors import ConfigError, SourceFormatError
from roadscene2vec.images.bev_camera import CameraBev
from roadscene2vec.images.bev_original import OriginalBev

# The values the original ships for 1280x720 Honda images (behaviour §4.2).
SHIPPED = {"width": 1280, "height": 720, "cropped_height": 396, "horizon_height": 720,
           "proj_ratio": 53, "xscale": 0.537, "yscale": 0.528}


def test_original_destination_squeezes_bottom_edge_as_documented():
    bev = OriginalBev(**SHIPPED)
    dst = bev.destination_quad()
    assert dst[0].tolist() == [627, 1116] and dst[1].tolist() == [652, 1116]
    assert dst[2].tolist() == [0, 720] and dst[3].tolist() == [1280, 720]


def test_original_ego_position_matches_documented_feet():
    bev = OriginalBev(**SHIPPED)
    ego = bev.ego_feet()
    # bottom-centre pixel -> warped x = 627 + 25/2, y = 720 + 396 -> times the scales
    assert ego == pytest.approx([639.5 * 0.537, 1116 * 0.528], abs=1e-6)
    assert ego == pytest.approx([343.4, 589.2], abs=0.1)


def test_original_horizon_corners_are_fixed_points():
    bev = OriginalBev(**SHIPPED)
    feet = bev.pixels_to_feet(np.array([[0.0, 324.0], [1280.0, 324.0]]))
    assert feet == pytest.approx(np.array([[0.0, 720 * 0.528], [1280 * 0.537, 720 * 0.528]]), abs=1e-6)


def test_original_offsets_point_ahead_and_left():
    bev = OriginalBev(**SHIPPED)
    ahead_left = bev.ground_offset_m(np.array([[500.0, 500.0]]))[0]
    assert ahead_left[0] > 0 and ahead_left[1] > 0
    assert bev.ground_offset_m(np.array([[640.0, 720.0]]))[0] == pytest.approx([0.0, 0.0], abs=1e-9)


def test_original_bev_json_round_trip_and_errors(tmp_path):
    path = tmp_path / "bev.json"
    OriginalBev(**SHIPPED).save(path)
    assert OriginalBev.load(path) == OriginalBev(**SHIPPED)
    path.write_text(json.dumps({**SHIPPED, "proj_ratio": 52}))
    with pytest.raises(SourceFormatError, match="proj_ratio"):
        OriginalBev.load(path)
    path.write_text(json.dumps({k: v for k, v in SHIPPED.items() if k != "xscale"}))
    with pytest.raises(SourceFormatError, match="xscale"):
        OriginalBev.load(path)


def _camera(**overrides) -> CameraBev:
    values = {"fx_px": 320.0, "fy_px": 320.0, "cx_px": 320.0, "cy_px": 180.0,
              "mount_height_m": 1.5, "pitch_rad": 0.05, "mount_forward_m": 0.8}
    values.update(overrides)
    return CameraBev(**values)


def test_camera_known_ground_point_lands_on_expected_pixel():
    cam = _camera(pitch_rad=0.0, mount_forward_m=0.0)
    # 10 m ahead, 2 m left, camera 1.5 m high, no pitch: u = cx - f*2/10, v = cy + f*1.5/10
    pixel = cam.project_ground(np.array([[10.0, 2.0]]))[0]
    assert pixel == pytest.approx([320 - 320 * 0.2, 180 + 320 * 0.15])
    assert cam.horizon_row_px() == pytest.approx(180.0)


def test_camera_pitch_moves_horizon_up():
    cam = _camera(pitch_rad=0.1)
    assert cam.horizon_row_px() == pytest.approx(180 - 320 * math.tan(0.1))
    # a far point approaches the horizon row
    far = cam.project_ground(np.array([[1e6, 0.0]]))[0]
    assert far[1] == pytest.approx(cam.horizon_row_px(), abs=1e-2)


@given(st.floats(2.0, 80.0), st.floats(-15.0, 15.0), st.floats(-0.2, 0.3))
def test_camera_ground_round_trip(x_m, y_m, pitch):
    cam = _camera(pitch_rad=pitch)
    pixel = cam.project_ground(np.array([[x_m, y_m]]))
    if pixel[0, 1] <= cam.horizon_row_px() + 1e-6:
        return  # numerically at the horizon
    back = cam.ground_offset_m(pixel)[0]
    assert back == pytest.approx([x_m, y_m], rel=1e-6, abs=1e-6)


def test_camera_pixels_above_horizon_are_nan():
    cam = _camera()
    out = cam.ground_offset_m(np.array([[320.0, cam.horizon_row_px() - 5.0]]))
    assert np.isnan(out).all()


def test_camera_rejects_bad_values():
    with pytest.raises(ConfigError, match="mount_height_m"):
        _camera(mount_height_m=0.0)
    with pytest.raises(ConfigError, match="pitch_rad"):
        _camera(pitch_rad=2.0)
