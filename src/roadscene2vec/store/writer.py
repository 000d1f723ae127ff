"""Append clips to a store, one part (one Parquet file per table) per :meth:`StoreWriter.write`.

Commit protocol (a crash at any point leaves every clip either fully in the store or absent):

1. each table of the new part is written atomically under a hidden name
   (``nodes/_part-000007.parquet``), invisible to pandas/pyarrow/DuckDB folder readers;
2. ``manifest.json`` listing the part and its clip ids is replaced atomically: the commit point;
3. the hidden files are renamed to their visible names (``nodes/part-000007.parquet``).

Opening a store for writing recovers: hidden files of committed parts are renamed (step 3 is
rolled forward), hidden files of uncommitted parts and temporaries are deleted (the interrupted
write is rolled back), and the committed clip ids are loaded so a resumed extraction skips them.
A lock (an ``flock`` on ``.writer.lock``, :mod:`.lock`) keeps a second writer out.
"""

from __future__ import annotations

import hashlib
import os
import shutil
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from roadscene2vec.errors import ConfigError, SourceFormatError, ValidationError
from roadscene2vec.store import lock as store_lock
from roadscene2vec.store.feature_spec import FeatureSpec
from roadscene2vec.store.lock import StoreLock
from roadscene2vec.store.manifest import (
    ExtractionInfo,
    Manifest,
    PartRecord,
    manifest_path,
    read_manifest,
    source_provenance,
    utc_now,
    write_manifest,
)
from roadscene2vec.store.prepared import PreparedClip, PreparedPart, prepare_clip, prepare_part
from roadscene2vec.store.raw import RAW_TABLES
from roadscene2vec.store.records import ExtractedClip, SkipRecord
from roadscene2vec.store.schema import (
    META_SCHEMA_VERSION,
    META_TABLE,
    SCHEMA_VERSION,
    TABLES,
    parse_part_file_name,
    part_file_name,
)
from roadscene2vec.util import atomic

LOCK_NAME = ".writer.lock"
#: Codec of part files. LZ4 (Parquet's LZ4_RAW) against zstd level 1, on the 9 tables of 100
#: highway clips (2026-12-25, medians of 9): written in 45 against 61 ms and read in 13 against
#: 27 ms, 12 % larger (7.05 against 6.28 MB). Reading and writing parts is what ingest,
#: re-extraction and training wait for; graph tables are still 16.5x smaller than JSON lines of
#: the same graphs (bench_store.py, 2026-12-25, integer columns delta-encoded; 21.5x with zstd
#: and dictionary pages in an earlier run).
#: Stores written with zstd read as before (the codec is recorded per column chunk).
COMPRESSION = "lz4"


def _dictionary_columns(schema: pa.Schema) -> list[str]:
    """Columns written with Parquet dictionary pages: strings (ids, kinds, names).

    Float columns (positions, features) rarely repeat a value: a dictionary page is built,
    overflows and is abandoned. Integer columns: see :func:`_delta_columns`.
    """
    return [field.name for field in schema if _is_text(field.type)]


def _is_text(kind: pa.DataType) -> bool:
    return pa.types.is_dictionary(kind) or pa.types.is_string(kind) or pa.types.is_large_string(kind)


def _delta_columns(schema: pa.Schema) -> dict[str, str]:
    """64-bit integer columns (frame numbers, lane and road ids) with Parquet's delta encoding.

    They are sorted or repeat in runs, so their deltas pack into a few bits. Against dictionary
    pages, on the 9 tables of 100 highway clips (2026-12-25, best of 15, alternated twice): the
    part files take 31-36 against 43-48 ms to write and 12-14 against 19-23 ms to read, at the
    same size (7.06 against 7.05 MB). Narrower integers (rows within a frame, edge ends, kind
    and relation indices) stay plain, compressed by the codec alone: on the same tables
    (2026-12-25, medians of 15, alternated) that writes them in 48.8 against 53.6 ms (the four
    graph tables 21.5 against 25.1 ms), reads them in 18.0 against 20.2 ms, and the files are
    1 % smaller (an edge's row numbers jump about, and delta-encoded they packed worse).
    Readers of Parquet 2 encodings (pyarrow, DuckDB, Spark, polars) read them; the encoding is
    recorded per column chunk, so older parts read as before.
    """
    return {field.name: "DELTA_BINARY_PACKED" for field in schema
            if pa.types.is_integer(field.type) and field.type.bit_width == 64}  # fmt: skip


#: Columns with min/max statistics in part files: frame numbers, which a query may filter on
#: (DuckDB and pyarrow skip a part whose frames are out of range). Statistics of every column
#: cost a quarter of the write time of the graph tables and serve no reader. Clip ids have none
#: since 2026-12-25: computing them over a dictionary column took 5.8 of 48 ms for the 9 tables
#: of 100 highway clips (medians of 15), and they could not skip a part: clip ids ("0_...",
#: "57_...", "100_...") sort as strings, so a part's min/max spans nearly all ids (the manifest
#: lists each part's clips, which is how this package finds a clip).
STATISTICS_COLUMNS = ("frame_index",)


def _statistics_columns(schema: pa.Schema) -> list[str]:
    return [name for name in STATISTICS_COLUMNS if name in schema.names]


#: Tables up to this size in memory [bytes] are encoded into memory, hashed there and written in
#: one call; larger ones are written to their file by the Parquet writer and hashed from it.
IN_MEMORY_TABLE_BYTES = 64 * 2**20


def _write_part_file(table: pa.Table, path: Path) -> str:
    """Write ``table`` as the Parquet file ``path`` (atomically); returns the file's SHA-256 (hex).

    A part's tables are small (of 32 highway clips, the largest holds 4.5 MB and encodes to
    1.1 MB): encoded into memory, their bytes are hashed without reading the file back, and the
    writer skips the per-file setup of pyarrow's file system layer (0.5 against 0.2 ms CPU for an
    empty table; a part has 9 files).
    """
    options = {"compression": COMPRESSION, "use_dictionary": _dictionary_columns(table.schema),
               "column_encoding": _delta_columns(table.schema),
               "write_statistics": _statistics_columns(table.schema)}  # fmt: skip
    if table.nbytes > IN_MEMORY_TABLE_BYTES:  # memory stays bounded: no second copy of a big table
        with atomic.atomic_path(path) as tmp:
            pq.write_table(table, tmp, **options)
        return atomic.file_sha256(path)
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink, **options)
    data = sink.getvalue()
    with atomic.atomic_path(path) as tmp, open(tmp, "wb") as handle:
        handle.write(data)
    return hashlib.sha256(data).hexdigest()


def _link_or_copy(source: Path, target: Path) -> None:
    """``target`` (created atomically) holds ``source``'s bytes: a hard link, or a copy where the
    file system refuses one (another device, no links). Linking a part's raw tables costs 0.2 ms
    against 10 ms to copy and hash them (100 highway clips) and stores them once on disk."""
    with atomic.atomic_path(target) as tmp:
        tmp.unlink()
        try:
            os.link(source, tmp)
        except OSError:
            shutil.copyfile(source, tmp)


class StoreLockedError(ConfigError):
    """Another writer holds the store's lock."""


def _acquire_lock(root: Path) -> StoreLock:
    taken = store_lock.acquire(root / LOCK_NAME)
    if isinstance(taken, str):
        raise StoreLockedError(
            f"{root}: another writer ({taken}) is writing this store; wait for it to finish "
            "(the lock is released when that process ends, however it ends)"
        )
    return taken


class StoreWriter:
    """Writer of a scene-graph store; use :meth:`open` (and ``with``, or :meth:`close`).

    Attributes:
        root: Store folder.
        manifest: The last committed manifest.
        recovered: Files removed or renamed by crash recovery when opening.
    """

    def __init__(self, root: Path, manifest: Manifest, lock: StoreLock, recovered: list[str]) -> None:
        self.root = root
        self.manifest = manifest
        self.recovered = recovered
        self._lock: StoreLock | None = lock
        self._paths: dict[str, str] = {}
        self._skipped: dict[str, SkipRecord] = {s.clip_id: s for s in manifest.skipped}
        self._dirty = False
        for p in manifest.parts:
            # ParquetFile, not pq.read_table: the latter imports pyarrow.dataset and pandas (~1 s).
            table = pq.ParquetFile(self._file("clips", p.part)).read(columns=["clip_id", "source_path"])
            self._paths.update(zip(table["clip_id"].to_pylist(), table["source_path"].to_pylist(), strict=True))

    @classmethod
    def open(
        cls,
        root: str | Path,
        *,
        extraction: ExtractionInfo,
        feature_spec: FeatureSpec,
        source: Mapping[str, Any] | None = None,
        overwrite: bool = False,
    ) -> StoreWriter:
        """Create a store, or open an existing one to append to (and resume) it.

        Args:
            root: Store folder (created if missing; must be empty or a store).
            extraction: Config and vocabularies; an existing store must have the same hash.
            feature_spec: Default node features; an existing store must have the same spec.
            source: Source dataset description, added to ``manifest.sources`` if new; what is
                not its location (``source_provenance``) must match the store's sources.
            overwrite: Delete an existing store at ``root`` first.

        Raises:
            ConfigError: ``root`` holds a store made with another config/feature spec or from
                another kind of source (images vs scenes, another detector ...), or a non-store
                folder that is not empty.
            SchemaVersionError: ``root`` holds a store of another schema version.
        """
        root = Path(root)
        if root.exists() and not manifest_path(root).is_file() and any(root.iterdir()):
            raise ConfigError(f"{root}: exists, is not empty and is not a store; choose another --output")
        root.mkdir(parents=True, exist_ok=True)
        lock = _acquire_lock(root)
        try:
            if overwrite and manifest_path(root).is_file():
                for entry in root.iterdir():  # a store: delete it all but our lock
                    if entry.is_dir():
                        shutil.rmtree(entry)
                    elif entry != lock.path:
                        entry.unlink()
            if manifest_path(root).is_file():
                manifest = read_manifest(root)
                _check_same_config(root, manifest, extraction, feature_spec)
                if source is not None:
                    _check_same_provenance(root, manifest, source)
            else:
                manifest = Manifest(extraction=extraction, feature_spec=feature_spec)
            known = [{"kind": "scenes", **s} for s in manifest.sources]
            if source is not None and {"kind": "scenes", **source} not in known:
                manifest = manifest.touched(sources=manifest.sources + (dict(source),))
            for table in TABLES:
                (root / table).mkdir(exist_ok=True)
            recovered = _recover(root, manifest)
            write_manifest(root, manifest)
        except BaseException:
            lock.release()
            raise
        return cls(root, manifest, lock, recovered)

    # -- queries ---------------------------------------------------------------------------

    @property
    def clip_ids(self) -> frozenset[str]:
        """Ids of the committed clips."""
        return frozenset(self._paths)

    def has_clip(self, clip_id: str) -> bool:
        """True when ``clip_id`` is committed."""
        return clip_id in self._paths

    def source_path(self, clip_id: str) -> str | None:
        """Source folder of a committed clip (``None`` if not committed)."""
        return self._paths.get(clip_id)

    # -- writes ----------------------------------------------------------------------------

    def prepare(self, clip: ExtractedClip) -> PreparedClip:
        """Convert one clip to its tables with this store's vocabularies (see :mod:`.prepared`).

        Raises:
            SourceFormatError: The clip cannot be converted (names its source and the cause).
            SceneGraphError: A graph is inconsistent with itself or the vocabularies.
        """
        info = self.manifest.extraction
        return prepare_clip(clip, info.node_kinds, info.relations)

    def write(self, clips: Sequence[ExtractedClip | PreparedClip] | PreparedPart, *,
              raw_files: Mapping[str, Path] | None = None,
              raw_sha256: Mapping[str, str] | None = None,
              graph_files: Mapping[str, tuple[Path, str]] | None = None) -> PartRecord | None:  # fmt: skip
        """Write ``clips`` as one new part and commit it.

        Extracted clips are converted in one build (:func:`.prepared.prepare_part`), clips
        already converted (:meth:`prepare`) are concatenated as they are, and a
        :class:`~.prepared.PreparedPart` is written as it is. One bad clip fails the whole call:
        convert clips one by one (:meth:`prepare`) to contain it.

        ``raw_files`` (raw table name -> Parquet file of another store's part) takes existing
        raw-frames tables instead of converting the clips' raw frames (re-extraction): the
        caller guarantees they hold exactly ``clips``, in this order. Each becomes a hard link
        of that file where the file system allows (a copy elsewhere): part files are only ever
        replaced, never changed in place, so two stores can share one. ``raw_sha256`` gives
        their digests as that store's manifest records them (then they are not read again;
        a damaged source file is thus reported by ``verify()`` of the new store too).

        ``graph_files`` (graph table name -> (Parquet file of another store's part, its digest
        as that store's manifest records it)) does the same for graph tables: each becomes a
        link of that file instead of being encoded from ``clips``. The caller guarantees the file
        holds exactly ``clips``' table (a re-extraction checks it with
        :func:`.arrow_arrays.identical_tables`), written by this schema version.

        Returns:
            The committed part, or ``None`` when ``clips`` is empty.

        Raises:
            ValidationError: A clip id is already in the store or repeated in ``clips``.
            SceneGraphError: A graph is inconsistent with itself or the vocabularies.
            SourceFormatError: A clip cannot be converted to the store's tables.
        """
        self._check_open()
        ids = list(clips.clip_ids) if isinstance(clips, PreparedPart) else [c.clip_id for c in clips]
        if not ids:
            return None
        repeated = sorted({i for i, n in Counter(ids).items() if n > 1} | {i for i in ids if i in self._paths})
        if repeated:
            raise ValidationError(f"{self.root}: clips already in the store or repeated in this write: {repeated[:10]}")
        info = self.manifest.extraction
        prepared = clips if isinstance(clips, PreparedPart) else prepare_part(clips, info.node_kinds, info.relations)
        tables = prepared.tables
        names = TABLES + (RAW_TABLES if raw_files is None and prepared.has_raw else ())
        linked = dict(graph_files or {})
        if not set(linked) <= set(TABLES):
            raise ValidationError(f"{self.root}: graph_files: expected graph tables {TABLES}, found {sorted(linked)}")
        part = self.manifest.next_part
        sha256 = {}
        for name in names:
            (self.root / name).mkdir(exist_ok=True)
            if name in linked:
                source, sha256[name] = linked[name]
                _link_or_copy(Path(source), self._file(name, part, hidden=True))
                continue
            meta = {META_SCHEMA_VERSION: str(SCHEMA_VERSION).encode(), META_TABLE: name.encode()}
            table = tables[name].replace_schema_metadata({**(tables[name].schema.metadata or {}), **meta})
            sha256[name] = _write_part_file(table, self._file(name, part, hidden=True))
        if raw_files is not None:
            for name in RAW_TABLES:
                target = self._file(name, part, hidden=True)
                _link_or_copy(Path(raw_files[name]), target)
                known = (raw_sha256 or {}).get(name)
                sha256[name] = known if known is not None else atomic.file_sha256(target)
            names = names + RAW_TABLES
        record = PartRecord(
            part=part,
            clip_ids=tuple(ids),
            num_frames=tables["frames"].num_rows,
            num_nodes=tables["nodes"].num_rows,
            num_edges=tables["edges"].num_rows,
            written_utc=utc_now(),
            raw=RAW_TABLES[0] in names,
            sha256=sha256,
        )
        for clip_id in ids:
            self._skipped.pop(clip_id, None)
        manifest = self.manifest.touched(parts=self.manifest.parts + (record,), skipped=tuple(self._skipped.values()))
        write_manifest(self.root, manifest)  # commit point
        self.manifest = manifest
        self._dirty = False
        for name in names:
            os.replace(self._file(name, part, hidden=True), self._file(name, part))
        self._paths.update(zip(prepared.clip_ids, prepared.source_paths, strict=True))
        return record

    def record_skipped(self, skips: Iterable[SkipRecord]) -> None:
        """Note skipped clips; they reach the manifest with the next write or :meth:`flush`."""
        self._check_open()
        for skip in skips:
            if skip.clip_id not in self._paths:
                self._skipped[skip.clip_id] = skip
                self._dirty = True

    def flush(self) -> None:
        """Commit pending skip records (a no-op when nothing is pending)."""
        self._check_open()
        if self._dirty:
            self.manifest = self.manifest.touched(skipped=tuple(self._skipped.values()))
            write_manifest(self.root, self.manifest)
            self._dirty = False

    def close(self) -> None:
        """Flush and release the lock (idempotent)."""
        if self._lock is None:
            return
        try:
            self.flush()
        finally:
            self._lock.release()
            self._lock = None

    def __enter__(self) -> StoreWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _file(self, table: str, part: int, *, hidden: bool = False) -> Path:
        return self.root / table / part_file_name(part, hidden=hidden)

    def _check_open(self) -> None:
        if self._lock is None:
            raise ValidationError(f"{self.root}: the writer is closed")


def _check_same_config(root: Path, manifest: Manifest, extraction: ExtractionInfo, spec: FeatureSpec) -> None:
    if manifest.extraction.sha256 != extraction.sha256:
        raise ConfigError(
            f"{root}: the store was extracted with config {manifest.extraction.sha256[:12]} "
            f"(rules {manifest.extraction.rules!r}), this run uses {extraction.sha256[:12]} "
            f"(rules {extraction.rules!r}); appending would mix graphs of two configs. "
            "Use the same --config/--rules, another --output, or --overwrite"
        )
    problems = manifest.feature_spec.compatible_with(spec)
    if problems:
        raise ConfigError(
            f"{root}: the store's feature spec differs from this run's: {'; '.join(problems)}; "
            "rerun with the store's choice of --kinematic-features, another --output, or --overwrite"
        )


def _check_same_provenance(root: Path, manifest: Manifest, source: Mapping[str, Any]) -> None:
    wanted = source_provenance(source)
    for known in manifest.sources:
        have = source_provenance(known)
        if have == wanted:
            continue
        differ = [f"{k}: store {have.get(k)!r}, this run {wanted.get(k)!r}"
                  for k in sorted(set(have) | set(wanted)) if k != "kind" and have.get(k) != wanted.get(k)]
        how = (f"this run extracts from {wanted['kind']}" if have["kind"] != wanted["kind"]
               else f"this run differs in {'; '.join(differ)}")
        raise ConfigError(
            f"{root}: the store holds graphs extracted from {have['kind']} (of {known.get('name', '?')}), {how}; "
            "appending would mix graphs made two ways. Use the store's --source/--detector/--bev/"
            "--score-threshold/--lanes, another --output, or --overwrite"
        )


def _recover(root: Path, manifest: Manifest) -> list[str]:
    """Roll committed parts forward, interrupted ones back; return what was changed."""
    committed = {p.part for p in manifest.parts}
    with_raw = {p.part for p in manifest.parts if p.raw}
    changes: list[str] = []
    for path in atomic.remove_stale_temporaries(root):
        changes.append(f"removed temporary {path.name}")
    for table in TABLES + tuple(t for t in RAW_TABLES if (root / t).is_dir()):
        folder = root / table
        for path in atomic.remove_stale_temporaries(folder):
            changes.append(f"removed temporary {table}/{path.name}")
        for path in sorted(folder.iterdir()):
            parsed = parse_part_file_name(path.name)
            if parsed is None:
                continue
            part, hidden = parsed
            if part in committed and hidden:
                os.replace(path, folder / part_file_name(part))
                changes.append(f"completed {table}/{path.name}")
            elif part not in committed:
                path.unlink()
                changes.append(f"removed uncommitted {table}/{path.name}")
        for part in sorted(committed if table in TABLES else with_raw):
            if not (folder / part_file_name(part)).is_file():
                raise SourceFormatError(
                    f"committed part {part} has no {table} file; the store is damaged: re-extract it "
                    "(rs2v extract --overwrite)",
                    path=folder / part_file_name(part),
                )
    return changes
