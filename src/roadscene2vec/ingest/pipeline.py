"""Dataset folder -> store: list clip folders, extract them (here, in processes or on Dask), write.

Work is per clip folder and results are written in folder order, a part every ``chunk_clips``
clips. A clip joins the write buffer only once converted to its Arrow tables
(:mod:`.prepared`), so with ``on_error="skip"`` a clip that fails anywhere (reading, extraction,
conversion) is recorded in the manifest with the exception and never takes other clips with it. Clips already in the store are not submitted again, so rerunning an interrupted (or
failed) extraction resumes it; completed clips are committed before an interruption or error
propagates.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import closing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from roadscene2vec.errors import ConfigError, RoadScene2VecError, require_module
from roadscene2vec.sources.limits import DEFAULT_LIMITS, ReadLimits
from roadscene2vec.store.feature_spec import FeatureSpec
from roadscene2vec.store.manifest import ExtractionInfo
from roadscene2vec.store.prepared import PreparedClip, describe
from roadscene2vec.store.records import SkipRecord
from roadscene2vec.store.workers import ExtractionOutcome, process_folder
from roadscene2vec.store.writer import StoreWriter

#: ``progress(done, total, clip_id)`` after each folder (``total`` counts only folders to process).
ProgressFn = Callable[[int, int, str], None]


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
        chunk_clips: Clips per written part.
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
    chunk_clips: int = 32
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
        if self.chunk_clips < 1:
            raise ConfigError(f"chunk_clips: expected >= 1, found {self.chunk_clips}")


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


def list_clip_folders(root: Path, limit: int | None = None) -> list[Path]:
    """Clip folders of a dataset root, in sequence order (``sources.iter_clip_folders``)."""
    from roadscene2vec.sources import iter_clip_folders

    folders = []
    for folder in iter_clip_folders(Path(root)):
        if limit is not None and len(folders) >= limit:
            break
        folders.append(folder)
    return folders


def extract_dataset(
    input_root: str | Path,
    output: str | Path,
    config: Any,
    options: ExtractOptions = ExtractOptions(),
    *,
    folders: Sequence[Path] | None = None,
    progress: ProgressFn | None = None,
    client: Any = None,
    work_kwargs: dict[str, Any] | None = None,
    source_info: Mapping[str, Any] | None = None,
) -> ExtractReport:
    """Extract every clip of a dataset into a store (creating, appending to or resuming it).

    Args:
        input_root: Dataset folder of clip folders.
        output: Store folder.
        config: Extraction config (``extract.ExtractionConfig``).
        options: Run options.
        folders: Clip folders to process instead of listing ``input_root``.
        progress: Called after each folder.
        client: A ``dask.distributed.Client`` to run on (instead of ``options.scheduler``).
        work_kwargs: Extra keyword arguments of :func:`~roadscene2vec.store.workers.process_folder`
            (``read_clip``, ``extractor_factory``; module-level functions).
        source_info: How the clips become frames, recorded in the manifest's ``sources``
            (default ``{"kind": "scenes"}``: ground truth); e.g. ``{"kind": "images",
            "detector": ..., "bev": ..., "score_threshold": ...}`` with an image ``read_clip``.
            A store made from another kind of source (or another detector ...) is not appended to.

    Returns:
        The run report.

    Raises:
        ExtractionFailedError: A clip failed with ``on_error="raise"`` (earlier clips are kept).
        ConfigError: The output holds a store made with another config or ``source_info``.
    """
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
    todo = []
    for folder in (f.resolve() for f in listed):
        known = writer.source_path(folder.name)
        if known is None:
            todo.append(folder)
        elif known == str(folder):
            report.already_stored += 1  # committed by an earlier run: resume past it
        else:
            _skip(writer, report, SkipRecord(folder.name, str(folder), f"duplicate: clip id already stored from {known}"))
    skip = options.on_error == "skip"
    kwargs = {"include_ignored": options.include_ignored, "skip_errors": skip, "prepare": True,
              "limits": options.limits, **(work_kwargs or {})}  # fmt: skip
    buffer: list[PreparedClip] = []
    try:
        with _backend(options, client) as submit, closing(_ordered(submit, todo, config, kwargs)) as results:
            for done, (folder, outcome) in enumerate(results, start=1):
                _take(outcome, writer, buffer, report, skip_errors=skip)
                if len(buffer) >= options.chunk_clips:
                    _flush(writer, buffer, report)
                if progress is not None:
                    progress(done, len(todo), folder.name)
    finally:
        try:
            _flush(writer, buffer, report)  # commit what was finished, also on error/interrupt
        finally:
            writer.close()
            report.store_counts = writer.manifest.counts()
            report.seconds = time.perf_counter() - started
    return report


def _skip(writer: StoreWriter, report: ExtractReport, skip: SkipRecord) -> None:
    writer.record_skipped([skip])
    report.skipped.append(skip)


def _take(outcome: ExtractionOutcome, writer: StoreWriter, buffer: list[PreparedClip], report: ExtractReport, *,
          skip_errors: bool = False) -> None:
    """Add a finished clip to ``buffer`` (converting it first if the worker did not) or record its skip."""
    if outcome.skip is not None:
        _skip(writer, report, outcome.skip)
        return
    clip = outcome.prepared
    if clip is None:
        assert outcome.clip is not None
        try:
            clip = writer.prepare(outcome.clip)
        except Exception as exc:  # this clip's failure, like any in process_folder
            if not skip_errors:
                raise ExtractionFailedError(outcome.folder, exc) from exc
            _skip(writer, report, SkipRecord(outcome.clip.clip_id, outcome.folder, describe(exc)))
            return
    known = writer.source_path(clip.clip_id)  # a clip id that differs from its folder name
    if known is not None or any(c.clip_id == clip.clip_id for c in buffer):
        _skip(writer, report, SkipRecord(clip.clip_id, outcome.folder, f"duplicate: clip id already stored from {known or 'this run'}"))
        return
    buffer.append(clip)


def _flush(writer: StoreWriter, buffer: list[PreparedClip], report: ExtractReport) -> None:
    if not buffer:
        return
    clips = list(buffer)
    # Every buffered clip is converted already, so only the store itself (disk, lock) can fail
    # here; such a write is not retried by the caller's cleanup.
    buffer.clear()
    part = writer.write(clips)
    assert part is not None
    report.written += len(part.clip_ids)
    report.frames += part.num_frames
    report.nodes += part.num_nodes
    report.edges += part.num_edges


def _ordered(submit, folders: Sequence[Path], config: Any, kwargs: dict[str, Any]) -> Iterator[tuple[Path, ExtractionOutcome]]:
    """Results in folder order, with a bounded number of folders in flight."""
    window = submit.window
    pending: deque = deque()
    queue = iter(folders)
    try:
        for folder in queue:
            pending.append((folder, submit(process_folder, str(folder), config, **kwargs)))
            if len(pending) >= window:
                yield _result(*pending.popleft())
        while pending:
            yield _result(*pending.popleft())
    finally:
        for _, future in pending:
            future.cancel()


def _result(folder: Path, future) -> tuple[Path, ExtractionOutcome]:
    try:
        return folder, future.result()
    except (KeyboardInterrupt, SystemExit):
        raise
    except Exception as exc:
        raise ExtractionFailedError(str(folder), exc) from exc


class _Done:
    """A finished "future" of the in-process backend (computed when its result is asked)."""

    def __init__(self, fn, args, kwargs) -> None:
        self._call = (fn, args, kwargs)

    def result(self):
        fn, args, kwargs = self._call
        return fn(*args, **kwargs)

    def cancel(self) -> bool:
        return True


class _backend:
    """Context manager yielding ``submit(fn, *args, **kwargs) -> future`` with a ``window``."""

    def __init__(self, options: ExtractOptions, client: Any) -> None:
        self.options, self.client, self._close = options, client, None

    def __enter__(self):
        if self.client is not None or self.options.scheduler:
            return self._dask()
        if self.options.workers > 1:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            # spawn: the parent may run threads (progress bars), which fork would copy mid-state.
            pool = ProcessPoolExecutor(self.options.workers, mp_context=multiprocessing.get_context("spawn"))
            self._close = lambda failed: pool.shutdown(wait=not failed, cancel_futures=True)
            return _Submit(pool.submit, 4 * self.options.workers)
        return _Submit(lambda fn, *a, **k: _Done(fn, a, k), 1)

    def _dask(self):
        distributed = require_module("dask.distributed", "dask")
        client = self.client
        if client is None:
            try:
                client = distributed.Client(self.options.scheduler, timeout="10s")
            except OSError as exc:
                raise ConfigError(
                    f"--scheduler {self.options.scheduler}: cannot reach the Dask scheduler ({exc}); "
                    "start one with `dask scheduler` (and `dask worker <address>`) or drop --scheduler"
                ) from exc
            self._close = lambda failed: client.close()
        threads = sum(client.nthreads().values()) or 1
        return _Submit(lambda fn, *a, **k: client.submit(fn, *a, pure=False, **k), 4 * threads)

    def __exit__(self, exc_type: object, *exc: object) -> None:
        if self._close is not None:
            self._close(exc_type is not None)


class _Submit:
    def __init__(self, fn, window: int) -> None:
        self._fn, self.window = fn, window

    def __call__(self, fn, *args, **kwargs):
        return self._fn(fn, *args, **kwargs)
