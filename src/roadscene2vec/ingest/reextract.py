"""Store -> store: extract again with another config from the raw-frames tables (no clip JSON).

A store written by ``rs2v extract`` from ground-truth scenes holds every source frame of its
clips in its raw tables (:mod:`.raw`). :func:`reextract_store` reads them part by part (memory
bounded by one part), rebuilds each clip's columns and labels, and extracts and writes them as
a first ingest would, so the graphs equal those extracted from the clip folders with the same
config. Resumable like :func:`.pipeline.extract_dataset`: clips already in the output are skipped.

Output parts follow the source's parts, and the raw-frames tables of a part whose clips are all
re-extracted are copied as they are (not decoded and encoded again); so are its graph tables that
come out bit for bit the source's (:func:`unchanged_graph_tables`: the nodes, when a config
changes only relations). Such a whole part is
extracted in one pass over its raw tables (:mod:`.whole_part`); a part of which some clips are
already in the output, or that the one pass refuses, goes clip by clip.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from roadscene2vec.errors import ConfigError, RoadScene2VecError
from roadscene2vec.extract import ExtractionConfig
from roadscene2vec.ingest.buffer import ClipBuffer
from roadscene2vec.ingest.options import ExtractOptions, ExtractReport, ProgressFn
from roadscene2vec.ingest.whole_part import extract_whole_part
from roadscene2vec.ingest.work import (
    ExtractionOutcome,
    extract_columnar,
    extract_columnar_many,
    graph_extractor,
)
from roadscene2vec.store.arrow_arrays import identical_tables
from roadscene2vec.store.feature_spec import FeatureSpec
from roadscene2vec.store.manifest import ExtractionInfo, PartRecord, read_manifest
from roadscene2vec.store.prepared import PreparedPart, prepare_part
from roadscene2vec.store.raw import RAW_TABLES, columns_of_part
from roadscene2vec.store.records import ClipRecord, SkipRecord
from roadscene2vec.store.schema import META_SCHEMA_VERSION, META_TABLE, SCHEMA_VERSION, TABLES, part_file_name
from roadscene2vec.store.writer import StoreWriter
from roadscene2vec.types.columns import ColumnarClip
from roadscene2vec.util.heap import job_heap


def reextract_store(
    source: str | Path,
    output: str | Path,
    config: ExtractionConfig,
    options: ExtractOptions | None = None,
    *,
    progress: ProgressFn | None = None,
) -> ExtractReport:
    """Extract the clips of the store ``source`` again with ``config`` into the store ``output``.

    Args:
        source: A store with raw-frames tables (made by ``rs2v extract`` from scenes).
        output: The new store (created, appended to or resumed; ``options.overwrite`` clears it).
        config: Extraction config (``extract.ExtractionConfig``).
        options: (default ``ExtractOptions()``) ``on_error``, ``overwrite`` and ``kinematic_features`` apply, and
            ``chunk_clips`` where a part is not copied whole (see the module docstring);
            workers and schedulers do not (the work is one pass over Parquet files).
        progress: Called after each clip with ``(done, total, clip_id)``.

    Raises:
        ConfigError: ``source`` has parts without raw tables, or ``output`` is ``source``.
        SourceFormatError: A raw table is damaged.
    """
    started = time.perf_counter()
    options = options or ExtractOptions()
    source, output = Path(source), Path(output)
    if source.resolve() == output.resolve():
        raise ConfigError(f"--output {output}: is the --from-store store itself; choose another folder")
    manifest = read_manifest(source)
    missing = [p.part for p in manifest.parts if not p.raw]
    if missing:
        raise ConfigError(
            f"{source}: parts {missing[:5]} have no raw-frames tables (the store was made from images, or "
            "before raw tables existed); re-extract from the clip folders with --input instead"
        )
    info = ExtractionInfo.from_config(config)
    spec = (FeatureSpec.with_kinematics if options.kinematic_features else FeatureSpec.one_hot)(info.node_kinds)
    origin = {"root": str(source.resolve()), "name": source.name, "kind": "scenes", "via": "raw-frames tables"}
    writer = StoreWriter.open(output, extraction=info, feature_spec=spec, source=origin, overwrite=options.overwrite)
    total = sum(len(p.clip_ids) for p in manifest.parts)
    report = ExtractReport(store=output, folders=total, recovered=list(writer.recovered))
    skip = options.on_error == "skip"
    buffer = ClipBuffer(writer, report, chunk_clips=options.part_clips(fast_source=True), skip_errors=skip)
    done = 0
    with job_heap():  # no GC walks over the imports' objects; freed memory reused (util.heap)
        try:
            for part in manifest.parts:
                done = _reextract_part(source, part, buffer, config, options, progress, done, total)
        finally:
            try:
                buffer.flush()
            finally:
                writer.close()
                report.store_counts = writer.manifest.counts()
                report.seconds = time.perf_counter() - started
    return report


def _reextract_part(source: Path, part: PartRecord, buffer: ClipBuffer, config: ExtractionConfig,
                    options: ExtractOptions, progress: ProgressFn | None, done: int, total: int) -> int:
    """Extract the clips of one source part; returns the number of clips done so far.

    When every clip of the part is extracted again and none is skipped, they become one output
    part whose raw-frames tables are copies of the source part's (same clips, same order: nothing
    to convert). Otherwise the clips join the write buffer with their raw frames, as at first ingest.
    """
    writer = buffer.writer
    clip_ids = [cid for cid in part.clip_ids if not writer.has_clip(cid)]
    buffer.report.already_stored += len(part.clip_ids) - len(clip_ids)
    if not clip_ids:
        return done
    if len(clip_ids) == len(part.clip_ids):  # the whole part: one pass, no per-clip work
        whole = extract_whole_part(source, part.part, clip_ids, config, graph_extractor(config))
        if whole is not None:
            _write_with_copied_raw(buffer, source, part, whole)
            for clip_id in clip_ids:
                done += 1
                if progress is not None:
                    progress(done, total, clip_id)
            return done
    clips = _part_clips(source, part.part, clip_ids)
    # The whole part in one extraction pass; clip by clip only when it fails (a bad clip).
    outcomes = extract_columnar_many([c for c, _ in clips], config, source_paths=[p for _, p in clips])
    if outcomes is None:
        outcomes = [_extract(clip, clip_source, config, options) for clip, clip_source in clips]
    for clip, _ in clips:
        done += 1
        if progress is not None:
            progress(done, total, clip.clip_id)
    if len(clip_ids) == len(part.clip_ids) and all(o.skip is None for o in outcomes):
        info = writer.manifest.extraction
        try:
            graphs_only = prepare_part([replace(o.clip, raw=None) for o in outcomes if o.clip is not None],
                                       info.node_kinds, info.relations)  # fmt: skip
        except Exception:  # a clip that cannot be converted: the general path below reports it
            graphs_only = None
        if graphs_only is not None:
            _write_with_copied_raw(buffer, source, part, graphs_only)
            return done
    for outcome in outcomes:
        buffer.take(outcome)
    return done


def _write_with_copied_raw(buffer: ClipBuffer, source: Path, part: PartRecord, prepared: PreparedPart) -> None:
    """Write one output part of ``prepared`` graphs whose raw-frames tables are source part ``part``'s
    (hard links where possible, with the digests the source's manifest records), and so are
    its graph tables that came out the same (:func:`unchanged_graph_tables`)."""
    buffer.flush()  # keep clip order
    name = part_file_name(part.part)
    known = {t: part.sha256[t] for t in RAW_TABLES if t in part.sha256}
    unchanged = unchanged_graph_tables(source, part, prepared.tables)
    record = buffer.writer.write(prepared, raw_files={t: source / t / name for t in RAW_TABLES}, raw_sha256=known,
                                 graph_files=unchanged)  # fmt: skip
    assert record is not None  # a whole part has clips
    buffer.count(record)
    for table in unchanged:
        buffer.report.unchanged_tables[table] = buffer.report.unchanged_tables.get(table, 0) + 1


def unchanged_graph_tables(source: Path, part: PartRecord, tables: Mapping[str, pa.Table]) -> dict[str, tuple[Path, str]]:
    """The graph tables of an output part identical to those of the source part ``part`` it re-extracts.

    A config that changes only relations (distance bins, sectors, units of the relation rules:
    what an extraction sweep varies) gives the same nodes, and often the same clips, as the
    source's: those tables are then links of the source's files, not encoded again (the nodes
    table holds most of a part's graph bytes, so a sweep's stores share them on disk too).
    Decided by content, never by config: each candidate file (one whose row count the source's
    manifest gives as ours; for the frames, whose node and edge totals too) is read and compared
    bit for bit (:func:`~roadscene2vec.store.arrow_arrays.identical_tables`); a file of another
    schema version, unreadable or different is written anew.

    Returns:
        Table name -> (the source's file, its digest as the source's manifest records it), for
        :meth:`StoreWriter.write`'s ``graph_files``.
    """
    name = part_file_name(part.part)
    rows = {"clips": len(part.clip_ids), "frames": part.num_frames, "nodes": part.num_nodes, "edges": part.num_edges}
    same_counts = {table: tables[table].num_rows == rows[table] for table in TABLES}
    # The frames table holds each frame's node and edge counts: other totals, another table.
    same_counts["frames"] &= same_counts["nodes"] and same_counts["edges"]
    out = {}
    for table in TABLES:
        known = part.sha256.get(table)
        if known is None or not same_counts[table]:
            continue
        path = source / table / name
        try:
            theirs = pq.ParquetFile(path).read(use_threads=False)
        except (OSError, pa.ArrowException):
            continue  # the general write makes the table; verify() of the source reports its file
        meta = theirs.schema.metadata or {}
        written_as = meta.get(META_TABLE) == table.encode() and meta.get(META_SCHEMA_VERSION) == str(SCHEMA_VERSION).encode()
        if written_as and identical_tables(tables[table], theirs):
            out[table] = (path, known)
    return out


def _part_clips(root: Path, part: int, clip_ids: list[str]) -> list[tuple[ColumnarClip, str]]:
    """The clips ``clip_ids`` of one part, rebuilt from its clips and raw tables, with their source folders."""
    name = part_file_name(part)
    # ParquetFile, not pq.read_table: the latter imports pyarrow.dataset and pandas (~1 s per run).
    rows = {r["clip_id"]: ClipRecord.from_row(r) for r in pq.ParquetFile(root / "clips" / name).read().to_pylist()}
    tables = {t: pq.ParquetFile(root / t / name).read() for t in RAW_TABLES}
    columns = columns_of_part(tables, clip_ids, where=str(root / "raw_frames" / name))
    out = []
    for clip_id in clip_ids:
        r = rows[clip_id]
        clip = ColumnarClip(clip_id, columns[clip_id], r.frame_period_s, r.labels, dict(r.metadata), r.ignored)
        out.append((clip, r.source_path))
    return out


def _extract(clip: ColumnarClip, record_path: str, config: ExtractionConfig, options: ExtractOptions) -> ExtractionOutcome:
    try:
        return extract_columnar(clip, config, source_path=record_path)
    except RoadScene2VecError as exc:
        if options.on_error != "skip":
            raise
        return ExtractionOutcome(record_path, skip=SkipRecord(clip.clip_id, record_path, f"{type(exc).__name__}: {exc}"))
