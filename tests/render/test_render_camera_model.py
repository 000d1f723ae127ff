"""CameraModel: closed-form pinhole projection, ground homography, validation, JSON sidecar."""

from __future__ import annotations

import math

import numpy as np
import pytest

from roadscene2vec.errors import ValidationError
from roadscene2vec.render import CameraModel
from roadscene2vec.types import Actor, ActorKind


def _ego(x=10.0, y=5.0, heading=0.7):
    return Actor("ego", ActorKind.CAR, (x, y, 0.0), heading)


def test_intrinsics_from_field_of_view_and_default_principal_point():
    cam = CameraModel(width_px=640, height_px=360, hfov_deg=90.0)
    k = cam.intrinsics()
    assert k[0, 0] == pytest.approx(320.0) and k[1, 1] == pytest.approx(320.0)
    assert (k[0, 2], k[1, 2]) == (319.5, 179.5)  # pixel centres at integers
    assert CameraModel(focal_px=500.0, cx_px=300.0, cy_px=200.0).intrinsics()[0].tolist() == [500.0, 0.0, 300.0]


def test_known_point_lands_on_the_closed_form_pixel():
    cam = CameraModel(mount_height_m=1.5, mount_forward_m=0.8, mount_lateral_m=0.3, pitch_rad=0.1)
    ego = _ego()
    c, s = math.cos(ego.heading_rad), math.sin(ego.heading_rad)
    forward, left, z = 20.0, 2.0, 0.5  # relative to the camera, in the ego's axes
    cam_x = ego.position_m[0] + c * 0.8 - s * 0.3
    cam_y = ego.position_m[1] + s * 0.8 + c * 0.3
    point = np.array([[cam_x + c * forward - s * left, cam_y + s * forward + c * left, z]])
    pixels, depth = cam.project(ego, point)

    th, h, f = 0.1, 1.5 - z, cam.fx_px
    z_c = forward * math.cos(th) + h * math.sin(th)
    y_c = h * math.cos(th) - forward * math.sin(th)
    assert depth[0] == pytest.approx(z_c)
    assert pixels[0, 0] == pytest.approx(319.5 + f * (-left) / z_c)
    assert pixels[0, 1] == pytest.approx(179.5 + f * y_c / z_c)


def test_point_behind_the_camera_projects_to_nan():
    cam = CameraModel()
    pixels, depth = cam.project(_ego(0, 0, 0), np.array([[-5.0, 0.0, 1.0], [5.0, 0.0, 1.0]]))
    assert depth[0] < 0 and np.isnan(pixels[0]).all()
    assert np.isfinite(pixels[1]).all()


def test_horizon_row_moves_up_when_pitching_down():
    level, down = CameraModel(pitch_rad=0.0), CameraModel(pitch_rad=0.1)
    assert level.horizon_row_px == pytest.approx(179.5)
    assert down.horizon_row_px == pytest.approx(179.5 - 320.0 * math.tan(0.1))
    far = down.project(_ego(0, 0, 0), np.array([[1e7, 0.0, 0.0]]))[0]
    assert far[0, 1] == pytest.approx(down.horizon_row_px, abs=1e-3)


def test_ground_homography_round_trip_matches_projection():
    cam = CameraModel(mount_height_m=1.3, mount_forward_m=1.1, mount_lateral_m=-0.2, pitch_rad=0.07)
    ego = _ego(3.0, -4.0, -1.2)
    homography = cam.ground_homography()
    ground_ego = np.array([[6.0, 1.0], [15.0, -3.5], [40.0, 7.0], [3.0, 0.0]])
    c, s = math.cos(ego.heading_rad), math.sin(ego.heading_rad)
    world = np.column_stack([
        ego.position_m[0] + c * ground_ego[:, 0] - s * ground_ego[:, 1],
        ego.position_m[1] + s * ground_ego[:, 0] + c * ground_ego[:, 1],
        np.zeros(len(ground_ego)),
    ])
    pixels, _ = cam.project(ego, world)
    hom = np.column_stack([ground_ego, np.ones(len(ground_ego))]) @ homography.T
    assert hom[:, :2] / hom[:, 2:] == pytest.approx(pixels, abs=1e-9)
    back = np.column_stack([pixels, np.ones(len(pixels))]) @ np.linalg.inv(homography).T
    assert back[:, :2] / back[:, 2:] == pytest.approx(ground_ego, abs=1e-9)


def test_world_to_camera_is_rigid_and_puts_the_camera_at_the_origin():
    cam = CameraModel(mount_lateral_m=0.4, pitch_rad=-0.05)
    ego = _ego()
    transform = cam.world_to_camera(ego)
    rotation = transform[:3, :3]
    assert rotation @ rotation.T == pytest.approx(np.eye(3), abs=1e-12)
    assert np.linalg.det(rotation) == pytest.approx(1.0)
    centre = cam.position_world_m(ego)
    assert rotation @ centre + transform[:3, 3] == pytest.approx(np.zeros(3), abs=1e-12)


@pytest.mark.parametrize("field, value, match", [
    ("width_px", 0, "width_px"), ("height_px", 2.5, "height_px"), ("hfov_deg", 180.0, "hfov_deg"),
    ("focal_px", -1.0, "focal_px"), ("mount_height_m", 0.0, "mount_height_m"), ("pitch_rad", 2.0, "pitch_rad"),
    ("near_m", 0.0, "near_m"), ("far_m", 0.1, "far_m"), ("cx_px", float("nan"), "cx_px"),
])
def test_invalid_configuration_names_the_field(field, value, match):
    with pytest.raises(ValidationError, match=match):
        CameraModel(**{field: value})


def test_json_sidecar_round_trip():
    cam = CameraModel(width_px=800, height_px=450, focal_px=600.0, pitch_rad=0.05, mount_lateral_m=0.2)
    data = cam.to_json()
    assert data["image_size_px"] == [800, 450]
    assert data["intrinsics"] == cam.intrinsics().tolist()
    assert np.asarray(data["ego_to_camera"]) == pytest.approx(cam.ego_to_camera())
    assert CameraModel.from_json(data) == cam
    with pytest.raises(ValidationError, match="unknown config keys"):
        CameraModel.from_json({"config": {"zoom": 2}})
    with pytest.raises(ValidationError, match="config"):
        CameraModel.from_json({"intrinsics": []})
