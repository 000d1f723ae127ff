"""Unknown velocities (image sources): the FrameBatch keeps them unknown and the timing rules use none."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roadscene2vec.extract import FrameBatch, GraphExtractor, load_extraction_config
from roadscene2vec.extract.columnar import batch_from_columns
from roadscene2vec.types import UNKNOWN_VELOCITY, Actor, ActorKind, Frame, TrafficLight, velocity_known
from roadscene2vec.types.columns import FrameColumns

from .scenes import car, lanes3, timing_edges


@pytest.fixture(scope="module")
def risk():
    return GraphExtractor(load_extraction_config(preset="risk"))


def _ego(speed_mps: float | None) -> Actor:
    velocity = UNKNOWN_VELOCITY if speed_mps is None else (speed_mps, 0.0, 0.0)
    return car("ego", 0.0, 0.0, velocity_mps=velocity, size_m=(4.6, 1.9, 1.5))


def test_unknown_velocity_is_all_nan_and_round_trips_through_columns():
    actor = car("1", 10.0, 0.0, velocity_mps=(math.nan, math.nan, math.nan))
    assert actor.velocity_mps is UNKNOWN_VELOCITY and not velocity_known(actor) and math.isnan(actor.speed_mps)
    frame = Frame(0, 0.0, _ego(None), (actor,))
    back = FrameColumns.from_frames([frame]).to_frames()[0]
    assert not velocity_known(back.ego) and not velocity_known(back.actor("1"))


def test_frame_without_the_ego_velocity_holds_relative_velocities():
    config = load_extraction_config(preset="risk")
    assert config.light_kind is not None
    frames = [Frame(0, 0.0, _ego(None), (car("1", 20.0, 0.0, velocity_mps=(-8.0, 0.5, 0.0)),
                                         car("2", 30.0, 3.5, velocity_mps=UNKNOWN_VELOCITY)),
                    lights=(TrafficLight("9", (40.0, 6.0, 4.0)),)),
              Frame(1, 0.1, _ego(20.0), (car("1", 19.2, 0.0, velocity_mps=(12.0, 0.5, 0.0)),),
                    lights=(TrafficLight("9", (39.0, 6.0, 4.0)),))]
    for batch in (FrameBatch.from_frames(frames, config),
                  batch_from_columns(FrameColumns.from_frames(frames), config)):
        v, speed = batch.v_ego_mps, batch.speed_mps
        assert speed is not None
        assert v[0, 0].tolist() == [0.0, 0.0]  # the ego relative to itself
        assert v[0, 1].tolist() == [-8.0, 0.5]  # used as given: relative
        assert np.isnan(v[0, 2]).all()  # unknown stays unknown
        assert np.isnan(speed[0, : batch.num_entities[0]]).all()  # no ground speeds in that frame
        assert batch.node_id[0, 3] == "light_9" and np.isnan(v[0, 3]).all()  # static, but the ego's speed is unknown
        assert v[1, 2] == pytest.approx([-20.0, 0.0])  # a light relative to an ego at 20 m/s
        # With the ego's speed known, velocities are world velocities as for ground truth.
        assert v[1, 1] == pytest.approx([-8.0, 0.5]) and speed[1, :2] == pytest.approx([20.0, math.hypot(12, 0.5)])


def test_touching_car_of_unknown_velocity_gets_no_ttc(risk):
    touching = car("1", 4.0, 0.0, velocity_mps=UNKNOWN_VELOCITY, lane_index=1)
    known = car("1", 4.0, 0.0, velocity_mps=(20.0, 0.0, 0.0), lane_index=1)
    assert timing_edges(risk, Frame(0, 0.0, _ego(20.0), (touching,), lanes=lanes3())) == {}
    edges = timing_edges(risk, Frame(0, 0.0, _ego(20.0), (known,), lanes=lanes3()))
    assert ("car_1", "TTC_Critical", "ego") in edges


def test_ttc_needs_only_the_relative_velocity_and_headway_the_ego_speed(risk):
    lead = car("1", 20.0, 0.0, velocity_mps=(17.0, 0.0, 0.0), lane_index=1)
    world = timing_edges(risk, Frame(0, 0.0, _ego(25.0), (lead,), lanes=lanes3()))
    relative = car("1", 20.0, 0.0, velocity_mps=(-8.0, 0.0, 0.0), lane_index=1)
    no_speed = timing_edges(risk, Frame(0, 0.0, _ego(None), (relative,), lanes=lanes3()))
    # (20 - 4.55) m / 8 m/s = 1.93 s; headway 15.45 m / 25 m/s = 0.62 s
    assert {k[1] for k in world} == {"TTC_Short", "Headway_Short"}
    assert {k[1] for k in no_speed} == {"TTC_Short"}


@settings(max_examples=80, deadline=None)
@given(x=st.floats(-60.0, 80.0), y=st.floats(-8.0, 8.0), rvx=st.floats(-30.0, 30.0), rvy=st.floats(-4.0, 4.0),
       ego_speed=st.floats(0.0, 35.0), heading=st.floats(-0.5, 0.5))
def test_ttc_edges_do_not_depend_on_how_the_velocities_are_given(risk, x, y, rvx, rvy, ego_speed, heading):
    """The same relative motion, given as world velocities (ego speed known) or relative ones (ego
    speed unknown), gives the same TTC edges; headway edges only with the ego speed."""
    kind = ActorKind.CAR
    world = Frame(0, 0.0, _ego(ego_speed), (car("1", x, y, heading, kind=kind, velocity_mps=(rvx + ego_speed, rvy, 0.0)),))
    rel = Frame(0, 0.0, _ego(None), (car("1", x, y, heading, kind=kind, velocity_mps=(rvx, rvy, 0.0)),))
    with_speed, without = timing_edges(risk, world), timing_edges(risk, rel)
    ttc = {k: v for k, v in with_speed.items() if k[1].startswith("TTC")}
    assert without == ttc
