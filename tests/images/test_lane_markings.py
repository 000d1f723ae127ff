"""Lane lines from the rendered image: offset and direction of the ego's lane, lanes of actors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fixtures.images_synthetic import LANE_M, straight_road
from roadscene2vec.images.bev_camera import CameraBev
from roadscene2vec.images.lane_markings import LaneLines, assign_from_lines, find_lane_lines
from roadscene2vec.render import CameraModel, render_camera
from roadscene2vec.types import Actor, ActorKind, Frame

CAMERA = CameraModel()
BEV = CameraBev.from_camera_model(CAMERA)


def _image(ego_y_m: float, heading_rad: float) -> np.ndarray:
    ego = Actor("ego", ActorKind.CAR, (0.0, ego_y_m, 0.0), heading_rad, size_m=(4.6, 1.9, 1.5))
    return render_camera(Frame(0, 0.0, ego), straight_road(), CAMERA).image


@pytest.mark.parametrize("ego_y, heading_deg", [(0.0, 0.0), (-1.2, 3.0), (0.8, -2.0)])
def test_lines_give_the_ego_offset_and_the_road_direction(ego_y, heading_deg):
    lines = find_lane_lines(_image(ego_y, math.radians(heading_deg)), BEV)
    assert lines is not None
    assert len(lines.centres_m) == 3 and lines.ego_lane == 1  # the middle of three lanes
    # the ego's lane centre (y = 0) seen from the ego, in its own frame
    assert -lines.centres_m[1] == pytest.approx(ego_y, abs=0.15)
    assert math.degrees(lines.road_heading_rad) == pytest.approx(-heading_deg, abs=0.5)
    assert lines.widths_m == pytest.approx([LANE_M] * 3, abs=0.25)
    assert not lines.open_left and not lines.open_right  # grass beyond the edge lines


def test_no_lines_on_a_blank_image():
    assert find_lane_lines(np.full((360, 640, 3), 90, np.uint8), BEV) is None


def test_assignment_extends_open_sides_and_flags_a_drifting_ego():
    lines = LaneLines(0.0, (5.0, 1.2, -2.3), 1, open_left=False, open_right=True)
    xy = np.array([[20.0, 0.0], [30.0, -3.5], [25.0, -7.0], [25.0, 6.0]])
    out = assign_from_lines(lines, xy, previous_offset_m=0.3)
    # right of the right line: extrapolated lanes; left of the closed left edge: none
    assert out.actor_lanes == (1, 2, 3, None)
    assert len(out.layout.lanes) == 4 and out.layout.ego_lane_index == 1
    assert out.layout.lanes[3].current.position_m[1] == pytest.approx(-7.55)
    assert out.ego_offset_m == pytest.approx(0.55) and out.invading_lane == 0  # drifting left
    assert assign_from_lines(lines, xy, previous_offset_m=0.8).invading_lane is None  # coming back
