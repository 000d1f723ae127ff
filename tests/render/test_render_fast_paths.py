"""The renderers' fast paths give the pixels of the plain ones: grouped ground fills, the batched
near-plane clip, the cached sky layer."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
from render_scenes import LANE_M, car, ego, frame

from roadscene2vec.render import CameraModel, render_camera, render_topdown
from roadscene2vec.render import sky as sky_module
from roadscene2vec.render.clipping import SHIFT_BITS, View, clip_near_many, clip_polygon, project_polygons
from roadscene2vec.render.dashcam import fill_ground
from roadscene2vec.render.road import ASPHALT, CHUNK_M, _folds, prepare_road
from roadscene2vec.render.sky import backdrop, draw_treeline, sky_layer
from roadscene2vec.types import LaneMarking
from roadscene2vec.types.road import LaneShape, RoadMap


def _curved_road(radius_m: float = 80.0, lanes: int = 3) -> RoadMap:
    """``lanes`` concentric lanes on a 150 deg arc (several chunks each), ego lane first."""
    angles = np.linspace(-math.pi / 2, -math.pi / 2 + math.radians(150), 60)
    shapes = []
    for index in range(lanes):
        r = radius_m + index * LANE_M
        line = np.stack([r * np.cos(angles), r * np.sin(angles) + radius_m], axis=1)
        left = LaneMarking.SOLID if index == 0 else LaneMarking.BROKEN
        right = LaneMarking.SOLID if index == lanes - 1 else LaneMarking.BROKEN
        shapes.append(LaneShape(f"arc{index}", line, LANE_M, left, right))
    return RoadMap(tuple(shapes))


@pytest.mark.parametrize("heading", [0.0, 0.4, -0.3])
def test_grouped_ground_fill_gives_the_pixels_of_filling_each_polygon_alone(heading):
    road = _curved_road()
    ground = prepare_road(road)
    assert (ground.groups > 0).sum() > 10  # several multi-chunk bands are grouped
    view = View.of(CameraModel(), ego(0.0, 3.6 * 0.0, heading))
    polygons = project_polygons(view, view.ground_to_camera(ground.vertices_m), ground.starts, ground.counts)
    colours = [tuple(c) for c in ground.colours.tolist()]
    smooth = (ground.layers > ASPHALT).tolist()
    grouped = np.zeros((360, 640, 3), np.uint8)
    alone = grouped.copy()
    fill_ground(grouped, polygons, colours, smooth, ground.groups.tolist())
    # The reference fills every band chunk alone (the small batched pieces stay batched).
    fill_ground(alone, polygons, colours, smooth, np.minimum(ground.groups, 0).tolist())
    assert grouped.any() and np.array_equal(grouped, alone)


def test_fill_ground_fills_grouped_pieces_like_separate_calls():
    squares = [np.array([[x, 10], [x + 20, 10], [x + 20, 30], [x, 30]], dtype=np.int32) * 16 for x in (0, 20, 40)]
    together, alone = np.zeros((40, 80, 3), np.uint8), np.zeros((40, 80, 3), np.uint8)
    fill_ground(together, squares, [(9, 8, 7)] * 3, [False] * 3, [5, 5, 5])
    for square in squares:
        cv2.fillPoly(alone, [square], (9, 8, 7), cv2.LINE_8, SHIFT_BITS)
    assert np.array_equal(together, alone) and (together[20, 5:55] == (9, 8, 7)).all()


def test_a_band_that_folds_over_itself_is_not_grouped():
    # A hairpin of radius 1 m: a 3.6 m wide lane folds on the inside of the turn.
    turn = np.array([[math.cos(a), math.sin(a)] for a in np.linspace(-math.pi / 2, math.pi / 2, 9)])
    line = np.concatenate([[[-40.0, -1.0]], turn, [[-40.0, 1.0]]])
    assert _folds(line, LANE_M / 2)
    assert not _folds(np.array([[0.0, 0.0], [100.0, 0.0], [200.0, 5.0]]), LANE_M / 2)
    ground = prepare_road(RoadMap((LaneShape("hairpin", line, LANE_M, LaneMarking.NONE, LaneMarking.NONE),)))
    assert len(ground.starts) > 2 and (ground.groups == -1).all()


def test_a_long_straight_lane_is_one_group_of_chunks():
    line = np.array([[0.0, 0.0], [10 * CHUNK_M, 0.0]])
    ground = prepare_road(RoadMap((LaneShape("l", line, LANE_M, LaneMarking.NONE, LaneMarking.NONE),)))
    assert len(ground.starts) == 10 and len(set(ground.groups.tolist())) == 1 and ground.groups[0] > 0


def test_the_batched_near_clip_equals_clipping_polygon_by_polygon():
    rng = np.random.default_rng(4)
    counts = rng.integers(3, 9, size=300)
    vertices = rng.uniform(-3.0, 3.0, size=(int(counts.sum()), 3))
    starts = np.cumsum(counts) - counts
    pick = rng.permutation(len(counts))[:200]
    near = np.array([[0.0, 0.0, 1.0, -0.3]])
    out, out_counts = clip_near_many(vertices, starts[pick], counts[pick], 0.3)
    offsets = np.cumsum(out_counts) - out_counts
    for k, index in enumerate(pick.tolist()):
        expected = clip_polygon(vertices[starts[index]:starts[index] + counts[index]], near)
        got = out[offsets[k]:offsets[k] + out_counts[k]]
        assert np.array_equal(got, expected)  # bit for bit, vertex order included
    assert (out_counts == 0).any() and (out_counts > counts[pick]).any()  # gone and grown pieces both tested


def test_project_polygons_clips_pieces_under_the_ego_like_the_exact_clip():
    view = View.of(CameraModel(), ego())
    # Quads on the ground from behind the camera to ahead of it, and one reaching far sideways.
    quads = [np.array([[-5.0, y0, 0.0], [20.0, y0, 0.0], [20.0, y0 + 3.0, 0.0], [-5.0, y0 + 3.0, 0.0]])
             for y0 in (-4.5, -1.5, 1.5)]
    quads.append(np.array([[-3.0, -2000.0, 0.0], [2.0, -2000.0, 0.0], [2.0, 2000.0, 0.0], [-3.0, 2000.0, 0.0]]))
    world = np.concatenate(quads)
    cam = view.to_camera(world)
    starts, counts = np.arange(0, 16, 4), np.full(4, 4)
    out = project_polygons(view, cam, starts, counts)

    def one_by_one(polygon):  # the former per-polygon path: near plane, then the guard planes if needed
        clipped = clip_polygon(polygon, view.planes[:1])
        pixels = view.project_fixed(clipped)
        if np.abs(pixels).max() < view.guard_fixed:
            return pixels
        return view.project_fixed(clip_polygon(clipped, view.planes[1:]))

    for start, pixels in zip(starts.tolist(), out, strict=True):
        assert pixels is not None and np.array_equal(pixels, one_by_one(cam[start:start + 4]))
        assert np.abs(pixels).max() < view.guard_fixed
    near_only = view.project_fixed(clip_polygon(cam[12:16], view.planes[:1]))
    assert np.abs(near_only).max() >= view.guard_fixed  # the wide quad needed the guard planes too


@pytest.mark.parametrize("heading", [0.0, 1.0, -2.9, 0.123456])
def test_sky_layer_is_backdrop_plus_tree_line_and_cached(heading):
    camera = CameraModel(pitch_rad=0.03)
    expected = backdrop(camera).copy()
    draw_treeline(expected, camera, heading)
    layer = sky_layer(camera, heading)
    assert np.array_equal(layer, expected) and not layer.flags.writeable
    assert sky_layer(camera, heading) is layer
    assert sky_layer(camera, heading + 1e-9) is layer  # same table rows in every column: same pixels


def test_sky_cache_is_bounded():
    camera = CameraModel()
    for k in range(3 * sky_module._SKY_CACHE_SIZE):
        sky_layer(camera, 0.05 * k)
    assert len(sky_module._SKY_CACHE) == sky_module._SKY_CACHE_SIZE


def test_renders_on_a_curved_road_keep_their_boxes_inside_the_image():
    road = _curved_road()
    me = ego(0.0, 0.0, 0.0)
    ahead = car("a", 25.0, 4.0, 0.2)
    shot = render_camera(frame(ahead, ego_actor=me), road, CameraModel())
    assert [b.actor_id for b in shot.boxes] == ["a"]
    assert render_topdown(frame(ahead, ego_actor=me), road).shape == (320, 320, 3)
