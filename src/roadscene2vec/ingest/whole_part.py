"""Re-extraction of one whole source part in a single pass: raw tables -> one batch -> the part's tables.

The general re-extraction (:mod:`.reextract`) rebuilds each clip's columns, extracts the clips,
splits the graphs per clip and converts them back into one part: per-clip work that cost more
than the extraction itself. When every clip of a source part is extracted again, nothing needs
a clip on its own: the raw tables already hold the part's frames clip after clip, so they become
one :class:`~roadscene2vec.types.columns.FrameColumns` (:func:`~roadscene2vec.store.raw.part_columns`),
one extraction pass over all its frames, and the part's tables straight from that one batch
(:func:`~roadscene2vec.store.tables.part_tables`). The tables are those of the general path
(tested table for table).

Anything unusual (tables not in the manifest's clip order, a value that does not convert, a
graph check that fails) returns ``None``, and the caller takes the general path, which reports
the precise error for the clip at fault.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from roadscene2vec.extract import ExtractionConfig
from roadscene2vec.extract.columnar import BATCH_FIELDS, batch_from_columns, select_frames, unread_components
from roadscene2vec.extract.subsample import subsample
from roadscene2vec.store import arrow_arrays as arrow
from roadscene2vec.store.chunks import DEFAULT_PAIR_BUDGET, chunk_positions, concat_graphs
from roadscene2vec.store.prepared import PreparedPart
from roadscene2vec.store.raw import RAW_TABLES, part_columns, raw_columns
from roadscene2vec.store.schema import CLIPS_SCHEMA, part_file_name
from roadscene2vec.store.tables import check_graphs, part_tables
from roadscene2vec.types.columns import FrameColumns

__all__ = ["EXTRACTION_FIELDS", "extract_whole_part", "kept_positions", "read_raw_tables"]


#: The frame columns a re-extraction reads: what the batch is built from, and the frames' times.
EXTRACTION_FIELDS = BATCH_FIELDS | {"timestamp_s"}


def read_raw_tables(root: Path, part: int, columns: dict[str, list[str]] | None = None) -> dict[str, pa.Table]:
    """The five raw-frames tables of one part of the store ``root`` (``columns``: table -> the columns to read).

    ``ParquetFile``, not ``pq.read_table`` (which imports pyarrow.dataset and pandas, ~1 s per
    run); one thread: the files are small, and a thread pool only adds hand-offs on a busy core.
    """
    name = part_file_name(part)
    return {t: pq.ParquetFile(root / t / name).read(columns=None if columns is None else columns[t], use_threads=False)
            for t in RAW_TABLES}  # fmt: skip


def kept_positions(frames_per_clip: np.ndarray, frames_limit: int | None) -> tuple[np.ndarray, np.ndarray]:
    """Part-wide positions of the frames ``frames_limit`` keeps, and the kept frames per clip.

    Args:
        frames_per_clip: int ``[C]`` source frames of each clip, the clips one after the other.
        frames_limit: The config's ``frames_limit`` (``None``: every frame).

    Returns:
        ``(positions [K], kept_per_clip [C])``, int64; each clip's positions as
        :func:`~roadscene2vec.extract.subsample.subsample` picks them from its own frames.
    """
    counts = np.asarray(frames_per_clip, dtype=np.int64)
    if frames_limit is None:
        return np.arange(int(counts.sum()), dtype=np.int64), counts
    starts = np.cumsum(counts) - counts
    kept = [np.asarray(subsample(range(int(n)), frames_limit), dtype=np.int64) + s
            for n, s in zip(counts.tolist(), starts.tolist(), strict=True)]  # fmt: skip
    return np.concatenate(kept or [np.zeros(0, np.int64)]), np.asarray([k.size for k in kept], dtype=np.int64)


def _clips_table(root: Path, part: int, clip_ids: Sequence[str]) -> pa.Table | None:
    """The source part's ``clips`` table, when it holds exactly ``clip_ids`` in that order in the current schema.

    Its rows are the output's but for the frame counts: a clip keeps its identity, labels and
    metadata (the metadata JSON is copied as written, not decoded and encoded again).
    """
    table = pq.ParquetFile(root / "clips" / part_file_name(part)).read(use_threads=False)
    ids = table.column("clip_id").to_pylist()
    if not table.schema.remove_metadata().equals(CLIPS_SCHEMA) or ids != list(clip_ids):
        return None  # an older schema, or another order: the general path rebuilds the rows
    # As ExtractedClip.from_columns derives them from the clip id.
    numbers = [int(clip_id.split("_", 1)[0]) for clip_id in ids]
    actions = [clip_id.split("_", 1)[1] if "_" in clip_id else "" for clip_id in ids]
    if table.column("sequence_number").to_pylist() != numbers or table.column("action").to_pylist() != actions:
        return None
    return table.replace_schema_metadata(None)


def _with_frames(table: pa.Table, kept: np.ndarray) -> pa.Table:
    """``table`` (a ``clips`` table) with ``num_frames`` set to ``kept`` (one count per row)."""
    index = table.schema.get_field_index("num_frames")
    field = table.schema.field(index)
    # Through the buffers, not pa.array: that imports pandas on first use (~0.4 s, store.arrow_arrays).
    return table.set_column(index, field, arrow.numeric(np.asarray(kept, dtype=np.int32), field.type))


def extract_whole_part(root: Path, part: int, clip_ids: Sequence[str], config: ExtractionConfig, extractor,
                       *, pair_budget: int = DEFAULT_PAIR_BUDGET) -> PreparedPart | None:  # fmt: skip
    """Extract every clip of source part ``part`` again with ``config`` (one pass), as a part ready to write.

    Args:
        root: The source store.
        part: The part number; ``clip_ids`` are all its clips, in the manifest's order.
        config: Extraction config.
        extractor: Its ``GraphExtractor`` (``extract_batch`` is called).
        pair_budget: Padded actor pairs per extraction chunk (:mod:`roadscene2vec.store.chunks`).

    Returns:
        The part's four graph tables (its raw tables are the source's, unchanged), or ``None``
        when anything is unusual (see the module docstring).
    """
    try:
        clips = _clips_table(root, part, clip_ids)
        if clips is None:
            return None
        # Only the columns the extraction reads: the raw tables themselves are copied, not rebuilt.
        unread = unread_components(config)
        tables = read_raw_tables(root, part, raw_columns(EXTRACTION_FIELDS, unread))
        found = part_columns(tables, clip_ids, fields=EXTRACTION_FIELDS, unread=unread)
        if found is None:
            return None
        columns, frames_per_clip = found
        del tables, found  # (the columns own what they use)
        positions, kept = kept_positions(frames_per_clip, config.frames_limit)
        held = [select_frames(columns, positions)]
        del columns
        stamps = np.array(held[0].timestamp_s, dtype=np.float64)
        graphs = _extract(held, config, extractor, pair_budget)
        if graphs is None:
            return None
        check_graphs("(a part)", graphs, len(config.node_kinds), len(config.relations))
        if not np.isfinite(stamps).all() or np.any(kept == 0):
            return None  # ExtractedClip refuses these: the general path names the clip
        tables = part_tables(_with_frames(clips, kept), graphs, kept, stamps, config.node_kinds, config.relations)
    except Exception:  # any failure: the general path extracts clip by clip and reports it
        return None
    return PreparedPart(tuple(clip_ids), tuple(str(p) for p in clips.column("source_path").to_pylist()), tables)


def _extract(held: list[FrameColumns], config: ExtractionConfig, extractor, pair_budget: int):
    """Graphs of every frame of the columns ``held`` alone (``None`` when the extractor drops a frame).

    The columns are taken out of ``held``: when the frames are one chunk, they are let go once
    its batch is built, so they are not alive with the rules' arrays (a fifth of the memory at
    the peak of the re-extraction of 100 highway clips, each page of it faulted in anew).
    """
    columns = held.pop()
    num_frames = columns.num_frames
    actors = np.diff(columns.actor_ptr)
    chunks = list(chunk_positions(range(num_frames), actors, pair_budget))
    if len(chunks) == 1:
        batch = batch_from_columns(columns, config)
        del columns
        graphs = extractor.extract_batch(batch)
    else:
        graphs = concat_graphs([extractor.extract_batch(batch_from_columns(select_frames(columns, chunk), config))
                                for chunk in chunks])  # fmt: skip
    return graphs if graphs.num_frames == num_frames else None
