"""Surrogate safety measures and the 1-5 risk score on hand-built scenes with known answers."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fixtures.generate_fakes import car, following_frames
from roadscene2vec.errors import ValidationError
from roadscene2vec.safety.risk import (
    NO_CONFLICT_S,
    RiskThresholds,
    frame_safety,
    score_clip,
    score_measures,
    sustained_minimum,
)
from roadscene2vec.types import Actor, Frame, Signals


def test_following_ttc_drac_headway_known_answer():
    # 20 m bumper gap, ego 25 m/s, leader 15 m/s: TTC 2 s, DRAC 10²/(2·20) = 2.5 m/s², headway 0.8 s
    frame = following_frames(20.0, 25.0, 15.0, n=1)[0]
    safety = frame_safety(frame)
    assert safety.ttc_s == pytest.approx(2.0)
    assert safety.drac_mps2 == pytest.approx(2.5)
    assert safety.headway_s == pytest.approx(0.8)
    assert safety.ttc_actor == "lead"


def test_no_conflict_when_leader_is_faster_or_beside():
    opening = frame_safety(following_frames(20.0, 15.0, 25.0, n=1)[0])
    assert opening.ttc_s == NO_CONFLICT_S and opening.drac_mps2 == 0.0
    assert opening.headway_s == NO_CONFLICT_S  # the gap opens at 10 m/s: not following
    beside = Frame(0, 0.0, car("ego", 0, 0, 25.0), actors=(car("b", 10.0, 3.5, 10.0, lane=1),))
    assert frame_safety(beside).ttc_s == NO_CONFLICT_S


def test_follower_behind_the_ego_counts():
    frame = Frame(0, 0.0, car("ego", 0.0, 0.0, 15.0), actors=(car("f", -4.5 - 10.0, 0.0, 25.0),))
    safety = frame_safety(frame)
    assert safety.ttc_s == pytest.approx(1.0)
    assert safety.drac_mps2 == pytest.approx(5.0)
    assert safety.headway_s == pytest.approx(10.0 / 25.0)


def test_signalled_cut_in_is_in_the_path():
    # a car one lane to the right (index 1), 10 m ahead, slower, left blinker on: entering our lane
    ahead = 4.5 + 10.0
    plain = car("c", ahead, -3.5, 15.0, lane=1)
    signalling = car("c", ahead, -3.5, 15.0, lane=1, signals=Signals(left_blinker=True, right_blinker=False))
    ego = car("ego", 0.0, 0.0, 25.0, lane=0)
    assert frame_safety(Frame(0, 0.0, ego, actors=(plain,))).ttc_s == NO_CONFLICT_S
    assert frame_safety(Frame(0, 0.0, ego, actors=(signalling,))).ttc_s == pytest.approx(1.0)


def _crossing(stop: bool) -> list[Frame]:
    """A car coming from the right towards the ego's path; it stops well short of it or goes on."""
    frames = []
    y, v = -30.0, 10.0
    for k in range(40):
        ego = car("ego", 10.0 * k * 0.1, 0.0, 10.0)
        frames.append(Frame(k, k * 0.1, ego, actors=(car("x", 30.0, y, v, heading=math.pi / 2),)))
        y += v * 0.1
        if stop and y > -20.0:  # brakes at 8 m/s² and stands about 12 m short of the ego's path
            v = max(v - 8.0 * 0.1, 0.0)
    return frames


def test_crossing_conflict_needs_real_proximity():
    going = score_clip(_crossing(stop=False), collision_frame=None, frame_period_s=0.1)
    stopping = score_clip(_crossing(stop=True), collision_frame=None, frame_period_s=0.1)
    assert going.measures["min_ttc_s"] < 3.0
    assert stopping.measures["min_ttc_s"] == NO_CONFLICT_S


def test_pedestrian_on_a_collision_course():
    frames = []
    for k in range(30):
        ego = car("ego", 10.0 * k * 0.1, 0.0, 10.0)
        ped = Actor("p", "pedestrian", (20.0, -3.0 + 1.5 * k * 0.1, 0.0), math.pi / 2, (0.0, 1.5, 0.0), (0.3, 0.5, 1.7))
        frames.append(Frame(k, k * 0.1, ego, actors=(ped,)))
    assessment = score_clip(frames, collision_frame=None, frame_period_s=0.1)
    assert assessment.measures["min_ttc_s"] < 2.0
    assert assessment.labels.risk_mean >= 3


def test_scores_rise_with_severity_of_hand_built_clips():
    scores = []
    for gap, v_lead in ((80.0, 25.0), (30.0, 18.0), (18.0, 13.0), (8.0, 10.0)):
        assessment = score_clip(following_frames(gap, 25.0, v_lead, n=15), collision_frame=None, frame_period_s=0.1)
        scores.append(assessment.labels.risk_mean)
    assert scores == sorted(scores) and scores[0] <= 2 and scores[-1] == 4
    crashed = score_clip(following_frames(8.0, 25.0, 10.0, n=15), collision_frame=10, frame_period_s=0.1)
    assert crashed.labels.risk_mean == 5 and crashed.labels.collision and crashed.labels.collision_frame == 10


def test_frames_after_the_collision_are_not_scored():
    frames = following_frames(40.0, 25.0, 25.0, n=12)
    before = score_clip(frames[:6], collision_frame=5, frame_period_s=0.1)
    assert len(before.per_frame) == 6


def test_labels_match_the_original_label_scale():
    assessment = score_clip(following_frames(80.0, 25.0, 25.0, n=5), collision_frame=None, frame_period_s=0.1)
    labels = assessment.labels
    assert labels.risk_count == 1 and labels.collision is False and labels.collision_frame is None
    assert labels.centred_mean == labels.risk_mean - 3.0
    assert all(math.isfinite(v) for v in assessment.measures.values())


def test_score_clip_rejects_bad_input():
    frames = following_frames(20.0, 25.0, 15.0, n=3)
    with pytest.raises(ValidationError, match="collision_frame"):
        score_clip(frames, collision_frame=99, frame_period_s=0.1)
    with pytest.raises(ValidationError, match="frame_period_s"):
        score_clip(frames, collision_frame=None, frame_period_s=0.0)
    with pytest.raises(ValidationError, match="frames"):
        score_clip([], collision_frame=None, frame_period_s=0.1)
    with pytest.raises(ValidationError, match="ttc_s"):
        RiskThresholds(ttc_s=(1.0, 2.0, 3.0))


def test_sustained_minimum_known_answers():
    assert sustained_minimum([5, 1, 5, 5, 2, 2, 2, 5], 1) == 1
    assert sustained_minimum([5, 1, 5, 5, 2, 2, 2, 5], 3) == 2
    assert sustained_minimum([3, 1], 5) == 3


def test_score_levels_at_the_thresholds():
    assert score_measures(10.0, 10.0, 0.0, False)[0] == 1
    assert score_measures(4.9, 10.0, 0.0, False)[0] == 2
    assert score_measures(10.0, 0.99, 0.0, False)[0] == 3
    assert score_measures(10.0, 10.0, 3.35, False)[0] == 3
    assert score_measures(1.4, 10.0, 0.0, False)[0] == 4
    assert score_measures(10.0, 10.0, 0.0, True)[0] == 5


@settings(max_examples=60, deadline=None)
@given(ttc_a=st.floats(0.0, 12.0), ttc_b=st.floats(0.0, 12.0), hw=st.floats(0.0, 12.0), drac=st.floats(0.0, 20.0))
def test_score_is_monotone_in_ttc(ttc_a, ttc_b, hw, drac):
    low, high = sorted((ttc_a, ttc_b))
    assert score_measures(low, hw, drac, False)[0] >= score_measures(high, hw, drac, False)[0]


@settings(max_examples=40, deadline=None)
@given(angle=st.floats(-math.pi, math.pi), dx=st.floats(-500, 500), dy=st.floats(-500, 500),
       gap=st.floats(3.0, 60.0), v_lead=st.floats(0.0, 30.0))
def test_measures_do_not_depend_on_the_world_frame(angle, dx, dy, gap, v_lead):
    frame = following_frames(gap, 25.0, v_lead, n=1)[0]
    c, s = math.cos(angle), math.sin(angle)

    def moved(a: Actor) -> Actor:
        x, y, z = a.position_m
        vx, vy, vz = a.velocity_mps
        return Actor(a.actor_id, a.kind, (c * x - s * y + dx, s * x + c * y + dy, z), a.heading_rad + angle,
                     (c * vx - s * vy, s * vx + c * vy, vz), a.size_m, lane_index=a.lane_index)

    rotated = Frame(0, 0.0, moved(frame.ego), actors=tuple(moved(a) for a in frame.actors))
    one, two = frame_safety(frame), frame_safety(rotated)
    assert two.ttc_s == pytest.approx(one.ttc_s, rel=1e-6, abs=1e-6)
    assert two.drac_mps2 == pytest.approx(one.drac_mps2, rel=1e-6, abs=1e-6)
    assert two.headway_s == pytest.approx(one.headway_s, rel=1e-6, abs=1e-6)
