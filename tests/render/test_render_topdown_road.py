"""Bird's-eye render, road geometry preparation, clipping and palette."""

from __future__ import annotations

import math

import numpy as np
import pytest
from render_scenes import LANE_M, car, ego, frame, straight_road

from roadscene2vec.errors import ValidationError
from roadscene2vec.render import CameraModel, render_topdown
from roadscene2vec.render.clipping import View, clip_polygon, project_polygons
from roadscene2vec.render.palette import kind_colour
from roadscene2vec.render.road import DASH_M, DASH_PERIOD_M, MARKING, prepare_road
from roadscene2vec.types import ActorKind, LaneMarking
from roadscene2vec.types.road import LaneShape, RoadMap


def _centroid_of(image: np.ndarray, colour: tuple[int, int, int]) -> tuple[float, float]:
    ys, xs = np.nonzero(np.abs(image.astype(int) - colour).sum(axis=2) <= 3)
    assert len(xs) > 0
    return float(xs.mean()), float(ys.mean())


@pytest.mark.parametrize("heading", [0.0, 1.1, -2.5])
def test_actor_ten_metres_ahead_is_forty_pixels_above_the_centre(heading):
    c, s = math.cos(heading), math.sin(heading)
    me = ego(5.0, -3.0, heading)
    ahead = car("a", 5.0 + 10.0 * c, -3.0 + 10.0 * s, heading)
    image = render_topdown(frame(ahead, ego_actor=me), RoadMap(()), size_px=(320, 320), metres_per_px=0.25)
    assert image.shape == (320, 320, 3) and image.dtype == np.uint8
    x, y = _centroid_of(image, kind_colour("a", ActorKind.CAR))
    # The windscreen band sits ahead of the centre, so allow for it along the heading axis.
    assert x == pytest.approx(159.5, abs=0.6)
    assert y == pytest.approx(159.5 - 40.0, abs=2.0)


def test_north_up_puts_an_actor_east_of_the_ego_to_the_right():
    me = ego(0.0, 0.0, 2.0)
    east = car("e", 8.0, 0.0, 0.0, kind=ActorKind.PEDESTRIAN, size=(0.3, 0.5, 1.75))
    image = render_topdown(frame(east, ego_actor=me), RoadMap(()), size_px=(200, 120), metres_per_px=0.2,
                           ego_up=False)
    assert image.shape == (120, 200, 3)
    x, y = _centroid_of(image, kind_colour("e", ActorKind.PEDESTRIAN))
    assert (x, y) == pytest.approx((99.5 + 40.0, 59.5), abs=0.6)


def test_topdown_draws_the_road_and_refuses_bad_arguments():
    image = render_topdown(frame(), straight_road(), size_px=(160, 160), metres_per_px=0.25)
    grey = np.abs(image.astype(int) - (92, 90, 88)).sum(axis=2) < 20
    assert grey[:, 70:90].mean() > 0.5 and grey[:, :10].mean() < 0.1  # road under the ego, grass beside
    with pytest.raises(ValidationError, match="size_px"):
        render_topdown(frame(), straight_road(), size_px=(0, 10))
    with pytest.raises(ValidationError, match="metres_per_px"):
        render_topdown(frame(), straight_road(), metres_per_px=-1.0)


def test_dashes_start_at_the_lane_start_and_repeat_every_period():
    lane = LaneShape("l", np.array([[0.0, 0.0], [100.0, 0.0]]), LANE_M, LaneMarking.NONE, LaneMarking.BROKEN)
    ground = prepare_road(RoadMap((lane,)))
    quads = [ground.vertices_m[a:a + n] for a, n, layer in zip(ground.starts, ground.counts, ground.layers, strict=True)
             if layer == MARKING]
    starts = sorted(float(q[:, 0].min()) for q in quads)
    assert starts[:3] == pytest.approx([0.0, DASH_PERIOD_M, 2 * DASH_PERIOD_M])
    assert all(float(q[:, 0].max() - q[:, 0].min()) == pytest.approx(DASH_M) for q in quads[:-1])
    assert all(q[:, 1].mean() == pytest.approx(-LANE_M / 2) for q in quads)


def test_a_border_shared_by_two_lanes_is_painted_once():
    one = prepare_road(RoadMap((LaneShape("a", np.array([[0.0, 0.0], [60.0, 0.0]]), LANE_M,
                                          LaneMarking.NONE, LaneMarking.BROKEN),)))
    two = prepare_road(straight_road(lanes=2, length_m=60.0))
    dashes = lambda g: int(((g.layers == MARKING) & g.batch).sum())  # noqa: E731
    assert dashes(two) == dashes(one)


def test_clip_polygon_cuts_at_the_near_plane():
    planes = np.array([[0.0, 0.0, 1.0, -1.0]])  # z >= 1
    square = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 2.0], [0.0, 0.0, 2.0]])
    out = clip_polygon(square, planes)
    assert sorted(map(tuple, out.tolist())) == [(0.0, 0.0, 1.0), (0.0, 0.0, 2.0), (1.0, 0.0, 1.0), (1.0, 0.0, 2.0)]
    assert len(clip_polygon(square - [0, 0, 5.0], planes)) == 0


def test_project_polygons_drops_what_is_behind_and_clips_what_crosses():
    view = View.of(CameraModel(), ego())
    ahead = np.array([[-1.0, 1.0, 5.0], [1.0, 1.0, 5.0], [1.0, 1.0, 9.0], [-1.0, 1.0, 9.0]])
    behind = ahead - [0.0, 0.0, 20.0]
    crossing = ahead - [0.0, 0.0, 7.0]
    vertices = np.concatenate([ahead, behind, crossing])
    out = project_polygons(view, vertices, np.array([0, 4, 8]), np.array([4, 4, 4]))
    assert out[0] is not None and out[0].shape == (4, 2) and out[1] is None
    assert out[2] is not None and np.abs(out[2]).max() < 30000 * 16


def test_colours_are_stable_across_runs():
    # Golden values: Python's salted hash() would change these from one process to the next.
    assert kind_colour("veh0", ActorKind.CAR) == (37, 37, 187)
    assert kind_colour("veh1", ActorKind.CAR) == (30, 30, 33)
    assert kind_colour("p", ActorKind.PEDESTRIAN) == (151, 82, 27)
