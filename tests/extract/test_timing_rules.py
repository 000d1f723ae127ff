"""Timing relations (TTC and headway, preset "risk") on hand-built scenes with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roadscene2vec.errors import ConfigError
from roadscene2vec.extract import GraphExtractor, load_extraction_config
from roadscene2vec.extract.loader import preset_data, validate_config
from roadscene2vec.extract.relations.timing import _STILL_MPS, time_to_collision
from roadscene2vec.types import Actor, ActorKind, Frame

from .scenes import TIMING, lanes3, moving, timing_edges, triples


@pytest.fixture(scope="module")
def risk():
    return GraphExtractor(load_extraction_config(preset="risk"))





def test_closing_on_a_slower_leader_in_the_lane():
    # Ego at 30 m/s, a car 20 m ahead (centres) at 20 m/s: bumper gap 20 - 4.5 = 15.5 m,
    # TTC = 15.5 / 10 = 1.55 s (TTC_Short: [1.5, 3)), headway = 15.5 / 30 = 0.517 s ([0.5, 1)).
    ex = GraphExtractor(load_extraction_config(preset="risk"))
    frame = Frame(0, 0.0, moving("ego", 0, 0, 30.0), (moving("1", 20.0, 0.0, 20.0),), lanes=lanes3())
    assert timing_edges(ex, frame) == {
        ("car_1", "TTC_Short", "ego"): 1, ("ego", "TTC_Short", "car_1"): 1,
        ("car_1", "Headway_Short", "ego"): 1, ("ego", "Headway_Short", "car_1"): 1,
    }


def test_a_car_in_the_next_lane_at_the_same_speed_has_no_timing_edge(risk):
    frame = Frame(0, 0.0, moving("ego", 0, 0, 30.0), (moving("2", 10.0, -3.5, 30.0),), lanes=lanes3())
    assert timing_edges(risk, frame) == {}


def test_a_faster_leader_pulling_away_gives_neither(risk):
    frame = Frame(0, 0.0, moving("ego", 0, 0, 25.0), (moving("3", 12.0, 0.0, 31.0),), lanes=lanes3())
    assert timing_edges(risk, frame) == {}


def test_headway_reaches_far_beyond_the_distance_bins(risk):
    # 60 m ahead at the same speed 33 m/s: no proximity edge (beyond 25 m), headway 55.5/33 = 1.68 s.
    frame = Frame(0, 0.0, moving("ego", 0, 0, 33.0), (moving("4", 60.0, 0.0, 33.0),), lanes=lanes3())
    graph = risk.extract_frames([frame]).frame(0)
    all_edges = triples(graph, risk.config.relations)
    assert {k for k in all_edges if k[2] == "ego" and k[0] == "car_4"} == {("car_4", "Headway_Medium", "ego")}


def test_crossing_car_on_a_collision_course(risk):
    # Ego east at 10 m/s; a car 20 m ahead and 20 m to the right drives north at 10 m/s. The boxes
    # (ego 4.5 x 1.8, the car turned by 90 deg) overlap along x from t = (20 - 3.15) / 10 and along
    # y from t = (20 - 3.15) / 10 as well: TTC = 1.685 s (TTC_Short); no headway (crossing).
    crossing = moving("5", 20.0, -20.0, 10.0, heading=math.pi / 2)
    frame = Frame(0, 0.0, moving("ego", 0, 0, 10.0), (crossing,))
    assert timing_edges(risk, frame) == {("car_5", "TTC_Short", "ego"): 1, ("ego", "TTC_Short", "car_5"): 1}


def test_overlapping_boxes_are_critical(risk):
    frame = Frame(0, 0.0, moving("ego", 0, 0, 10.0), (moving("6", 3.0, 0.5, 10.0),), lanes=lanes3())
    e = timing_edges(risk, frame)
    assert e[("car_6", "TTC_Critical", "ego")] == 1
    assert e[("car_6", "Headway_Critical", "ego")] == 1  # gap 0 behind a car at the same speed


def test_pedestrians_get_ttc_but_no_headway(risk):
    walker = Actor("7", ActorKind.PEDESTRIAN, (10.0, 0.0, 0.0), 0.0, velocity_mps=(0.0, 0.0, 0.0),
                   size_m=(0.5, 0.5, 1.8))
    frame = Frame(0, 0.0, moving("ego", 0, 0, 8.0), (walker,))
    # Gap 10 - 2.25 - 0.25 = 7.5 m at 8 m/s closing: 0.94 s.
    assert timing_edges(risk, frame) == {("pedestrian_7", "TTC_Critical", "ego"): 1,
                                         ("ego", "TTC_Critical", "pedestrian_7"): 1}


def test_default_preset_has_no_timing_relations():
    cfg = load_extraction_config()
    assert not set(TIMING) & set(cfg.relations)


@settings(max_examples=200, deadline=None)
@given(dx=st.floats(-80, 80), dy=st.floats(-30, 30), vx=st.floats(-40, 40), vy=st.floats(-40, 40),
       rx=st.floats(0.5, 8), ry=st.floats(0.5, 4))
def test_ttc_is_when_the_boxes_first_touch(dx, dy, vx, vy, rx, ry):
    """Property: at the TTC the boxes touch (or overlap now), and just before it they did not."""
    ttc = float(time_to_collision(*(np.array([v]) for v in (dx, dy, vx, vy)), np.array([rx]), np.array([ry]))[0])

    def overlap(t, tol=1e-6):
        # An axis slower than the rule's "still" speed counts as not moving: allow its drift, in
        # the direction of the tolerance (found by hypothesis: dx = rx = 1 m, vx = 1 mm/s, TTC 1 s).
        def reach(v):
            return tol + (math.copysign(abs(v) * t, tol) if abs(v) <= _STILL_MPS else 0.0)

        return abs(dx + vx * t) <= rx + reach(vx) and abs(dy + vy * t) <= ry + reach(vy)

    if math.isinf(ttc):  # never touching: no time where they overlap by more than rounding (1e-6 m)
        assert not any(overlap(t, tol=-1e-6) for t in np.linspace(0, 100, 2001))
    else:
        assert ttc >= 0 and overlap(ttc)
        if ttc > 1e-3:
            assert not overlap(ttc * (1 - 1e-3) - 1e-6)


def test_timing_needs_the_default_rules_and_bins():
    data = preset_data("risk")
    data["timing"] = {"ttc": [], "headway": []}
    with pytest.raises(ConfigError, match="timing"):
        validate_config(data, source="test")
    data = preset_data("risk")
    data["timing"]["ttc"][1]["max_s"] = 1.0
    with pytest.raises(ConfigError, match=r"timing\.ttc\[1\]\.max_s"):
        validate_config(data, source="test")


def test_presets_stack_on_their_base():
    metres, risk = load_extraction_config(preset="metres"), load_extraction_config(preset="risk")
    assert metres.units == risk.units == "metres"
    assert [b.max_distance for b in metres.proximity] == [4, 7, 10, 16, 25]
    assert risk.relations[:16] == load_extraction_config().relations
    with pytest.raises(ConfigError, match="preset"):
        load_extraction_config(preset="fast")
