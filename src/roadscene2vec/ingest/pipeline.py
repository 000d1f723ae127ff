"""Dataset folder -> store: list clip folders, extract them (here, in processes or on Dask), write.

Work items are groups of up to :data:`MAX_GROUP_CLIPS` consecutive clip folders: each folder is
read on its own, the group's clips are extracted in one pass (``work.process_folders``), and
results are written in folder order, a part every ``chunk_clips`` clips. The write buffer (:mod:`.buffer`) converts a part's clips to Arrow tables together and,
if that fails, clip by clip, so with ``on_error="skip"`` a clip that fails anywhere (reading,
extraction, conversion) is recorded in the manifest with the exception and never takes other
clips with it. Clips already in the store are not submitted again, so rerunning an interrupted (or
failed) extraction resumes it; completed clips are committed before an interruption or error
propagates (an interrupt loses the group in progress, which a rerun extracts again).
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Generator, Mapping, Sequence
from concurrent.futures import Future
from contextlib import closing
from pathlib import Path
from typing import Any

from roadscene2vec.errors import ConfigError
from roadscene2vec.extract import ExtractionConfig
from roadscene2vec.ingest.backends import Backend
from roadscene2vec.ingest.buffer import ClipBuffer
from roadscene2vec.ingest.options import ExtractionFailedError, ExtractOptions, ExtractReport, ProgressFn
from roadscene2vec.ingest.reader import ClipReader, ExtractorFactory
from roadscene2vec.ingest.work import ExtractionOutcome, process_folders
from roadscene2vec.sources import iter_clip_folders
from roadscene2vec.store.feature_spec import FeatureSpec
from roadscene2vec.store.manifest import ExtractionInfo
from roadscene2vec.store.records import SkipRecord
from roadscene2vec.store.writer import StoreWriter
from roadscene2vec.util.heap import job_heap

__all__ = ["ExtractOptions", "ExtractReport", "ExtractionFailedError", "extract_dataset", "list_clip_folders"]

#: The keys ``work_kwargs`` may hold (the older spelling of ``reader`` and ``extractor_factory``).
_WORK_KEYS = ("read_clip", "extractor_factory")


def list_clip_folders(root: Path, limit: int | None = None) -> list[Path]:
    """Clip folders of a dataset root, in sequence order (``sources.iter_clip_folders``)."""
    folders: list[Path] = []
    for folder in iter_clip_folders(Path(root)):
        if limit is not None and len(folders) >= limit:
            break
        folders.append(folder)
    return folders


def extract_dataset(
    input_root: str | Path,
    output: str | Path,
    config: ExtractionConfig,
    options: ExtractOptions | None = None,
    *,
    folders: Sequence[Path] | None = None,
    progress: ProgressFn | None = None,
    client: Any = None,
    reader: ClipReader | None = None,
    extractor_factory: ExtractorFactory | None = None,
    source_info: Mapping[str, Any] | None = None,
    work_kwargs: Mapping[str, Any] | None = None,
) -> ExtractReport:
    """Extract every clip of a dataset into a store (creating, appending to or resuming it).

    Args:
        input_root: Dataset folder of clip folders.
        output: Store folder.
        config: Extraction config (``extract.ExtractionConfig``).
        options: Run options (default ``ExtractOptions()``).
        folders: Clip folders to process instead of listing ``input_root``.
        progress: Called after each folder.
        client: A ``dask.distributed.Client`` to run on (instead of ``options.scheduler``).
        reader: Clip folder -> ``Clip`` (default: the columnar reader of ground-truth scenes);
            picklable (:mod:`.reader`).
        extractor_factory: Config -> extractor (default ``GraphExtractor``); picklable.
        source_info: How the clips become frames, recorded in the manifest's ``sources``
            (default ``{"kind": "scenes"}``: ground truth); e.g. ``{"kind": "images",
            "detector": ..., "bev": ..., "score_threshold": ...}`` with an image ``read_clip``.
            A store made from another kind of source (or another detector ...) is not appended to.
        work_kwargs: Deprecated spelling of ``reader``/``extractor_factory``: a mapping with
            keys ``read_clip`` and/or ``extractor_factory``.

    Returns:
        The run report.

    Raises:
        ExtractionFailedError: A clip failed with ``on_error="raise"`` (earlier clips are kept).
        ConfigError: The output holds a store made with another config or ``source_info``, or
            ``work_kwargs`` has another key.
    """
    reader, extractor_factory = _work_functions(reader, extractor_factory, work_kwargs)
    options = options or ExtractOptions()
    started = time.perf_counter()
    input_root = Path(input_root)
    listed = list(folders) if folders is not None else list_clip_folders(input_root, options.limit)
    info = ExtractionInfo.from_config(config)
    spec_factory = FeatureSpec.with_kinematics if options.kinematic_features else FeatureSpec.one_hot
    source = {"root": str(input_root.resolve()), "name": input_root.name, "kind": "scenes", **(source_info or {})}
    writer = StoreWriter.open(
        output, extraction=info, feature_spec=spec_factory(info.node_kinds), source=source, overwrite=options.overwrite
    )
    report = ExtractReport(store=Path(output), folders=len(listed), recovered=list(writer.recovered))
    skip = options.on_error == "skip"
    # The ground-truth reader and extractor are fast; a custom one (images) is not.
    fast = reader is None and extractor_factory is None
    part_clips = options.part_clips(fast_source=fast)
    buffer = ClipBuffer(writer, report, chunk_clips=part_clips, skip_errors=skip)
    todo = []
    for folder in (f.resolve() for f in listed):
        known = writer.source_path(folder.name)
        if known is None:
            todo.append(folder)
        elif known == str(folder):
            report.already_stored += 1  # committed by an earlier run: resume past it
        else:
            buffer.skip(SkipRecord(folder.name, str(folder), f"duplicate: clip id already stored from {known}"))
    # prepare=False: the buffer converts a whole part at once (and clip by clip only to contain a bad one).
    kwargs = {"include_ignored": options.include_ignored, "skip_errors": skip, "prepare": False,
              "limits": options.limits, "read_clip": reader, "extractor_factory": extractor_factory}  # fmt: skip
    # A custom reader or extractor gains nothing from groups (process_folders runs them folder by
    # folder): one folder per work item keeps their interrupt granularity.
    group_clips = part_clips if fast else 1
    # job_heap: the cyclic GC's full collections no longer walk the imports' objects, and freed
    # memory is reused instead of page-faulted in again (util.heap).
    with job_heap():
        try:
            with Backend(options, client) as submit, closing(_ordered(submit, todo, config, kwargs, group_clips)) as results:
                for done, (folder, outcome) in enumerate(results, start=1):
                    if outcome.error is not None:
                        raise ExtractionFailedError(str(folder), outcome.error) from outcome.error
                    buffer.take(outcome)
                    if progress is not None:
                        progress(done, len(todo), folder.name)
        finally:
            try:
                buffer.flush()  # commit what was finished, also on error/interrupt
            finally:
                writer.close()
                report.store_counts = writer.manifest.counts()
                report.seconds = time.perf_counter() - started
    return report


def _work_functions(reader: ClipReader | None, factory: ExtractorFactory | None,
                    work_kwargs: Mapping[str, Any] | None) -> tuple[ClipReader | None, ExtractorFactory | None]:
    """``reader`` and ``extractor_factory``, or their older spelling in ``work_kwargs``."""
    if not work_kwargs:
        return reader, factory
    unknown = sorted(set(work_kwargs) - set(_WORK_KEYS))
    if unknown:
        raise ConfigError(f"work_kwargs: expected keys among {list(_WORK_KEYS)}, found {unknown}; "
                          "pass reader= and extractor_factory= instead")
    return work_kwargs.get("read_clip", reader), work_kwargs.get("extractor_factory", factory)


#: Most clip folders per work item: their clips are extracted in one pass (``process_folders``).
MAX_GROUP_CLIPS = 16


def _groups(folders: Sequence[Path], chunk_clips: int, window: int) -> list[list[Path]]:
    """Consecutive groups of folders, one work item each: at most :data:`MAX_GROUP_CLIPS` and
    ``chunk_clips`` folders, and with workers (``window`` > 1) at least ``window`` groups, so
    every worker gets work."""
    size = min(MAX_GROUP_CLIPS, chunk_clips)
    if window > 1:
        size = min(size, -(-len(folders) // window))
    size = max(1, size)
    return [list(folders[i : i + size]) for i in range(0, len(folders), size)]


def _ordered(submit: Any, folders: Sequence[Path], config: ExtractionConfig, kwargs: dict[str, Any],
             chunk_clips: int) -> Generator[tuple[Path, ExtractionOutcome], None, None]:  # fmt: skip
    """Results in folder order, with a bounded number of folder groups in flight."""
    window = submit.window
    pending: deque = deque()
    try:
        for group in _groups(folders, chunk_clips, window):
            pending.append((group, submit(process_folders, [str(f) for f in group], config, **kwargs)))
            if len(pending) >= window:
                yield from _results(*pending.popleft())
        while pending:
            yield from _results(*pending.popleft())
    finally:
        for _, future in pending:
            future.cancel()


def _results(group: list[Path], future: Future) -> list[tuple[Path, ExtractionOutcome]]:
    try:
        outcomes = future.result()
    except (KeyboardInterrupt, SystemExit):
        raise
    except Exception as exc:  # the work item itself failed (a worker died...): name its first folder
        raise ExtractionFailedError(str(group[0]), exc) from exc
    return list(zip(group, outcomes, strict=False))  # with an error, the outcomes stop at it
