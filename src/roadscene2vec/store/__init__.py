"""Versioned, columnar on-disk store of scene graphs (Parquet tables + ``manifest.json``)."""

from roadscene2vec.store.feature_spec import DEFAULT_KINEMATICS, FeatureSpec, KinematicFeature
from roadscene2vec.store.manifest import ExtractionInfo, Manifest, PartRecord, read_manifest
from roadscene2vec.store.pipeline import ExtractionFailedError, ExtractOptions, ExtractReport, extract_dataset
from roadscene2vec.store.reader import PartData, SceneGraphStore
from roadscene2vec.store.records import ClipRecord, ExtractedClip, SkipRecord
from roadscene2vec.store.schema import SCHEMA_VERSION, TABLES
from roadscene2vec.store.writer import StoreLockedError, StoreWriter

__all__ = [
    "DEFAULT_KINEMATICS",
    "SCHEMA_VERSION",
    "TABLES",
    "ClipRecord",
    "ExtractOptions",
    "ExtractReport",
    "ExtractedClip",
    "ExtractionFailedError",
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
    "extract_dataset",
    "read_manifest",
]
