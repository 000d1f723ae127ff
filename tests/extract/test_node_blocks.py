"""The default rules' node arrays, filled at their positions, equal ``assemble`` of padded blocks and a mask."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from roadscene2vec.extract import GraphExtractor, load_extraction_config
from roadscene2vec.extract.assemble import Edges, assemble, interleave, node_values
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
    merged = interleave(groups, batch.num_frames)
    got, want = rules._nodes(batch, lanes, merged), _blocks(rules, batch, lanes, _with_frames(merged))
    assert got.node_ids == want.node_ids
    for name in ("frame_index", "node_ptr", "node_kind", "edge_ptr", "edge_index", "edge_type"):
        a, b = getattr(got, name), getattr(want, name)
        assert a.dtype == b.dtype and np.array_equal(a, b), name
    for name in NODE_COLUMNS:
        a, b = got.node_values[name], want.node_values[name]
        assert a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True), name


def _with_frames(merged):
    """The merged edges as :class:`Edges`, each with its frame position."""
    frame = np.repeat(np.arange(merged.per_frame.size), merged.per_frame)
    return Edges(frame, merged.index[0], merged.index[1], merged.relation)


@settings(max_examples=30, deadline=None)
@given(sizes=st.lists(st.lists(st.integers(0, 4), min_size=3, max_size=3), min_size=1, max_size=4), seed=st.integers(0, 99))
def test_interleave_merges_frame_by_frame_in_group_order(sizes, seed):
    rng = np.random.default_rng(seed)
    groups = []
    for per_frame in sizes:  # edges per frame of one group, frame-sorted
        frame = np.repeat(np.arange(3), per_frame)
        groups.append(Edges(frame, rng.integers(0, 9, frame.size), rng.integers(0, 9, frame.size),
                            np.full(frame.size, len(groups))))  # fmt: skip
    merged = interleave(groups, 3)
    assert merged.per_frame.dtype == np.int64 and merged.per_frame.tolist() == np.sum(sizes, axis=0).tolist()
    assert merged.index.dtype == np.int64 and merged.index.shape == (2, merged.relation.size)
    # Per frame, group 0's edges, then group 1's ...: a stable sort of the groups' edges by frame.
    whole = Edges.concat(groups)
    want = whole.take(np.argsort(whole.frame, kind="stable"))
    assert np.array_equal(merged.index, np.stack([want.source, want.target]))
    assert merged.relation.dtype == np.int64 and np.array_equal(merged.relation, want.relation)
