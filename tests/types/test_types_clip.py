"""Frame, Labels and Clip: ordering, ids, the neutral-is-risky default, label arithmetic."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from roadscene2vec.errors import ValidationError
from roadscene2vec.types import (
    DEFAULT_RISKY_THRESHOLD,
    Actor,
    ActorKind,
    Clip,
    Frame,
    Labels,
    Sign,
    TrafficLight,
    outcome_class,
)

EGO = Actor("ego", ActorKind.CAR, (0.0, 0.0, 0.0), 0.0)
CAR = Actor("1", ActorKind.CAR, (10.0, 0.0, 0.0), 0.0)


def _frames(*indices: int) -> tuple[Frame, ...]:
    return tuple(Frame(i, 0.1 * n, EGO, (CAR,)) for n, i in enumerate(indices))


def test_frame_lookup_and_duplicate_ids():
    frame = Frame(3, 0.0, EGO, [CAR])
    assert frame.actors == (CAR,) and frame.actor("ego") is EGO and frame.actor("1") is CAR
    with pytest.raises(KeyError):
        frame.actor("2")
    with pytest.raises(ValidationError, match="duplicate actor id '1'"):
        Frame(3, 0.0, EGO, (CAR, CAR))
    with pytest.raises(ValidationError, match="duplicate actor id 'ego'"):
        Frame(3, 0.0, EGO, (Actor("ego", ActorKind.BUS, (0, 0, 0), 0.0),))
    with pytest.raises(ValidationError, match="frame_index"):
        Frame(True, 0.0, EGO)
    with pytest.raises(ValidationError, match="timestamp_s"):
        Frame(1, float("nan"), EGO)
    with pytest.raises(ValidationError, match="actors"):
        Frame(1, 0.0, EGO, ("car",))
    light = TrafficLight("t", (0, 0, 0))
    with pytest.raises(ValidationError, match="lights: duplicate id 't'"):
        Frame(1, 0.0, EGO, lights=(light, light))
    sign = Sign("s", (0, 0, 0))
    with pytest.raises(ValidationError, match="signs: duplicate id 's'"):
        Frame(1, 0.0, EGO, signs=(sign, sign))
    assert len(Frame(1, 0.0, EGO, lights=(light,), signs=(Sign("t", (0, 0, 0)),)).signs) == 1


def test_neutral_mean_is_risky_by_default():
    assert DEFAULT_RISKY_THRESHOLD == 3.0
    assert Labels(3.0, 1).risky is True
    assert Labels(2.999, 1).risky is False
    assert Labels(3.0, 1, risky_threshold=3.5).risky is False
    assert Labels().risky is None and Labels().is_rated is False
    assert Labels(4.5, 2).centred_mean == 1.5


@given(st.lists(st.integers(1, 5), min_size=1, max_size=30))
def test_with_rating_keeps_the_running_mean(ratings):
    labels = Labels(collision=True, collision_frame=4)
    for rating in ratings:
        labels = labels.with_rating(rating)
    assert labels.risk_count == len(ratings)
    assert labels.risk_mean == pytest.approx(sum(ratings) / len(ratings))
    assert (labels.collision, labels.collision_frame) == (True, 4)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"risk_mean": 0.5, "risk_count": 1}, r"risk_mean: expected a value in \[1, 5\]"),
        ({"risk_mean": 3.0, "risk_count": 0}, "risk_count"),
        ({"risk_mean": None, "risk_count": 2}, "risk_mean"),
        ({"risk_mean": True, "risk_count": 1}, "risk_mean"),
        ({"risk_count": -1}, "risk_count"),
        ({"risky_threshold": 6.0}, "risky_threshold"),
        ({"collision": "yes"}, "collision"),
        ({"collision": False, "collision_frame": 3}, "collision_frame"),
    ],
)
def test_invalid_labels(kwargs, match):
    with pytest.raises(ValidationError, match=match):
        Labels(**kwargs)
    with pytest.raises(ValidationError, match="rating"):
        Labels().with_rating(6)


def test_clip_properties():
    clip = Clip("22_lane_change", _frames(5, 6, 9), 0.05, image_paths={"6": "x/6.jpg"})
    assert clip.sequence_number == 22 and clip.action == "lane_change"
    assert clip.num_frames == 3 and clip.duration_s == pytest.approx(0.2)
    assert clip.image_paths == {6: Path("x/6.jpg")}
    assert Clip("7", _frames(1)).action == ""


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"clip_id": "lanechange_22"}, "clip_id"),
        ({"clip_id": "3/x"}, "clip_id"),
        ({"frames": ()}, "at least one frame"),
        ({"frames": _frames(2, 2)}, "duplicate frame index 2"),
        ({"frames": _frames(3, 1)}, "decreasing frame index 1"),
        ({"frame_period_s": 0.0}, "frame_period_s"),
        ({"labels": {"risk_mean": 3}}, "labels"),
        ({"ignored": 1}, "ignored"),
        ({"image_paths": {99: "a.jpg"}}, r"images for frames \[99\]"),
        ({"labels": Labels(collision=True, collision_frame=42)}, "collision_frame"),
    ],
)
def test_invalid_clips(kwargs, match):
    base = {"clip_id": "1_x", "frames": _frames(1, 2)}
    base.update(kwargs)
    with pytest.raises(ValidationError, match=match):
        Clip(**base)


@pytest.mark.parametrize(
    ("score", "collision", "expected"),
    [(1.0, False, "safe"), (2.99, None, "safe"), (3.0, False, "risky"), (3.99, False, "risky"),
     (4.0, False, "near_miss"), (5.0, False, "near_miss"), (1.0, True, "collision"), (None, None, "unrated"),
     (None, True, "collision")],
)
def test_outcome_classes_at_their_bounds(score, collision, expected):
    labels = Labels(score, 0 if score is None else 1, collision=collision)
    assert labels.outcome == expected == outcome_class(score, collision)
