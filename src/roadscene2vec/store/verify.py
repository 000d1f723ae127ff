"""Full consistency check of a store that reports every problem and never raises.

Checked: the manifest lists each part and each clip once; every committed part has every table
file, readable, with the content hash recorded at write time (a swapped or damaged file is
found even when it parses), row counts equal to the manifest's and rows in clip order; no
visible part file is left that the manifest does not list.
"""

from __future__ import annotations

from collections import Counter
from typing import Any

import numpy as np
import pyarrow.parquet as pq

from roadscene2vec.store.prepared import describe
from roadscene2vec.store.raw import RAW_TABLES
from roadscene2vec.store.schema import TABLES, parse_part_file_name
from roadscene2vec.util.atomic import file_sha256


def verify_store(store: Any) -> list[str]:
    """Every inconsistency of ``store`` (a :class:`~roadscene2vec.store.reader.SceneGraphStore`), as messages."""
    problems: list[str] = []
    parts = store.manifest.parts
    for number, count in Counter(p.part for p in parts).items():
        if count > 1:
            problems.append(f"manifest.json: part {number} listed {count} times")
    clips = Counter(c for p in parts for c in p.clip_ids)
    for clip_id, count in clips.items():
        if count > 1:
            problems.append(f"manifest.json: clip {clip_id!r} listed {count} times")
    for part in parts:
        problems += _part_problems(store, part)
    listed = {p.part for p in parts}
    for table in TABLES + RAW_TABLES:
        folder = store.root / table
        for path in sorted(folder.iterdir()) if folder.is_dir() else ():
            parsed = parse_part_file_name(path.name)
            if parsed is not None and not parsed[1] and parsed[0] not in listed:
                problems.append(f"{path}: part file not listed in manifest.json (left over or copied in)")
    return problems


def _part_problems(store: Any, part: Any) -> list[str]:
    problems = []
    tables = TABLES + (RAW_TABLES if part.raw else ())
    expected_rows = {"clips": len(part.clip_ids), "frames": part.num_frames, "nodes": part.num_nodes,
                     "edges": part.num_edges}  # fmt: skip
    for name in tables:
        path = store._file(name, part.part)
        if not path.is_file():
            problems.append(f"{path}: committed part file missing")
            continue
        recorded = part.sha256.get(name)
        try:
            if recorded and file_sha256(path) != recorded:
                problems.append(f"{path}: content hash differs from manifest.json (file replaced or damaged)")
                continue
            rows = pq.ParquetFile(path).metadata.num_rows
        except Exception as exc:  # verify reports, never raises: any unreadable file is a finding
            problems.append(f"{path}: unreadable ({describe(exc)})")
            continue
        if name in expected_rows and rows != expected_rows[name]:
            problems.append(f"{path}: {rows} rows, manifest.json says {expected_rows[name]}")
    if problems:
        return problems
    try:
        problems += _order_problems(store, part)
    except Exception as exc:  # as above
        problems.append(f"part {part.part}: cannot be read ({describe(exc)})")
    return problems


def _order_problems(store: Any, part: Any) -> list[str]:
    problems = []
    clip_ids = pq.read_table(store._file("clips", part.part), columns=["clip_id"])["clip_id"].to_pylist()
    if clip_ids != list(part.clip_ids):
        problems.append(f"part {part.part}: clips table lists {clip_ids[:5]}..., manifest.json {list(part.clip_ids)[:5]}...")
        return problems
    data = store._load_part(part.part)
    ids = np.repeat(np.arange(len(part.clip_ids)), np.diff(data.clip_frame_ptr))
    for name, counts in (("frames", None), ("nodes", np.diff(data.frame_node_ptr)), ("edges", np.diff(data.frame_edge_ptr))):
        column = store._read(name, store._file(name, part.part), ["clip_id"])["clip_id"].to_pylist()
        expected = ids if counts is None else np.repeat(ids, counts)
        if column != [part.clip_ids[i] for i in expected]:
            problems.append(f"part {part.part}: {name}.clip_id rows do not follow the clip order")
    return problems
