"""Read one clip folder of the original layout (either recorder version, or ours) into a :class:`Clip`.

A clip folder ``<integer>`` or ``<integer>_<suffix>`` holds:

* ``scene_raw/``: either **one** ``<first>-<last>.json`` (newer recorder, and our writer) or
  several ``*.txt`` JSON files with parts of the clip (older recorders, :mod:`.legacy`). Having
  both kinds, or several ``.json`` files, is ambiguous and an error (the original silently took
  the first ``.json``);
* ``raw_images/`` (optional, :mod:`.images`), ``label.txt``, ``ignore.txt``, ``metadata.txt``
  (optional, :mod:`.labels`), and for our clips ``rs2v/clip.json`` (:mod:`.sidecar`).

Frame timing: ``timestamp_s = (frame - first frame) * frame_period_s`` where the period is
``rs2v/clip.json``'s ``frame_period_s`` or, for original data, the recorder's 0.05 s (CARLA
synchronous mode at 20 Hz); stored timestamps win when ``clip.json`` has them.

Memory: a large ``<first>-<last>.json`` (from :data:`STREAM_MIN_BYTES`) is decoded one frame
object at a time. A first pass checks the file's syntax and top-level keys frame by frame,
keeping only where each frame's text starts; frames are then parsed again, one at a time, as
they are converted, so the clip is never held as parsed JSON objects all at once (a 4,000-actor
frame's dicts are freed before the next is parsed). Anything unusual in that first pass (a
syntax error, a repeated or non-canonical frame key, an empty file...) hands the file to the
whole-file decoder, which raises its precise error, so errors are exactly those of decoding the
file whole.

Labels: ``label.txt`` is the authority (the original annotator updates only that file). When
``rs2v/clip.json`` holds the same rating count and a mean equal within 1e-9, its full-precision
mean is used (the text form loses the last bit in ``mean - 3 + 3``); when they disagree the clip
was re-annotated, ``label.txt`` wins and a note says so. Collision flags come from ``clip.json``.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from roadscene2vec.errors import SourceFormatError, ValidationError
from roadscene2vec.sources.original import _json
from roadscene2vec.sources.original import labels as label_files
from roadscene2vec.sources.original._fields import Where, frame_number
from roadscene2vec.sources.original.frame_json import decode_frame
from roadscene2vec.sources.original.images import RAW_IMAGES, list_images
from roadscene2vec.sources.original.legacy import frames_of_file, merge_frame_files
from roadscene2vec.sources.original.sidecar import ClipSidecar, read_clip_sidecar
from roadscene2vec.sources.original.trim import trim_clip
from roadscene2vec.types import CLIP_ID_PATTERN, DEFAULT_RISKY_THRESHOLD, Clip, Labels
from roadscene2vec.util.atomic import is_temporary

SCENE_RAW = "scene_raw"
#: Frame period of the original recorder (CARLA synchronous mode, ``fixed_delta_seconds``) [s].
ORIGINAL_FRAME_PERIOD_S = 0.05
_MEAN_TOLERANCE = 1e-9


@dataclass(frozen=True, slots=True)
class ReadInfo:
    """How a clip was read.

    Attributes:
        layout: ``"json"`` (newer recorder), ``"txt"`` (older recorders) or ``"rs2v"`` (ours).
        notes: Things worth reporting that did not stop the read (images without a frame...).
    """

    layout: str
    notes: tuple[str, ...] = field(default_factory=tuple)


def _scene_files(scene: Path) -> tuple[list[Path], list[Path]]:
    """The ``*.json`` and the ``*.txt`` frame files under ``scene`` (at any depth), each sorted.

    Hidden names (temporaries included) and anything not a file are left out. One ``os.walk``
    for both suffixes: two ``Path.rglob`` passes cost three times as much. Like ``rglob``, the
    walk does not descend into symlinked folders and skips folders it cannot list.
    """
    found = []
    for root, _, names in os.walk(scene):
        found += [Path(root, n) for n in names if n.endswith((".json", ".txt")) and not n.startswith(".")]
    files = sorted(p for p in found if p.is_file() and not is_temporary(p))
    return [p for p in files if p.name.endswith(".json")], [p for p in files if p.name.endswith(".txt")]


#: Scene files from this size [bytes] are decoded a frame at a time; smaller ones whole (the
#: first pass parses the text twice, about 8 % of a small clip's read time, for no memory gain).
STREAM_MIN_BYTES = 16 * 2**20
_DECODER = json.JSONDecoder(object_pairs_hook=_json.JsonObject)  # as _json.loads decodes
_JSON_SPACE = " \t\n\r"


class _JsonFrames(Mapping[int, tuple[Any, Path]]):
    """Frame number -> (frame dictionary, file) of one JSON file, each frame decoded when asked for.

    Built by :meth:`scan`; ``spans`` maps each frame number to the start of its value in ``text``.
    """

    def __init__(self, path: Path, text: str, spans: dict[int, int]) -> None:
        self.path, self.text, self.spans = path, text, spans

    def __getitem__(self, number: int) -> tuple[Any, Path]:
        return _DECODER.raw_decode(self.text, self.spans[number])[0], self.path

    def __iter__(self) -> Iterator[int]:
        return iter(self.spans)

    def __len__(self) -> int:
        return len(self.spans)

    @staticmethod
    def scan(path: Path) -> _JsonFrames | None:
        """Check ``path`` frame by frame; ``None`` when the whole-file decoder must decide (see the module docstring)."""
        text = _json.read_text(path)
        try:
            return _JsonFrames(path, text, _frame_spans(text))
        except (ValueError, RecursionError):  # JSONDecodeError, a huge integer, or any irregularity
            return None


def _frame_spans(text: str) -> dict[int, int]:
    """Start of each frame's value in ``text``, a JSON object ``{"<frame>": value, ...}``.

    Raises:
        ValueError: Anything the whole-file decoder would refuse, or an empty object (left to it).
    """
    def space(at: int) -> int:
        while at < len(text) and text[at] in _JSON_SPACE:
            at += 1
        return at

    spans: dict[int, int] = {}
    keys: set[str] = set()
    at = space(0)
    if text[at:at + 1] != "{":
        raise ValueError("not an object")
    at = space(at + 1)
    while True:
        if text[at:at + 1] != '"':
            raise ValueError("expected a key")
        key, at = json.decoder.scanstring(text, at + 1, True)
        at = space(at)
        if text[at:at + 1] != ":":
            raise ValueError("expected ':'")
        start = space(at + 1)
        _, at = _DECODER.raw_decode(text, start)  # parsed to find its end, then dropped
        number = frame_number(key)
        if key in keys or number is None or number in spans:
            raise ValueError("repeated or non-canonical frame key")
        keys.add(key)
        spans[number] = start
        at = space(at)
        if text[at:at + 1] == "}":
            break
        if text[at:at + 1] != ",":
            raise ValueError("expected ',' or '}'")
        at = space(at + 1)
    if space(at + 1) != len(text):
        raise ValueError("extra data")
    return spans


def load_raw_frames(folder: Path) -> tuple[Mapping[int, tuple[Any, Path]], str]:
    """Frame number -> (frame dictionary, file) from ``scene_raw/``, and the layout name.

    A single ``.json`` file's frames are decoded when looked up (one at a time, see the module
    docstring); ``*.txt`` files are merged whole.
    """
    scene = folder / SCENE_RAW
    if not scene.is_dir():
        raise SourceFormatError(
            "missing scene_raw/ folder; expected frame dictionaries (image-only clips cannot be read "
            "into the clip model)",
            path=scene,
        )
    json_files, txt_files = _scene_files(scene)
    if json_files and txt_files:
        raise SourceFormatError(
            f"expected either one <first>-<last>.json or *.txt frame files, found both "
            f"({json_files[0].name}, {txt_files[0].name})",
            path=scene,
        )
    if len(json_files) > 1:
        names = ", ".join(p.name for p in json_files[:4])
        raise SourceFormatError(
            f"expected one <first>-<last>.json, found {len(json_files)}: {names}", path=scene
        )
    frames: Mapping[int, tuple[Any, Path]]
    if json_files:
        try:
            large = json_files[0].stat().st_size >= STREAM_MIN_BYTES
        except OSError:
            large = False  # the whole-file reader reports it
        lazy = _JsonFrames.scan(json_files[0]) if large else None
        frames, layout, where = lazy if lazy is not None else frames_of_file(json_files[0]), "json", json_files[0]
    elif txt_files:
        frames, layout, where = merge_frame_files(txt_files), "txt", scene
    else:
        raise SourceFormatError("expected frame files (*.json or *.txt), found none", path=scene)
    if not frames:
        raise SourceFormatError("empty clip: the frame files hold no frames", path=where)
    return frames, layout


def _labels(folder: Path, record: ClipSidecar | None, threshold: float, notes: list[str]) -> Labels:
    path = folder / label_files.LABEL_FILE
    text = label_files.parse_label_text(_json.read_text(path), path) if path.is_file() else None
    mean, count = text if text is not None else (None, 0)
    collision = collision_frame = None
    if record is not None:
        collision, collision_frame = record.collision, record.collision_frame
        same = (
            text is not None
            and record.risk_mean is not None
            and record.risk_count == count
            and abs(record.risk_mean - text[0]) <= _MEAN_TOLERANCE
        )
        if same:
            mean = record.risk_mean
        elif (record.risk_mean, record.risk_count) != (mean, count):
            notes.append(
                f"label.txt ({mean}, {count}) differs from rs2v/clip.json "
                f"({record.risk_mean}, {record.risk_count}); using label.txt"
            )
    try:
        return Labels(mean, count, threshold, collision, collision_frame)
    except ValidationError as exc:
        raise SourceFormatError(str(exc), path=path if text is not None else folder) from exc


def read_clip_with_info(folder: Path, *, risky_threshold: float | None = None) -> tuple[Clip, ReadInfo]:
    """Like :func:`read_clip`, also returning how the clip was read."""
    folder = Path(folder)
    if not folder.is_dir():
        raise SourceFormatError("expected a clip folder, found no such folder", path=folder)
    if CLIP_ID_PATTERN.match(folder.name) is None:
        raise SourceFormatError(
            f"expected a clip folder named '<integer>' or '<integer>_<suffix>', found {folder.name!r}",
            path=folder,
        )
    record = read_clip_sidecar(folder)
    raw, layout = load_raw_frames(folder)
    period = record.frame_period_s if record is not None else ORIGINAL_FRAME_PERIOD_S
    first = min(raw)
    frames = []
    for number in sorted(raw):
        value, source = raw[number]  # decoded here, one frame at a time, for a single .json
        if record is not None and record.timestamps_s is not None:
            if number not in record.timestamps_s:
                raise SourceFormatError(
                    "rs2v/clip.json timestamps_s has no entry for this frame", path=folder, frame=number
                )
            stamp = record.timestamps_s[number]
        else:
            stamp = (number - first) * period
        frames.append(decode_frame(Where(source, number), number, value, stamp))
    notes: list[str] = []
    threshold = risky_threshold
    if threshold is None:
        threshold = record.risky_threshold if record is not None else DEFAULT_RISKY_THRESHOLD
    labels = _labels(folder, record, threshold, notes)
    numbers = set(raw)
    del raw  # the JSON text of a lazily decoded file
    images = list_images(folder / RAW_IMAGES)
    stray = sorted(set(images) - numbers)
    if stray:
        notes.append(f"{len(stray)} image(s) in raw_images/ have no frame in scene_raw/ (first: {stray[0]})")
        images = {k: v for k, v in images.items() if k in numbers}
    try:
        clip = Clip(
            clip_id=folder.name,
            frames=tuple(frames),
            frame_period_s=period,
            labels=labels,
            metadata=label_files.read_metadata(folder),
            ignored=label_files.read_ignore(folder),
            image_paths=images,
        )
    except ValidationError as exc:
        raise SourceFormatError(str(exc), path=folder) from exc
    return trim_clip(clip, path=folder / label_files.METADATA_FILE), ReadInfo("rs2v" if record is not None else layout, tuple(notes))


def read_clip(folder: Path, *, risky_threshold: float | None = None) -> Clip:
    """Read one clip folder.

    Args:
        folder: The clip folder (``<dataset>/<integer>_<suffix>``).
        risky_threshold: Mean rating (1..5) from which the clip counts as risky. ``None`` keeps
            the threshold stored by our writer, else the original's 3.0 (a neutral mean is risky).

    Returns:
        The clip, with frames in frame order and ``image_paths`` from ``raw_images/``.

    Raises:
        SourceFormatError: Any file of the folder breaks its format; the message names the file,
            the frame and the key, what was expected and what was found.
        SchemaVersionError: ``rs2v/clip.json`` was written by a newer roadscene2vec.
    """
    return read_clip_with_info(folder, risky_threshold=risky_threshold)[0]
