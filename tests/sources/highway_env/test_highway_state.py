"""highway-env -> world conversion: closed-form positions, headings, lanes (stand-ins, no simulator)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from roadscene2vec.sources.highway_env.state import (
    LINE_CONTINUOUS_LINE,
    LINE_NONE,
    LINE_STRIPED,
    frame_from_road,
    lane_layout,
    road_map,
    to_world_heading,
    to_world_xy,
    vehicle_to_actor,
)
from roadscene2vec.types import ActorKind, LaneMarking


class FakeLane:
    """A straight highway-env lane along +x at screen ``y = y0`` (mimics ``StraightLane``)."""

    def __init__(self, y0: float, line_types, width: float = 4.0, length: float = 10_000.0) -> None:
        self.start = np.array([0.0, y0])
        self.width, self.length, self.line_types = width, length, line_types

    def position(self, s, lateral):
        return np.array([s, self.start[1] + lateral])

    def local_coordinates(self, p):
        return float(p[0] - self.start[0]), float(p[1] - self.start[1])

    def width_at(self, s):
        return self.width


def highway(n: int = 4) -> list[FakeLane]:
    """highway-env's ``straight_road_network`` line types: solid edges, striped between."""
    return [
        FakeLane(
            4.0 * k,
            [
                LINE_CONTINUOUS_LINE if k == 0 else LINE_STRIPED,
                LINE_CONTINUOUS_LINE if k == n - 1 else LINE_NONE,
            ],
        )
        for k in range(n)
    ]


def vehicle(
    x, y, lane, *, heading=0.0, speed=25.0, length=5.0, width=2.0, acc=0.0, steering=0.0, target=None
):
    return SimpleNamespace(
        position=np.array([x, y]),
        heading=heading,
        speed=speed,
        LENGTH=length,
        WIDTH=width,
        action={"acceleration": acc, "steering": steering},
        lane_index=("0", "1", lane),
        target_lane_index=("0", "1", lane if target is None else target),
        crashed=False,
    )


def road_of(lanes, vehicles):
    return SimpleNamespace(network=SimpleNamespace(graph={"0": {"1": lanes}}), vehicles=vehicles)


def test_vehicle_ten_metres_ahead_in_the_lane_to_the_right():
    lanes = highway(4)
    ego = vehicle(100.0, 4.0, 1)  # lane 1 at screen y = 4 m
    other = vehicle(110.0, 8.0, 2)  # lane 2, 10 m ahead
    frame = frame_from_road(
        road_of(lanes, [ego, other]),
        ego,
        {id(ego): "ego", id(other): "veh0"},
        {},
        frame_index=0,
        timestamp_s=0.0,
        range_m=100.0,
        orig_lane_index=None,
    )
    assert frame.ego.position_m == (100.0, -4.0, 0.0)
    (actor,) = frame.actors
    assert actor.position_m == (110.0, -8.0, 0.0)
    assert actor.lane_index == 2 and frame.ego.lane_index == 1
    # In the ego frame (heading 0 = east) "to the right" is negative world y.
    assert actor.position_m[1] - frame.ego.position_m[1] == pytest.approx(-4.0)
    assert frame.lanes.ego_lane_index == 1
    assert frame.ego_orig_lane_index == 1 and frame.ego_invading_lane is None


def test_lane_zero_is_leftmost_and_markings_solid_at_edges():
    layout = lane_layout(highway(4), np.array([200.0, 0.0]), 0)
    ys = [lane.current.position_m[1] for lane in layout.lanes]
    assert ys == [0.0, -4.0, -8.0, -12.0]  # left (north) to right (south) when driving east
    marks = [(lane.current.left_marking, lane.current.right_marking) for lane in layout.lanes]
    assert marks[0] == (LaneMarking.SOLID, LaneMarking.BROKEN)
    assert marks[1] == marks[2] == (LaneMarking.BROKEN, LaneMarking.BROKEN)
    assert marks[3] == (LaneMarking.BROKEN, LaneMarking.SOLID)
    assert [lane.current.lane_change for lane in layout.lanes] == ["Right", "Both", "Both", "Left"]
    assert layout.lanes[0].ahead[0].position_m == (300.0, 0.0, 0.0)
    assert layout.lanes[0].behind[0].position_m == (100.0, 0.0, 0.0)


def test_lane_layout_omits_waypoints_off_the_road_ends():
    layout = lane_layout(highway(2), np.array([50.0, 0.0]), 0)
    assert layout.lanes[0].behind == () and len(layout.lanes[0].ahead) == 1


def test_heading_turning_right_on_screen_is_negative_in_world():
    v = vehicle(0.0, 0.0, 0, heading=0.1, speed=20.0)
    actor = vehicle_to_actor(v, "veh1", ActorKind.CAR)
    assert actor.heading_rad == pytest.approx(-0.1)
    assert actor.velocity_mps[0] == pytest.approx(20.0 * math.cos(0.1))
    assert actor.velocity_mps[1] == pytest.approx(-20.0 * math.sin(0.1))
    assert actor.size_m == (5.0, 2.0, 1.5)


def test_signals_are_derived_from_target_lane_and_braking():
    changing_left = vehicle(0.0, 4.0, 1, target=0, acc=-3.0)
    sig = vehicle_to_actor(changing_left, "a", ActorKind.CAR, brake_threshold_mps2=1.0).signals
    assert (sig.left_blinker, sig.right_blinker, sig.brake) == (True, False, True)
    cruising = vehicle(0.0, 4.0, 1, acc=-0.5)
    sig = vehicle_to_actor(cruising, "a", ActorKind.CAR, brake_threshold_mps2=1.0).signals
    assert (sig.left_blinker, sig.right_blinker, sig.brake) == (False, False, False)


def test_invading_lane_is_the_target_lane_while_changing():
    lanes = highway(3)
    ego = vehicle(100.0, 4.0, 1, target=2)
    frame = frame_from_road(
        road_of(lanes, [ego]),
        ego,
        {id(ego): "ego"},
        {},
        frame_index=3,
        timestamp_s=0.3,
        range_m=100.0,
        orig_lane_index=1,
    )
    assert frame.ego_invading_lane == 2 and frame.ego.signals.right_blinker is True


def test_range_filter_and_truck_kind():
    lanes = highway(3)
    ego = vehicle(500.0, 0.0, 0)
    near = vehicle(580.0, 8.0, 2, length=10.0, width=2.5)
    far = vehicle(620.0, 0.0, 0)
    ids = {id(ego): "ego", id(near): "veh0", id(far): "veh1"}
    frame = frame_from_road(
        road_of(lanes, [ego, near, far]),
        ego,
        ids,
        {id(near): ActorKind.TRUCK},
        frame_index=0,
        timestamp_s=0.0,
        range_m=100.0,
        orig_lane_index=None,
    )
    assert [a.actor_id for a in frame.actors] == ["veh0"]
    assert frame.actors[0].kind is ActorKind.TRUCK and frame.actors[0].size_m == (10.0, 2.5, 3.5)


def test_road_map_spans_the_requested_range():
    rm = road_map(highway(3), (100.0, 400.0))
    assert [shape.lane_id for shape in rm.lanes] == ["lane0", "lane1", "lane2"]
    line = rm.lanes[2].centerline_m
    assert line[0].tolist() == [100.0, -8.0] and line[-1].tolist() == [400.0, -8.0]
    assert rm.lanes[0].left_marking is LaneMarking.SOLID and rm.lanes[2].right_marking is LaneMarking.SOLID


@given(
    x=st.floats(-1e4, 1e4),
    y=st.floats(-1e3, 1e3),
    heading=st.floats(-3.1, 3.1),
    speed=st.floats(0.0, 40.0),
    acc=st.floats(-6.0, 6.0),
)
def test_conversion_is_a_mirror_in_y(x, y, heading, speed, acc):
    actor = vehicle_to_actor(vehicle(x, y, 0, heading=heading, speed=speed, acc=acc), "v", ActorKind.CAR)
    assert to_world_xy(x, y) == (x, -y)
    assert actor.position_m[:2] == (x, -y)
    assert actor.heading_rad == pytest.approx(-heading, abs=1e-9)
    # highway-env velocity = speed * (cos h, sin h) on screen -> mirrored.
    assert actor.velocity_mps[0] == pytest.approx(speed * math.cos(heading), abs=1e-9)
    assert actor.velocity_mps[1] == pytest.approx(-speed * math.sin(heading), abs=1e-9)
    # With zero steering the acceleration is purely longitudinal.
    ax, ay, _ = actor.acceleration_mps2
    assert ax == pytest.approx(acc * math.cos(heading), abs=1e-9)
    assert ay == pytest.approx(-acc * math.sin(heading), abs=1e-9)


@given(h=st.floats(-50.0, 50.0))
def test_world_heading_is_wrapped(h):
    w = to_world_heading(h)
    assert -math.pi <= w <= math.pi
    assert math.cos(w) == pytest.approx(math.cos(-h), abs=1e-9)
    assert math.sin(w) == pytest.approx(math.sin(-h), abs=1e-9)


def test_invading_lasts_until_the_ego_settles_in_the_new_lane():
    lanes = highway(3)
    crossing = vehicle(100.0, 6.9, 2)  # in lane 2 (y = 8), 1.1 m short of its centre
    settled = vehicle(100.0, 7.7, 2)
    for ego, expected in ((crossing, 2), (settled, None)):
        frame = frame_from_road(
            road_of(lanes, [ego]),
            ego,
            {id(ego): "ego"},
            {},
            frame_index=5,
            timestamp_s=0.5,
            range_m=100.0,
            orig_lane_index=1,
        )
        assert frame.ego_invading_lane == expected
