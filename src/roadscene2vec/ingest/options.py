"""Options and report of an extraction run, and its error."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from roadscene2vec.errors import ConfigError, RoadScene2VecError
from roadscene2vec.sources.limits import DEFAULT_LIMITS, ReadLimits
from roadscene2vec.store.prepared import describe
from roadscene2vec.store.records import SkipRecord

#: ``progress(done, total, clip_id)`` after each folder (``total`` counts only folders to process).
ProgressFn = Callable[[int, int, str], None]

#: Clips per written part from ground-truth scenes (and in re-extraction) when ``chunk_clips`` is
#: not given. These clips are extracted at hundreds per second, so a part's fixed cost (nine
#: Parquet files, their digests, a manifest commit) outweighed its clips at 32 per part: on 100
#: highway clips, 128 per part cut first-ingest CPU time by 15 % and re-extraction by 27 %
#: (medians of 6 alternated runs, 2026-12-25). A kill still loses under a second of work.
SCENE_PART_CLIPS = 128
#: The same for other sources (camera images through a detector, custom readers): seconds per
#: clip, so small parts keep what a kill loses (and the memory a part holds) small.
SLOW_SOURCE_PART_CLIPS = 32


class ExtractionFailedError(RoadScene2VecError, RuntimeError):
    """Extracting one clip folder failed with ``on_error="raise"``.

    Attributes:
        folder: The clip folder.
    """

    def __init__(self, folder: str, cause: BaseException) -> None:
        self.folder = folder
        super().__init__(f"{folder}: {describe(cause)}")


@dataclass(frozen=True, slots=True)
class ExtractOptions:
    """How to run an extraction.

    Attributes:
        workers: Local worker processes; 1 runs in this process. Ignored with ``scheduler``.
        scheduler: Dask scheduler address (``tcp://host:port``); clip folders must be readable
            at the same path on the Dask workers.
        on_error: ``"raise"`` stops at the first bad clip (naming its folder); ``"skip"``
            records it in the manifest with the reason and goes on.
        include_ignored: Keep clips whose ``ignore.txt`` is non-zero.
        limit: Only the first ``limit`` clip folders of the dataset (in sequence order).
        chunk_clips: Clips per written part (``None``: :data:`SCENE_PART_CLIPS` for ground-truth
            scenes and re-extraction, :data:`SLOW_SOURCE_PART_CLIPS` for images and custom
            readers; see :meth:`part_clips`).
        overwrite: Delete an existing store at the output first.
        kinematic_features: Save a feature spec with kinematic columns (else one-hot only).
        limits: Plausibility and size limits of a clip (coordinates, actors per frame, frames);
            a clip beyond them is refused with an error naming the limit.
    """

    workers: int = 1
    scheduler: str | None = None
    on_error: Literal["raise", "skip"] = "raise"
    include_ignored: bool = False
    limit: int | None = None
    chunk_clips: int | None = None
    overwrite: bool = False
    kinematic_features: bool = False
    limits: ReadLimits = DEFAULT_LIMITS

    def __post_init__(self) -> None:
        if self.on_error not in ("raise", "skip"):
            raise ConfigError(f"on_error: expected 'raise' or 'skip', found {self.on_error!r}")
        if self.workers < 1:
            raise ConfigError(f"workers: expected >= 1, found {self.workers}")
        if self.limit is not None and self.limit < 0:
            raise ConfigError(f"limit: expected >= 0, found {self.limit}")
        if self.chunk_clips is not None and self.chunk_clips < 1:
            raise ConfigError(f"chunk_clips: expected >= 1, found {self.chunk_clips}")

    def part_clips(self, *, fast_source: bool) -> int:
        """Clips per written part: ``chunk_clips`` if given, else the default for the source."""
        if self.chunk_clips is not None:
            return self.chunk_clips
        return SCENE_PART_CLIPS if fast_source else SLOW_SOURCE_PART_CLIPS


@dataclass(slots=True)
class ExtractReport:
    """What an extraction run did.

    Attributes:
        store: Store folder.
        folders: Clip folders considered (after ``limit``).
        already_stored: Of those, clips committed by an earlier run (not redone).
        written: Clips written by this run; ``frames``/``nodes``/``edges`` are their totals.
        skipped: Clips skipped by this run, with reasons.
        seconds: Wall time of the run [s].
        store_counts: Totals of the whole store afterwards (``Manifest.counts()``).
        recovered: Crash-recovery actions taken when opening the store.
        unchanged_tables: Re-extraction: graph table -> written parts whose table came out bit
            for bit the source store's and was taken from it (a link of its file).
    """

    store: Path
    folders: int = 0
    already_stored: int = 0
    written: int = 0
    frames: int = 0
    nodes: int = 0
    edges: int = 0
    skipped: list[SkipRecord] = field(default_factory=list)
    seconds: float = 0.0
    store_counts: dict[str, int] = field(default_factory=dict)
    recovered: list[str] = field(default_factory=list)
    unchanged_tables: dict[str, int] = field(default_factory=dict)
