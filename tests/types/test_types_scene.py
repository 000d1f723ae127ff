"""Waypoint, Lane, LaneLayout, TrafficLight, Sign."""

from __future__ import annotations

import pytest

from roadscene2vec.errors import ValidationError
from roadscene2vec.types import (
    Lane,
    LaneLayout,
    LaneMarking,
    LightState,
    Sign,
    SignKind,
    TrafficLight,
    Waypoint,
)

WP = Waypoint((0.0, 0.0, 0.0))


def test_waypoint_normalises_markings_and_rejects_bad_values():
    wp = Waypoint([1, 2, 3], left_marking="solid", right_marking=LaneMarking.NONE, width_m=3)
    assert wp.position_m == (1.0, 2.0, 3.0) and wp.left_marking is LaneMarking.SOLID and wp.width_m == 3.0
    for kwargs, field in (
        ({"width_m": 0.0}, "width_m"),
        ({"width_m": float("nan")}, "width_m"),
        ({"left_marking": "dotted"}, "left_marking"),
        ({"lane_id": "2"}, "lane_id"),
        ({"is_junction": 0}, "is_junction"),
        ({"lane_type": None}, "lane_type"),
        ({"lane_change": 3}, "lane_change"),
    ):
        with pytest.raises(ValidationError, match=field):
            Waypoint((0, 0, 0), **kwargs)


def test_lane_validation():
    lane = Lane(0, WP, ahead=[WP], behind=[])
    assert lane.ahead == (WP,) and lane.behind == () and lane.width_m == 3.5
    with pytest.raises(ValidationError, match="index"):
        Lane(-1, WP)
    with pytest.raises(ValidationError, match="current"):
        Lane(0, (0.0, 0.0, 0.0))
    with pytest.raises(ValidationError, match="ahead"):
        Lane(0, WP, ahead=[(1.0, 2.0, 0.0)])


def test_layout_requires_ordered_lanes_and_a_valid_ego_lane():
    layout = LaneLayout([Lane(0, WP), Lane(1, WP)], 1)
    assert len(layout.lanes) == 2 and layout.ego_lane_index == 1
    assert LaneLayout((), None).lanes == ()
    with pytest.raises(ValidationError, match="position 0 has index 1"):
        LaneLayout((Lane(1, WP),), None)
    with pytest.raises(ValidationError, match="ego_lane_index"):
        LaneLayout((Lane(0, WP),), 1)
    with pytest.raises(ValidationError, match="ego_lane_index"):
        LaneLayout((), 0)
    with pytest.raises(ValidationError, match="lanes"):
        LaneLayout((WP,), None)


def test_light_and_sign():
    light = TrafficLight("3", (1, 2, 3), "red")
    assert light.state is LightState.RED and light.position_m == (1.0, 2.0, 3.0)
    sign = Sign("4", (0, 0, 0), "speed_limit", 50)
    assert sign.kind is SignKind.SPEED_LIMIT and sign.value == 50.0
    with pytest.raises(ValidationError, match="state"):
        TrafficLight("3", (0, 0, 0), "blue")
    with pytest.raises(ValidationError, match="light_id"):
        TrafficLight("", (0, 0, 0))
    with pytest.raises(ValidationError, match="value"):
        Sign("4", (0, 0, 0), SignKind.SPEED_LIMIT, float("inf"))
    with pytest.raises(ValidationError, match="kind"):
        Sign("4", (0, 0, 0), "no_parking")
    with pytest.raises(ValidationError, match="name"):
        TrafficLight("3", (0, 0, 0), name=None)
