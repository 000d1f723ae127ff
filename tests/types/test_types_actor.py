"""Actor and Signals: validation names the field; values are normalised to tuples of floats."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from roadscene2vec.errors import ValidationError
from roadscene2vec.types import Actor, ActorKind, Signals


def test_defaults_and_normalisation():
    actor = Actor("7", "truck", [1, 2, 3], 0, velocity_mps=[3, 4, 0])
    assert actor.kind is ActorKind.TRUCK
    assert actor.position_m == (1.0, 2.0, 3.0) and all(type(v) is float for v in actor.position_m)
    assert actor.velocity_mps == (3.0, 4.0, 0.0) and actor.heading_rad == 0.0
    assert actor.signals == Signals() and actor.acceleration_mps2 is None


@given(st.floats(-100, 100), st.floats(-100, 100), st.floats(-10, 10))
def test_speed_is_horizontal_norm(vx, vy, vz):
    actor = Actor("a", ActorKind.CAR, (0, 0, 0), 0.0, velocity_mps=(vx, vy, vz))
    assert actor.speed_mps == pytest.approx(math.hypot(vx, vy))
    assert actor.xy_m == (0.0, 0.0)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"actor_id": ""}, "actor_id"),
        ({"actor_id": 5}, "actor_id"),
        ({"kind": "hovercraft"}, "kind"),
        ({"position_m": (0, 0)}, "position_m"),
        ({"position_m": (0, float("nan"), 0)}, "position_m"),
        ({"position_m": (True, 0, 0)}, "position_m"),
        ({"velocity_mps": (0, float("inf"), 0)}, "velocity_mps"),
        ({"velocity_mps": (float("nan"), 0, 0)}, "velocity_mps"),  # unknown is all three NaN
        ({"size_m": (4, 0, 1)}, "size_m"),
        ({"acceleration_mps2": (1, 2)}, "acceleration_mps2"),
        ({"angular_velocity_radps": "fast"}, "angular_velocity_radps"),
        ({"heading_rad": float("nan")}, "heading_rad"),
        ({"heading_rad": False}, "heading_rad"),
        ({"pitch_rad": "up"}, "pitch_rad"),
        ({"lane_index": True}, "lane_index"),
        ({"lane_id": 1.5}, "lane_id"),
        ({"signals": (True, False, None)}, "signals"),
        ({"name": None}, "name"),
    ],
)
def test_invalid_fields_are_named(kwargs, field):
    base = {"actor_id": "a", "kind": ActorKind.CAR, "position_m": (0, 0, 0), "heading_rad": 0.0}
    base.update(kwargs)
    with pytest.raises(ValidationError, match=field):
        Actor(**base)


def test_signals_accept_bool_or_none_only():
    assert Signals(True, None, False).right_blinker is None
    with pytest.raises(ValidationError, match="brake"):
        Signals(brake=1)


def test_frozen():
    actor = Actor("a", ActorKind.CAR, (0, 0, 0), 0.0)
    with pytest.raises(AttributeError):
        actor.heading_rad = 1.0  # type: ignore[misc]
    assert ActorKind.PEDESTRIAN.is_vehicle is False and ActorKind.BUS.is_vehicle is True
