"""``manifest.json``: what a store holds and how it was made; its rewrite is the commit point.

The manifest lists the committed parts with their clip ids. A part's files exist before it is
listed; a clip is in the store exactly when its part is listed (see ``writer.StoreWriter``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from roadscene2vec import __version__
from roadscene2vec.errors import RoadScene2VecError, SchemaVersionError, SourceFormatError
from roadscene2vec.store.feature_spec import FeatureSpec
from roadscene2vec.store.records import SkipRecord
from roadscene2vec.store.schema import SCHEMA_VERSION
from roadscene2vec.util import atomic
from roadscene2vec.util.safe_load import load_json, source_error

MANIFEST_NAME = "manifest.json"
FORMAT_NAME = "roadscene2vec-store"
#: Keys of a ``sources`` entry that say where clips came from; the others say how they were
#: made (``kind``: ``"scenes"`` for ground truth, ``"images"`` with the detector, BEV, ...).
SOURCE_LOCATION_KEYS = ("root", "name")


def source_provenance(source: Mapping[str, Any]) -> dict[str, Any]:
    """How a source's clips were made: its entry without :data:`SOURCE_LOCATION_KEYS`.

    Entries written before sources had a ``kind`` are ground truth (``"kind": "scenes"``).
    """
    return {"kind": "scenes", **{k: v for k, v in source.items() if k not in SOURCE_LOCATION_KEYS}}


def utc_now() -> str:
    """Current UTC time, ISO 8601 with seconds."""
    return datetime.now(UTC).isoformat(timespec="seconds")


@dataclass(frozen=True, slots=True)
class ExtractionInfo:
    """The extraction config a store was made with, and the vocabularies it defines.

    Attributes:
        config: The resolved config as JSON (``ExtractionConfig.to_json()``).
        sha256: Its content hash (appending needs the same hash).
        rules: Rule set name (``"default"`` or ``"compat"``).
        node_kinds: Node vocabulary; ``nodes.kind_index`` indexes it.
        relations: Relation vocabulary; ``edges.relation_index`` indexes it.
        relation_colors: Drawing colour per relation.
    """

    config: Mapping[str, Any]
    sha256: str
    rules: str
    node_kinds: tuple[str, ...]
    relations: tuple[str, ...]
    relation_colors: Mapping[str, str] = field(default_factory=dict)

    @staticmethod
    def from_config(config: Any) -> ExtractionInfo:
        """Read the fields of an ``extract.ExtractionConfig`` (duck-typed: store does not import it)."""
        rules = getattr(config, "rules", "default")
        return ExtractionInfo(
            config=config.to_json(),
            sha256=str(config.sha256),
            rules=str(getattr(rules, "value", rules)),
            node_kinds=tuple(config.node_kinds),
            relations=tuple(config.relations),
            relation_colors=dict(getattr(config, "relation_colors", {}) or {}),
        )

    def to_json(self) -> dict[str, Any]:
        """JSON object."""
        return {
            "sha256": self.sha256,
            "rules": self.rules,
            "node_kinds": list(self.node_kinds),
            "relations": list(self.relations),
            "relation_colors": dict(self.relation_colors),
            "config": dict(self.config),
        }

    @staticmethod
    def from_json(data: Mapping[str, Any]) -> ExtractionInfo:
        """Inverse of :meth:`to_json`."""
        return ExtractionInfo(
            config=dict(data["config"]),
            sha256=str(data["sha256"]),
            rules=str(data["rules"]),
            node_kinds=tuple(data["node_kinds"]),
            relations=tuple(data["relations"]),
            relation_colors=dict(data.get("relation_colors", {})),
        )


@dataclass(frozen=True, slots=True)
class PartRecord:
    """A committed part: one file per table holding these clips, in this order."""

    part: int
    clip_ids: tuple[str, ...]
    num_frames: int
    num_nodes: int
    num_edges: int
    written_utc: str
    raw: bool = False  # the part has raw-frames tables (store.raw)
    #: Table -> SHA-256 of its part file (checked by ``verify``; empty for parts written before).
    sha256: Mapping[str, str] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """JSON object."""
        extra = {"sha256": dict(self.sha256)} if self.sha256 else {}
        return {
            "part": self.part,
            "clip_ids": list(self.clip_ids),
            "num_frames": self.num_frames,
            "num_nodes": self.num_nodes,
            "num_edges": self.num_edges,
            "written_utc": self.written_utc,
            "raw": self.raw,
            **extra,
        }

    @staticmethod
    def from_json(data: Mapping[str, Any]) -> PartRecord:
        """Inverse of :meth:`to_json`."""
        return PartRecord(
            part=int(data["part"]),
            clip_ids=tuple(data["clip_ids"]),
            num_frames=int(data["num_frames"]),
            num_nodes=int(data["num_nodes"]),
            num_edges=int(data["num_edges"]),
            written_utc=str(data["written_utc"]),
            raw=bool(data.get("raw", False)),
            sha256={str(k): str(v) for k, v in (data.get("sha256") or {}).items()},
        )


@dataclass(frozen=True, slots=True)
class Manifest:
    """Content of ``manifest.json``.

    Attributes:
        extraction: Config, hash and vocabularies.
        feature_spec: Default node features of the store.
        sources: Source datasets clips came from (``{"root": ..., "name": ..., "kind": ...}``, plus
            the detector, BEV and threshold for ``"kind": "images"``), in order of use.
        parts: Committed parts, in write order.
        skipped: Clips not written, with reasons (a clip written later leaves this list).
        schema_version: :data:`SCHEMA_VERSION` of the writer.
        package_version: roadscene2vec version of the last writer.
        created_utc / updated_utc: ISO 8601 times.
    """

    extraction: ExtractionInfo
    feature_spec: FeatureSpec
    sources: tuple[Mapping[str, Any], ...] = ()
    parts: tuple[PartRecord, ...] = ()
    skipped: tuple[SkipRecord, ...] = ()
    schema_version: int = SCHEMA_VERSION
    package_version: str = __version__
    created_utc: str = field(default_factory=utc_now)
    updated_utc: str = field(default_factory=utc_now)

    @property
    def next_part(self) -> int:
        """Number of the next part to write."""
        return max((p.part for p in self.parts), default=0) + 1

    def counts(self) -> dict[str, int]:
        """Totals over the committed parts (and the number of skipped clips)."""
        return {
            "clips": sum(len(p.clip_ids) for p in self.parts),
            "frames": sum(p.num_frames for p in self.parts),
            "nodes": sum(p.num_nodes for p in self.parts),
            "edges": sum(p.num_edges for p in self.parts),
            "parts": len(self.parts),
            "skipped": len(self.skipped),
        }

    def skip_reasons(self) -> dict[str, int]:
        """Number of skipped clips per reason kind (text before the first ``:``)."""
        reasons: dict[str, int] = {}
        for skip in self.skipped:
            key = skip.reason.split(":", 1)[0]
            reasons[key] = reasons.get(key, 0) + 1
        return reasons

    def touched(self, **changes: Any) -> Manifest:
        """Copy with ``changes`` applied and ``updated_utc``/``package_version`` refreshed."""
        return replace(self, updated_utc=utc_now(), package_version=__version__, **changes)

    def to_json(self) -> dict[str, Any]:
        """JSON object (``counts`` is informative; readers recompute it)."""
        return {
            "format": FORMAT_NAME,
            "schema_version": self.schema_version,
            "package_version": self.package_version,
            "created_utc": self.created_utc,
            "updated_utc": self.updated_utc,
            "counts": self.counts(),
            "sources": [dict(s) for s in self.sources],
            "extraction": self.extraction.to_json(),
            "feature_spec": self.feature_spec.to_json(),
            "skipped": [s.to_json() for s in self.skipped],
            "parts": [p.to_json() for p in self.parts],
        }

    @staticmethod
    def from_json(data: Mapping[str, Any], *, path: Path) -> Manifest:
        """Parse and version-check a manifest.

        Raises:
            SchemaVersionError: Written with another schema version (message says what to do).
            SourceFormatError: Not a store manifest, or a field is missing.
        """
        if data.get("format") != FORMAT_NAME:
            raise SourceFormatError(
                f"not a roadscene2vec store manifest: expected format {FORMAT_NAME!r}, found {data.get('format')!r}",
                path=path,
                key="format",
            )
        check_schema_version(data.get("schema_version"), data.get("package_version"), path)
        try:
            return Manifest(
                extraction=ExtractionInfo.from_json(data["extraction"]),
                feature_spec=FeatureSpec.from_json(data["feature_spec"]),
                sources=tuple(dict(s) for s in data.get("sources", [])),
                parts=tuple(PartRecord.from_json(p) for p in data["parts"]),
                skipped=tuple(SkipRecord(**s) for s in data.get("skipped", [])),
                schema_version=int(data["schema_version"]),
                package_version=str(data.get("package_version", "?")),
                created_utc=str(data.get("created_utc", "")),
                updated_utc=str(data.get("updated_utc", "")),
            )
        except (KeyError, TypeError, ValueError) as exc:
            if isinstance(exc, SchemaVersionError):
                raise
            raise SourceFormatError(f"invalid manifest field: {type(exc).__name__}: {exc}", path=path) from exc


def check_schema_version(found: Any, writer_version: Any, path: Path) -> None:
    """Refuse a store of another schema version, saying what to do.

    Raises:
        SchemaVersionError: ``found`` is not :data:`SCHEMA_VERSION`.
    """
    if found == SCHEMA_VERSION:
        return
    written_by = f"roadscene2vec {writer_version}" if writer_version else "an unknown roadscene2vec"
    if isinstance(found, int) and not isinstance(found, bool) and found > SCHEMA_VERSION:
        hint = (
            f"it was written by a newer release ({written_by}); upgrade roadscene2vec "
            f"(this is {__version__}) to read it"
        )
    else:
        hint = (
            f"it was written by an older release ({written_by}) in a layout this release does not read; "
            "re-create it with `rs2v extract --input <dataset> --output <new store>`"
        )
    raise SchemaVersionError(
        f"{path}: store schema version {found!r}, this release reads version {SCHEMA_VERSION}: {hint}"
    )


def manifest_path(root: str | Path) -> Path:
    """``<root>/manifest.json``."""
    return Path(root) / MANIFEST_NAME


def read_manifest(root: str | Path) -> Manifest:
    """Read and check ``<root>/manifest.json``.

    Raises:
        FileNotFoundError: ``root`` is not a store (no manifest).
        SchemaVersionError: Another schema version.
        SourceFormatError: Malformed manifest.
    """
    path = manifest_path(root)
    if not path.is_file():
        raise FileNotFoundError(f"{root}: not a scene-graph store (no {MANIFEST_NAME}); create one with `rs2v extract`")
    data = load_json(path, max_bytes=512 * 1024 * 1024, error=source_error)  # limits, duplicate keys refused
    if not isinstance(data, dict):
        raise SourceFormatError(f"expected a JSON object, found {type(data).__name__}", path=path)
    try:
        return Manifest.from_json(data, path=path)
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        if isinstance(exc, RoadScene2VecError):
            if str(path) in str(exc):
                raise
            raise type(exc)(f"{path}: {str(exc)[:300]}") from None  # a nested part's error: name the file
        raise SourceFormatError(f"malformed manifest ({type(exc).__name__}: {str(exc)[:200]}); the store is "
                                "damaged: re-extract it (rs2v extract --overwrite)", path=path) from None


def write_manifest(root: str | Path, manifest: Manifest) -> None:
    """Write ``<root>/manifest.json`` atomically (the commit point of every write)."""
    atomic.write_json(manifest_path(root), manifest.to_json())
