"""Store write -> read round trips: known answers on a hand-built clip, and random graphs."""

from __future__ import annotations

import numpy as np
import pyarrow.parquet as pq
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fixtures.store_synthetic import NODE_KINDS, RELATIONS, synthetic_clips
from roadscene2vec.store import ClipRecord, ExtractedClip, SceneGraphStore
from roadscene2vec.types import Labels
from roadscene2vec.types.graph import NODE_COLUMNS, FrameGraph, GraphBatch


def _record(clip_id: str, frames: int, labels: Labels | None = None) -> ClipRecord:
    number = int(clip_id.split("_")[0])
    return ClipRecord(
        clip_id=clip_id,
        sequence_number=number,
        action=clip_id.partition("_")[2],
        num_frames=frames,
        frame_period_s=0.05,
        labels=labels or Labels(),
        ignored=False,
        source_path=f"/data/{clip_id}",
        metadata={"weather": "rain", "n": 3},
    )


def _two_frame_clip() -> ExtractedClip:
    f0 = FrameGraph(
        frame_index=10,
        node_ids=("ego", "car_1", "lane_0", "road"),
        node_kind=[0, 1, 4, 5],
        node_values={"x_ego_m": [0.0, 7.5, np.nan, np.nan], "distance_m": [0.0, 7.5, np.nan, np.nan]},
        edge_index=[[0, 1, 1, 0, 2], [2, 2, 0, 1, 3]],
        edge_type=[0, 0, 4, 4, 0],
    )
    f1 = FrameGraph(frame_index=12, node_ids=("ego", "road"), node_kind=[0, 5], edge_index=[[0], [1]], edge_type=[0])
    labels = Labels(risk_mean=4.0, risk_count=2, collision=True, collision_frame=12)
    return ExtractedClip(_record("7_lanechange", 2, labels), GraphBatch.from_frame_graphs([f0, f1]), np.array([0.5, 0.6]))


def test_known_clip_rows_and_round_trip(tmp_path, open_writer):
    clip = _two_frame_clip()
    with open_writer(tmp_path / "s") as writer:
        part = writer.write([clip])
    assert (part.num_frames, part.num_nodes, part.num_edges) == (2, 6, 6)
    nodes = pq.read_table(tmp_path / "s" / "nodes" / "part-000001.parquet").to_pylist()
    assert [(r["frame_index"], r["node_row"], r["node_id"], r["kind"]) for r in nodes] == [
        (10, 0, "ego", "ego"), (10, 1, "car_1", "car"), (10, 2, "lane_0", "lane"), (10, 3, "road", "road"),
        (12, 0, "ego", "ego"), (12, 1, "road", "road"),
    ]  # fmt: skip
    assert nodes[1]["x_ego_m"] == 7.5 and np.isnan(nodes[2]["x_ego_m"])
    edges = pq.read_table(tmp_path / "s" / "edges" / "part-000001.parquet").to_pylist()
    assert [(r["src_row"], r["dst_row"], r["relation"]) for r in edges][:3] == [(0, 2, "isIn"), (1, 2, "isIn"), (1, 0, "near")]
    frames = pq.read_table(tmp_path / "s" / "frames" / "part-000001.parquet").to_pylist()
    assert [(r["position"], r["frame_index"], r["timestamp_s"], r["num_nodes"], r["num_edges"]) for r in frames] == [
        (0, 10, 0.5, 4, 5), (1, 12, 0.6, 2, 1),
    ]  # fmt: skip

    store = SceneGraphStore(tmp_path / "s")
    back = store.clip("7_lanechange")
    assert back.record == clip.record
    assert back.record.labels.risky is True and back.record.labels.collision_frame == 12
    assert np.array_equal(back.timestamps_s, [0.5, 0.6])
    for a, b in zip(back.graphs.to_frame_graphs(), clip.graphs.to_frame_graphs(), strict=True):
        assert a.equals(b)
    frame = store.frame_graph("7_lanechange", frame_index=12)
    assert frame.node_ids == ("ego", "road") and frame.edge_triples() == {("ego", 0, "road")}
    assert store.frame_graph("7_lanechange", position=0).num_nodes == 4


def test_many_parts_select_and_verify(tmp_path, open_writer):
    clips = synthetic_clips(9, num_frames=5, num_cars=3)
    with open_writer(tmp_path / "s") as writer:
        for start in range(0, 9, 4):
            writer.write(clips[start : start + 4])
    store = SceneGraphStore(tmp_path / "s")
    assert store.clip_ids == [c.clip_id for c in clips]
    assert store.manifest.counts()["parts"] == 3
    assert store.verify() == []
    risky = store.select(risky=True)
    assert risky == [c.clip_id for c in clips if c.record.labels.risky is True]
    assert store.select(rated=False) == [c.clip_id for c in clips if not c.record.labels.is_rated]
    assert store.select(min_frames=6) == []
    assert store.labels(clips[4].clip_id) == clips[4].record.labels
    for clip in clips:
        got = store.graphs(clip.clip_id)
        assert got.node_ids == clip.graphs.node_ids
        assert np.array_equal(got.edge_index, clip.graphs.edge_index)


def test_missing_clip_and_frame_messages(tmp_path, open_writer):
    with open_writer(tmp_path / "s") as writer:
        writer.write([_two_frame_clip()])
    store = SceneGraphStore(tmp_path / "s")
    try:
        store.graphs("8_nothere")
    except KeyError as exc:
        assert "7_lanechange" in str(exc)
    else:
        raise AssertionError("expected KeyError")
    try:
        store.frame_graph("7_lanechange", frame_index=11)
    except KeyError as exc:
        assert "10, 12" in str(exc)
    else:
        raise AssertionError("expected KeyError")


@st.composite
def frame_graphs(draw, frame_index: int) -> FrameGraph:
    n = draw(st.integers(0, 6))
    ids = draw(st.lists(st.text(min_size=1, max_size=6), min_size=n, max_size=n, unique=True))
    kinds = draw(st.lists(st.integers(0, len(NODE_KINDS) - 1), min_size=n, max_size=n))
    floats = st.floats(width=32, allow_nan=True, allow_infinity=False)
    values = {c: draw(st.lists(floats, min_size=n, max_size=n)) for c in NODE_COLUMNS}
    e = draw(st.integers(0, 8)) if n else 0
    src = draw(st.lists(st.integers(0, max(n - 1, 0)), min_size=e, max_size=e))
    dst = draw(st.lists(st.integers(0, max(n - 1, 0)), min_size=e, max_size=e))
    rel = draw(st.lists(st.integers(0, len(RELATIONS) - 1), min_size=e, max_size=e))
    return FrameGraph(frame_index, ids, kinds, values, np.array([src, dst]).reshape(2, -1), rel)


@st.composite
def extracted_clips(draw, number: int) -> ExtractedClip:
    t = draw(st.integers(0, 4))
    start = draw(st.integers(-5, 10**9))
    graphs = [draw(frame_graphs(start + 3 * k)) for k in range(t)]
    rated = draw(st.booleans())
    labels = Labels(
        risk_mean=draw(st.floats(1, 5)) if rated else None,
        risk_count=draw(st.integers(1, 9)) if rated else 0,
        collision=draw(st.sampled_from([None, False, True])),
    )
    suffix = draw(st.sampled_from(["", "_lanechange", "_x_y"]))
    record = _record(f"{number}{suffix}", t, labels)
    stamps = np.sort(draw(st.lists(st.floats(0, 1e4), min_size=t, max_size=t)))
    return ExtractedClip(record, GraphBatch.from_frame_graphs(graphs), np.asarray(stamps, dtype=np.float64))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_random_round_trip(tmp_path_factory, open_writer, data):
    root = tmp_path_factory.mktemp("store") / "s"
    count = data.draw(st.integers(1, 4))
    clips = [data.draw(extracted_clips(i)) for i in range(count)]
    split = data.draw(st.integers(0, count))
    with open_writer(root) as writer:
        writer.write(clips[:split])
        writer.write(clips[split:])
    store = SceneGraphStore(root)
    assert store.clip_ids == [c.clip_id for c in clips]
    assert store.verify() == []
    for clip in clips:
        back = store.clip(clip.clip_id)
        assert back.record == clip.record
        assert np.array_equal(back.timestamps_s, clip.timestamps_s)
        assert np.array_equal(back.graphs.frame_index, clip.graphs.frame_index)
        for a, b in zip(back.graphs.to_frame_graphs(), clip.graphs.to_frame_graphs(), strict=True):
            assert a.equals(b, atol=0.0)


def test_extracted_clip_checks():
    from fixtures.store_synthetic import synthetic_scene_clip
    from roadscene2vec.errors import ValidationError

    clip = synthetic_scene_clip(1, num_frames=3)
    graphs = GraphBatch.from_frame_graphs([FrameGraph(7, ("ego",), [0])])
    try:
        ExtractedClip.from_clip(clip, graphs, source_path="/x")
    except ValidationError as exc:
        assert "frame 7" in str(exc)
    else:
        raise AssertionError("expected ValidationError")
    good = GraphBatch.from_frame_graphs([FrameGraph(0, ("ego",), [0]), FrameGraph(2, ("ego",), [0])])
    extracted = ExtractedClip.from_clip(clip, good, source_path="/x")
    assert extracted.timestamps_s.tolist() == [0.0, 0.2] and extracted.record.num_frames == 2
