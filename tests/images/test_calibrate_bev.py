"""BEV calibration from lane-line points recovers a usable original-style projection."""

from __future__ import annotations

import numpy as np
import pytest

from roadscene2vec.errors import ConfigError
from roadscene2vec.images.bev_camera import CameraBev
from roadscene2vec.images.calibrate import calibrate

FT = 0.3048


def _scene():
    cam = CameraBev(fx_px=640, fy_px=640, cx_px=640, cy_px=360, mount_height_m=1.5, pitch_rad=0.05)
    left = cam.project_ground(np.array([[8.0, 1.8], [40.0, 1.8]])).ravel()
    right = cam.project_ground(np.array([[8.0, -1.8], [40.0, -1.8]])).ravel()
    dash = cam.project_ground(np.array([[10.0 + 10 * FT, -1.8], [10.0, -1.8]])).ravel()
    return cam, tuple(left), tuple(right), tuple(dash)


def test_calibration_finds_horizon_and_parallel_lines():
    cam, left, right, dash = _scene()
    result = calibrate(1280, 720, left, right, dash, lane_width_ft=3.6 / FT)
    assert result.horizon_row_px == pytest.approx(cam.horizon_row_px(), abs=0.5)
    assert result.bev.cropped_height == round(720 - cam.horizon_row_px())
    assert result.parallel_error_deg < 1.0
    assert result.bev.proj_ratio % 2 == 1


def test_calibrated_projection_preserves_ground_distances():
    cam, left, right, dash = _scene()
    bev = calibrate(1280, 720, left, right, dash, lane_width_ft=3.6 / FT).bev
    truth = np.array([[20.0, 0.0], [40.0, 0.0], [20.0, 3.6]])
    est = bev.ground_offset_m(cam.project_ground(truth))
    along = est[1, 0] - est[0, 0]
    across = est[2, 1] - est[0, 1]
    assert along == pytest.approx(20.0, rel=0.1)
    assert across == pytest.approx(3.6, rel=0.1)


def test_calibration_rejects_bad_points():
    _, left, right, dash = _scene()
    with pytest.raises(ConfigError, match="left_line"):
        calibrate(1280, 720, (0, 0, 5000, 10), right, dash)
    with pytest.raises(ConfigError, match="parallel"):
        calibrate(1280, 720, (100, 700, 100, 400), (900, 700, 900, 400), dash)
