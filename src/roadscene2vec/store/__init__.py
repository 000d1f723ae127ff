"""Versioned, columnar on-disk store of scene graphs (Parquet tables + ``manifest.json``).

The store only stores: the extraction that fills it is :mod:`roadscene2vec.ingest`.
``ExtractOptions``, ``ExtractReport``, ``ExtractionFailedError`` and ``extract_dataset`` are
still importable from here for one release (docs/python-api.md showed them here), with a
``DeprecationWarning``; import them from ``roadscene2vec.ingest``.
"""

from typing import Any

from roadscene2vec.store.feature_spec import DEFAULT_KINEMATICS, FeatureSpec, KinematicFeature
from roadscene2vec.store.manifest import ExtractionInfo, Manifest, PartRecord, read_manifest
from roadscene2vec.store.reader import PartData, SceneGraphStore
from roadscene2vec.store.records import ClipRecord, ExtractedClip, SkipRecord
from roadscene2vec.store.schema import SCHEMA_VERSION, TABLES
from roadscene2vec.store.writer import StoreLockedError, StoreWriter

__all__ = [
    "DEFAULT_KINEMATICS",
    "SCHEMA_VERSION",
    "TABLES",
    "ClipRecord",
    "ExtractedClip",
    "ExtractionInfo",
    "FeatureSpec",
    "KinematicFeature",
    "Manifest",
    "PartData",
    "PartRecord",
    "SceneGraphStore",
    "SkipRecord",
    "StoreLockedError",
    "StoreWriter",
    "read_manifest",
]

#: Names that moved to :mod:`roadscene2vec.ingest` (deprecated here, see the module docstring).
_MOVED_TO_INGEST = ("ExtractOptions", "ExtractReport", "ExtractionFailedError", "extract_dataset")


def __getattr__(name: str) -> Any:
    if name not in _MOVED_TO_INGEST:
        raise AttributeError(f"module 'roadscene2vec.store' has no attribute {name!r}")
    import importlib
    import warnings

    warnings.warn(f"roadscene2vec.store.{name} moved to roadscene2vec.ingest.{name}; import it from there",
                  DeprecationWarning, stacklevel=2)
    # importlib, not an import statement: the one sanctioned arrow from store up to ingest, for
    # one release (tests/architecture/test_layering.py lists it as the only exception).
    return getattr(importlib.import_module("roadscene2vec.ingest"), name)
