"""Dash-cam render and ground-truth boxes on hand-built scenes with known answers."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
from render_scenes import BUS, CAR, FLAT, car, ego, frame, straight_road

from roadscene2vec.errors import ValidationError
from roadscene2vec.render import CameraModel, render_camera
from roadscene2vec.render.templates import actor_mesh
from roadscene2vec.types import ActorKind, LightState, Sign, Signals, SignKind, TrafficLight

ROAD = straight_road()


def _only(render, actor_id):
    found = [b for b in render.boxes if b.actor_id == actor_id]
    assert len(found) == 1, [b.actor_id for b in render.boxes]
    return found[0]


def _hull_px(camera, ego_actor, corners_world):
    pixels, depth = camera.project(ego_actor, corners_world)
    assert (depth > 0).all()
    return cv2.convexHull(pixels.astype(np.float32)).reshape(-1, 2)


def _box_corners(actor, local=None):
    """World corners of ``local`` [8, 3] (default: the actor's 3-D box)."""
    length, width, height = actor.size_m
    if local is None:
        local = np.array([[x, y, z] for x in (-length / 2, length / 2) for y in (-width / 2, width / 2)
                          for z in (0.0, height)])
    c, s = math.cos(actor.heading_rad), math.sin(actor.heading_rad)
    x, y, z = actor.position_m
    return np.column_stack([x + c * local[:, 0] - s * local[:, 1], y + s * local[:, 0] + c * local[:, 1],
                            z + local[:, 2]])


def test_car_straight_ahead_is_centred_and_tight():
    ahead = car("a", 20.0)
    render = render_camera(frame(ahead), ROAD, FLAT)
    assert render.image.shape == (360, 640, 3) and render.image.dtype == np.uint8
    box = _only(render, "a")
    x0, y0, x1, y1 = box.xyxy_px
    assert (x0 + x1) / 2 == pytest.approx(319.5, abs=1e-6)
    expected = _hull_px(FLAT, frame().ego, _box_corners(ahead))
    assert box.xyxy_px == pytest.approx((*expected.min(axis=0), *expected.max(axis=0)), abs=1e-3)
    assert box.occlusion == pytest.approx(0.0) and box.truncation == pytest.approx(0.0)
    assert box.kind == "car" and not box.is_occluded
    assert box.distance_m == pytest.approx(math.dist(FLAT.position_world_m(frame().ego), (20.0, 0.0, 0.75)))
    # The car is drawn where its box is: the box centre differs from the empty road.
    empty = render_camera(frame(), ROAD, FLAT).image
    cx, cy = int((x0 + x1) / 2), int((y0 + y1) / 2)
    assert np.abs(render.image[cy, cx].astype(int) - empty[cy, cx].astype(int)).sum() > 30


def test_car_behind_the_camera_is_not_drawn():
    empty = render_camera(frame(), ROAD, FLAT)
    behind = render_camera(frame(car("b", -15.0)), ROAD, FLAT)
    assert behind.boxes == ()
    assert np.array_equal(behind.image, empty.image)


def test_car_straddling_the_camera_plane_draws_only_on_its_side():
    # A car level with the ego in the lane to the right: half of it is behind the camera.
    # Without near-plane clipping its rear would wrap around to the left of the image.
    beside = render_camera(frame(car("s", 0.5, -3.6)), ROAD, FLAT)
    empty = render_camera(frame(), ROAD, FLAT)
    changed = np.abs(beside.image.astype(int) - empty.image.astype(int)).sum(axis=2) > 0
    assert changed[:, 330:].any()
    assert not changed[:, :300].any()
    box = _only(beside, "s")
    assert box.xyxy_px[2] == pytest.approx(639.0) and box.truncation > 0.3


def test_nearer_car_fully_covering_a_farther_one_marks_it_occluded():
    near, far = car("near", 12.0, kind=ActorKind.BUS, size=BUS), car("far", 40.0)
    render = render_camera(frame(near, far), ROAD, FLAT)
    assert [b.actor_id for b in render.boxes] == ["near", "far"]  # nearest first
    hidden = _only(render, "far")
    assert hidden.occlusion == pytest.approx(1.0) and hidden.is_occluded
    assert _only(render, "near").occlusion == pytest.approx(0.0)
    assert render.boxes[1].to_json()["occluded"] is True


def test_partial_occlusion_matches_the_projected_overlap():
    # Far bus straight ahead shows only its rear face (camera below its roof, inside its width).
    far = car("far", 28.0, kind=ActorKind.BUS, size=BUS)
    near = car("near", 14.0, 1.4, kind=ActorKind.BUS, size=BUS)
    render = render_camera(frame(near, far), ROAD, FLAT)
    box = _only(render, "far")

    ego_actor = frame().ego
    body = actor_mesh(ActorKind.BUS, BUS).part_corners[0]
    far_hull = _hull_px(FLAT, ego_actor, _box_corners(far, body))
    near_hull = _hull_px(FLAT, ego_actor, _box_corners(near, body))
    overlap, _ = cv2.intersectConvexConvex(far_hull, near_hull)
    expected = overlap / cv2.contourArea(far_hull)
    assert 0.3 < expected < 0.6
    # OpenCV's fill includes the pixels an edge passes through, so the measured overlap runs
    # about one pixel column (here ~2.5 %) wider than the exact polygon overlap.
    assert box.occlusion == pytest.approx(expected, abs=0.03)
    assert not _only(render, "near").is_occluded


def test_truncation_at_the_image_border():
    # Box centre on the right image edge: about half of it lies outside.
    distance = 15.0
    lateral = -(639.0 - 319.5) / FLAT.fx_px * distance
    edge = car("edge", distance + 0.0, lateral)
    render = render_camera(frame(edge), ROAD, FLAT)
    box = _only(render, "edge")
    hull = _hull_px(FLAT, frame().ego, _box_corners(edge))
    image = np.array([[0, 0], [639, 0], [639, 359], [0, 359]], dtype=np.float32)
    inside, _ = cv2.intersectConvexConvex(hull, image)
    assert box.truncation == pytest.approx(1.0 - inside / cv2.contourArea(hull), abs=1e-3)
    assert 0.3 < box.truncation < 0.7
    assert box.xyxy_px[2] == pytest.approx(639.0)
    assert box.xyxy_px[0] == pytest.approx(float(hull[:, 0].min()), abs=1e-3)


def test_render_is_deterministic_and_colours_follow_the_actor_id():
    scene = frame(car("a", 15.0), car("b", 30.0, -3.6))
    first = render_camera(scene, ROAD, FLAT)
    again = render_camera(frame(car("a", 15.0), car("b", 30.0, -3.6)), ROAD, FLAT)
    assert first.image.tobytes() == again.image.tobytes()
    assert first.boxes == again.boxes
    renamed = render_camera(frame(car("zz", 15.0), car("b", 30.0, -3.6)), ROAD, FLAT)
    assert renamed.image.tobytes() != first.image.tobytes()


def test_dashes_are_fixed_to_the_world():
    # Moving the ego by one dash period gives the same road (compared up to ~45 m ahead, where
    # the draw distance plays no part); by half a period it does not.
    road = straight_road()
    base, period, half = (render_camera(frame(ego_actor=ego(x)), road, FLAT).image[200:].astype(int)
                          for x in (0.0, 12.0, 6.0))

    def changed(a, b):  # pixels that differ clearly (anti-aliased edges may differ by a few levels)
        return int((np.abs(a - b).sum(axis=2) > 60).sum())

    assert changed(base, period) < 60
    assert changed(base, half) > 1000


def test_every_kind_light_state_and_sign_renders():
    actors = [car(kind.value, 10.0 + 6.0 * i, (-1) ** i * 2.0, kind=kind,
                  size={ActorKind.PEDESTRIAN: (0.3, 0.5, 1.75), ActorKind.BICYCLE: (1.6, 0.65, 1.7),
                        ActorKind.MOTORCYCLE: (2.2, 0.9, 1.5), ActorKind.TRUCK: (7.1, 2.4, 3.2),
                        ActorKind.BUS: BUS}.get(kind, CAR))
              for i, kind in enumerate(ActorKind)]
    actors[0] = actors[0].__class__(**{**{f: getattr(actors[0], f) for f in actors[0].__slots__},
                                       "signals": Signals(left_blinker=True, right_blinker=True, brake=True)})
    lights = tuple(TrafficLight(f"tl_{state.value}", (12.0 + 5.0 * i, 3.5, 0.0), state, math.pi)
                   for i, state in enumerate(LightState))
    signs = tuple(Sign(f"sign_{kind.value}", (14.0 + 6.0 * i, -6.0, 0.0), kind, 50.0, math.pi)
                  for i, kind in enumerate(SignKind))
    render = render_camera(frame(*actors, lights=lights, signs=signs), ROAD, CameraModel(pitch_rad=0.05))
    kinds = {b.kind for b in render.boxes}
    assert {k.value for k in ActorKind} <= kinds and {"traffic_light", "sign"} <= kinds
    assert {b.subtype for b in render.boxes if b.kind == "traffic_light"} == {s.value for s in LightState}


def test_lit_lamp_shows_the_light_state():
    def lamp_colour(state):
        light = TrafficLight("tl", (12.0, 1.0, 0.0), state, math.pi)
        render = render_camera(frame(lights=(light,)), ROAD, FLAT)
        x0, y0, x1, y1 = (int(round(v)) for v in _only(render, "tl").xyxy_px)
        crop = render.image[y0:y1 + 1, x0:x1 + 1].reshape(-1, 3).astype(int)
        return crop[np.argmax(crop.sum(axis=1))]  # brightest pixel: the lit lamp

    red, green = lamp_colour(LightState.RED), lamp_colour(LightState.GREEN)
    assert red[2] > 200 and red[1] < 120   # BGR
    assert green[1] > 200 and green[2] < 170


def test_invalid_arguments_are_refused():
    with pytest.raises(ValidationError, match="camera"):
        render_camera(frame(), ROAD, object())
    with pytest.raises(ValidationError, match="min_visible_px"):
        render_camera(frame(), ROAD, FLAT, min_visible_px=0)
