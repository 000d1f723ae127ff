"""Table schemas of the scene-graph store (Parquet, one file per table per written part).

A store is a folder::

    manifest.json              schema version, extraction config + hash, feature spec, parts, skips
    clips/part-000001.parquet  one row per clip (labels, metadata)
    frames/part-000001.parquet one row per kept frame
    nodes/part-000001.parquet  one row per node of every frame
    edges/part-000001.parquet  one row per edge of every frame

Rows of a part are in clip order, then frame order, then node (edge) row order, so a clip's rows
are contiguous and its offsets follow from ``clips.num_frames`` and ``frames.num_nodes`` /
``frames.num_edges``. String columns that repeat (clip ids, kinds, relations, node ids) are
dictionary-encoded; pandas reads them as categoricals, DuckDB as VARCHAR.

Bump :data:`SCHEMA_VERSION` on every change of these schemas or of their meaning.
"""

from __future__ import annotations

import pyarrow as pa

from roadscene2vec.types.graph import NODE_COLUMNS

#: Version of the on-disk layout. Readers refuse other versions (see ``manifest.read_manifest``).
SCHEMA_VERSION = 1

#: The tables of a store, in write order.
TABLES: tuple[str, ...] = ("clips", "frames", "nodes", "edges")

#: Parquet key-value metadata keys written into every part file.
META_SCHEMA_VERSION = b"roadscene2vec.schema_version"
META_TABLE = b"roadscene2vec.table"

_DICT = pa.dictionary(pa.int32(), pa.string())

CLIPS_SCHEMA = pa.schema(
    [
        pa.field("clip_id", pa.string(), nullable=False),
        pa.field("sequence_number", pa.int64(), nullable=False),
        pa.field("action", pa.string(), nullable=False),
        pa.field("num_frames", pa.int32(), nullable=False),  # frames kept in the store
        pa.field("frame_period_s", pa.float64(), nullable=False),
        pa.field("risk_mean", pa.float64()),  # 1 (safe) .. 5 (risky); null when unrated
        pa.field("risk_count", pa.int32(), nullable=False),
        pa.field("risky_threshold", pa.float64(), nullable=False),
        pa.field("risky", pa.bool_()),  # null when unrated
        pa.field("collision", pa.bool_()),  # null when unknown
        pa.field("collision_frame", pa.int64()),  # source frame number, null if none
        pa.field("ignored", pa.bool_(), nullable=False),
        pa.field("source_path", pa.string(), nullable=False),
        pa.field("metadata_json", pa.string(), nullable=False),
    ]
)

FRAMES_SCHEMA = pa.schema(
    [
        pa.field("clip_id", _DICT, nullable=False),
        pa.field("position", pa.int32(), nullable=False),  # 0-based position among kept frames
        pa.field("frame_index", pa.int64(), nullable=False),  # source frame number
        pa.field("timestamp_s", pa.float64(), nullable=False),
        pa.field("num_nodes", pa.int32(), nullable=False),
        pa.field("num_edges", pa.int32(), nullable=False),
    ]
)

NODES_SCHEMA = pa.schema(
    [
        pa.field("clip_id", _DICT, nullable=False),
        pa.field("frame_index", pa.int64(), nullable=False),
        pa.field("node_row", pa.int32(), nullable=False),  # row within the frame graph
        pa.field("node_id", _DICT, nullable=False),
        pa.field("kind", _DICT, nullable=False),
        pa.field("kind_index", pa.int32(), nullable=False),  # index in manifest node_kinds
    ]
    + [pa.field(name, pa.float32()) for name in NODE_COLUMNS]  # NaN where not applicable
)

EDGES_SCHEMA = pa.schema(
    [
        pa.field("clip_id", _DICT, nullable=False),
        pa.field("frame_index", pa.int64(), nullable=False),
        pa.field("src_row", pa.int32(), nullable=False),
        pa.field("dst_row", pa.int32(), nullable=False),
        pa.field("relation", _DICT, nullable=False),
        pa.field("relation_index", pa.int32(), nullable=False),  # index in manifest relations
    ]
)

SCHEMAS: dict[str, pa.Schema] = {
    "clips": CLIPS_SCHEMA,
    "frames": FRAMES_SCHEMA,
    "nodes": NODES_SCHEMA,
    "edges": EDGES_SCHEMA,
}


def part_file_name(part: int, *, hidden: bool = False) -> str:
    """File name of part number ``part`` (``part-000007.parquet``).

    A hidden name (leading ``_``) is used between writing a part and committing it; pandas,
    pyarrow datasets and this package's reader ignore such files.
    """
    return f"{'_' if hidden else ''}part-{part:06d}.parquet"


def parse_part_file_name(name: str) -> tuple[int, bool] | None:
    """Inverse of :func:`part_file_name`: ``(part, hidden)``, or ``None`` for other names."""
    hidden = name.startswith("_")
    stem = name[1:] if hidden else name
    if not (stem.startswith("part-") and stem.endswith(".parquet")):
        return None
    digits = stem[len("part-") : -len(".parquet")]
    if not digits.isdigit():
        return None
    return int(digits), hidden
