"""The per-clip work of an extraction: read one clip folder, extract its graphs.

Runs in the main process, in worker processes or on Dask workers, so everything here is a
module-level function of picklable arguments: workers get a folder path (each reads its own
clip) and return an :class:`ExtractionOutcome` of numpy arrays (or, with ``prepare=True``, of the
clip's Arrow tables, so a clip that cannot be stored is refused here, alone).

With ``skip_errors`` every exception raised for one clip (reading, extraction, conversion) becomes
a skip record naming the exception type and message: a clip folder is untrusted input, and any
failure on it, typed or not, is that clip's failure and must not stop the others.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from roadscene2vec.extract import ExtractionConfig, GraphExtractor
from roadscene2vec.extract.columnar import batch_from_columns, concat_columns, select_frames
from roadscene2vec.extract.subsample import subsample
from roadscene2vec.ingest.reader import (
    ClipExtractor,
    ClipReader,
    ExtractorFactory,
    default_extractor,
    default_read_clip,
)
from roadscene2vec.sources.limits import DEFAULT_LIMITS, ReadLimits, check_columns
from roadscene2vec.sources.original.columnar import read_clip_columns, read_clips_concatenated
from roadscene2vec.store.chunks import DEFAULT_PAIR_BUDGET, extract_in_chunks, split_graphs
from roadscene2vec.store.prepared import PreparedClip, describe, prepare_clip
from roadscene2vec.store.records import ExtractedClip, SkipRecord
from roadscene2vec.store.tables import check_graphs
from roadscene2vec.types.columns import ColumnarClip, FrameColumns, JoinedColumns, frame_range

__all__ = ["IGNORED_REASON", "ExtractionOutcome", "default_extractor", "default_read_clip", "extract_columnar",
           "extract_columnar_many", "graph_extractor", "process_folder", "process_folders"]

#: Reason of clips left out because their ``ignore.txt`` is non-zero (the reason's kind is "ignored").
IGNORED_REASON = "ignored: ignore.txt is non-zero; pass --include-ignored to keep it"

_EXTRACTORS: dict[tuple[ExtractorFactory, str], ClipExtractor] = {}


@dataclass(frozen=True, slots=True, eq=False)
class ExtractionOutcome:
    """Result of one folder: an extracted clip, its prepared tables, a skip record or an error (one is set)."""

    folder: str
    clip: ExtractedClip | None = None
    skip: SkipRecord | None = None
    prepared: PreparedClip | None = None
    #: With ``skip_errors`` off, the exception that stopped :func:`process_folders` at this folder
    #: (always its last outcome; the caller raises it as the old per-folder work did).
    error: Exception | None = None


def _done(clip: ExtractedClip, config: ExtractionConfig, folder: str, prepare: bool) -> ExtractionOutcome:
    if not prepare:
        return ExtractionOutcome(folder, clip=clip)
    return ExtractionOutcome(folder, prepared=prepare_clip(clip, config.node_kinds, config.relations))


def _failed(path: Path, exc: Exception) -> ExtractionOutcome:
    folder = str(path)
    return ExtractionOutcome(folder, skip=SkipRecord(path.name, folder, describe(exc)))


def _extractor(factory: ExtractorFactory, config: ExtractionConfig) -> ClipExtractor:
    key = (factory, str(config.sha256))
    extractor = _EXTRACTORS.get(key)
    if extractor is None:
        extractor = _EXTRACTORS[key] = factory(config)  # one per process and config
    return extractor


def graph_extractor(config: ExtractionConfig) -> GraphExtractor:
    """The process's default extractor for ``config`` (the columnar paths call its ``extract_batch``)."""
    extractor = _extractor(default_extractor, config)
    assert isinstance(extractor, GraphExtractor)  # default_extractor builds one
    return extractor


def process_folder(
    folder: str,
    config: ExtractionConfig,
    *,
    include_ignored: bool = False,
    skip_errors: bool = False,
    read_clip: ClipReader | None = None,
    extractor_factory: ExtractorFactory | None = None,
    prepare: bool = False,
    limits: ReadLimits = DEFAULT_LIMITS,
) -> ExtractionOutcome:
    """Read and extract one clip folder.

    Args:
        folder: Clip folder.
        config: Extraction config (``extract.ExtractionConfig``).
        include_ignored: Keep clips flagged in ``ignore.txt`` (the original's CARLA extractor
            kept them by mistake; by default they are skipped with a reason).
        skip_errors: Turn any exception raised for this clip into a skip record (type and
            message); otherwise it propagates.
        read_clip: Folder -> ``Clip`` (default: the original-layout reader).
        extractor_factory: Config -> object with ``extract_clip(clip) -> GraphBatch``.
        prepare: Return the clip converted to its Arrow tables (``ExtractionOutcome.prepared``)
            instead of its graphs, so conversion failures are this clip's failures.
        limits: Plausibility limits of clips read by the default reader (``sources.limits``).

    Returns:
        The outcome for ``folder``.
    """
    path = Path(folder)
    if read_clip is None and extractor_factory is None:
        return _process_columnar(path, config, include_ignored=include_ignored, skip_errors=skip_errors, prepare=prepare,
                                 limits=limits)  # fmt: skip
    try:
        clip = (read_clip or default_read_clip)(path)
        if read_clip is None:
            check_columns(ColumnarClip.from_clip(clip).columns, path, limits)
        if clip.ignored and not include_ignored:
            return ExtractionOutcome(folder, skip=SkipRecord(clip.clip_id, folder, IGNORED_REASON))
        graphs = _extractor(extractor_factory or default_extractor, config).extract_clip(clip)
        if graphs.num_frames == 0:
            reason = f"no frames: the extractor kept none of the clip's {clip.num_frames} frames"
            return ExtractionOutcome(folder, skip=SkipRecord(clip.clip_id, folder, reason))
        check_graphs(clip.clip_id, graphs, len(config.node_kinds), len(config.relations))
        return _done(ExtractedClip.from_clip(clip, graphs, source_path=folder), config, folder, prepare)
    except Exception as exc:  # any failure on untrusted input is this clip's (module docstring)
        if not skip_errors:
            raise
        return _failed(path, exc)


def extract_columnar(clip: ColumnarClip, config: ExtractionConfig, *, source_path: str, prepare: bool = False,
                     pair_budget: int = DEFAULT_PAIR_BUDGET) -> ExtractionOutcome:  # fmt: skip
    """Extract a :class:`~roadscene2vec.types.columns.ColumnarClip` (no Frame objects on the way).

    Long or crowded clips are extracted in frame chunks of at most ``pair_budget`` padded actor
    pairs (:mod:`.chunks`), so peak memory does not grow with the clip. With ``prepare`` the
    outcome holds the clip's Arrow tables (see :func:`process_folder`).
    """
    columns = clip.columns
    positions = subsample(range(columns.num_frames), config.frames_limit)
    extractor = graph_extractor(config)

    def extract(chunk):
        return extractor.extract_batch(batch_from_columns(select_frames(columns, chunk), config, clip_id=clip.clip_id))

    graphs = extract_in_chunks(positions, np.diff(columns.actor_ptr), pair_budget, extract)
    if graphs.num_frames == 0:
        reason = f"no frames: the extractor kept none of the clip's {columns.num_frames} frames"
        return ExtractionOutcome(source_path, skip=SkipRecord(clip.clip_id, source_path, reason))
    check_graphs(clip.clip_id, graphs, len(config.node_kinds), len(config.relations))
    return _done(ExtractedClip.from_columns(clip, graphs, source_path=source_path), config, source_path, prepare)


def extract_columnar_many(clips: Sequence[ColumnarClip], config: ExtractionConfig, *, source_paths: Sequence[str],
                          pair_budget: int = DEFAULT_PAIR_BUDGET,
                          concatenated: FrameColumns | None = None) -> list[ExtractionOutcome] | None:  # fmt: skip
    """Extract several clips in one pass: their kept frames concatenated into one batch.

    The rules treat frames independently (as :func:`extract_columnar`'s frame chunks rely on),
    so each clip's graphs equal those of :func:`extract_columnar` (tested); building one batch
    instead of one per clip removes most of the per-clip cost of extraction. Frame chunks keep the
    padded pairs of a chunk within ``pair_budget``.

    ``concatenated``: the clips' columns one after the other, when the caller has built them
    (``concat_columns`` of every clip's columns, in order); used when every frame is kept,
    instead of building the same arrays again.

    Returns:
        One outcome per clip (graphs, or a "no frames" skip), or ``None`` when anything fails:
        the caller then extracts the clips one by one, so a bad clip's error is its own.
    """
    if not clips:
        return []
    try:
        extractor = graph_extractor(config)
        kept = [select_frames(c.columns, np.asarray(subsample(range(c.columns.num_frames), config.frames_limit),
                                                    dtype=np.int64)) for c in clips]  # fmt: skip
        # select_frames returns a clip's own columns when it keeps every frame.
        every_frame = all(k is c.columns for k, c in zip(kept, clips, strict=True))
        columns = concatenated if concatenated is not None and every_frame else concat_columns(kept)

        def extract(chunk):
            return extractor.extract_batch(batch_from_columns(select_frames(columns, chunk), config))

        graphs = extract_in_chunks(range(columns.num_frames), np.diff(columns.actor_ptr), pair_budget, extract)
        if graphs.num_frames != columns.num_frames:
            return None
        # One check of all frames (each clip's graphs are a slice of valid frames); a failure
        # sends the clips to the one-by-one path, whose check names the clip.
        check_graphs("(a group of clips)", graphs, len(config.node_kinds), len(config.relations))
        # Every frame kept: the batch's columns are the clips' raw frames joined. The clips keep
        # views of them as their raw frames (their own arrays are freed), and a part of exactly
        # these clips builds its raw tables from the join itself, not from a second one.
        joined = None
        if every_frame:
            frames = tuple(c.columns.num_frames for c in clips)
            joined = JoinedColumns(columns, tuple(c.clip_id for c in clips), frames)
            starts = np.cumsum([0, *frames[:-1]]).tolist()
            clips = [replace(c, columns=frame_range(columns, a, a + n)) for c, a, n in zip(clips, starts, frames, strict=True)]
        outcomes = []
        for clip, part, path in zip(clips, split_graphs(graphs, [k.num_frames for k in kept]), source_paths, strict=True):
            if part.num_frames == 0:
                reason = f"no frames: the extractor kept none of the clip's {clip.columns.num_frames} frames"
                outcomes.append(ExtractionOutcome(path, skip=SkipRecord(clip.clip_id, path, reason)))
                continue
            extracted = ExtractedClip.from_columns(clip, part, source_path=path, raw_joined=joined)
            outcomes.append(ExtractionOutcome(path, clip=extracted))
        return outcomes
    except Exception:  # any failure: the caller extracts clip by clip (see Returns)
        return None


def _process_columnar(path: Path, config: ExtractionConfig, *, include_ignored: bool, skip_errors: bool, prepare: bool,
                      limits: ReadLimits) -> ExtractionOutcome:  # fmt: skip
    """Ground-truth scenes: the columnar reader and extractor (the fast path of ``rs2v extract``)."""
    folder = str(path)
    try:
        clip = read_clip_columns(path)
        check_columns(clip.columns, path, limits)
        if clip.ignored and not include_ignored:
            return ExtractionOutcome(folder, skip=SkipRecord(clip.clip_id, folder, IGNORED_REASON))
        return extract_columnar(clip, config, source_path=folder, prepare=prepare)
    except Exception as exc:  # any failure on untrusted input is this clip's (module docstring)
        if not skip_errors:
            raise
        return _failed(path, exc)


def process_folders(
    folders: Sequence[str],
    config: ExtractionConfig,
    *,
    include_ignored: bool = False,
    skip_errors: bool = False,
    read_clip: ClipReader | None = None,
    extractor_factory: ExtractorFactory | None = None,
    prepare: bool = False,
    limits: ReadLimits = DEFAULT_LIMITS,
) -> list[ExtractionOutcome]:
    """:func:`process_folder` for several folders, extracting the readable clips in one pass.

    Each folder is read (and checked) on its own, so a bad folder is refused alone as before;
    the clips read are then extracted together (:func:`extract_columnar_many`), and one by one
    only when that fails. Arguments as :func:`process_folder`; a custom reader or extractor, or
    ``prepare``, runs :func:`process_folder` per folder.

    Returns:
        One outcome per folder, in order. With ``skip_errors`` off, the outcomes stop at the
        first folder that failed, whose outcome holds the exception (``error``): what
        :func:`process_folder` would have raised there, after the folders before it.
    """
    if read_clip is not None or extractor_factory is not None or prepare:
        done = []
        for folder in folders:
            try:
                done.append(process_folder(folder, config, include_ignored=include_ignored, skip_errors=skip_errors,
                                           read_clip=read_clip, extractor_factory=extractor_factory, prepare=prepare,
                                           limits=limits))  # fmt: skip
            except Exception as exc:  # raised as the per-folder work raised it (see Returns)
                done.append(ExtractionOutcome(folder, error=exc))
                break
        return done
    outcomes: list[ExtractionOutcome | None] = [None] * len(folders)
    errors: dict[int, Exception] = {}
    clips: list[tuple[int, ColumnarClip]] = []
    # The common case in one go (each folder read, the whole-array checks once for all); any
    # folder out of it, and the folders are read one by one for their own outcomes.
    found = read_clips_concatenated([Path(f) for f in folders], limits)
    together, every = (None, None) if found is None else found
    for i, folder in enumerate(folders):
        path = Path(folder)
        try:
            if together is not None:
                clip = together[i]
            else:
                clip = read_clip_columns(path)
                check_columns(clip.columns, path, limits)
        except Exception as exc:  # any failure on untrusted input is this clip's (module docstring)
            if not skip_errors:
                errors[i] = exc
                break  # the folders after it are not read, as before
            outcomes[i] = _failed(path, exc)
            continue
        if clip.ignored and not include_ignored:
            outcomes[i] = ExtractionOutcome(folder, skip=SkipRecord(clip.clip_id, folder, IGNORED_REASON))
        else:
            clips.append((i, clip))
    # The reader's concatenation holds every folder's clip: only usable when none was left out.
    whole = every if together is not None and len(clips) == len(folders) else None
    extracted = extract_columnar_many([c for _, c in clips], config, source_paths=[folders[i] for i, _ in clips],
                                      concatenated=whole)  # fmt: skip
    if extracted is not None:
        for (i, _), outcome in zip(clips, extracted, strict=True):
            outcomes[i] = outcome
    else:
        for i, clip in clips:
            try:
                outcomes[i] = extract_columnar(clip, config, source_path=folders[i])
            except Exception as exc:  # this clip's failure, as in process_folder
                if not skip_errors:
                    errors[i] = exc
                    break
                outcomes[i] = _failed(Path(folders[i]), exc)
    stop = min(errors, default=len(folders))
    done = [o for o in outcomes[:stop] if o is not None]
    if stop < len(folders):
        done.append(ExtractionOutcome(folders[stop], error=errors[stop]))
    return done
