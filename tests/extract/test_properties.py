"""Properties on random frames: invariance, symmetry, well-formed graphs, batch independence."""

from __future__ import annotations

import dataclasses
import math
from collections import Counter

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from roadscene2vec.types.graph import NODE_COLUMNS

from .oracle import compat_graph, default_graph
from .scenes import carla_frames, comparable, random_frames, triples

SETTINGS = settings(max_examples=40, deadline=None)


def moved(frame, angle, dx, dy):
    """``frame`` rotated by ``angle`` [rad] about the origin, then shifted by ``(dx, dy)`` [m]."""
    c, s = math.cos(angle), math.sin(angle)

    def point(p):
        return (c * p[0] - s * p[1] + dx, s * p[0] + c * p[1] + dy, p[2])

    def vector(v):
        return (c * v[0] - s * v[1], s * v[0] + c * v[1], v[2])

    def actor(a):
        return dataclasses.replace(a, position_m=point(a.position_m), velocity_mps=vector(a.velocity_mps),
                                   heading_rad=a.heading_rad + angle)

    lanes = frame.lanes
    if lanes is not None:
        lanes = dataclasses.replace(lanes, lanes=tuple(
            dataclasses.replace(lane, current=dataclasses.replace(lane.current, position_m=point(lane.current.position_m)))
            for lane in lanes.lanes))
    return dataclasses.replace(
        frame, ego=actor(frame.ego), actors=tuple(actor(a) for a in frame.actors), lanes=lanes,
        lights=tuple(dataclasses.replace(x, position_m=point(x.position_m), heading_rad=x.heading_rad + angle)
                     for x in frame.lights),
        signs=tuple(dataclasses.replace(x, position_m=point(x.position_m), heading_rad=x.heading_rad + angle)
                    for x in frame.signs))


@SETTINGS
@given(frame=random_frames(), angle=st.floats(-math.pi, math.pi), shift=st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)))
def test_default_relations_survive_global_rotation_and_translation(frame, angle, shift, default_extractor, default_config):
    cfg = default_config
    oracle = default_graph(frame, cfg)
    before = default_extractor.extract_frames([frame]).frame(0)
    after = default_extractor.extract_frames([moved(frame, angle, *shift)]).frame(0)
    assert comparable(triples(before, cfg.relations), oracle, cfg) == comparable(triples(after, cfg.relations), oracle, cfg)
    if not oracle.lanes_ambiguous:
        assert before.node_ids == after.node_ids
    for column in NODE_COLUMNS:
        a, b = before.node_values[column][:len(frame.actors) + 1], after.node_values[column][:len(frame.actors) + 1]
        gap = np.abs(np.remainder(a - b + np.pi, 2 * np.pi) - np.pi) if column == "heading_ego_rad" else np.abs(a - b)
        assert np.all(gap < 5e-3), column


@SETTINGS
@given(frame=carla_frames(), shift=st.tuples(st.integers(-500, 500), st.integers(-500, 500)))
def test_compat_is_invariant_to_integer_translation(frame, shift, compat_extractor):
    try:
        compat_graph(frame, compat_extractor.config)
    except ZeroDivisionError:
        return
    cfg = compat_extractor.config
    a = compat_extractor.extract_frames([frame]).frame(0)
    b = compat_extractor.extract_frames([moved(frame, 0.0, *shift)]).frame(0)
    assert a.node_ids == b.node_ids
    # Distances and angles only see integer differences, so they are exactly invariant. The lane
    # offset rotates absolute coordinates by the ego yaw, whose cosine is inexact (cos 90 deg =
    # 6e-17), so an actor exactly at the threshold may change lanes, as in the original.
    def semantic(graph):
        return Counter(e for e in triples(graph, cfg.relations).elements() if e[1] != "isIn" or "lane" not in e[2])
    assert semantic(a) == semantic(b)


def _proximity_symmetric(graph, cfg):
    names = {b.relation for b in cfg.proximity}
    edges = Counter((s, r, t) for (s, r, t), n in triples(graph, cfg.relations).items() for _ in range(n) if r in names)
    return all(edges[(t, r, s)] == n for (s, r, t), n in edges.items())


@SETTINGS
@given(frames=st.lists(random_frames(), min_size=1, max_size=3))
def test_default_graphs_are_well_formed(frames, default_extractor, default_config):
    cfg = default_config
    frames = [dataclasses.replace(f, frame_index=i) for i, f in enumerate(frames)]
    batch = default_extractor.extract_frames(frames)
    assert batch.num_frames == len(frames)
    for position, frame in enumerate(frames):
        graph = batch.frame(position)  # FrameGraph checks that every endpoint is a node
        src, dst = graph.edge_index
        assert not np.any(src == dst)
        assert graph.edge_type.min(initial=0) >= 0 and graph.edge_type.max(initial=0) < len(cfg.relations)
        assert graph.node_kind.min() >= 0 and graph.node_kind.max() < len(cfg.node_kinds)
        assert max(triples(graph, cfg.relations).values(), default=1) == 1  # no duplicate edges
        pairs = Counter((s, t) for s, r, t in triples(graph, cfg.relations)
                        if r in {x.relation for x in cfg.directional.sectors})
        assert max(pairs.values(), default=1) == 1  # one sector per ordered pair
        assert _proximity_symmetric(graph, cfg)
        alone = default_extractor.extract_frames([frame]).frame(0)
        assert alone.equals(graph)  # a frame's graph does not depend on its batch


@SETTINGS
@given(frames=st.lists(carla_frames(), min_size=1, max_size=3))
def test_compat_proximity_is_symmetric(frames, compat_extractor):
    frames = [dataclasses.replace(f, frame_index=i) for i, f in enumerate(frames)]
    try:
        for frame in frames:
            compat_graph(frame, compat_extractor.config)
    except ZeroDivisionError:
        return
    batch = compat_extractor.extract_frames(frames)
    for position in range(len(frames)):
        assert _proximity_symmetric(batch.frame(position), compat_extractor.config)
