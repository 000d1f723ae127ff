"""FrameGraph invariants and GraphBatch split/concatenate round trip."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from roadscene2vec.errors import SceneGraphError
from roadscene2vec.types.graph import NODE_COLUMNS, FrameGraph, GraphBatch


def _graph(frame: int = 0) -> FrameGraph:
    return FrameGraph(
        frame_index=frame,
        node_ids=("ego", "car_1", "lane_0"),
        node_kind=[0, 1, 5],
        node_values={"x_ego_m": [0.0, 12.0, np.nan], "distance_m": [0.0, 12.0, np.nan]},
        edge_index=[[1, 0, 1], [0, 2, 2]],
        edge_type=[2, 0, 0],
    )


def test_frame_graph_fills_missing_columns_and_lists_triples():
    g = _graph()
    assert g.num_nodes == 3 and g.num_edges == 3
    assert set(g.node_values) == set(NODE_COLUMNS)
    assert np.isnan(g.node_values["vx_ego_mps"]).all() and g.node_values["x_ego_m"].dtype == np.float32
    assert g.edge_triples() == {("car_1", 2, "ego"), ("ego", 0, "lane_0"), ("car_1", 0, "lane_0")}
    assert g.equals(_graph()) and not g.equals(_graph(frame=1))
    assert FrameGraph(0, ("ego",), [0]).edge_index.shape == (2, 0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"node_ids": ("ego", "ego", "x")}, "duplicate node ids"),
        ({"node_kind": [0, 1]}, "node_kind has 2 entries"),
        ({"node_values": {"speed": [1, 2, 3]}}, "unknown node columns"),
        ({"node_values": {"x_ego_m": [1.0]}}, "shape"),
        ({"edge_index": [[0, 3], [1, 1]], "edge_type": [0, 0]}, "outside 0..2"),
        ({"edge_type": [0]}, "3 edges but 1 edge types"),
        ({"edge_index": [0, 1, 2], "edge_type": [0, 0, 0]}, r"\[2, E\]"),
    ],
)
def test_frame_graph_rejects_broken_graphs(kwargs, match):
    base = {
        "frame_index": 0, "node_ids": ("ego", "car_1", "lane_0"), "node_kind": [0, 1, 5],
        "edge_index": [[1, 0, 1], [0, 2, 2]], "edge_type": [2, 0, 0],
    }  # fmt: skip
    base.update(kwargs)
    with pytest.raises(SceneGraphError, match=match):
        FrameGraph(**base)


@st.composite
def graphs(draw, frame: int) -> FrameGraph:
    n = draw(st.integers(1, 5))
    e = draw(st.integers(0, 6))
    ends = st.integers(0, n - 1)
    return FrameGraph(
        frame_index=frame,
        node_ids=tuple(f"n{i}" for i in range(n)),
        node_kind=draw(st.lists(st.integers(0, 8), min_size=n, max_size=n)),
        node_values={"distance_m": draw(st.lists(st.floats(0, 100, width=32), min_size=n, max_size=n))},
        edge_index=[
            draw(st.lists(ends, min_size=e, max_size=e)),
            draw(st.lists(ends, min_size=e, max_size=e)),
        ],
        edge_type=draw(st.lists(st.integers(0, 11), min_size=e, max_size=e)),
    )


@given(st.lists(st.integers(0, 3), min_size=0, max_size=4).flatmap(
    lambda sizes: st.tuples(*[graphs(i) for i in range(len(sizes))])
))  # fmt: skip
def test_batch_round_trip(frame_graphs):
    batch = GraphBatch.from_frame_graphs(list(frame_graphs))
    assert batch.num_frames == len(frame_graphs)
    assert int(batch.node_ptr[-1]) == sum(g.num_nodes for g in frame_graphs)
    back = batch.to_frame_graphs()
    assert len(back) == len(frame_graphs)
    assert all(a.equals(b) for a, b in zip(back, frame_graphs, strict=True))
