"""The default rules' node arrays, filled at their positions, equal ``assemble`` of padded blocks and a mask."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from roadscene2vec.extract import GraphExtractor, load_extraction_config
from roadscene2vec.extract.assemble import Edges, assemble, edge_index, interleave, node_values
from roadscene2vec.extract.relations import assign_lanes
from roadscene2vec.types.graph import NODE_COLUMNS

from .scenes import random_frames

EXTRACTOR = GraphExtractor(load_extraction_config(rules="default"))


def _blocks(rules, batch, lanes, edges):
    """The padded ``[F, M + L + 1]`` construction the rules used before, through ``assemble``."""
    F, M = batch.valid.shape
    L = int(lanes.count.max()) if F else 0
    C = M + L + 1
    ids = np.empty((F, C), dtype=object)
    ids[:, :M] = batch.node_id
    ids[:, M : M + L] = np.asarray([f"lane_{k}" for k in range(L)], dtype=object)[None, :]
    ids[:, -1] = "road"
    kinds = np.empty((F, C), dtype=np.int64)
    kinds[:, :M], kinds[:, M : M + L], kinds[:, -1] = batch.kind, rules.kinds[0], rules.kinds[1]
    mask = np.ones((F, C), dtype=bool)
    mask[:, :M] = batch.valid
    mask[:, M : M + L] = np.arange(L)[None, :] < lanes.count[:, None]
    values = {}
    for name, column in node_values(batch.xy_ego_m, batch.heading_ego_rad, batch.v_ego_mps).items():
        padded = np.full((F, C), np.nan, dtype=np.float32)
        padded[:, :M] = column
        values[name] = padded
    return assemble(batch.frame_index, ids, kinds, mask, values, edges, sorted_by_frame=True)


@settings(max_examples=60, deadline=None)
@given(frames=st.lists(random_frames(), min_size=1, max_size=5))
def test_nodes_equal_the_padded_blocks(frames):
    rules = EXTRACTOR._rules
    batch = EXTRACTOR.batch(frames)
    lanes = assign_lanes(batch, EXTRACTOR.config, EXTRACTOR.tables)
    groups = rules._belonging(batch, lanes)
    groups.append(rules._relations(batch, lanes, *rules._close_pairs(batch)))
    edges, per_frame = interleave(groups, batch.num_frames)
    assert per_frame.dtype == np.int64 and per_frame.tolist() == np.bincount(edges.frame, minlength=len(frames)).tolist()
    got, want = rules._nodes(batch, lanes, edges, per_frame), _blocks(rules, batch, lanes, edges)
    assert got.node_ids == want.node_ids
    for name in ("frame_index", "node_ptr", "node_kind", "edge_ptr", "edge_index", "edge_type"):
        a, b = getattr(got, name), getattr(want, name)
        assert a.dtype == b.dtype and np.array_equal(a, b), name
    for name in NODE_COLUMNS:
        a, b = got.node_values[name], want.node_values[name]
        assert a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True), name


@settings(max_examples=30, deadline=None)
@given(sizes=st.lists(st.lists(st.integers(0, 4), min_size=3, max_size=3), min_size=1, max_size=4), seed=st.integers(0, 99))
def test_interleaved_edges_are_their_own_edge_index_and_others_are_stacked(sizes, seed):
    rng = np.random.default_rng(seed)
    groups = []
    for per_frame in sizes:  # edges per frame of one group, frame-sorted
        frame = np.repeat(np.arange(3), per_frame)
        groups.append(Edges(frame, rng.integers(0, 9, frame.size), rng.integers(0, 9, frame.size),
                            np.full(frame.size, len(groups))))  # fmt: skip
    merged, per_frame = interleave(groups, 3)
    assert per_frame.tolist() == np.sum(sizes, axis=0).tolist()
    block = edge_index(merged)
    assert block.dtype == np.int64 and block.shape == (2, merged.frame.size)
    assert np.array_equal(block, np.stack([merged.source, merged.target]))
    assert merged.frame.size == 0 or np.shares_memory(block, merged.source)  # no copy
    separate = Edges(merged.frame, merged.source.copy(), merged.target.copy(), merged.relation)
    stacked = edge_index(separate)
    assert np.array_equal(stacked, block) and not np.shares_memory(stacked, separate.source)
