"""The tables are plain Parquet: pandas and DuckDB read them without roadscene2vec."""

from __future__ import annotations

import pandas as pd
import pytest

from fixtures.store_synthetic import synthetic_clips
from roadscene2vec.store import SceneGraphStore

duckdb = pytest.importorskip("duckdb")


@pytest.fixture
def store_root(tmp_path, open_writer):
    clips = synthetic_clips(5, num_frames=4, num_cars=3)
    with open_writer(tmp_path / "s") as writer:
        writer.write(clips[:2])
        writer.write(clips[2:])
    return tmp_path / "s", clips


def test_pandas_reads_every_table(store_root):
    root, clips = store_root
    frames = pd.read_parquet(root / "frames")
    assert len(frames) == 20 and set(frames.columns) >= {"clip_id", "frame_index", "timestamp_s", "num_nodes"}
    nodes = pd.read_parquet(root / "nodes")
    assert str(nodes["kind"].dtype) == "category"
    assert (nodes["kind"] == "ego").sum() == 20
    clips_df = pd.read_parquet(root / "clips")
    assert clips_df["clip_id"].tolist() == [c.clip_id for c in clips]
    assert clips_df["risky"].isna().sum() == sum(c.record.labels.risky is None for c in clips)


def test_duckdb_queries_the_folders_directly(store_root):
    root, clips = store_root
    con = duckdb.connect()
    total = con.execute(f"SELECT count(*) FROM read_parquet('{root}/edges/*.parquet')").fetchone()[0]
    assert total == sum(c.graphs.edge_type.shape[0] for c in clips)
    per_clip = dict(
        con.execute(
            f"SELECT clip_id, sum(num_nodes) FROM read_parquet('{root}/frames/*.parquet') GROUP BY clip_id"
        ).fetchall()
    )
    assert per_clip == {c.clip_id: int(c.graphs.node_ptr[-1]) for c in clips}


def test_store_duckdb_views_join_nodes_and_edges(store_root):
    root, clips = store_root
    con = SceneGraphStore(root).to_duckdb()
    rows = con.execute(
        """
        SELECT s.kind, e.relation, t.kind, count(*) AS n
        FROM edges e
        JOIN nodes s ON s.clip_id = e.clip_id AND s.frame_index = e.frame_index AND s.node_row = e.src_row
        JOIN nodes t ON t.clip_id = e.clip_id AND t.frame_index = e.frame_index AND t.node_row = e.dst_row
        WHERE e.relation = 'isIn' AND s.kind = 'lane'
        GROUP BY ALL
        """
    ).fetchall()
    assert rows == [("lane", "isIn", "road", 3 * 20)]
