"""Lane layout from waypoints and whole frames, on the stand-in three-lane road."""

from __future__ import annotations

import pytest
from carla_fakes import Actor, Named, TrafficLight, Walker, Waypoint, lane_centre_y, waypoint_of

from roadscene2vec.sources.carla.convert import build_frame
from roadscene2vec.sources.carla.lanes import lane_layout, marking
from roadscene2vec.sources.carla.spawn import lane_change_options
from roadscene2vec.types import ActorKind, LaneMarking, LightState


def test_same_direction_lanes_left_to_right():
    layout, lookup = lane_layout(Waypoint(50.0, -2))
    assert [lane.current.lane_id for lane in layout.lanes] == [-1, -2, -3]  # no opposite lane, no shoulder
    assert layout.ego_lane_index == 1
    assert [lane.current.position_m[1] for lane in layout.lanes] == [-1.75, -5.25, -8.75]  # mirrored y
    first = layout.lanes[0]
    assert first.current.left_marking is LaneMarking.SOLID_SOLID
    assert layout.lanes[2].current.right_marking is LaneMarking.SOLID
    assert first.ahead[0].position_m[0] == 150.0 and first.ahead[0].road_id == 2
    assert first.behind[0].position_m[0] == -50.0
    assert lookup[(1, -3)] == 2 and lookup[(2, -1)] == 0


def test_ego_in_the_leftmost_lane_has_index_zero():
    layout, _ = lane_layout(Waypoint(10.0, -1))
    assert layout.ego_lane_index == 0 and len(layout.lanes) == 3


@pytest.mark.parametrize(
    ("name", "expected"),
    [
        ("Broken", LaneMarking.BROKEN),
        ("SolidBroken", LaneMarking.SOLID_BROKEN),
        ("NONE", LaneMarking.NONE),
        ("BottsDots", LaneMarking.OTHER),
        ("Curb", LaneMarking.OTHER),
    ],
)
def test_marking_names(name, expected):
    assert marking(Named(name)) is expected


def test_marking_values_of_the_carla_library():
    carla = pytest.importorskip("carla")
    assert marking(carla.LaneMarkingType.SolidSolid) is LaneMarking.SOLID_SOLID
    assert marking(int(carla.LaneMarkingType.Broken)) is LaneMarking.BROKEN
    assert marking(int(carla.LaneMarkingType.NONE)) is LaneMarking.NONE


def test_lane_change_options():
    assert lane_change_options(Waypoint(10.0, -2)) == ["left", "right"]
    assert lane_change_options(Waypoint(10.0, -1)) == ["right"]  # left of -1 is the opposite lane
    assert lane_change_options(Waypoint(10.0, -3)) == ["left"]
    assert lane_change_options(Waypoint(10.0, -4)) == []  # a shoulder


def scene():
    ego = Actor(
        1,
        "vehicle.tesla.model3",
        x=50.0,
        y=lane_centre_y(-2),
        light_state=0x20,
        attributes={"base_type": "car"},
    )
    ahead_next_road = Actor(2, "vehicle.audi.tt", x=130.0, y=lane_centre_y(-3))  # road 2, 80 m ahead
    behind_left = Actor(
        3,
        "vehicle.carlamotors.european_hgv",
        x=20.0,
        y=lane_centre_y(-1),
        attributes={"base_type": "truck"},
        light_state=0x08,
    )
    oncoming = Actor(4, "vehicle.audi.a2", x=60.0, y=lane_centre_y(1), yaw=180.0)
    walker = Walker(5, "walker.pedestrian.0003", x=55.0, y=lane_centre_y(-5))
    far = Actor(6, "vehicle.audi.a2", x=170.0, y=lane_centre_y(-2))  # 120 m away
    light = TrafficLight(7, Named("Red"), x=90.0, y=12.0)
    sign = Actor(8, "traffic.speed_limit.90", x=80.0, y=12.0)
    camera = Actor(9, "sensor.camera.rgb", x=50.0, y=lane_centre_y(-2))
    return ego, [ego, ahead_next_road, behind_left, oncoming, walker, far, light, sign, camera]


def test_frame_from_a_scene():
    ego, actors = scene()
    frame = build_frame(
        frame_index=1234,
        timestamp_s=0.05,
        ego=ego,
        actors=actors,
        waypoint_of=waypoint_of,
        range_m=100.0,
        orig_lane_index=None,
        invading_lane=0,
    )
    assert frame.frame_index == 1234 and frame.ego.actor_id == "1"
    assert frame.ego.lane_index == 1 and frame.ego_orig_lane_index == 1 and frame.ego_invading_lane == 0
    assert frame.ego.signals.left_blinker is True and frame.ego.lane_id == -2 and frame.ego.road_id == 1
    by_id = {a.actor_id: a for a in frame.actors}
    assert sorted(by_id) == ["2", "3", "4", "5"]  # far vehicle and camera left out
    assert by_id["2"].lane_index == 2 and by_id["2"].road_id == 2  # matched on the next road
    assert by_id["3"].lane_index == 0 and by_id["3"].kind is ActorKind.TRUCK and by_id["3"].signals.brake
    assert by_id["4"].lane_index is None  # oncoming lane is not in the layout
    assert by_id["5"].kind is ActorKind.PEDESTRIAN and by_id["5"].lane_index is None
    assert [light.state for light in frame.lights] == [LightState.RED]
    assert [(s.kind.value, s.value) for s in frame.signs] == [("speed_limit", 90.0)]


def test_frame_keeps_the_original_lane_index():
    ego, actors = scene()
    frame = build_frame(
        frame_index=2, timestamp_s=0.1, ego=ego, actors=actors, waypoint_of=waypoint_of, orig_lane_index=2
    )
    assert frame.ego_orig_lane_index == 2 and frame.ego_invading_lane is None
