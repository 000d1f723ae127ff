"""Reading hand-written clips of each original layout gives the values computed by hand."""

from __future__ import annotations

import math

import pytest

from roadscene2vec.sources.original import read_clip, read_clip_with_info
from roadscene2vec.sources.original.names import DEFAULT_SIZE_M
from roadscene2vec.types import ActorKind, LaneMarking, LightState, Signals, SignKind


def test_newer_layout_frames_and_timing(newer_clip):
    clip, info = read_clip_with_info(newer_clip)
    assert info.layout == "json"
    assert clip.clip_id == "22_lanechange" and clip.sequence_number == 22 and clip.action == "lanechange"
    assert [f.frame_index for f in clip.frames] == [1000, 1001, 1002]
    assert clip.frame_period_s == 0.05
    assert [f.timestamp_s for f in clip.frames] == pytest.approx([0.0, 0.05, 0.10])


def test_newer_layout_ego_in_world_frame(newer_clip):
    ego = read_clip(newer_clip).frames[1].ego
    # CARLA (100, 60, 0), yaw 90 deg (facing CARLA +y = south), velocity (0, 10, 0) m/s.
    assert ego.actor_id == "ego" and ego.kind is ActorKind.CAR and ego.name == "Tesla Model3"
    assert ego.position_m == (100.0, -60.0, 0.0)
    assert ego.heading_rad == pytest.approx(-math.pi / 2)
    assert ego.velocity_mps == (0.0, -10.0, 0.0)
    # Heading and velocity agree: the ego drives where it points.
    assert math.atan2(ego.velocity_mps[1], ego.velocity_mps[0]) == pytest.approx(ego.heading_rad)
    assert ego.angular_velocity_radps == pytest.approx((0.0, 0.0, -math.radians(30)))
    assert (ego.lane_index, ego.lane_id, ego.road_id) == (1, -2, 10)
    assert ego.signals == Signals()  # the recorded booleans are constants: unknown
    assert ego.acceleration_mps2 is None and ego.size_m == DEFAULT_SIZE_M[ActorKind.CAR]


def test_newer_layout_actor_kinds_and_lanes(newer_clip):
    frames = read_clip(newer_clip).frames
    first, last = frames[0], frames[2]
    kinds = {a.actor_id: a.kind for a in first.actors}
    assert kinds == {"301": ActorKind.TRUCK, "302": ActorKind.MOTORCYCLE, "401": ActorKind.PEDESTRIAN}
    truck = first.actor("301")
    assert truck.position_m == (96.0, -70.0, 0.0) and truck.lane_index == 0
    assert truck.size_m == DEFAULT_SIZE_M[ActorKind.TRUCK]
    moto = first.actor("302")
    assert moto.heading_rad == pytest.approx(math.pi) and moto.velocity_mps == (-3.0, 0.0, 0.0)
    assert first.ego_orig_lane_index == 1
    assert first.ego_invading_lane is None and last.ego_invading_lane == 0
    lanes = first.lanes
    assert lanes.ego_lane_index == 1 and len(lanes.lanes) == 2
    assert lanes.lanes[0].current.position_m == (96.5, -50.0, 0.0)
    assert lanes.lanes[0].ahead[0].position_m == (96.5, -150.0, 0.0)
    assert lanes.lanes[1].current.right_marking is LaneMarking.NONE
    assert lanes.lanes[1].current.left_marking is LaneMarking.BROKEN
    assert (lanes.lanes[1].current.lane_id, lanes.lanes[1].current.road_id) == (-2, 10)


def test_newer_layout_lights_signs_labels_metadata_images(newer_clip):
    clip = read_clip(newer_clip)
    frame = clip.frames[0]
    (light,) = frame.lights
    assert light.light_id == "501" and light.state is LightState.UNKNOWN
    assert light.position_m == (120.0, -40.0, 0.0) and light.heading_rad == pytest.approx(math.pi / 2)
    (sign,) = frame.signs
    assert (sign.kind, sign.value) == (SignKind.SPEED_LIMIT, 30.0)
    # label.txt "-0.5, 2": mean rating 2.5 of 2 ratings, below the neutral 3 -> safe.
    assert clip.labels.risk_mean == 2.5 and clip.labels.risk_count == 2 and clip.labels.risky is False
    assert clip.labels.collision is None
    assert clip.metadata["lane_change_direction"] == "left" and clip.ignored is False
    assert sorted(clip.image_paths) == [1000, 1001, 1002]
    assert clip.image_paths[1000].name == "00001000.jpg"


def test_risky_threshold_is_configurable(newer_clip):
    assert read_clip(newer_clip, risky_threshold=2.5).labels.risky is True
    assert read_clip(newer_clip, risky_threshold=2.6).labels.risky is False


def test_oldest_layout(oldest_clip):
    clip, info = read_clip_with_info(oldest_clip)
    assert info.layout == "txt" and clip.clip_id == "5" and clip.action == ""
    assert [f.frame_index for f in clip.frames] == [100, 101, 102, 103]
    assert clip.frames[3].timestamp_s == pytest.approx(0.15)
    frame = clip.frames[2]
    assert frame.ego.position_m == (12.0, 20.0, 0.0) and frame.ego.kind is ActorKind.CAR
    assert frame.ego.lane_id is None and frame.ego.lane_index is None
    assert frame.actor("77").velocity_mps == (6.0, 0.0, 0.0)
    (lane,) = frame.lanes.lanes
    assert frame.lanes.ego_lane_index == 0
    assert lane.current.width_m == 3.5 and lane.current.lane_type == "Driving"
    assert (lane.current.left_marking, lane.current.right_marking) == (LaneMarking.BROKEN, LaneMarking.SOLID)
    assert lane.current.position_m == frame.ego.position_m and lane.current.lane_change == "unknown"
    # "1.0, 1": one rating of 4 -> risky; no metadata.txt, no ignore.txt.
    assert clip.labels.risk_mean == 4.0 and clip.labels.risky is True
    assert clip.metadata == {} and clip.ignored is False
    assert clip.image_paths[103].suffix == ".png"


def test_intermediate_layout(intermediate_clip):
    clip = read_clip(intermediate_clip)
    assert [f.frame_index for f in clip.frames] == [43989, 43990, 43991, 43992]
    frame = clip.frames[0]
    assert frame.actor("271").kind is ActorKind.BICYCLE
    assert frame.actor("270").position_m == (20.0, 4.0, 0.0)
    assert frame.actor("270").signals == Signals()  # 32/16/8 are enum constants, not states
    layout = frame.lanes
    widths = [lane.current.width_m for lane in layout.lanes]
    assert widths == [4.0, 3.0, 3.5, 3.0]  # far left first
    assert layout.ego_lane_index == 2
    # Ego at (0, 0) heading east: lanes to the left are at +y, offsets from the recorded widths.
    ys = [lane.current.position_m[1] for lane in layout.lanes]
    assert ys == pytest.approx([3.25 + 3.5, 3.25, 0.0, -3.25])
    assert [lane.current.lane_id for lane in layout.lanes] == [1, -1, -2, -3]
    assert layout.lanes[3].current.right_marking is LaneMarking.NONE
    assert layout.lanes[0].current.lane_change == "Both" and layout.lanes[0].current.road_id == 36
    assert clip.ignored is True
    assert clip.labels.risk_mean == 3.0 and clip.labels.risky is True  # neutral counts as risky
