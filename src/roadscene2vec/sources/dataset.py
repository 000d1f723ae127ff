"""Load a whole dataset folder of clips with an explicit error policy.

A dataset root's immediate sub-folders named ``<integer>`` or ``<integer>_<suffix>`` are clips,
sorted by the integer (the original's sequence key), then by name. Files at the root, hidden
entries (``.git``...) and leftovers of interrupted atomic writes are ignored. Any other folder is
unexpected: with ``on_error="skip"`` it is reported in :attr:`DatasetLoad.skipped` with the reason,
with ``on_error="raise"`` it stops the load. Bad clips follow the same policy, so nothing is ever
dropped silently.
"""

from __future__ import annotations

import os
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from roadscene2vec.errors import RoadScene2VecError, SourceFormatError, ValidationError
from roadscene2vec.sources.original.reader import read_clip_with_info
from roadscene2vec.types import CLIP_ID_PATTERN, OUTCOMES, ActorKind, Clip
from roadscene2vec.util.atomic import is_temporary

OnError = Literal["raise", "skip"]


@dataclass(frozen=True, slots=True)
class SkippedClip:
    """A clip folder (or unexpected folder) left out of a load, and why."""

    clip_id: str
    path: Path
    reason: str


@dataclass(frozen=True, slots=True)
class DatasetLoad:
    """Result of :func:`load_dataset`.

    Attributes:
        root: The dataset folder.
        clips: Loaded clips, sorted by sequence number (then folder name).
        skipped: Folders left out, with reasons (only with ``on_error="skip"``).
        layouts: Clip id -> layout it was read from (``"json"``, ``"txt"`` or ``"rs2v"``).
        notes: Clip id -> things reported while reading that did not stop the read.
    """

    root: Path
    clips: list[Clip] = field(default_factory=list)
    skipped: list[SkippedClip] = field(default_factory=list)
    layouts: dict[str, str] = field(default_factory=dict)
    notes: dict[str, tuple[str, ...]] = field(default_factory=dict)


def _sort_key(path: Path) -> tuple[int, str]:
    match = CLIP_ID_PATTERN.match(path.name)
    assert match is not None  # callers pass matching names only
    return int(match.group("number")), path.name


def _ignored(name: str) -> bool:
    return name.startswith(".") or is_temporary(name)


def _scan(root: Path) -> tuple[list[Path], list[Path]]:
    clips, unexpected = [], []
    with os.scandir(root) as entries:
        for entry in entries:
            if _ignored(entry.name) or not entry.is_dir():
                continue
            (clips if CLIP_ID_PATTERN.match(entry.name) else unexpected).append(Path(root) / entry.name)
    return sorted(clips, key=_sort_key), sorted(unexpected)


def _check_root(root: Path) -> Path:
    root = Path(root)
    if not root.exists():
        raise FileNotFoundError(f"{root}: dataset folder does not exist")
    if not root.is_dir():
        raise NotADirectoryError(f"{root}: expected a dataset folder of clip folders, found a file")
    return root


def iter_clip_folders(root: Path) -> Iterator[Path]:
    """Clip folders of a dataset root, sorted by integer prefix (see the module docstring).

    Raises:
        FileNotFoundError: ``root`` does not exist.
        NotADirectoryError: ``root`` is a file.
    """
    yield from _scan(_check_root(root))[0]


def _progress(total: int, enabled: bool):
    if not enabled:
        return None
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    progress = Progress(
        TextColumn("loading clips"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(),
        console=Console(stderr=True), transient=True,
    )  # fmt: skip
    progress.start()
    return progress, progress.add_task("clips", total=total)


def load_dataset(
    root: Path,
    *,
    on_error: OnError = "raise",
    risky_threshold: float | None = None,
    progress: bool = False,
) -> DatasetLoad:
    """Read every clip of a dataset folder.

    Args:
        root: Dataset folder.
        on_error: ``"raise"`` stops at the first bad clip or unexpected folder; ``"skip"`` records
            it in :attr:`DatasetLoad.skipped` with the reason and goes on.
        risky_threshold: Passed to :func:`~roadscene2vec.sources.original.read_clip` (``None``:
            the clip's stored threshold, else the original's 3.0).
        progress: Show a Rich progress bar on stderr.

    Returns:
        The loaded clips, skipped folders with reasons, layouts and notes.

    Raises:
        ValidationError: ``on_error`` is neither ``"raise"`` nor ``"skip"``.
        FileNotFoundError, NotADirectoryError: ``root`` is not a folder.
        SourceFormatError, SchemaVersionError, OSError: a bad clip, with ``on_error="raise"``.
    """
    if on_error not in ("raise", "skip"):
        raise ValidationError(f"on_error: expected 'raise' or 'skip', found {on_error!r}")
    folders, unexpected = _scan(_check_root(root))
    result = DatasetLoad(root=Path(root))
    for path in unexpected:
        reason = "folder name is not '<integer>' or '<integer>_<suffix>'; not a clip folder"
        if on_error == "raise":
            raise SourceFormatError(reason, path=path)
        result.skipped.append(SkippedClip(path.name, path, reason))
    bar = _progress(len(folders), progress)
    try:
        for path in folders:
            try:
                clip, info = read_clip_with_info(path, risky_threshold=risky_threshold)
            except (RoadScene2VecError, OSError) as exc:
                if on_error == "raise":
                    raise
                result.skipped.append(SkippedClip(path.name, path, str(exc)))
            except Exception as exc:  # a reader bug on hostile input is still this clip's failure
                if on_error == "raise":
                    raise SourceFormatError(f"cannot read the clip ({type(exc).__name__}: {str(exc)[:300]})", path=path) from exc
                result.skipped.append(SkippedClip(path.name, path, f"{type(exc).__name__}: {str(exc)[:300]}"))
            else:
                result.clips.append(clip)
                result.layouts[clip.clip_id] = info.layout
                if info.notes:
                    result.notes[clip.clip_id] = info.notes
            if bar is not None:
                bar[0].advance(bar[1])
    finally:
        if bar is not None:
            bar[0].stop()
    return result


def _stats(values: list[float]) -> dict[str, float | None]:
    if not values:
        return {"min": None, "mean": None, "max": None}
    return {"min": min(values), "mean": sum(values) / len(values), "max": max(values)}


def _per_frame(counts: list[int]) -> dict[str, float | None]:
    stats = _stats([float(c) for c in counts])
    return {"mean": stats["mean"], "max": None if stats["max"] is None else int(stats["max"])}


def _outcome_balance(clips: list[Clip]) -> dict[str, dict[str, int]]:
    """Action (folder suffix, ``"-"`` for none) and ``"all"`` -> outcome class -> clips."""
    names = (*OUTCOMES, "unrated")
    table: dict[str, Counter] = {"all": Counter()}
    for clip in clips:
        outcome = clip.labels.outcome
        table["all"][outcome] += 1
        table.setdefault(clip.action or "-", Counter())[outcome] += 1
    return {action: {name: counts.get(name, 0) for name in names} for action, counts in sorted(table.items())}


def dataset_summary(load: DatasetLoad) -> dict[str, Any]:
    """Counts describing a loaded dataset (what ``rs2v inspect`` shows), JSON-compatible.

    Keys: ``root``, ``clips``, ``frames``, ``frames_per_clip`` and ``duration_s`` (min/mean/max),
    ``frame_rate_hz`` (rate -> number of clips), ``layouts`` (layout -> clips),
    ``actors_per_frame`` (kind and ``all`` -> mean/max over every frame, ego excluded),
    ``lights_per_frame``, ``signs_per_frame``, ``labels`` (risky/safe/unrated clips and the
    thresholds used), ``outcomes`` (action -> safe/risky/near_miss/collision/unrated clips, see
    :data:`~roadscene2vec.types.OUTCOMES`; the action is the folder suffix, e.g. the scenario),
    ``collisions`` (yes/no/unknown), ``ignored`` (count and ids), ``skipped`` (clip id, path,
    reason) and ``notes``.
    """
    clips = load.clips
    frames = [frame for clip in clips for frame in clip.frames]
    by_kind: dict[str, list[int]] = {kind.value: [] for kind in ActorKind}
    for frame in frames:
        counts = Counter(actor.kind.value for actor in frame.actors)
        for kind, values in by_kind.items():
            values.append(counts.get(kind, 0))
    actors = {kind: _per_frame(values) for kind, values in by_kind.items()}
    actors["all"] = _per_frame([len(frame.actors) for frame in frames])
    rates = Counter(round(1.0 / clip.frame_period_s, 6) for clip in clips)
    risky = [clip.labels.risky for clip in clips]
    collision = [clip.labels.collision for clip in clips]
    ignored = [clip.clip_id for clip in clips if clip.ignored]
    return {
        "root": str(load.root),
        "clips": len(clips),
        "frames": len(frames),
        "frames_per_clip": _stats([float(clip.num_frames) for clip in clips]),
        "duration_s": _stats([clip.duration_s for clip in clips]),
        "frame_rate_hz": {f"{rate:g}": n for rate, n in sorted(rates.items())},
        "layouts": dict(sorted(Counter(load.layouts.values()).items())),
        "actors_per_frame": actors,
        "lights_per_frame": _per_frame([len(frame.lights) for frame in frames]),
        "signs_per_frame": _per_frame([len(frame.signs) for frame in frames]),
        "labels": {
            "risky": risky.count(True),
            "safe": risky.count(False),
            "unrated": risky.count(None),
            "risky_thresholds": sorted({clip.labels.risky_threshold for clip in clips}),
        },
        "outcomes": _outcome_balance(clips),
        "collisions": {
            "yes": collision.count(True),
            "no": collision.count(False),
            "unknown": collision.count(None),
        },
        "ignored": {"count": len(ignored), "clips": ignored},
        "skipped": [{"clip_id": s.clip_id, "path": str(s.path), "reason": s.reason} for s in load.skipped],
        "notes": {clip_id: list(notes) for clip_id, notes in load.notes.items()},
    }
