"""Read a scene-graph store: list and filter clips, read a clip's graphs and labels.

Only committed parts (those listed in ``manifest.json``) are read, so a store that is being
written, or whose writer crashed, reads consistently.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from roadscene2vec.errors import SourceFormatError
from roadscene2vec.store.feature_spec import FeatureSpec
from roadscene2vec.store.manifest import ExtractionInfo, Manifest, check_schema_version, read_manifest
from roadscene2vec.store.records import ClipRecord, ExtractedClip
from roadscene2vec.store.schema import META_SCHEMA_VERSION, SCHEMAS, TABLES, part_file_name
from roadscene2vec.types import Labels
from roadscene2vec.types.graph import NODE_COLUMNS, FrameGraph, GraphBatch

_PART_CACHE_SIZE = 4


@dataclass(frozen=True, slots=True, eq=False)
class PartData:
    """The arrays of one part, with offsets to cut it into clips and frames.

    Clip ``c`` owns frames ``clip_frame_ptr[c]:clip_frame_ptr[c+1]``; frame ``f`` owns nodes
    ``frame_node_ptr[f]:frame_node_ptr[f+1]`` and edges ``frame_edge_ptr[f]:frame_edge_ptr[f+1]``.

    Attributes:
        part: Part number.
        records: The clips, in part order.
        clip_frame_ptr: int64 ``[C + 1]``.
        frame_index: Source frame numbers, int64 ``[F]``.
        timestamp_s: Frame times [s], float64 ``[F]``.
        frame_node_ptr: int64 ``[F + 1]``.
        frame_edge_ptr: int64 ``[F + 1]``.
        node_kind: int64 ``[N]``.
        node_values: float32 ``[N]`` per name of ``NODE_COLUMNS``.
        node_ids: Node names, object array ``[N]``.
        edge_index: Frame-local (source row, target row), int64 ``[2, E]``.
        edge_type: int64 ``[E]``.
    """

    part: int
    records: tuple[ClipRecord, ...]
    clip_frame_ptr: np.ndarray
    frame_index: np.ndarray
    timestamp_s: np.ndarray
    frame_node_ptr: np.ndarray
    frame_edge_ptr: np.ndarray
    node_kind: np.ndarray
    node_values: dict[str, np.ndarray]
    node_ids: np.ndarray
    edge_index: np.ndarray
    edge_type: np.ndarray

    def clip(self, position: int) -> ExtractedClip:
        """The clip at ``position`` in this part, as graphs with local offsets."""
        f0, f1 = int(self.clip_frame_ptr[position]), int(self.clip_frame_ptr[position + 1])
        n0, n1 = int(self.frame_node_ptr[f0]), int(self.frame_node_ptr[f1])
        e0, e1 = int(self.frame_edge_ptr[f0]), int(self.frame_edge_ptr[f1])
        graphs = GraphBatch(
            frame_index=self.frame_index[f0:f1].copy(),
            node_ptr=self.frame_node_ptr[f0 : f1 + 1] - n0,
            node_ids=tuple(self.node_ids[n0:n1].tolist()),
            node_kind=self.node_kind[n0:n1].copy(),
            node_values={k: v[n0:n1].copy() for k, v in self.node_values.items()},
            edge_ptr=self.frame_edge_ptr[f0 : f1 + 1] - e0,
            edge_index=self.edge_index[:, e0:e1].copy(),
            edge_type=self.edge_type[e0:e1].copy(),
        )
        return ExtractedClip(record=self.records[position], graphs=graphs, timestamps_s=self.timestamp_s[f0:f1])


def _ptr(counts: np.ndarray) -> np.ndarray:
    return np.concatenate([[0], np.cumsum(counts, dtype=np.int64)]).astype(np.int64)


class SceneGraphStore:
    """A store opened for reading.

    Args:
        root: Store folder (holding ``manifest.json``).

    Raises:
        FileNotFoundError: ``root`` is not a store.
        SchemaVersionError: The store has another schema version.
    """

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)
        self.manifest: Manifest = read_manifest(self.root)
        self._where: dict[str, tuple[int, int]] = {}
        for part in self.manifest.parts:
            for position, clip_id in enumerate(part.clip_ids):
                self._where[clip_id] = (part.part, position)
        self._parts: OrderedDict[int, PartData] = OrderedDict()
        self._records: dict[str, ClipRecord] | None = None

    @classmethod
    def open(cls, root: str | Path) -> SceneGraphStore:
        """Open the store at ``root`` (same as the constructor)."""
        return cls(root)

    # -- metadata --------------------------------------------------------------------------

    @property
    def extraction(self) -> ExtractionInfo:
        """Config, hash and vocabularies of the extraction."""
        return self.manifest.extraction

    @property
    def node_kinds(self) -> tuple[str, ...]:
        """Node vocabulary (``kind_index`` order)."""
        return self.manifest.extraction.node_kinds

    @property
    def relations(self) -> tuple[str, ...]:
        """Relation vocabulary (``edge_type`` order)."""
        return self.manifest.extraction.relations

    @property
    def feature_spec(self) -> FeatureSpec:
        """The store's default node features."""
        return self.manifest.feature_spec

    @property
    def clip_ids(self) -> list[str]:
        """Committed clip ids, in write order."""
        return list(self._where)

    def __len__(self) -> int:
        return len(self._where)

    def __contains__(self, clip_id: object) -> bool:
        return clip_id in self._where

    def __iter__(self) -> Iterator[str]:
        return iter(self.clip_ids)

    def records(self) -> dict[str, ClipRecord]:
        """Every clip's record, by id (write order)."""
        if self._records is None:
            table = self.table("clips")
            rows = (ClipRecord.from_row(r) for r in table.to_pylist())
            self._records = {r.clip_id: r for r in rows}
        return self._records

    def record(self, clip_id: str) -> ClipRecord:
        """The record of one clip."""
        self._locate(clip_id)
        return self.records()[clip_id]

    def labels(self, clip_id: str) -> Labels:
        """The labels of one clip."""
        return self.record(clip_id).labels

    def select(
        self,
        *,
        rated: bool | None = None,
        risky: bool | None = None,
        collision: bool | None = None,
        action: str | None = None,
        ignored: bool | None = None,
        min_frames: int = 0,
    ) -> list[str]:
        """Ids of the clips matching every given condition (``None`` = any), in write order."""
        out = []
        for clip_id, r in self.records().items():
            labels = r.labels
            if rated is not None and labels.is_rated != rated:
                continue
            if risky is not None and labels.risky is not risky:
                continue
            if collision is not None and labels.collision is not collision:
                continue
            if action is not None and r.action != action:
                continue
            if ignored is not None and r.ignored != ignored:
                continue
            if r.num_frames < min_frames:
                continue
            out.append(clip_id)
        return out

    # -- graphs ----------------------------------------------------------------------------

    def clip(self, clip_id: str) -> ExtractedClip:
        """Record, graphs and frame times of one clip."""
        part, position = self._locate(clip_id)
        return self.read_part(part).clip(position)

    def graphs(self, clip_id: str) -> GraphBatch:
        """The frame graphs of one clip."""
        return self.clip(clip_id).graphs

    def frame_graph(self, clip_id: str, *, frame_index: int | None = None, position: int | None = None) -> FrameGraph:
        """One frame's graph, by source frame number or by 0-based position among kept frames.

        Raises:
            KeyError: No such clip or frame (the message lists what exists).
        """
        graphs = self.graphs(clip_id)
        frames = graphs.frame_index.tolist()
        if (frame_index is None) == (position is None):
            raise ValueError("frame_graph: give exactly one of frame_index and position")
        if position is None:
            if frame_index not in frames:
                raise KeyError(f"clip {clip_id!r} has no frame {frame_index}; it has {_describe(frames)}")
            position = frames.index(frame_index)
        if not 0 <= position < len(frames):
            raise KeyError(f"clip {clip_id!r}: position {position} outside 0..{len(frames) - 1}")
        return graphs.frame(position)

    def iter_parts(self) -> Iterator[PartData]:
        """Every committed part's arrays, in write order (for bulk conversion)."""
        for part in self.manifest.parts:
            yield self.read_part(part.part)

    def part_of(self, clip_id: str) -> tuple[int, int]:
        """``(part number, position in the part)`` of a clip."""
        return self._locate(clip_id)

    def read_part(self, part: int) -> PartData:
        """Arrays of one part (the last few are cached).

        Raises:
            SourceFormatError: A file is missing, of another schema or inconsistent with the manifest.
        """
        if part in self._parts:
            self._parts.move_to_end(part)
            return self._parts[part]
        data = self._load_part(part)
        self._parts[part] = data
        while len(self._parts) > _PART_CACHE_SIZE:
            self._parts.popitem(last=False)
        return data

    # -- tables ----------------------------------------------------------------------------

    def part_files(self, table: str) -> list[Path]:
        """Files of ``table`` for every committed part, in write order."""
        if table not in TABLES:
            raise KeyError(f"unknown table {table!r}; expected one of {TABLES}")
        return [self._file(table, p.part) for p in self.manifest.parts]

    def table(self, name: str, columns: list[str] | None = None) -> pa.Table:
        """A whole table (committed parts only) as one Arrow table."""
        files = self.part_files(name)
        if not files:
            return SCHEMAS[name].empty_table() if columns is None else SCHEMAS[name].empty_table().select(columns)
        return pa.concat_tables([self._read(name, f, columns) for f in files])

    def to_duckdb(self, connection: Any = None) -> Any:
        """A DuckDB connection with views ``clips``, ``frames``, ``nodes``, ``edges`` over the committed parts."""
        from roadscene2vec.errors import require_module

        duckdb = require_module("duckdb", "dev")
        con = duckdb.connect() if connection is None else connection
        for name in TABLES:
            files = [str(f) for f in self.part_files(name)]
            if files:
                listing = ", ".join("'" + f.replace("'", "''") + "'" for f in files)
                con.execute(f"CREATE OR REPLACE VIEW {name} AS SELECT * FROM read_parquet([{listing}])")
            else:
                con.register(f"_{name}_empty", SCHEMAS[name].empty_table())
                con.execute(f"CREATE OR REPLACE VIEW {name} AS SELECT * FROM _{name}_empty")
        return con

    def verify(self) -> list[str]:
        """Full consistency check (:mod:`.verify`): every problem found, as messages; never raises.

        Covers parts or clips listed twice, missing, unreadable or swapped part files (content
        hashes), row counts, row order and part files the manifest does not list.
        """
        from roadscene2vec.store.verify import verify_store

        return verify_store(self)

    # -- internals -------------------------------------------------------------------------

    def _locate(self, clip_id: str) -> tuple[int, int]:
        try:
            return self._where[clip_id]
        except KeyError:
            raise KeyError(f"{self.root}: no clip {clip_id!r}; the store has {_describe(self.clip_ids)}") from None

    def _file(self, table: str, part: int) -> Path:
        visible = self.root / table / part_file_name(part)
        if visible.is_file():
            return visible
        hidden = self.root / table / part_file_name(part, hidden=True)
        return hidden if hidden.is_file() else visible  # committed but not yet renamed

    def _read(self, table: str, path: Path, columns: list[str] | None = None) -> pa.Table:
        if not path.is_file():
            raise SourceFormatError("committed part file missing; re-extract the store", path=path)
        try:
            schema = pq.read_schema(path)
        except (pa.ArrowException, OSError) as exc:
            raise SourceFormatError(f"not a readable Parquet file ({type(exc).__name__}: {str(exc)[:200]}); "
                                    "run verify() and re-extract the store", path=path) from None  # fmt: skip
        meta = schema.metadata or {}
        found = meta.get(META_SCHEMA_VERSION, b"?").decode("utf-8", "replace")
        check_schema_version(int(found) if found.isdigit() else found, None, path)
        expected = SCHEMAS[table]
        for name in columns or expected.names:
            if schema.get_field_index(name) < 0:
                raise SourceFormatError(
                    f"{table} table lacks column {name!r}; found {schema.names}", path=path, key=name
                )
        try:
            return pq.read_table(path, columns=columns)
        except (pa.ArrowException, OSError) as exc:
            raise SourceFormatError(f"not a readable Parquet file ({type(exc).__name__}: {str(exc)[:200]}); "
                                    "run verify() and re-extract the store", path=path) from None  # fmt: skip

    def _load_part(self, part: int) -> PartData:
        record = next(p for p in self.manifest.parts if p.part == part)
        files = {t: self._file(t, part) for t in TABLES}
        clips = self._read("clips", files["clips"])
        frames = self._read("frames", files["frames"], ["frame_index", "timestamp_s", "num_nodes", "num_edges"])
        nodes = self._read("nodes", files["nodes"], ["node_id", "kind_index", *NODE_COLUMNS])
        edges = self._read("edges", files["edges"], ["src_row", "dst_row", "relation_index"])
        ids = clips["clip_id"].to_pylist()
        if tuple(ids) != record.clip_ids:
            raise SourceFormatError(f"clips differ from the manifest's part {part}", path=files["clips"])
        clip_frame_ptr = _ptr(clips["num_frames"].to_numpy())
        frame_node_ptr = _ptr(frames["num_nodes"].to_numpy())
        frame_edge_ptr = _ptr(frames["num_edges"].to_numpy())
        for name, expected, found in (
            ("frames", clip_frame_ptr[-1], frames.num_rows),
            ("nodes", frame_node_ptr[-1], nodes.num_rows),
            ("edges", frame_edge_ptr[-1], edges.num_rows),
        ):
            if expected != found:
                raise SourceFormatError(f"expected {expected} rows (from the counts), found {found}", path=files[name])
        return PartData(
            part=part,
            records=tuple(ClipRecord.from_row(r) for r in clips.to_pylist()),
            clip_frame_ptr=clip_frame_ptr,
            frame_index=frames["frame_index"].to_numpy().astype(np.int64),
            timestamp_s=frames["timestamp_s"].to_numpy().astype(np.float64),
            frame_node_ptr=frame_node_ptr,
            frame_edge_ptr=frame_edge_ptr,
            node_kind=nodes["kind_index"].to_numpy().astype(np.int64),
            node_values={c: nodes[c].to_numpy().astype(np.float32) for c in NODE_COLUMNS},
            node_ids=_strings(nodes["node_id"]),
            edge_index=np.stack([edges["src_row"].to_numpy(), edges["dst_row"].to_numpy()]).astype(np.int64).reshape(2, -1),
            edge_type=edges["relation_index"].to_numpy().astype(np.int64),
        )


def _strings(column: pa.ChunkedArray) -> np.ndarray:
    """A dictionary-encoded string column as an object array (one Python string per distinct value)."""
    parts = []
    for chunk in column.chunks:
        if pa.types.is_dictionary(chunk.type):
            values = np.asarray(chunk.dictionary.to_pylist(), dtype=object)
            parts.append(values[chunk.indices.to_numpy(zero_copy_only=False)])
        else:
            parts.append(np.asarray(chunk.to_pylist(), dtype=object))
    return np.concatenate(parts) if parts else np.zeros(0, dtype=object)


def _describe(values: list[Any]) -> str:
    if not values:
        return "none"
    if len(values) <= 8:
        return ", ".join(map(str, values))
    return f"{len(values)}: {', '.join(map(str, values[:4]))} ... {', '.join(map(str, values[-2:]))}"
