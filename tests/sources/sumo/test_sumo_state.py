"""Conversions from SUMO conventions: compass angles, front-bumper positions, lane indices."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from roadscene2vec.sources.sumo.roadmap import EdgeInfo, point_along
from roadscene2vec.sources.sumo.state import StateReader, heading_from_compass, lane_layout
from roadscene2vec.types import LaneMarking, Signals


@pytest.mark.parametrize(("compass", "heading"), [(0.0, math.pi / 2), (90.0, 0.0), (180.0, -math.pi / 2),
                                                  (270.0, math.pi), (45.0, math.pi / 4)])
def test_compass_to_heading(compass, heading):
    assert math.isclose(math.cos(heading_from_compass(compass)), math.cos(heading), abs_tol=1e-12)
    assert math.isclose(math.sin(heading_from_compass(compass)), math.sin(heading), abs_tol=1e-12)


@given(st.floats(0.0, 360.0))
def test_heading_is_wrapped(compass):
    assert -math.pi <= heading_from_compass(compass) <= math.pi


def _edge() -> EdgeInfo:
    # SUMO lanes: 0 sidewalk, 1 parking strip, 2 and 3 driving lanes (3 = leftmost), y = lane centre
    ys = (-9.0, -7.0, -4.8, -1.6)
    shapes = tuple(np.array([[0.0, y], [100.0, y]]) for y in ys)
    return EdgeInfo("e", 7, (2, 3), shapes, (2.5, 2.3, 3.2, 3.2), 13.89, 100.0, False)


def test_relative_lane_index_counts_driving_lanes_from_the_left():
    edge = _edge()
    assert edge.relative_index(3) == 0 and edge.relative_index(2) == 1
    assert edge.relative_index(1) is None and edge.relative_index(0) is None


def test_lane_layout_left_to_right():
    layout = lane_layout(_edge(), 30.0, 2)
    assert [lane.index for lane in layout.lanes] == [0, 1] and layout.ego_lane_index == 1
    left, right = layout.lanes
    assert left.current.position_m[1] == pytest.approx(-1.6) and right.current.position_m[1] == pytest.approx(-4.8)
    assert left.current.left_marking is LaneMarking.SOLID and right.current.right_marking is LaneMarking.SOLID
    assert left.current.right_marking is LaneMarking.BROKEN and left.current.lane_change == "Right"
    assert left.ahead[0].position_m[0] == pytest.approx(100.0)  # clamped at the end of the edge
    assert left.behind[0].position_m[0] == pytest.approx(0.0)


def test_point_along_polyline():
    shape = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]])
    point, heading = point_along(shape, 15.0)
    assert point == pytest.approx([10.0, 5.0]) and heading == pytest.approx(math.pi / 2)
    assert point_along(shape, 99.0)[0] == pytest.approx([10.0, 10.0])


def test_invading_lane_follows_blinker_and_lateral_offset():
    edge = _edge()
    left = Signals(left_blinker=True, right_blinker=False)
    assert StateReader._invading(edge, 2, 0.8, left) == 0  # moving left, still in the right lane
    assert StateReader._invading(edge, 3, -0.8, left) == 0  # already across, centring
    assert StateReader._invading(edge, 2, 0.0, left) is None
    assert StateReader._invading(edge, 2, 0.8, Signals()) is None
