"""Conversions between extracted clips and Arrow tables (vectorised, numpy + pyarrow).

Arrays are built from their buffers (:mod:`.arrow_arrays`), one build per part rather than per
clip: the same tables as ``pa.array``/``from_pylist`` would give, without pyarrow's pandas import.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pyarrow as pa

from roadscene2vec.errors import SceneGraphError
from roadscene2vec.store import arrow_arrays as arrow
from roadscene2vec.store.chunks import concat_graphs
from roadscene2vec.store.records import ClipRecord, ExtractedClip
from roadscene2vec.store.schema import CLIPS_SCHEMA, EDGES_SCHEMA, FRAMES_SCHEMA, NODES_SCHEMA
from roadscene2vec.types.graph import NODE_COLUMNS, GraphBatch
from roadscene2vec.util.codes import renumber_first_seen


def _column(values: list, field: pa.Field) -> pa.Array:
    """One ``clips`` column from Python values (``None`` is null), typed as ``pa.Table.from_pylist`` would."""
    type_ = field.type
    if type_ == pa.string():
        return arrow.strings(values)
    null = np.fromiter((v is None for v in values), dtype=bool, count=len(values))
    filled: list[bool] | list[int] | list[float]
    if type_ == pa.bool_():
        if any(v is not None and not isinstance(v, bool | np.bool_) for v in values):
            raise TypeError(f"{field.name}: expected booleans, found {values[:5]!r}")
        filled = [bool(v) for v in values]
    elif pa.types.is_integer(type_):
        if any(v is not None and (isinstance(v, bool | float) or not isinstance(v, int | np.integer)) for v in values):
            raise TypeError(f"{field.name}: expected integers, found {values[:5]!r}")
        filled = [0 if v is None else v for v in values]
    else:
        filled = [0.0 if v is None else float(v) for v in values]
    dtype = {pa.bool_(): bool, pa.int32(): np.int32, pa.int64(): np.int64, pa.float64(): np.float64}[type_]
    return arrow.numeric(np.asarray(filled, dtype=dtype), type_, null if null.any() else None)


def clips_table(clips: Sequence[ExtractedClip]) -> pa.Table:
    """The ``clips`` table of ``clips`` (one row each, in order)."""
    return records_table([c.record for c in clips])


def records_table(records: Sequence[ClipRecord]) -> pa.Table:
    """The ``clips`` table of ``records`` (one row each, in order)."""
    rows = [r.to_row() for r in records]
    return pa.Table.from_arrays([_column([r[f.name] for r in rows], f) for f in CLIPS_SCHEMA], schema=CLIPS_SCHEMA)


def check_graphs(clip_id: str, graphs: GraphBatch, num_kinds: int, num_relations: int) -> None:
    """Structural checks of a GraphBatch (offsets, vocabulary ranges, edge endpoints)."""
    _check_shapes(clip_id, graphs)
    _check_values(clip_id, graphs, num_kinds, num_relations)


def _check_shapes(clip_id: str, graphs: GraphBatch) -> None:
    """The checks of :func:`check_graphs` that look at shapes and the offsets' ends only (O(1))."""
    frames = graphs.num_frames
    node_ptr, edge_ptr = np.asarray(graphs.node_ptr), np.asarray(graphs.edge_ptr)
    where = f"clip {clip_id!r}"
    if node_ptr.shape != (frames + 1,) or edge_ptr.shape != (frames + 1,):
        raise SceneGraphError(f"{where}: node_ptr/edge_ptr must have {frames + 1} entries")
    if node_ptr[0] != 0 or edge_ptr[0] != 0:
        raise SceneGraphError(f"{where}: node_ptr/edge_ptr must start at 0 and not decrease")
    n, e = int(node_ptr[-1]), int(edge_ptr[-1])
    if len(graphs.node_ids) != n or graphs.node_kind.shape != (n,) or graphs.edge_type.shape != (e,):
        raise SceneGraphError(f"{where}: array lengths disagree with node_ptr[-1]={n} / edge_ptr[-1]={e}")
    if graphs.edge_index.shape != (2, e):
        raise SceneGraphError(f"{where}: edge_index must be [2, {e}], found {graphs.edge_index.shape}")
    for name in NODE_COLUMNS:
        if np.asarray(graphs.node_values[name]).shape != (n,):
            raise SceneGraphError(f"{where}: node column {name!r} must have {n} values")


def _check_values(clip_id: str, graphs: GraphBatch, num_kinds: int, num_relations: int) -> None:
    """The checks of :func:`check_graphs` that hold frame by frame, value by value (shapes checked)."""
    node_ptr, edge_ptr = np.asarray(graphs.node_ptr), np.asarray(graphs.edge_ptr)
    where = f"clip {clip_id!r}"
    if np.any(np.diff(node_ptr) < 0) or np.any(np.diff(edge_ptr) < 0):
        raise SceneGraphError(f"{where}: node_ptr/edge_ptr must start at 0 and not decrease")
    n, e = int(node_ptr[-1]), int(edge_ptr[-1])
    if n and (graphs.node_kind.min() < 0 or graphs.node_kind.max() >= num_kinds):
        raise SceneGraphError(f"{where}: node kind index outside the vocabulary of {num_kinds} kinds")
    if e and (graphs.edge_type.min() < 0 or graphs.edge_type.max() >= num_relations):
        raise SceneGraphError(f"{where}: relation index outside the vocabulary of {num_relations} relations")
    if e:
        counts = np.diff(node_ptr)
        limit = np.repeat(counts, np.diff(edge_ptr))
        if graphs.edge_index.min() < 0 or np.any(graphs.edge_index >= limit):
            raise SceneGraphError(f"{where}: edge endpoint outside its frame's nodes")


def build_tables(
    clips: Sequence[ExtractedClip], node_kinds: Sequence[str], relations: Sequence[str]
) -> dict[str, pa.Table]:
    """The four tables of one part.

    Args:
        clips: Clips in write order.
        node_kinds: Node vocabulary (``kind_index`` -> name).
        relations: Relation vocabulary (``relation_index`` -> name).

    Returns:
        ``{"clips": ..., "frames": ..., "nodes": ..., "edges": ...}``.

    Raises:
        SceneGraphError: A graph is inconsistent or uses an index outside the vocabularies.
    """
    if not clips:
        return part_tables([], _no_graphs(), np.zeros(0, np.int64), np.zeros(0), node_kinds, relations)
    graphs = _checked_concat(clips, len(node_kinds), len(relations))
    frames = np.asarray([c.graphs.num_frames for c in clips], dtype=np.int64)
    stamps = np.concatenate([c.timestamps_s for c in clips])
    return part_tables([c.record for c in clips], graphs, frames, stamps, node_kinds, relations)


def _node_id_column(graphs: GraphBatch) -> pa.DictionaryArray:
    """The ``node_id`` column: ``encode_strings(graphs.node_ids)``, from the extractor's codes when it kept them."""
    coded = graphs.coded_node_ids()
    if coded is None:
        return arrow.encode_strings(graphs.node_ids)
    return arrow.dictionary(*renumber_first_seen(coded.codes, coded.vocabulary))


def _checked_concat(clips: Sequence[ExtractedClip], num_kinds: int, num_relations: int) -> GraphBatch:
    """The clips' graphs one after the other, checked as :func:`check_graphs` checks each clip.

    The shapes clip by clip, the values once over the concatenation: they hold frame by frame
    and value by value, so the concatenation passes exactly when every clip does (checking
    100 clips one by one cost 6 ms of a 0.4 s ingest). When the values fail, the clips are
    checked one by one, so that the error names the clip at fault.
    """
    for clip in clips:
        _check_shapes(clip.clip_id, clip.graphs)
    graphs = concat_graphs([c.graphs for c in clips])
    try:
        _check_values("(a part)", graphs, num_kinds, num_relations)
    except SceneGraphError:
        for clip in clips:
            _check_values(clip.clip_id, clip.graphs, num_kinds, num_relations)
        raise
    return graphs


def _no_graphs() -> GraphBatch:
    ints = np.zeros(0, dtype=np.int64)
    return GraphBatch(frame_index=ints, node_ptr=np.zeros(1, np.int64), node_ids=(), node_kind=ints,
                      node_values={k: np.zeros(0, np.float32) for k in NODE_COLUMNS}, edge_ptr=np.zeros(1, np.int64),
                      edge_index=np.zeros((2, 0), np.int64), edge_type=ints)  # fmt: skip


def part_tables(records: Sequence[ClipRecord] | pa.Table, graphs: GraphBatch, frames_per_clip: np.ndarray,
                timestamps_s: np.ndarray, node_kinds: Sequence[str], relations: Sequence[str]) -> dict[str, pa.Table]:  # fmt: skip
    """The four tables of one part from the graphs of all its clips in one batch (checked already).

    Args:
        records: The clips' rows, in write order, or their ``clips`` table already built
            (re-extraction takes the source's, with the new frame counts).
        graphs: Every frame of the clips, clip after clip (``check_graphs`` passed on it).
        frames_per_clip: int ``[C]`` frames of each clip in ``graphs``.
        timestamps_s: float64 ``[F]`` time of each frame since its clip's start [s].
        node_kinds, relations: The vocabularies (as :func:`build_tables`).

    Returns:
        The tables :func:`build_tables` gives for the same clips.
    """
    if isinstance(records, pa.Table):
        clips_table, clip_ids = records, records.column("clip_id").to_pylist()
    else:
        clips_table, clip_ids = records_table(records), [r.clip_id for r in records]
    num_frames = np.asarray(frames_per_clip, dtype=np.int64)
    node_ptr, edge_ptr = np.asarray(graphs.node_ptr), np.asarray(graphs.edge_ptr)
    nodes_per_frame, edges_per_frame = np.diff(node_ptr), np.diff(edge_ptr)
    frame_clip = np.repeat(np.arange(len(clip_ids)), num_frames)
    frame_index = np.asarray(graphs.frame_index, dtype=np.int64)
    clip_of_frame = arrow.dictionary(frame_clip, clip_ids)
    position = np.arange(frame_index.shape[0]) - np.repeat(np.cumsum(num_frames) - num_frames, num_frames)

    frames_table = pa.Table.from_arrays(
        [
            clip_of_frame,
            arrow.numeric(position.astype(np.int32), pa.int32()),
            arrow.numeric(frame_index, pa.int64()),
            arrow.numeric(np.asarray(timestamps_s, dtype=np.float64), pa.float64()),
            arrow.numeric(arrow.checked_int32(nodes_per_frame, "nodes per frame"), pa.int32()),
            arrow.numeric(arrow.checked_int32(edges_per_frame, "edges per frame"), pa.int32()),
        ],
        schema=FRAMES_SCHEMA,
    )

    # Per-frame values repeated for each node (and edge below): one pass, no [N] frame index to gather by.
    node_row = np.arange(int(nodes_per_frame.sum())) - np.repeat(node_ptr[:-1], nodes_per_frame)
    node_kind = np.asarray(graphs.node_kind, dtype=np.int64)
    values = [arrow.numeric(np.asarray(graphs.node_values[name], np.float32), pa.float32()) for name in NODE_COLUMNS]
    nodes_table = pa.Table.from_arrays(
        [
            arrow.dictionary(np.repeat(frame_clip, nodes_per_frame), clip_ids),
            arrow.numeric(np.repeat(frame_index, nodes_per_frame), pa.int64()),
            arrow.numeric(node_row.astype(np.int32), pa.int32()),
            _node_id_column(graphs),
            arrow.dictionary(node_kind, node_kinds),
            arrow.numeric(node_kind.astype(np.int32), pa.int32()),
            *values,
        ],
        schema=NODES_SCHEMA,
    )

    edge_index = np.asarray(graphs.edge_index).reshape(2, -1)
    edge_type = np.asarray(graphs.edge_type, dtype=np.int64)
    edges_table = pa.Table.from_arrays(
        [
            arrow.dictionary(np.repeat(frame_clip, edges_per_frame), clip_ids),
            arrow.numeric(np.repeat(frame_index, edges_per_frame), pa.int64()),
            arrow.numeric(edge_index[0].astype(np.int32), pa.int32()),
            arrow.numeric(edge_index[1].astype(np.int32), pa.int32()),
            arrow.dictionary(edge_type, relations),
            arrow.numeric(edge_type.astype(np.int32), pa.int32()),
        ],
        schema=EDGES_SCHEMA,
    )
    return {"clips": clips_table, "frames": frames_table, "nodes": nodes_table, "edges": edges_table}
