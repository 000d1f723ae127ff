"""Non-destructive trim of a clip folder, kept in ``metadata.txt``.

The original annotator trimmed a clip by deleting the image files before or after a frame. The
browser annotator (``rs2v app``) deletes nothing: it records the kept range of source frame
numbers, both ends included, in the clip's ``metadata.txt``::

    {..., "rs2v_trim": {"first_frame": 24, "last_frame": 61}}

``metadata.txt`` stays one dict literal, so the original tool still reads it. The readers of
this package (:func:`.reader.read_clip`, the columnar reader, the image pipeline and the frame
preprocessor) apply the range, so extraction and training see the trimmed clip. A collision
frame outside the kept range moves to the next kept frame (the last one if none follows), as the
image pipeline does for subsampling, so a collision label survives a trim.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any, TypeVar

from roadscene2vec.errors import SourceFormatError

#: Key of the trim range in ``metadata.txt``.
TRIM_KEY = "rs2v_trim"
_FIELDS = ("first_frame", "last_frame")

T = TypeVar("T")


def trim_range(metadata: Mapping[str, Any], *, path: Path | None = None) -> tuple[int, int] | None:
    """The kept ``(first_frame, last_frame)`` of a clip's metadata, ``None`` when untrimmed.

    Raises:
        SourceFormatError: ``rs2v_trim`` is not ``{"first_frame": int, "last_frame": int}`` with
            ``first_frame <= last_frame``.
    """
    value = metadata.get(TRIM_KEY)
    if value is None:
        return None
    if not isinstance(value, Mapping) or set(value) != set(_FIELDS):
        raise SourceFormatError(f"expected {{'first_frame': int, 'last_frame': int}}, found {value!r}",
                                path=path, key=TRIM_KEY)
    ends = [value[name] for name in _FIELDS]
    for name, end in zip(_FIELDS, ends, strict=True):
        if isinstance(end, bool) or not isinstance(end, int) or end < 0:
            raise SourceFormatError(f"expected a frame number >= 0, found {end!r}", path=path,
                                    key=f"{TRIM_KEY}.{name}")
    if ends[0] > ends[1]:
        raise SourceFormatError(f"expected first_frame <= last_frame, found {ends[0]} > {ends[1]}", path=path,
                                key=TRIM_KEY)
    return ends[0], ends[1]


def with_trim(metadata: Mapping[str, Any], kept: tuple[int, int] | None) -> dict[str, Any]:
    """A copy of ``metadata`` with the trim range set (``None`` removes it)."""
    out = {k: v for k, v in metadata.items() if k != TRIM_KEY}
    if kept is not None:
        out[TRIM_KEY] = {"first_frame": int(kept[0]), "last_frame": int(kept[1])}
        trim_range(out)  # validate what we are about to write
    return out


def keep_frames(frames: Mapping[int, T], kept: tuple[int, int] | None) -> dict[int, T]:
    """The entries of ``frames`` (frame number -> anything) inside ``kept``."""
    if kept is None:
        return dict(frames)
    return {n: v for n, v in frames.items() if kept[0] <= n <= kept[1]}


def trim_folder_images(folder: Path, images: Mapping[int, T]) -> dict[int, T]:
    """``images`` of a clip folder restricted to its trim range (reads ``metadata.txt``)."""
    from roadscene2vec.sources.original.labels import METADATA_FILE, read_metadata

    return keep_frames(images, trim_range(read_metadata(Path(folder)), path=Path(folder) / METADATA_FILE))


def is_trimmed(folder: Path) -> bool:
    """Whether the clip folder's ``metadata.txt`` holds a valid trim range."""
    from roadscene2vec.sources.original.labels import METADATA_FILE, read_metadata

    return trim_range(read_metadata(Path(folder)), path=Path(folder) / METADATA_FILE) is not None


def trim_clip(clip: Any, *, path: Path | None = None) -> Any:
    """``clip`` (a :class:`~roadscene2vec.types.Clip`) with only the frames of its trim range.

    Returns ``clip`` itself when its metadata holds no trim.

    Raises:
        SourceFormatError: A malformed range, or one that keeps none of the clip's frames.
    """
    kept = trim_range(clip.metadata, path=path)
    if kept is None:
        return clip
    frames = tuple(f for f in clip.frames if kept[0] <= f.frame_index <= kept[1])
    if not frames:
        numbers = (clip.frames[0].frame_index, clip.frames[-1].frame_index)
        raise SourceFormatError(f"expected a range overlapping the clip's frames {numbers[0]}..{numbers[1]}, "
                                f"found {kept[0]}..{kept[1]}", path=path, key=TRIM_KEY)
    labels = clip.labels
    numbers = [f.frame_index for f in frames]
    if labels.collision_frame is not None and labels.collision_frame not in numbers:
        later = [n for n in numbers if n >= labels.collision_frame]
        labels = replace(labels, collision_frame=later[0] if later else numbers[-1])
    return replace(clip, frames=frames, labels=labels, image_paths=keep_frames(clip.image_paths, kept))
