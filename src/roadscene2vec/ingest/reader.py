"""What the per-clip work calls: a clip reader and an extractor factory (typed protocols).

The defaults are the original-layout reader of :mod:`roadscene2vec.sources` and
:class:`~roadscene2vec.extract.GraphExtractor`; an image source passes its own reader
(``functools.partial(roadscene2vec.images.pipeline.read_image_clip, source=...)``). Readers and
factories run in worker processes and on Dask workers, so they must be picklable: module-level
functions or ``functools.partial`` of them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Protocol

from roadscene2vec.extract import ExtractionConfig, GraphExtractor
from roadscene2vec.sources import read_clip
from roadscene2vec.types.clip import Clip
from roadscene2vec.types.graph import GraphBatch


class ClipReader(Protocol):
    """Clip folder -> :class:`~roadscene2vec.types.clip.Clip` (raises on a bad folder)."""

    def __call__(self, folder: Path, /) -> Clip: ...


class ClipExtractor(Protocol):
    """What the per-clip work needs of an extractor."""

    def extract_clip(self, clip: Clip, /) -> GraphBatch: ...


class ExtractorFactory(Protocol):
    """Extraction config -> extractor (called once per process and config)."""

    def __call__(self, config: ExtractionConfig, /) -> ClipExtractor: ...


def default_read_clip(folder: Path) -> Clip:
    """The original-layout reader (``roadscene2vec.sources.read_clip``)."""
    return read_clip(folder)


def default_extractor(config: ExtractionConfig) -> GraphExtractor:
    """``roadscene2vec.extract.GraphExtractor(config)``."""
    return GraphExtractor(config)
