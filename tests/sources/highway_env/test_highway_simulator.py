"""HighwayEnvSimulator against the real highway-env: determinism, collisions, lanes, records."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("highway_env")

from roadscene2vec.errors import ConfigError  # noqa: E402
from roadscene2vec.sources.highway_env import HighwayEnvSimulator  # noqa: E402
from roadscene2vec.sources.protocol import ClipRequest, ClipSimulator  # noqa: E402
from roadscene2vec.types import ActorKind  # noqa: E402

pytestmark = pytest.mark.highway

#: A configuration that makes the ego crash into its leader within 3 s for seed 0: it never
#: looks ahead, drives 38-40 m/s and the traffic is dense.
CRASHING = {
    "risky": True,
    "risky_ego_attention_m": 0.0,
    "risky_ego_speed_mps": [38.0, 40.0],
    "vehicles_density": 2.0,
    "vehicles_count": 10,
    "vehicles_behind": 0,
}
SMALL = {"vehicles_count": 10, "vehicles_behind": 2}


def request(
    seed: int, *, seconds: float = 3.0, scenario: str = "highway-lanechange", **options
) -> ClipRequest:
    return ClipRequest(
        clip_number=7, scenario=scenario, seed=seed, fps_hz=10.0, duration_s=seconds, options=options
    )


@pytest.fixture(scope="module")
def sim() -> HighwayEnvSimulator:
    return HighwayEnvSimulator()


@pytest.fixture(scope="module")
def safe_clip(sim):
    return sim.simulate(request(3, seconds=6.0, risky=False, lane_change_window_s=[1.0, 1.5], **SMALL))


def test_is_a_clip_simulator(sim):
    assert isinstance(sim, ClipSimulator)
    assert sim.name == "highway-env"
    assert "highway-lanechange" in sim.scenarios()


def test_same_seed_same_frames_other_seed_other_frames(sim):
    a = sim.simulate(request(11, seconds=2.0, **SMALL))
    b = sim.simulate(request(11, seconds=2.0, **SMALL))
    c = sim.simulate(request(12, seconds=2.0, **SMALL))
    assert a.clip.frames == b.clip.frames
    assert a.scenario_record == b.scenario_record
    assert a.clip.frames != c.clip.frames


def test_frames_count_and_timing(safe_clip):
    clip = safe_clip.clip
    assert clip.num_frames == 60 and clip.frame_period_s == pytest.approx(0.1)
    assert [f.frame_index for f in clip.frames] == list(range(60))
    assert clip.frames[-1].timestamp_s == pytest.approx(5.9)
    assert clip.clip_id == "7_highway-lanechange"


def test_safe_clip_changes_lane_without_collision(safe_clip):
    clip, record = safe_clip.clip, safe_clip.scenario_record
    assert clip.labels.collision is False and clip.labels.collision_frame is None
    assert 1.0 <= clip.labels.risk_mean <= 5.0
    lc = record["lane_change"]
    assert lc["commanded_frame"] is not None and lc["completed_frame"] is not None
    step = -1 if lc["direction"] == "left" else 1
    assert lc["to_lane"] == lc["from_lane"] + step
    first, last = clip.frames[0], clip.frames[-1]
    assert last.ego.lane_index == first.ego.lane_index + step
    assert last.ego_orig_lane_index == first.ego.lane_index
    during = clip.frames[lc["commanded_frame"]]
    assert during.ego_invading_lane == lc["to_lane"]
    blinker = during.ego.signals.left_blinker if step < 0 else during.ego.signals.right_blinker
    assert blinker is True
    assert clip.metadata["lane_change_direction"] == lc["direction"]


def test_risky_configuration_collides_and_labels_the_frame(sim):
    result = sim.simulate(request(0, **CRASHING))
    labels = result.clip.labels
    assert labels.collision is True and labels.risk_mean == 5.0
    frame = labels.collision_frame
    assert frame is not None and frame in {f.frame_index for f in result.clip.frames}
    event = next(e for e in result.scenario_record["collisions"] if e["involves_ego"])
    assert event["frame"] == frame and "ego" in event["actors"] and len(event["actors"]) == 2
    other = next(a for a in event["actors"] if a != "ego")
    crash = result.clip.frames[frame]
    gap = abs(crash.actor(other).position_m[0] - crash.ego.position_m[0])
    assert gap < 12.0  # the partner is next to the ego


def test_safe_version_of_the_same_scene_does_not_collide(sim):
    result = sim.simulate(request(0, **{**CRASHING, "risky": False}))
    assert result.clip.labels.collision is False


def test_lanes_of_every_frame_are_ordered_left_to_right(safe_clip):
    for frame in safe_clip.clip.frames[::10]:
        ys = [lane.current.position_m[1] for lane in frame.lanes.lanes]
        assert ys == sorted(ys, reverse=True) and len(ys) == 4
        for actor in (frame.ego, *frame.actors):
            lane_y = frame.lanes.lanes[actor.lane_index].current.position_m[1]
            assert (
                abs(actor.position_m[1] - lane_y) <= 2.0 + 1e-6
                or actor.signals.left_blinker
                or actor.signals.right_blinker
            )


def test_trucks_are_longer_boxes(sim):
    result = sim.simulate(request(5, seconds=0.5, truck_share=1.0, **SMALL))
    trucks = [a for a in result.clip.frames[0].actors if a.kind is ActorKind.TRUCK]
    assert trucks and all(a.size_m == (10.0, 2.5, 3.5) for a in trucks)
    assert set(result.scenario_record["trucks"]) >= {a.actor_id for a in trucks}


def test_records_are_json(safe_clip):
    json.dumps(safe_clip.clip.metadata, allow_nan=False)
    json.dumps(safe_clip.scenario_record, allow_nan=False)
    assert safe_clip.clip.metadata["simulator"] == "highway-env"
    safety = safe_clip.scenario_record["safety"]
    assert safety["measures"]["risk_score"] == safe_clip.clip.labels.risk_mean
    assert [f["frame"] for f in safety["per_frame"]] == [f.frame_index for f in safe_clip.clip.frames]
    assert safe_clip.road_map.lanes and len(safe_clip.road_map.lanes) == 4


def test_sumo_style_options_are_understood(sim):
    result = sim.simulate(request(2, seconds=0.5, severity=2, lanes=3, vehicles=5))
    assert result.scenario_record["risky"] is True
    assert len(result.clip.frames[0].lanes.lanes) == 3
    assert "severity" in sim.describe_options()


def test_cruise_scenario_keeps_the_lane(sim):
    result = sim.simulate(request(3, seconds=3.0, scenario="highway-cruise", risky=False, **SMALL))
    assert result.scenario_record["lane_change"]["commanded_frame"] is None
    assert "lane_change_direction" not in result.clip.metadata


def test_bad_requests_name_the_problem(sim):
    with pytest.raises(ConfigError, match="scenario"):
        sim.simulate(request(0, scenario="intersection"))
    with pytest.raises(ConfigError, match="lane_count"):
        sim.simulate(request(0, lane_count=3))
    with pytest.raises(ConfigError, match="severity"):
        sim.simulate(request(0, severity=5))
    with pytest.raises(ConfigError, match="truck_share"):
        sim.simulate(request(0, truck_share=2.0))


def test_clip_round_trips_through_the_clip_folder_writer(sim, tmp_path):
    from roadscene2vec.sources.original import read_clip, write_clip

    result = sim.simulate(request(0, **CRASHING))
    folder = write_clip(result.clip, tmp_path, sidecars={"scenario": dict(result.scenario_record)})
    back = read_clip(folder)
    assert back.frames == result.clip.frames and back.labels == result.clip.labels
    assert back.metadata == result.clip.metadata
