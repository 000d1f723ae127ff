"""roadscene2vec's own files inside a clip folder: ``<clip>/rs2v/<name>.json``.

``rs2v/clip.json`` (written by :func:`~.writer.write_clip`) completes what the original layout
cannot hold::

    {"format": "roadscene2vec.clip", "schema_version": 1, "frame_period_s": 0.1,
     "timestamps_s": {"<frame>": t, ...} | null,       # only when not (frame - first) * period
     "labels": {"risk_mean": 3.5 | null, "risk_count": 2, "risky_threshold": 3.0,
                "collision": true | false | null, "collision_frame": 17 | null}}

Other sidecars (``rs2v/scenario.json``...) are free-form JSON written for colleagues' stages and
read back with :func:`read_sidecar`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from roadscene2vec.errors import SchemaVersionError, ValidationError
from roadscene2vec.sources.original import _fields as f
from roadscene2vec.sources.original import _json
from roadscene2vec.sources.original._fields import Where
from roadscene2vec.types import Labels

SIDECAR_DIR = "rs2v"
CLIP_SIDECAR = "clip"
CLIP_FORMAT = "roadscene2vec.clip"
#: Version of ``rs2v/clip.json`` and of the ``rs2v`` records in the frame JSON.
SCHEMA_VERSION = 1
#: Frame periods accepted [s] (1 kHz .. one frame a minute).
MIN_FRAME_PERIOD_S, MAX_FRAME_PERIOD_S = 1e-3, 60.0
#: Most ratings of one clip (the store keeps the count as int32).
MAX_RISK_COUNT = 2**31 - 1
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


def check_name(name: str, what: str) -> str:
    """Validate a sidecar or image-folder name (one path component, no hidden or odd names)."""
    if not isinstance(name, str) or not _NAME.match(name):
        raise ValidationError(
            f"{what} name: expected letters, digits, '_', '.', '-' (not starting with '.'), found {name!r}"
        )
    return name


def sidecar_path(clip_folder: Path, name: str) -> Path:
    """Path of the sidecar ``name`` of a clip folder."""
    return Path(clip_folder) / SIDECAR_DIR / f"{check_name(name, 'sidecar')}.json"


def read_sidecar(clip_folder: Path, name: str) -> Any | None:
    """The JSON value of ``<clip_folder>/rs2v/<name>.json``, or ``None`` if there is none.

    Raises:
        SourceFormatError: The file exists but is not valid JSON.
        ValidationError: ``name`` is not a valid sidecar name.
    """
    path = sidecar_path(clip_folder, name)
    if not path.is_file():
        return None
    return _json.plain(_json.load_file(path))


@dataclass(frozen=True, slots=True)
class ClipSidecar:
    """The decoded ``rs2v/clip.json``."""

    frame_period_s: float
    timestamps_s: dict[int, float] | None
    risk_mean: float | None
    risk_count: int
    risky_threshold: float
    collision: bool | None
    collision_frame: int | None


def read_clip_sidecar(clip_folder: Path) -> ClipSidecar | None:
    """Decode ``rs2v/clip.json`` (``None`` when absent, i.e. original data).

    Raises:
        SchemaVersionError: Written by a newer roadscene2vec.
        SourceFormatError: Malformed or mistyped.
    """
    path = sidecar_path(clip_folder, CLIP_SIDECAR)
    if not path.is_file():
        return None
    where = Where(path)
    record = f.obj(where, _json.load_file(path))
    version = f.integer(*f.field(where, record, "schema_version"))
    if version > SCHEMA_VERSION:
        raise SchemaVersionError(
            f"{path}: schema_version {version} is newer than this release reads ({SCHEMA_VERSION}); "
            "upgrade roadscene2vec"
        )
    fmt = f.string(*f.field(where, record, "format"))
    if fmt != CLIP_FORMAT:
        raise where.child("format").error(f"expected {CLIP_FORMAT!r}, found {fmt!r}")
    period_where, period = f.field(where, record, "frame_period_s")
    period = f.number(period_where, period)
    if not MIN_FRAME_PERIOD_S <= period <= MAX_FRAME_PERIOD_S:
        raise period_where.error(f"expected a frame period in [{MIN_FRAME_PERIOD_S}, {MAX_FRAME_PERIOD_S}] s, found {period!r}")
    stamps_where, stamps = f.field(where, record, "timestamps_s", None)
    timestamps = None if stamps is None else _timestamps(stamps_where, stamps)
    lw, labels = f.field(where, record, "labels")
    labels = f.obj(lw, labels)
    result = ClipSidecar(
        frame_period_s=period,
        timestamps_s=timestamps,
        risk_mean=f.optional_number(*f.field(lw, labels, "risk_mean")),
        risk_count=f.integer(*f.field(lw, labels, "risk_count")),
        risky_threshold=f.number(*f.field(lw, labels, "risky_threshold")),
        collision=f.optional_boolean(*f.field(lw, labels, "collision")),
        collision_frame=f.optional_integer(*f.field(lw, labels, "collision_frame")),
    )
    try:  # the labels' own rules, so a bad value here is blamed on this file, not label.txt
        Labels(result.risk_mean, result.risk_count, result.risky_threshold, result.collision, result.collision_frame)
    except ValidationError as exc:
        raise lw.error(str(exc)) from None
    if result.risk_count > MAX_RISK_COUNT:
        raise lw.child("risk_count").error(f"expected at most {MAX_RISK_COUNT} ratings, found {result.risk_count}")
    return result


def _timestamps(where: Where, stamps: Any) -> dict[int, float]:
    """``timestamps_s``: frame-number keys, finite times that never decrease with the frame number."""
    timestamps = {}
    for key, value in f.obj(where, stamps).items():
        number = f.frame_number(key)
        if number is None:
            raise where.child(key[:40]).error("expected a frame number (1 to 18 ASCII digits) as key")
        if number in timestamps:
            raise where.child(key).error(f"frame {number} written twice (keys written differently)")
        timestamps[number] = f.number(where.child(key), value)
    ordered = sorted(timestamps)
    for before, after in zip(ordered, ordered[1:], strict=False):
        if timestamps[after] < timestamps[before]:
            raise where.child(str(after)).error(
                f"expected times that never decrease with the frame number, found {timestamps[after]!r} s at frame "
                f"{after} after {timestamps[before]!r} s at frame {before}"
            )
    return timestamps
