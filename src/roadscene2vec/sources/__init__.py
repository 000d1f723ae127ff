"""Ingest adapters: clip folders of the original layout, and whole datasets of them."""

from roadscene2vec.sources.dataset import (
    DatasetLoad,
    SkippedClip,
    dataset_summary,
    iter_clip_folders,
    load_dataset,
)
from roadscene2vec.sources.original import read_clip, read_sidecar, write_clip

__all__ = [
    "DatasetLoad",
    "SkippedClip",
    "dataset_summary",
    "iter_clip_folders",
    "load_dataset",
    "read_clip",
    "read_sidecar",
    "write_clip",
]
