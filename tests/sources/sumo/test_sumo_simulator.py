"""SumoSimulator end to end: safe clips are collision-free, injected collisions are SUMO-confirmed,
risk rises with severity, runs are deterministic, frames follow the data model's conventions."""

from __future__ import annotations

import statistics

import pytest

from roadscene2vec.errors import ConfigError
from roadscene2vec.sources.protocol import ClipRequest, ClipSimulator

pytestmark = pytest.mark.sumo

SEEDS = (1, 2, 3)


def _run(simulator, scenario, seed, severity=0, injection=None, **extra):
    options = {"severity": severity, **({"injection": injection} if injection else {}), **extra}
    return simulator.simulate(ClipRequest(clip_number=seed, scenario=scenario, seed=seed, options=options))


def test_implements_the_protocol(simulator):
    assert isinstance(simulator, ClipSimulator)
    assert set(simulator.scenarios()) == {"highway-lanechange", "urban"}
    with pytest.raises(ConfigError, match="scenario"):
        _run(simulator, "moon", 1)
    with pytest.raises(ConfigError, match="red_light"):
        _run(simulator, "highway-lanechange", 1, severity=2, injection="red_light")
    assert "red_light" in simulator.injection_kinds("urban")
    assert "red_light" not in simulator.injection_kinds("highway-lanechange")
    assert "cut_in" in simulator.injection_kinds("highway-lanechange") and simulator.injection_kinds("moon") == ()


@pytest.mark.parametrize("scenario", ["highway-lanechange", "urban"])
def test_safe_clips_have_no_collision(simulator, scenario):
    for seed in SEEDS:
        result = _run(simulator, scenario, seed)
        record = result.scenario_record
        assert result.clip.labels.collision is False and result.clip.labels.collision_frame is None
        assert record["ego_collision"] is None and record["injection"] is None
        assert not [c for c in record["collisions"] if c["ego_involved"]]


@pytest.mark.parametrize(
    ("scenario", "kind"),
    [("highway-lanechange", "hard_brake"), ("highway-lanechange", "unsafe_lane_change"),
     ("highway-lanechange", "speeding"), ("urban", "hard_brake")],
)
def test_collision_level_injections_are_confirmed_by_sumo(simulator, scenario, kind):
    for seed in SEEDS:
        result = _run(simulator, scenario, seed, severity=3, injection=kind)
        record, labels = result.scenario_record, result.clip.labels
        assert record["injection"]["kind"] == kind and record["injection"]["applied"]
        assert labels.collision is True, (seed, record["injection"])
        first = record["ego_collision"]
        assert first is not None and "ego" in (first["collider"], first["victim"])
        assert labels.collision_frame == first["frame"]
        assert labels.risk_mean == 5
        frames = [f.frame_index for f in result.clip.frames]
        assert frames[0] < labels.collision_frame <= frames[-1]


def test_risk_rises_with_injected_severity(simulator):
    means = []
    for severity in (0, 1, 2, 3):
        scores = [_run(simulator, "highway-lanechange", seed, severity, "hard_brake").clip.labels.risk_mean
                  for seed in (1, 2, 3, 4)]
        means.append(statistics.mean(scores))
    assert means[0] <= means[1] < means[2] < means[3] == 5.0, means


def test_same_request_same_clip_even_after_other_clips(simulator):
    first = _run(simulator, "urban", 5, severity=2, injection="cut_in")
    _run(simulator, "highway-lanechange", 6)
    again = _run(simulator, "urban", 5, severity=2, injection="cut_in")
    assert first.clip.frames == again.clip.frames
    assert first.clip.labels == again.clip.labels
    assert first.scenario_record == again.scenario_record
    other = _run(simulator, "urban", 6, severity=2, injection="cut_in")
    assert other.clip.frames != first.clip.frames


def test_frames_follow_the_conventions(simulator):
    result = _run(simulator, "highway-lanechange", 2, fps=None)
    clip = result.clip
    assert len(clip.frames) == 100 and clip.frame_period_s == pytest.approx(0.1)
    indices = [f.frame_index for f in clip.frames]
    assert indices == list(range(indices[0], indices[0] + 100))
    assert [round(f.timestamp_s, 6) for f in clip.frames] == [round(0.1 * k, 6) for k in range(100)]
    lanes = result.scenario_record["plan"]["lanes"]
    for frame in clip.frames:
        assert frame.lanes is not None and len(frame.lanes.lanes) == lanes
        assert frame.ego.lane_index == frame.lanes.ego_lane_index
        for actor in frame.actors:
            dx, dy = actor.position_m[0] - frame.ego.position_m[0], actor.position_m[1] - frame.ego.position_m[1]
            assert (dx * dx + dy * dy) ** 0.5 <= 100.0 + 12.0  # radius measured at the front bumper
    first = clip.frames[0]
    assert first.ego_orig_lane_index == lanes - 1 - result.scenario_record["plan"]["ego_lane_sumo"]
    # the ego drives east on the eastbound carriageway: heading close to 0 rad
    assert abs(first.ego.heading_rad) < 0.3 and first.ego.velocity_mps[0] > 0
    assert clip.metadata["lane_change_direction"] in ("left", "right")


def test_urban_frames_have_lights_signs_and_road_users(simulator):
    result = _run(simulator, "urban", 4)
    frames = result.clip.frames
    kinds = {a.kind.value for f in frames for a in f.actors}
    assert {"car", "pedestrian"} <= kinds
    assert any(f.lights for f in frames) and any(f.signs for f in frames)
    states = {light.state.value for f in frames for light in f.lights}
    assert states <= {"red", "yellow", "green", "off", "unknown"} and states & {"red", "green"}


def test_shorter_clips_and_other_frame_rates(simulator):
    result = simulator.simulate(ClipRequest(clip_number=1, scenario="highway-lanechange", seed=3, fps_hz=20.0,
                                            duration_s=2.0, options={}))
    assert len(result.clip.frames) == 40 and result.clip.frame_period_s == pytest.approx(0.05)
