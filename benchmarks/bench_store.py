"""Store size per 1,000 frames, and write/read throughput against JSON-lines of the same graphs.

Both formats hold the same synthetic clips (``fixtures.store_synthetic``: ~15 nodes, ~37 edges per
frame, six float kinematic columns per node). The baseline writes one JSON object per frame;
reading it back builds the same GraphBatch per clip that the store reader returns. Also
measured: store -> tensors (SceneGraphDataset) and collate vs PyG's Batch.from_data_list.
Every ratio compares two measurements of this run.

Run: ``.venv/bin/python benchmarks/bench_store.py [--clips 200 --frames 50]``.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from roadscene2vec.store import ExtractionInfo, FeatureSpec, SceneGraphStore, StoreWriter
from roadscene2vec.types.graph import NODE_COLUMNS, GraphBatch

# The synthetic clips are the test kit's (tests/fixtures), not part of the package.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from fixtures.store_synthetic import NODE_KINDS, RELATION_COLORS, RELATIONS, synthetic_clips  # noqa: E402


def _folder_bytes(path: Path) -> int:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())


def _timed(fn):
    start = time.perf_counter()
    value = fn()
    return value, time.perf_counter() - start


def write_store(root: Path, clips, chunk: int) -> None:
    info = ExtractionInfo({}, "0" * 64, "default", NODE_KINDS, RELATIONS, RELATION_COLORS)
    with StoreWriter.open(root, extraction=info, feature_spec=FeatureSpec.one_hot(NODE_KINDS)) as writer:
        for start in range(0, len(clips), chunk):
            writer.write(clips[start : start + chunk])


def read_store(root: Path) -> int:
    store = SceneGraphStore(root)
    frames = 0
    for part in store.iter_parts():
        for position in range(len(part.records)):
            frames += part.clip(position).graphs.num_frames
    return frames


def _num(value: float) -> float | None:
    return None if math.isnan(value) else float(value)


def write_jsonl(path: Path, clips) -> None:
    with open(path, "w", encoding="utf-8") as handle:
        for clip in clips:
            g = clip.graphs
            for f in range(g.num_frames):
                n0, n1, e0, e1 = g.node_ptr[f], g.node_ptr[f + 1], g.edge_ptr[f], g.edge_ptr[f + 1]
                record = {
                    "clip_id": clip.clip_id,
                    "frame_index": int(g.frame_index[f]),
                    "timestamp_s": float(clip.timestamps_s[f]),
                    "nodes": [
                        {"id": g.node_ids[i], "kind": NODE_KINDS[int(g.node_kind[i])],
                         **{c: _num(g.node_values[c][i]) for c in NODE_COLUMNS}}  # fmt: skip
                        for i in range(n0, n1)
                    ],
                    "edges": [
                        [int(g.edge_index[0, e]), int(g.edge_index[1, e]), RELATIONS[int(g.edge_type[e])]]
                        for e in range(e0, e1)
                    ],
                }
                handle.write(json.dumps(record) + "\n")


def read_jsonl(path: Path) -> int:
    kind_index = {k: i for i, k in enumerate(NODE_KINDS)}
    relation_index = {r: i for i, r in enumerate(RELATIONS)}
    by_clip: dict[str, list[dict]] = {}
    with open(path, encoding="utf-8") as handle:
        for line in handle:
            record = json.loads(line)
            by_clip.setdefault(record["clip_id"], []).append(record)
    frames = 0
    for records in by_clip.values():
        nodes = [n for r in records for n in r["nodes"]]
        edges = [e for r in records for e in r["edges"]]
        nan = float("nan")
        batch = GraphBatch(
            frame_index=np.array([r["frame_index"] for r in records], np.int64),
            node_ptr=np.cumsum([0] + [len(r["nodes"]) for r in records]),
            node_ids=tuple(n["id"] for n in nodes),
            node_kind=np.array([kind_index[n["kind"]] for n in nodes], np.int64),
            node_values={c: np.array([nan if n[c] is None else n[c] for n in nodes], np.float32) for c in NODE_COLUMNS},
            edge_ptr=np.cumsum([0] + [len(r["edges"]) for r in records]),
            edge_index=np.array([[e[0] for e in edges], [e[1] for e in edges]], np.int64).reshape(2, -1),
            edge_type=np.array([relation_index[e[2]] for e in edges], np.int64),
        )
        frames += batch.num_frames
    return frames


def bench_tensors(root: Path, num_frames_total: int) -> None:
    import torch
    from torch_geometric.data import Batch

    from roadscene2vec.tensorize import SceneGraphDataset, collate_clips

    dataset, seconds = _timed(lambda: SceneGraphDataset(root, unrated="safe").preload())
    print(f"store -> tensors (SceneGraphDataset.preload): {num_frames_total / seconds:,.0f} graphs/s")
    items = [dataset[i] for i in range(min(32, len(dataset)))]
    graphs = sum(i.num_frames for i in items)
    repeats = 20
    _, ours = _timed(lambda: [collate_clips(items) for _ in range(repeats)])
    data_lists = [item.to_data_list() for item in items]
    _, pyg = _timed(lambda: [Batch.from_data_list([d for dl in data_lists for d in dl]) for _ in range(repeats)])
    print(
        f"collate {len(items)} clips ({graphs} graphs): collate_clips {graphs * repeats / ours:,.0f} graphs/s, "
        f"Batch.from_data_list {graphs * repeats / pyg:,.0f} graphs/s -> {pyg / ours:.1f}x faster"
    )
    assert torch.equal(collate_clips(items).edge_index, Batch.from_data_list([d for dl in data_lists for d in dl]).edge_index)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clips", type=int, default=200)
    parser.add_argument("--frames", type=int, default=50, help="frames per clip")
    parser.add_argument("--chunk", type=int, default=32, help="clips per store part")
    args = parser.parse_args()

    clips = synthetic_clips(args.clips, num_frames=args.frames, num_cars=10)
    frames = sum(c.graphs.num_frames for c in clips)
    nodes = sum(int(c.graphs.node_ptr[-1]) for c in clips)
    edges = sum(int(c.graphs.edge_ptr[-1]) for c in clips)
    print(f"data: {len(clips)} clips, {frames} frames, {nodes / frames:.1f} nodes and {edges / frames:.1f} edges per frame")
    workdir = Path(tempfile.mkdtemp(prefix="bench-store-"))
    try:
        _, w_store = _timed(lambda: write_store(workdir / "store", clips, args.chunk))
        _, w_json = _timed(lambda: write_jsonl(workdir / "graphs.jsonl", clips))
        read_frames, r_store = _timed(lambda: read_store(workdir / "store"))
        json_frames, r_json = _timed(lambda: read_jsonl(workdir / "graphs.jsonl"))
        assert read_frames == json_frames == frames
        size_store = _folder_bytes(workdir / "store")
        size_json = (workdir / "graphs.jsonl").stat().st_size
        per_k = 1000 / frames
        print(f"size per 1,000 frames: store {size_store * per_k / 1024:,.1f} KiB, "
              f"JSON-lines {size_json * per_k / 1024:,.1f} KiB -> store is {size_json / size_store:.1f}x smaller")  # fmt: skip
        print(f"write: store {frames / w_store:,.0f} frames/s, JSON-lines {frames / w_json:,.0f} frames/s "
              f"-> {w_json / w_store:.1f}x")  # fmt: skip
        print(f"read (to GraphBatch per clip): store {frames / r_store:,.0f} frames/s, "
              f"JSON-lines {frames / r_json:,.0f} frames/s -> {r_json / r_store:.1f}x")  # fmt: skip
        bench_tensors(workdir / "store", frames)
    finally:
        shutil.rmtree(workdir, ignore_errors=True)


if __name__ == "__main__":
    main()
