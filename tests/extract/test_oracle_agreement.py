"""The vectorised extractor agrees with the per-pair oracle on random frames (both rule sets)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roadscene2vec.errors import SceneGraphError
from roadscene2vec.extract import GraphExtractor, load_extraction_config
from roadscene2vec.extract.loader import merge, preset_data, validate_config
from roadscene2vec.types.graph import NODE_COLUMNS

from .oracle import compat_graph, default_graph
from .scenes import carla_frames, comparable, ordered_triples, random_frames, triples

SETTINGS = settings(max_examples=60, deadline=None)


def _check_default(graph, frame, cfg):
    oracle = default_graph(frame, cfg)
    if oracle.lanes_ambiguous:
        assert [i for i in graph.node_ids if not i.startswith("lane_")] == \
            [i for i in oracle.node_ids if not i.startswith("lane_")]
    else:
        assert list(graph.node_ids) == oracle.node_ids
        assert [cfg.node_kinds[k] for k in graph.node_kind] == oracle.node_kinds
    mine = comparable(triples(graph, cfg.relations), oracle, cfg)
    theirs = comparable(oracle.edges, oracle, cfg)
    assert mine == theirs, (sorted(mine - theirs), sorted(theirs - mine))
    for row, node in enumerate(graph.node_ids):
        if node in oracle.values:
            expected = np.asarray(oracle.values[node], dtype=np.float64)
            found = np.asarray([graph.node_values[c][row] for c in NODE_COLUMNS], dtype=np.float64)
            heading_gap = abs(math.remainder(found[4] - expected[4], 2 * math.pi))
            assert heading_gap < 1e-4
            assert np.allclose(np.delete(found, 4), np.delete(expected, 4), atol=2e-3), node


@SETTINGS
@given(frames=st.lists(random_frames(), min_size=1, max_size=4))
def test_default_matches_oracle(frames, default_extractor, default_config):
    frames = [f.__class__(i, f.timestamp_s, f.ego, f.actors, f.lights, f.signs, f.lanes, f.ego_orig_lane_index,
                          f.ego_invading_lane) for i, f in enumerate(frames)]
    batch = default_extractor.extract_frames(frames)
    for position, frame in enumerate(frames):
        _check_default(batch.frame(position), frame, default_config)


# A compat config that relates more kind pairs than the shipped one, to exercise ordered pairs,
# car-car relations and several ranges.
_RICH_COMPAT = validate_config(merge(preset_data("compat"), {"pairs": [
    {"kinds": ["ego_car", "car"], "relations": ["proximity", "directional"], "max_distance": 25},
    {"kinds": ["car", "car"], "relations": ["proximity", "directional"], "max_distance": 16},
    {"kinds": ["moto", "car"], "relations": ["directional"], "max_distance": 25},
    {"kinds": ["ego_car", "bicycle"], "relations": ["proximity"], "max_distance": 10},
]}), source="test")


@pytest.mark.parametrize("rich", [False, True], ids=["shipped", "rich"])
@SETTINGS
@given(frames=st.lists(carla_frames(), min_size=1, max_size=3))
def test_compat_matches_oracle_exactly(frames, rich, compat_config):
    cfg = _RICH_COMPAT if rich else compat_config
    frames = [f.__class__(i, f.timestamp_s, f.ego, f.actors) for i, f in enumerate(frames)]
    expected = []
    for frame in frames:
        try:
            expected.append(compat_graph(frame, cfg))
        except ZeroDivisionError:
            with pytest.raises(SceneGraphError, match="ZeroDivisionError"):
                GraphExtractor(cfg).extract_frames(frames)
            return
    batch = GraphExtractor(cfg).extract_frames(frames)
    for position, oracle in enumerate(expected):
        graph = batch.frame(position)
        assert list(graph.node_ids) == oracle.node_ids
        assert [cfg.node_kinds[k] for k in graph.node_kind] == oracle.node_kinds
        assert ordered_triples(graph, cfg.relations) == oracle.edges


def test_compat_same_position_raises_naming_actors(compat_extractor):
    from roadscene2vec.types import Clip, Frame

    from .scenes import car, ego

    frame = Frame(7, 0.0, ego(name="Tesla Model3"), (car("42", 0.0, 0.0, z=1.0, name="Audi Tt"),))
    with pytest.raises(SceneGraphError, match=r"clip '3_lanechange', frame 7: 'ego' and 'car_42'"):
        compat_extractor.extract_clip(Clip("3_lanechange", (frame,)))
    assert load_extraction_config(rules="compat").rules == "compat"
