"""Clip bookkeeping of the recorder: when to request, invade, stop; labels and the sidecar."""

from __future__ import annotations

import pytest

from roadscene2vec.sources.carla.episode import (
    LaneChangeTracker,
    assemble_clip,
    collision_frame_of,
    next_clip_number,
    weather_dict,
)
from roadscene2vec.types import Actor, ActorKind, Frame


def frame(index: int, lane: int, x: float = 0.0) -> Frame:
    ego = Actor("1", ActorKind.CAR, (x, 0.0, 0.0), 0.0, velocity_mps=(20.0, 0.0, 0.0), lane_index=lane)
    return Frame(frame_index=index, timestamp_s=(index - 100) * 0.05, ego=ego)


def tracker(**kw) -> LaneChangeTracker:
    args = {"direction": "left", "fps_hz": 20.0, "request_after_s": 1.0, "settle_s": 0.5, "max_ticks": 200}
    return LaneChangeTracker(**{**args, **kw})


def test_request_at_the_set_time_and_again_until_the_change_starts():
    t = tracker()
    assert [tick for tick in range(65) if t.should_request(tick)] == [20, 40, 60]
    t = tracker()
    requested = []
    for tick in range(65):
        if t.should_request(tick):
            requested.append(tick)
        t.invading_lane(100 + tick, [100 + 25] if tick >= 25 else [])  # a marking crossed at tick 25
    assert requested == [20] and t.requests == 1


def test_lane_change_completes_then_settles():
    t = tracker()
    stops = []
    for tick in range(100):
        t.should_request(tick)
        lane = 2 if tick < 40 else 1  # the ego reaches lane 1 at tick 40
        invading = t.invading_lane(100 + tick, [])
        if tick == 30:
            assert invading == 1  # requested, not yet done
        if tick == 10:
            assert invading is None  # not requested yet
        if t.update(tick, frame(100 + tick, lane), collided=False):
            stops.append(tick)
            break
    assert t.orig_lane == 2 and t.target_lane == 1 and t.completed_tick == 40
    assert stops == [50] and t.stop_reason == "lane_change_done"  # 0.5 s = 10 ticks after


def test_invasion_keeps_the_lane_active_for_half_a_second():
    t = tracker(direction="right")
    t.orig_lane, t.requested_tick, t.completed_tick = 0, 5, 8
    assert t.invading_lane(200, [195]) == 1
    assert t.invading_lane(205, []) == 1
    assert t.invading_lane(206, []) is None


def test_collision_and_time_limit_stop():
    t = tracker()
    assert t.update(0, frame(100, 1), collided=True) and t.stop_reason == "collision"
    t = tracker(max_ticks=3)
    assert [t.update(k, frame(100 + k, 1), collided=False) for k in range(3)] == [False, False, True]
    assert t.stop_reason == "time_limit"


def test_collision_frame_is_the_first_recorded_frame_at_or_after_the_event():
    frames = [frame(100 + k, 1) for k in range(5)]
    assert collision_frame_of(frames, []) is None
    assert collision_frame_of(frames, [{"frame": 103}, {"frame": 102}]) == 102
    assert collision_frame_of(frames, [{"frame": 90}]) == 100
    assert collision_frame_of(frames, [{"frame": 999}]) == 104


def test_next_clip_number():
    assert next_clip_number([]) == 0
    assert next_clip_number(["3_lanechange", "10", "notes", "7_x"]) == 11


def test_weather_keys():
    class Weather:
        cloudiness, precipitation, sun_altitude_angle = 10.0, 0.0, 45.0

    assert weather_dict(Weather()) == {"precipitation": 0.0, "cloudiness": 10.0, "sun_altitude_angle": 45.0}


def test_assembled_clip_has_collision_labels_and_partner():
    frames = [frame(100 + k, 2 if k < 3 else 1, x=20.0 * 0.05 * k) for k in range(6)]
    t = tracker()
    t.orig_lane, t.requested_tick, t.completed_tick, t.stop_reason = 2, 1, 3, "collision"
    collisions = [
        {
            "frame": 105,
            "other_actor_id": "42",
            "other_type_id": "vehicle.audi.tt",
            "normal_impulse_Ns": [1.0, 0.0, 0.0],
        }
    ]
    clip, scenario = assemble_clip(
        clip_number=12,
        frames=frames,
        frame_period_s=0.05,
        tracker=t,
        collisions=collisions,
        invasions=[{"frame": 102, "markings": ["Broken"]}],
        metadata={"simulator": "carla", "cloudiness": 10.0},
        record={"ego_actor_id": "1"},
    )
    assert clip.clip_id == "12_lanechange"
    assert (
        clip.labels.collision is True and clip.labels.collision_frame == 105 and clip.labels.risk_mean == 5.0
    )
    assert clip.metadata["lane_change_direction"] == "left" and clip.metadata["cloudiness"] == 10.0
    assert scenario["collisions"][0]["other_actor_id"] == "42"
    assert scenario["lane_change"] == {
        "direction": "left",
        "from_lane": 2,
        "to_lane": 1,
        "requested_frame": 101,
        "completed_frame": 103,
        "requests": 0,
    }
    assert scenario["stop_reason"] == "collision" and scenario["ego_actor_id"] == "1"
    assert scenario["safety"]["collision"] == 1.0


def test_assembled_clip_without_collision():
    frames = [frame(100 + k, 1, x=1.0 * k) for k in range(4)]
    clip, scenario = assemble_clip(
        clip_number=0,
        frames=frames,
        frame_period_s=0.05,
        tracker=tracker(),
        collisions=[],
        invasions=[],
        metadata={},
        record={},
    )
    assert clip.labels.collision is False and clip.labels.collision_frame is None
    assert 1.0 <= clip.labels.risk_mean < 5.0
    assert scenario["lane_change"]["requested_frame"] is None


@pytest.mark.parametrize("direction,step", [("left", -1), ("right", 1)])
def test_target_lane(direction, step):
    t = tracker(direction=direction)
    t.orig_lane = 2
    assert t.target_lane == 2 + step
