"""Timing relations with ``ttc_model: path`` (preset "risk-path"): the risk labeller's TTC and headway.

Hand-built scenes with known answers, and a property: for a car heading the ego's way, the TTC
bin of the graph is the bin of the labeller's TTC (``safety.risk.frame_safety``) on the same frame.
"""

from __future__ import annotations

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from roadscene2vec.extract import GraphExtractor, load_extraction_config
from roadscene2vec.safety.risk import frame_safety
from roadscene2vec.types import Frame, Signals

from .scenes import car, lanes3, moving, timing_edges

TTC_BINS = ((1.5, "TTC_Critical"), (3.0, "TTC_Short"), (5.0, "TTC_Long"))


@pytest.fixture(scope="module")
def path():
    return GraphExtractor(load_extraction_config(preset="risk-path"))


@pytest.fixture(scope="module")
def contact():
    return GraphExtractor(load_extraction_config(preset="risk"))





def both_ways(*relations, other="car_1"):
    return {k: 1 for r in relations for k in ((other, r, "ego"), ("ego", r, other))}


def test_slower_car_signalling_into_the_ego_lane(path, contact):
    # Ego at 30 m/s in lane 1; a car 20 m ahead in lane 2 at 20 m/s with its left blinker on:
    # gap 20 - 4.5 = 15.5 m, TTC 15.5 / 10 = 1.55 s (TTC_Short), headway 15.5 / 30 = 0.52 s.
    other = moving("1", 20.0, -3.5, 20.0, lane_index=2, signals=Signals(left_blinker=True))
    frame = Frame(0, 0.0, moving("ego", 0, 0, 30.0, lane_index=1), (other,), lanes=lanes3())
    assert timing_edges(path, frame) == both_ways("TTC_Short", "Headway_Short")
    assert timing_edges(contact, frame) == {}  # the boxes never touch at constant velocity


def test_the_same_car_without_blinker_is_not_in_the_path(path):
    other = moving("1", 20.0, -3.5, 20.0, lane_index=2)
    frame = Frame(0, 0.0, moving("ego", 0, 0, 30.0, lane_index=1), (other,), lanes=lanes3())
    assert timing_edges(path, frame) == {}


def test_the_ego_blinker_alone_does_not_count_its_recorded_lane_change_does(path):
    ego = moving("ego", 0, 0, 30.0, lane_index=1, signals=Signals(right_blinker=True))
    other = moving("1", 20.0, -3.5, 20.0, lane_index=2)
    assert timing_edges(path, Frame(0, 0.0, ego, (other,), lanes=lanes3())) == {}
    changing = Frame(0, 0.0, ego, (other,), lanes=lanes3(), ego_invading_lane=2)
    assert timing_edges(path, changing) == both_ways("TTC_Short", "Headway_Short")


def test_a_car_beside_drifting_over_is_a_side_conflict(path, contact):
    # Level with the ego in the next lane, drifting towards it at 3 m/s: the boxes would touch in
    # (3.5 - 1.8) / 3 = 0.57 s (contact TTC_Critical); the labeller counts no car-following conflict.
    other = car("1", 0.5, -3.5, 0.0, velocity_mps=(30.0, 3.0, 0.0), lane_index=2, signals=Signals(left_blinker=True))
    frame = Frame(0, 0.0, moving("ego", 0, 0, 30.0, lane_index=1), (other,), lanes=lanes3())
    assert ("car_1", "TTC_Critical", "ego") in timing_edges(contact, frame)
    assert timing_edges(path, frame) == {}


def test_same_lane_leader_is_unchanged(path):
    frame = Frame(0, 0.0, moving("ego", 0, 0, 30.0, lane_index=1), (moving("1", 20.0, 0.0, 20.0, lane_index=1),),
                  lanes=lanes3())
    assert timing_edges(path, frame) == both_ways("TTC_Short", "Headway_Short")


def _bin(ttc_s: float) -> str | None:
    return next((name for bound, name in TTC_BINS if ttc_s < bound), None)


@settings(max_examples=150, deadline=None)
@given(x=st.floats(-70.0, 70.0), lane=st.integers(0, 2), lateral=st.floats(-1.2, 1.2),
       heading=st.floats(-0.4, 0.4), ego_speed=st.floats(0.0, 35.0), speed=st.floats(0.0, 35.0),
       blinker=st.sampled_from([None, "left", "right"]), invading=st.sampled_from([None, 0, 2]))
def test_ttc_bin_matches_the_labeller(path, x, lane, lateral, heading, ego_speed, speed, blinker, invading):
    y = (1 - lane) * 3.5 + lateral
    signals = Signals(left_blinker=blinker == "left", right_blinker=blinker == "right")
    other = moving("1", x, y, speed, heading, lane_index=lane, signals=signals)
    frame = Frame(0, 0.0, moving("ego", 0, 0, ego_speed, lane_index=1), (other,), lanes=lanes3(),
                  ego_invading_lane=invading)
    expected = frame_safety(frame).ttc_s
    assume(all(abs(expected - bound) > 1e-6 for bound, _ in TTC_BINS))  # float32 positions in the graph
    got = {k[1] for k in timing_edges(path, frame) if k[1].startswith("TTC") and k[0] == "ego"}
    assert got == ({_bin(expected)} - {None})
