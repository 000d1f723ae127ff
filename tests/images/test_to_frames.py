"""Detections -> frames: footprint fitting, ranging of lights and signs, and the frame contents."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from roadscene2vec.detect.detections import Detections
from roadscene2vec.images.bev_camera import CameraBev
from roadscene2vec.images.bev_original import OriginalBev
from roadscene2vec.images.to_frames import (
    ToFramesConfig,
    detections_to_frame,
    footprint_centres,
    place_detections,
    range_by_height,
)
from roadscene2vec.render import CameraModel
from roadscene2vec.types import Actor, ActorKind, LightState

CAMERA = CameraModel()
BEV = CameraBev.from_camera_model(CAMERA)
EGO = Actor("ego", ActorKind.CAR, (0.0, 0.0, 0.0), 0.0)


def box_of(x, y, length, width, z0=0.0, z1=1.5):
    """The 2-D box of an ego-aligned 3-D box centred at (x, y) (ego frame = world frame here)."""
    corners = np.array([[x + sx * length / 2, y + sy * width / 2, z] for sx in (-1, 1) for sy in (-1, 1)
                        for z in (z0, z1)])
    px, depth = CAMERA.project(EGO, corners)
    assert (depth > 0).all()
    return np.array([*px.min(axis=0), *px.max(axis=0)])


def visible_box_of(x, y, length, width, height=1.5, samples=400):
    """The in-image bounds of an aligned 3-D box (as the renderer's boxes: clipped to the image)."""
    corners = np.array([[x + sx * length / 2, y + sy * width / 2, z] for sx in (-1, 1) for sy in (-1, 1)
                        for z in (0.0, height)])
    edges = [(i, j) for i in range(8) for j in range(i + 1, 8) if bin(i ^ j).count("1") == 1]
    t = np.linspace(0.0, 1.0, samples)[:, None]
    points = np.concatenate([corners[i] + t * (corners[j] - corners[i]) for i, j in edges])
    px, depth = CAMERA.project(EGO, points)
    w, h = CAMERA.width_px, CAMERA.height_px
    inside = (depth > CAMERA.near_m) & (px[:, 0] >= 0) & (px[:, 0] <= w - 1) & (px[:, 1] >= 0) & (px[:, 1] <= h - 1)
    outside_left = ((depth > CAMERA.near_m) & (px[:, 0] < 0)).any()
    outside_right = ((depth > CAMERA.near_m) & (px[:, 0] > w - 1)).any()
    box = np.array([*px[inside].min(axis=0), *px[inside].max(axis=0)])
    if outside_left:
        box[0] = 0.0
    if outside_right:
        box[2] = w - 1.0
    return box


def dets(boxes, labels):
    return Detections(np.asarray(boxes, dtype=np.float32).reshape(-1, 4), tuple(labels), np.ones(len(labels)),
                      (CAMERA.width_px, CAMERA.height_px))


@settings(max_examples=60, deadline=None)
@given(x=st.floats(6.0, 80.0), y=st.floats(-12.0, 12.0), kind=st.sampled_from(["car", "truck", "motorcycle"]))
def test_footprint_fit_recovers_the_centre_of_an_aligned_box(x, y, kind):
    length, width, _ = ToFramesConfig().sizes_m[kind]
    assume(x - length / 2 > 3.0)  # the rear must be ahead of the camera
    box = box_of(x, y, length, width)
    if box[0] <= 1 or box[2] >= CAMERA.width_px - 2 or box[3] >= CAMERA.height_px - 2:
        return  # cut by the image border: covered by the next tests
    out = footprint_centres(dets([box], [kind]), BEV, np.array([[length, width]]))[0]
    # float32 box coordinates limit the precision far away
    assert out == pytest.approx([x, y], abs=2e-3 * x)


def test_bottom_centre_alone_is_off_by_half_a_length():
    box = box_of(30.0, 0.0, 12.0, 2.5)
    plain = place_detections(dets([box], ["truck"]), BEV, ToFramesConfig(footprint_correction=False))
    fitted = place_detections(dets([box], ["truck"]), BEV, ToFramesConfig())
    assert plain.xy_ego_m[0] == pytest.approx([24.0, 0.0], abs=1e-3)
    assert fitted.xy_ego_m[0] == pytest.approx([30.0, 0.0], abs=1e-3)


def test_vehicle_cut_by_the_side_uses_its_far_corner():
    full = box_of(7.0, -3.6, 4.5, 1.8)
    cut = full.copy()
    cut[2] = CAMERA.width_px - 1  # the right edge leaves the image
    out = footprint_centres(dets([cut], ["car"]), BEV, np.array([[4.5, 1.8]]))[0]
    assert out == pytest.approx([7.0, -3.6], abs=0.02)


@pytest.mark.parametrize("x, y", [(3.5, 3.66), (5.0, -3.66), (4.0, 3.66), (6.5, -3.66)])
def test_vehicle_whose_near_face_is_out_of_view_is_placed_from_its_side(x, y):
    box = visible_box_of(x, y, 4.5, 1.8)
    assert box[0] <= 1.0 or box[2] >= CAMERA.width_px - 2  # cut by the border
    assert box[3] < CAMERA.height_px - 2  # its bottom is in view
    out = footprint_centres(dets([box], ["car"]), BEV, np.array([[4.5, 1.8]]))[0]
    assert out == pytest.approx([x, y], abs=0.25)


def test_vehicle_beside_the_ego_gets_the_next_lane():
    # Only the front of the car is in view: the box's inner edge is its front-right corner.
    inner = CAMERA.project(EGO, np.array([[2.0 + 2.25, 3.6 - 0.9, 0.0]]))[0][0, 0]
    cut = np.array([0.0, 150.0, inner, CAMERA.height_px - 1])
    out = footprint_centres(dets([cut], ["car"]), BEV, np.array([[4.5, 1.8]]), adjacent_lane_m=3.6)[0]
    assert out == pytest.approx([2.0, 3.6], abs=0.05)


def test_lights_and_signs_are_ranged_by_their_height():
    box = box_of(30.0, 5.0, 0.28, 0.34, 2.55, 3.45)
    # The 0.28 m deep housing shows its near top and its far bottom: the box is slightly taller
    # than 0.9 m at one depth, so the range comes out ~1.6 % short.
    assert range_by_height(BEV, box[None], np.array([0.9]))[0] == pytest.approx([30.0, 5.0], rel=0.02)
    plate = box_of(20.0, -6.0, 0.04, 0.8, 1.6, 2.4)
    assert range_by_height(BEV, plate[None], np.array([0.8]))[0] == pytest.approx([20.0, -6.0], rel=0.005)
    placed = place_detections(dets([box], ["traffic_light"]), BEV, ToFramesConfig())
    assert placed.kept.tolist() == [True]


def test_frame_contents_and_filters():
    boxes = [box_of(20.0, 0.0, 4.5, 1.8), box_of(40.0, 3.6, 12.0, 2.55, z1=3.2), [10, 20, 30, 40],
             box_of(200.0, 0.0, 4.5, 1.8), box_of(30.0, 5.0, 0.28, 0.34, 2.55, 3.45)]
    d = Detections(np.array(boxes, dtype=np.float32), ("car", "bus", "pedestrian", "car", "traffic_light"),
                   [0.9, 0.8, 0.7, 0.6, 0.5], (640, 360), ids=("a", "b", "c", "d", "e"))
    frame = detections_to_frame(d, BEV, 7, 0.7)
    # c is above the horizon, d is beyond 100 m
    assert [a.actor_id for a in frame.actors] == ["a", "b"]
    assert [a.kind for a in frame.actors] == [ActorKind.CAR, ActorKind.BUS]
    assert frame.actors[1].position_m[:2] == pytest.approx((40.0, 3.6), abs=0.05)
    assert all(a.heading_rad == 0.0 and a.lane_index is None for a in frame.actors)
    assert frame.ego.position_m == (0.0, 0.0, 0.0) and frame.frame_index == 7
    assert [x.light_id for x in frame.lights] == ["e"] and frame.lights[0].state is LightState.UNKNOWN
    plain = detections_to_frame(Detections(d.boxes_xyxy_px[:2], ("car", "car"), [1, 1], (640, 360)), BEV, 0)
    assert [a.actor_id for a in plain.actors] == ["0", "1"]


def test_hood_filter_and_original_bev_skip_hanging_objects():
    bev = OriginalBev(640, 360, 180, 360, 27, 0.2, 0.2)
    d = Detections(np.array([[300, 300, 340, 350], [300, 150, 340, 250], [310, 200, 320, 210]], np.float32),
                   ("car", "car", "sign"), [1, 1, 1], (640, 360))
    placed = place_detections(d, bev, ToFramesConfig(hood_margin_px=100))
    assert placed.kept.tolist() == [False, True, False]
    assert math.isnan(placed.xy_ego_m[2, 0])


def test_box_fit_beats_the_bottom_edge_on_noisy_far_boxes():
    rng = np.random.default_rng(0)
    truth = np.column_stack([rng.uniform(40.0, 90.0, 40), rng.choice([-3.66, 0.0, 3.66], 40)])
    boxes = np.array([box_of(x, y, 4.5, 1.8) for x, y in truth]) + rng.normal(0.0, 0.6, (40, 4))
    d = dets(boxes, ["car"] * 40)
    fitted = place_detections(d, BEV, ToFramesConfig()).xy_ego_m
    bottom_only = place_detections(d, BEV, ToFramesConfig(box_fit=False)).xy_ego_m
    both = np.isfinite(fitted[:, 0]) & np.isfinite(bottom_only[:, 0])  # far ones may fall beyond 100 m
    assert both.sum() >= 30

    def error(xy):
        return np.abs(xy[both, 0] - truth[both, 0]).mean()

    assert error(fitted) < 0.8 * error(bottom_only), (error(fitted), error(bottom_only))
    exact = place_detections(dets(np.array([box_of(x, y, 4.5, 1.8) for x, y in truth]), ["car"] * 40), BEV,
                             ToFramesConfig()).xy_ego_m
    assert exact == pytest.approx(truth, abs=0.05)
