"""Plausibility limits of a clip read from disk, checked on its columns whichever reader made them.

The readers check types and finiteness; these limits catch values that are finite but absurd
(a coordinate of 1e308 becomes an infinite feature once squared, a lane index of 1e30 a garbage
integer) and clips too large to extract in bounded memory. One vectorised pass over
:class:`~roadscene2vec.types.columns.FrameColumns`, so the fast JSON path, its exact-values
sidecar and the object reader are held to the same rules.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roadscene2vec.errors import ConfigError, SourceFormatError
from roadscene2vec.types.columns import INT_NULL, FrameColumns


@dataclass(frozen=True, slots=True)
class ReadLimits:
    """What a clip may hold.

    Attributes:
        max_abs_coordinate_m: Largest absolute position component [m] (10,000 km: UTM
            coordinates fit).
        max_abs_speed_mps: Largest absolute velocity component [m/s].
        max_size_m: Largest actor extent [m].
        max_abs_angle_rad: Largest absolute heading/pitch/roll [rad] (any wrapping, no garbage).
        max_abs_lane_index: Largest absolute lane index (lane positions, not ids).
        max_actors_per_frame: Most road users in one frame (the ego included).
        max_frames: Most frames in one clip.
    """

    max_abs_coordinate_m: float = 1e7
    max_abs_speed_mps: float = 1e3
    max_size_m: float = 1e3
    max_abs_angle_rad: float = 1e4
    max_abs_lane_index: int = 1000
    max_actors_per_frame: int = 10_000
    max_frames: int = 200_000

    def __post_init__(self) -> None:
        for name in ReadLimits.__slots__:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0 or value != value:
                raise ConfigError(f"ReadLimits.{name}: expected a positive number, found {value!r}")


DEFAULT_LIMITS = ReadLimits()


def _scene_file(folder: Path) -> Path:
    """The file that holds a clip's frames (the one scene JSON, else the scene folder)."""
    scene = Path(folder) / "scene_raw"
    files = sorted(scene.glob("*.json")) if scene.is_dir() else []
    return files[0] if len(files) == 1 else scene


def check_columns(columns: FrameColumns, folder: str | Path, limits: ReadLimits = DEFAULT_LIMITS) -> None:
    """Refuse a clip whose columns break ``limits`` or hold text that cannot be written as UTF-8.

    Raises:
        SourceFormatError: Naming the clip's scene file, the first offending frame and the
            column, the limit and the value found.
    """
    where = _scene_file(Path(folder))
    frames = columns.num_frames
    if frames > limits.max_frames:
        raise SourceFormatError(f"expected at most {limits.max_frames:,} frames in a clip (ReadLimits.max_frames), "
                                f"found {frames:,}", path=where)  # fmt: skip
    counts = np.diff(columns.actor_ptr)
    if counts.size and counts.max() > limits.max_actors_per_frame:
        at = int(np.argmax(counts))
        raise SourceFormatError(f"expected at most {limits.max_actors_per_frame:,} actors per frame "
                                f"(ReadLimits.max_actors_per_frame), found {int(counts[at]):,}",
                                path=where, frame=int(columns.frame_index[at]))  # fmt: skip
    actor_frame = np.repeat(np.arange(frames), counts)
    light_frame = np.repeat(np.arange(frames), np.diff(columns.light_ptr))
    sign_frame = np.repeat(np.arange(frames), np.diff(columns.sign_ptr))
    wp_frame = np.repeat(np.repeat(np.arange(frames), np.diff(columns.lane_ptr)), np.diff(columns.waypoint_ptr))
    bounded = (
        ("position_m", columns.position_m, actor_frame, limits.max_abs_coordinate_m),
        ("velocity_mps", columns.velocity_mps, actor_frame, limits.max_abs_speed_mps),
        ("size_m", columns.size_m, actor_frame, limits.max_size_m),
        ("heading_rad", columns.heading_rad, actor_frame, limits.max_abs_angle_rad),
        ("pitch_rad", columns.pitch_rad, actor_frame, limits.max_abs_angle_rad),
        ("roll_rad", columns.roll_rad, actor_frame, limits.max_abs_angle_rad),
        ("light_position_m", columns.light_position_m, light_frame, limits.max_abs_coordinate_m),
        ("sign_position_m", columns.sign_position_m, sign_frame, limits.max_abs_coordinate_m),
        ("wp_position_m", columns.wp_position_m, wp_frame, limits.max_abs_coordinate_m),
        ("wp_width_m", columns.wp_width_m, wp_frame, limits.max_size_m),
    )
    for name, values, frame_of, bound in bounded:
        _bounded(name, np.asarray(values, dtype=np.float64), frame_of, bound, columns, where)
    lanes = np.asarray(columns.lane_index)
    known = lanes != INT_NULL
    _bounded("lane_index", np.where(known, lanes, 0).astype(np.float64), actor_frame, limits.max_abs_lane_index,
             columns, where)  # fmt: skip
    stamps = np.asarray(columns.timestamp_s, dtype=np.float64)
    if not np.isfinite(stamps).all() or (frames > 1 and (np.diff(stamps) < 0).any()):
        clip_json = Path(folder) / "rs2v" / "clip.json"
        raise SourceFormatError("expected finite timestamps that never decrease with the frame number",
                                path=clip_json if clip_json.is_file() else where)  # fmt: skip
    for name in ("actor_id", "name", "kind", "light_id", "light_name", "sign_id", "sign_name"):
        _encodable(name, getattr(columns, name), where)


def within_limits(columns: FrameColumns, frames_per_clip: Sequence[int], limits: ReadLimits = DEFAULT_LIMITS) -> bool:
    """Whether every clip of a concatenation passes :func:`check_columns` (one pass over all of them).

    Every limit holds value by value or frame by frame (timestamps: within each clip), so the
    concatenation of clips passes exactly when each clip does; ``False`` says only that one of
    them does not: check them one by one for the error naming the clip, frame and column.

    Args:
        columns: The clips' columns one after the other (``types.columns.concat_columns``).
        frames_per_clip: Frames of each clip, in order.
        limits: As for :func:`check_columns`.
    """
    if any(n > limits.max_frames for n in frames_per_clip):
        return False
    counts = np.diff(columns.actor_ptr)
    if counts.size and counts.max() > limits.max_actors_per_frame:
        return False
    bounded = ((columns.position_m, limits.max_abs_coordinate_m), (columns.velocity_mps, limits.max_abs_speed_mps),
               (columns.size_m, limits.max_size_m), (columns.heading_rad, limits.max_abs_angle_rad),
               (columns.pitch_rad, limits.max_abs_angle_rad), (columns.roll_rad, limits.max_abs_angle_rad),
               (columns.light_position_m, limits.max_abs_coordinate_m),
               (columns.sign_position_m, limits.max_abs_coordinate_m),
               (columns.wp_position_m, limits.max_abs_coordinate_m), (columns.wp_width_m, limits.max_size_m))  # fmt: skip
    for values, bound in bounded:
        if not (np.abs(np.asarray(values, dtype=np.float64)) <= bound).all():  # NaN fails, as in _bounded
            return False
    lanes = np.asarray(columns.lane_index)
    if not (np.abs(np.where(lanes != INT_NULL, lanes, 0).astype(np.float64)) <= limits.max_abs_lane_index).all():
        return False
    stamps = np.asarray(columns.timestamp_s, dtype=np.float64)
    within = np.ones(max(stamps.size - 1, 0), dtype=bool)
    within[np.cumsum(np.asarray(frames_per_clip, dtype=np.int64))[:-1] - 1] = False  # a step into the next clip
    if not np.isfinite(stamps).all() or (np.diff(stamps)[within] < 0).any():
        return False
    try:
        for name in ("actor_id", "name", "kind", "light_id", "light_name", "sign_id", "sign_name"):
            "".join(getattr(columns, name).tolist()).encode("utf-8")
    except (TypeError, UnicodeEncodeError):
        return False
    return True


def _bounded(name: str, values: np.ndarray, frame_of: np.ndarray, bound: float, columns: FrameColumns,
             where: Path) -> None:  # fmt: skip
    if values.size == 0:
        return
    rows = values.reshape(values.shape[0], -1)
    bad = ~(np.abs(rows) <= bound).all(axis=1)  # NaN counts as bad where a column must be known
    if bad.any():
        row = int(np.argmax(bad))
        frame = int(columns.frame_index[frame_of[row]]) if frame_of.size > row else None
        raise SourceFormatError(f"expected |value| <= {bound:g} (ReadLimits), found {rows[row].tolist()}",
                                path=where, frame=frame, key=name)  # fmt: skip


def _encodable(name: str, values: np.ndarray, where: Path) -> None:
    items = values.tolist()
    try:  # the common case in one C call: every value is text that encodes (a lone surrogate does not)
        "".join(items).encode("utf-8")
        return
    except (TypeError, UnicodeEncodeError):
        pass  # non-text values, or a bad text: find the culprit one by one
    texts = [v for v in items if isinstance(v, str) and not v.isascii()]
    for text in texts:
        try:
            text.encode("utf-8")
        except UnicodeEncodeError:
            raise SourceFormatError(f"expected text that can be written as UTF-8, found {text[:40]!r} "
                                    "(a lone surrogate)", path=where, key=name) from None  # fmt: skip
