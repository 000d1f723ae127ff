"""Clip folder -> :class:`~roadscene2vec.types.columns.ColumnarClip`, straight from JSON to arrays.

The fast path decodes each frame file with msgspec into typed records (JSON types are checked in
C while parsing, see :mod:`._structs`), gathers every field into one numpy array per column and
validates the arrays as wholes: finite numbers, positive sizes and widths, known kinds, states
and markings, one current waypoint per lane, the ego's lane inside its layout, ids unique per
frame, frame numbers unique. Repeated actor ids or frame numbers, which JSON decoders merge
silently, are found by counting the ``"velocity_abs"`` and ``"rs2v"`` keys of the file.

Whatever the fast path does not accept (a malformed file, the two older ``lane`` forms, a value
outside 64-bit integers...) is read by the object reader (:func:`.reader.read_clip`) instead,
which either reads it or raises its precise error naming the file, the frame, the key, what was
expected and what was found. So both readers accept the same files and give the same frames
(tested by hypothesis); only images are not listed or checked here, since scene extraction does
not use them.

Clips written by our writer also hold ``rs2v/frames.safetensors`` (:mod:`.exact_sidecar`), the
same columns in binary, bound to the scene JSON by its size and SHA-256. When it matches the JSON
as it is now, it is read instead of the JSON (several times faster) and passes the same
whole-array checks; otherwise (absent, stale after an edit of the JSON, unreadable) the JSON is.

Known difference: a key repeated *inside one record* (other than ``velocity_abs``/``rs2v``) is
an error for the object reader; msgspec keeps its last value.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from itertools import chain
from pathlib import Path
from typing import Any

import msgspec
import numpy as np

from roadscene2vec.sources.limits import DEFAULT_LIMITS, ReadLimits, within_limits
from roadscene2vec.sources.original import _structs as s
from roadscene2vec.sources.original import labels as label_files
from roadscene2vec.sources.original._fields import Where
from roadscene2vec.sources.original.coords import (
    angular_velocity_to_world,
    carla_to_world,
    pitch_deg_to_rad,
    roll_deg_to_rad,
    yaw_deg_to_heading_rad,
)
from roadscene2vec.sources.original.exact_sidecar import bind_exact_sidecar
from roadscene2vec.sources.original.lanes import (
    _LANE_CHANGE_BY_INT,
    _LANE_TYPE_BY_INT,
    _MARKING_BY_INT,
    _MARKING_BY_NAME,
)
from roadscene2vec.sources.original.names import DEFAULT_SIZE_M, actor_kind_from_name, sign_kind_from_name
from roadscene2vec.sources.original.reader import SCENE_RAW, _labels, _scene_files, read_clip
from roadscene2vec.sources.original.sidecar import ClipSidecar, read_clip_sidecar
from roadscene2vec.sources.original.trim import trim_range
from roadscene2vec.types import (
    CLIP_ID_PATTERN,
    DEFAULT_RISKY_THRESHOLD,
    ActorKind,
    LaneMarking,
    LightState,
    SignKind,
)
from roadscene2vec.types.columns import (
    INT_NULL,
    ROLE_AHEAD,
    ROLE_BEHIND,
    ROLE_CURRENT,
    ColumnarClip,
    FrameColumns,
    concat_columns,
)

ORIGINAL_FRAME_PERIOD_S = 0.05
_FRAME_KEY = re.compile(r"[0-9]{1,18}\Z")  # ASCII frame numbers that fit int64 (as _fields.FRAME_KEY)
_KINDS = frozenset(k.value for k in ActorKind)
_STATES = frozenset(k.value for k in LightState)
_SIGN_KINDS = frozenset(k.value for k in SignKind)
_NAN3 = (math.nan, math.nan, math.nan)
_FLAG = {None: -1, False: 0, True: 1}


class _Refused(Exception):
    """The fast path does not take this input; the object reader decides."""


def read_clip_columns(folder: Path, *, risky_threshold: float | None = None) -> ColumnarClip:
    """Read one clip folder into columns (the object reader's result for anything unusual).

    Args:
        folder: The clip folder.
        risky_threshold: As for :func:`.reader.read_clip`.

    Raises:
        SourceFormatError: As :func:`.reader.read_clip` (its message, file, frame and key).
    """
    folder = Path(folder)
    try:
        return _fast(folder, risky_threshold)
    except (_Refused, msgspec.MsgspecError, ValueError, TypeError, OverflowError, KeyError, OSError, RecursionError):
        return ColumnarClip.from_clip(read_clip(folder, risky_threshold=risky_threshold))


def read_clips_columns(folders: Sequence[Path], limits: ReadLimits = DEFAULT_LIMITS) -> list[ColumnarClip] | None:
    """Read several clip folders, with the whole-array checks run once over all of them.

    :func:`read_clip_columns` then :func:`~roadscene2vec.sources.limits.check_columns`, folder
    by folder, checks every clip's arrays on their own: at 100 clips that was a third of the
    reading. The checks hold value by value, or frame by frame, so a concatenation of clips
    passes them exactly when every clip does; here they run once over the clips read from their
    exact-values sidecars (clips read from JSON were checked while parsing).

    Returns:
        The clips, equal to what the one-by-one path gives, or ``None`` as soon as anything is
        not the common case (a folder for the object reader, a refused check, any error): the
        caller then reads the folders one by one, which gives each folder its own outcome and
        precise error.
    """
    found = read_clips_concatenated(folders, limits)
    return None if found is None else found[0]


def read_clips_concatenated(folders: Sequence[Path],
                            limits: ReadLimits = DEFAULT_LIMITS) -> tuple[list[ColumnarClip], FrameColumns | None] | None:  # fmt: skip
    """:func:`read_clips_columns`, and the clips' columns one after the other (``concat_columns``).

    The checks need that concatenation anyway; an extraction of all the clips' frames can take
    it instead of building it again (``None`` for no folders).
    """
    clips: list[ColumnarClip] = []
    deferred: list[FrameColumns] = []
    try:
        for folder in folders:
            clip, unchecked = _read_fast(Path(folder), None, defer_checks=True)  # unchecked: its sidecar's arrays
            clips.append(clip)
            if unchecked:
                deferred.append(clip.columns)
        if not clips:
            return clips, None
        every = concat_columns([clip.columns for clip in clips])
        if deferred:
            c = every if len(deferred) == len(clips) else concat_columns(deferred)
            _validate(c, _known(c.acceleration_mps2), _known(c.angular_velocity_radps), ~np.isnan(c.sign_value))
        if not within_limits(every, [clip.num_frames for clip in clips], limits):
            return None
    except Exception:  # anything unusual: the one-by-one path decides (see read_clips_columns)
        return None
    return clips, every


def _fast(folder: Path, risky_threshold: float | None) -> ColumnarClip:
    """The fast path alone (raises ``_Refused`` and kin for what it does not take)."""
    return _read_fast(folder, risky_threshold)[0]


def _read_fast(folder: Path, risky_threshold: float | None, *, defer_checks: bool = False) -> tuple[ColumnarClip, bool]:
    """The clip, and whether the whole-array checks of its sidecar's arrays are left to the caller
    (``defer_checks``; clips read from JSON are always checked)."""
    if not folder.is_dir() or CLIP_ID_PATTERN.match(folder.name) is None:
        raise _Refused
    metadata = label_files.read_metadata(folder)  # read once: is_trimmed would read it again
    if trim_range(metadata, path=folder / label_files.METADATA_FILE) is not None:
        raise _Refused  # a trimmed clip goes to the object reader, which applies the trim
    record = read_clip_sidecar(folder)
    scene = folder / SCENE_RAW
    json_files, txt_files = _scene_files(scene)
    if (json_files and txt_files) or len(json_files) > 1 or not (json_files or txt_files):
        raise _Refused
    period = record.frame_period_s if record is not None else ORIGINAL_FRAME_PERIOD_S
    columns, data = _from_sidecar(folder, json_files, record, period, check=not defer_checks)
    unchecked = columns is not None and defer_checks
    if columns is None:
        frames = _decode_files(json_files or txt_files, data)
        numbers = sorted(frames)
        columns = _columns(folder, [frames[n] for n in numbers], numbers, _stamps(numbers, record, period))
    threshold = risky_threshold
    if threshold is None:
        threshold = record.risky_threshold if record is not None else DEFAULT_RISKY_THRESHOLD
    labels = _labels(folder, record, threshold, [])
    if labels.collision_frame is not None and labels.collision_frame not in set(columns.frame_index.tolist()):
        raise _Refused
    if not (isinstance(period, float) and math.isfinite(period) and period > 0):
        raise _Refused
    return ColumnarClip(folder.name, columns, period, labels, metadata, label_files.read_ignore(folder)), unchecked


def _stamps(numbers: list[int], record: ClipSidecar | None, period: float) -> list[float]:
    """Timestamps [s] of the frames ``numbers``: ``clip.json``'s, else from the frame period."""
    if record is not None and record.timestamps_s is not None:
        return [record.timestamps_s[n] for n in numbers]
    return [(n - numbers[0]) * period for n in numbers]


def _from_sidecar(folder: Path, json_files: list[Path], record: ClipSidecar | None,
                  period: float, *, check: bool = True) -> tuple[FrameColumns | None, bytes | None]:  # fmt: skip
    """The columns of ``rs2v/frames.safetensors`` when it matches the one scene JSON, and that
    JSON's bytes when they had to be read (``None``: not read; the sidecar is bound by the
    JSON's modification time and size, :func:`.exact_sidecar.bind_exact_sidecar`).

    ``check=False`` leaves the whole-array checks (:func:`_validate`) to the caller.
    """
    if len(json_files) != 1:
        return None, None
    arrays, data = bind_exact_sidecar(folder, json_files[0].relative_to(folder).as_posix())
    if arrays is None:
        return None, data
    if arrays["frame_index"].size == 0 or (np.diff(arrays["frame_index"]) <= 0).any():
        return None, data
    numbers = arrays["frame_index"].tolist()
    columns = FrameColumns(timestamp_s=np.asarray(_stamps(numbers, record, period), dtype=np.float64), **arrays)
    if check:
        _validate(columns, _known(columns.acceleration_mps2), _known(columns.angular_velocity_radps),
                  ~np.isnan(columns.sign_value))  # fmt: skip
    return columns, data


def _known(vectors: np.ndarray) -> np.ndarray:
    """bool ``[n]``: the row's vector is given (NaN codes unknown; a partly NaN row is refused)."""
    unknown = np.isnan(vectors)
    if (unknown.any(axis=1) != unknown.all(axis=1)).any():
        raise _Refused
    return ~unknown[:, 0]


def _decode_files(files: list[Path], data: bytes | None) -> dict[int, s.FrameRecord]:
    """Frame number -> decoded frame of the frame files (``data``: the first file's bytes, if read)."""
    frames: dict[int, s.FrameRecord] = {}
    for i, path in enumerate(files):
        data = data if i == 0 and data is not None else path.read_bytes()
        decoded = s.CLIP_DECODER.decode(data)
        records = exact = 0
        for key, frame in decoded.items():
            if not _FRAME_KEY.match(key) or int(key) in frames:
                raise _Refused
            frames[int(key)] = frame
            items = [frame.ego, *frame.actors.values(), *frame.pedestrians.values(),
                     *frame.trafficlights.values(), *frame.signs.values()]  # fmt: skip
            records += len(items)
            exact += sum(item.rs2v is not msgspec.UNSET for item in items)
        if data.count(s.RECORD_KEY) != records or data.count(s.EXACT_KEY) != exact:
            raise _Refused  # a repeated frame number or id (the decoder kept one of them)
    if not frames:
        raise _Refused
    return frames


def _columns(folder: Path, frames: list[s.FrameRecord], numbers: list[int], stamps: list[float]) -> FrameColumns:
    people: list[list[s.ExactActor]] = []
    for number, frame in zip(numbers, frames, strict=True):
        ego = _exact(folder, number, "ego", "ego", frame.ego)
        others = [(b, k, r) for b, d in (("actors", frame.actors), ("pedestrians", frame.pedestrians)) for k, r in d.items()]
        users = [_exact(folder, number, b, k, r) for b, k, r in others]
        if users and all(u.index is not None for u in users):
            users = [u for _, _, u in sorted((u.index, i, u) for i, u in enumerate(users))]
        people.append([ego, *users])
    flat = [a for group in people for a in group]
    lights = [_light(k, r) for fr in frames for k, r in fr.trafficlights.items()]
    signs = [_sign(k, r) for fr in frames for k, r in fr.signs.items()]
    accel = [a.acceleration_mps2 for a in flat]
    omega = [a.angular_velocity_radps for a in flat]
    cols = FrameColumns(
        frame_index=np.asarray(numbers, dtype=np.int64),
        timestamp_s=np.asarray(stamps, dtype=np.float64),
        orig_lane=_ints([fr.ego.orig_lane_idx for fr in frames]),
        invading_lane=_ints([fr.ego.invading_lane for fr in frames]),
        actor_ptr=_ptr([len(g) for g in people]),
        actor_id=_obj([a.actor_id for a in flat]), kind=_obj([a.kind for a in flat]), name=_obj([a.name for a in flat]),
        position_m=_f3([a.position_m for a in flat]), heading_rad=_f1([a.heading_rad for a in flat]),
        velocity_mps=_f3([a.velocity_mps for a in flat]), size_m=_f3([a.size_m for a in flat]),
        acceleration_mps2=_f3([v or _NAN3 for v in accel]), pitch_rad=_f1([a.pitch_rad for a in flat]),
        roll_rad=_f1([a.roll_rad for a in flat]), angular_velocity_radps=_f3([v or _NAN3 for v in omega]),
        lane_index=_ints([a.lane_index for a in flat]), lane_id=_ints([a.lane_id for a in flat]),
        road_id=_ints([a.road_id for a in flat]),
        signals=_signals([a.signals for a in flat]),
        light_ptr=_ptr([len(fr.trafficlights) for fr in frames]), light_id=_obj([t[0] for t in lights]),
        light_name=_obj([t[1] for t in lights]), light_state=_obj([t[2] for t in lights]),
        light_position_m=_f3([t[3] for t in lights]), light_heading_rad=_f1([t[4] for t in lights]),
        sign_ptr=_ptr([len(fr.signs) for fr in frames]), sign_id=_obj([g[0] for g in signs]),
        sign_name=_obj([g[1] for g in signs]), sign_kind=_obj([g[2] for g in signs]),
        sign_position_m=_f3([g[3] for g in signs]), sign_heading_rad=_f1([g[4] for g in signs]),
        sign_value=_f1([math.nan if g[5] is None else g[5] for g in signs]),
        **_lanes(frames),
    )  # fmt: skip
    _validate(cols, [v is not None for v in accel], [v is not None for v in omega], [g[5] is not None for g in signs])
    return cols


def _exact(folder: Path, number: int, bucket: str, key: str, r: s.ActorRecord) -> s.ExactActor:
    """The record's exact state; converted from the recorder's keys for original records."""
    if r.rs2v is not msgspec.UNSET:
        return r.rs2v
    if msgspec.UNSET in (r.name, r.location, r.rotation, r.velocity):
        raise _Refused
    kind = actor_kind_from_name(r.name, Where(folder, number, f"{bucket}.name"), bucket=bucket)
    yaw, roll, pitch = r.rotation
    return s.ExactActor(
        actor_id="ego" if bucket == "ego" else key, kind=kind.value, position_m=carla_to_world(r.location),
        heading_rad=yaw_deg_to_heading_rad(yaw), velocity_mps=carla_to_world(r.velocity), size_m=DEFAULT_SIZE_M[kind],
        pitch_rad=pitch_deg_to_rad(pitch), roll_rad=roll_deg_to_rad(roll), signals=s.Flags(), name=r.name,
        angular_velocity_radps=None if r.ang_velocity is None else angular_velocity_to_world(r.ang_velocity),
        lane_index=r.lane_idx, lane_id=r.lane_id, road_id=r.road_id,
    )  # fmt: skip


def _placement(r: s.LightRecord | s.SignRecord) -> tuple[tuple[float, float, float], float]:
    if r.location is msgspec.UNSET or r.rotation is msgspec.UNSET:
        raise _Refused
    return carla_to_world(r.location), yaw_deg_to_heading_rad(r.rotation[0])


def _light(key: str, r: s.LightRecord) -> tuple:
    if r.rs2v is not msgspec.UNSET:
        e = r.rs2v
        return key, e.name, e.state, e.position_m, e.heading_rad
    position, heading = _placement(r)
    return key, "Traffic Light" if r.name is msgspec.UNSET else r.name, LightState.UNKNOWN.value, position, heading


def _sign(key: str, r: s.SignRecord) -> tuple:
    if r.rs2v is not msgspec.UNSET:
        e = r.rs2v
        return key, e.name, e.kind, e.position_m, e.heading_rad, e.value
    if r.name is msgspec.UNSET:
        raise _Refused
    kind, value = sign_kind_from_name(r.name)
    position, heading = _placement(r)
    return key, r.name, kind.value, position, heading, value


_MARKINGS: dict[Any, str] = {}


def _marking(value: str | int) -> str:
    found = _MARKINGS.get(value)
    if found is None:
        if isinstance(value, str):
            found = _MARKING_BY_NAME.get(value.lower(), LaneMarking.OTHER).value
        elif value in _MARKING_BY_INT:
            found = _MARKING_BY_INT[value].value
        else:
            raise _Refused
        _MARKINGS[value] = found
    return found


def _enum(value: str | int, table: dict[int, str]) -> str:
    return value if isinstance(value, str) else table.get(value, f"code {value}")


def _lanes(frames: list[s.FrameRecord]) -> dict[str, np.ndarray]:
    points: list[tuple[int, s.WaypointRecord]] = []
    per_frame, per_lane, ego_lane = [], [], []
    for fr in frames:
        lay = fr.lane
        per_frame.append(0 if lay is None else len(lay.lanes))
        ego_lane.append(None if lay is None else lay.ego_lane_idx)
        if lay is None:
            continue
        if lay.ego_lane_idx is not None and not 0 <= lay.ego_lane_idx < len(lay.lanes):
            raise _Refused
        for lane in lay.lanes:
            if len(lane.curr) != 1:
                raise _Refused
            points.append((ROLE_CURRENT, lane.curr[0]))
            points += [(ROLE_AHEAD, w) for w in lane.next]
            points += [(ROLE_BEHIND, w) for w in lane.prev]
            per_lane.append(1 + len(lane.next) + len(lane.prev))
    wps = [w for _, w in points]
    xyz = _f3([(w.location_x, w.location_y, w.location_z) for w in wps])
    xyz[:, 1] = -xyz[:, 1]  # CARLA's y is our -y
    return {
        "has_layout": np.asarray([fr.lane is not None for fr in frames], dtype=bool),
        "ego_lane_index": _ints(ego_lane), "lane_ptr": _ptr(per_frame),
        "waypoint_ptr": _ptr(per_lane), "wp_role": np.asarray([r for r, _ in points], dtype=np.int8),
        "wp_position_m": xyz, "wp_width_m": _f1([w.lane_width for w in wps]),
        "wp_lane_id": _ints([w.lane_id for w in wps]), "wp_road_id": _ints([w.road_id for w in wps]),
        "wp_lane_type": _obj([_enum(w.lane_type, _LANE_TYPE_BY_INT) for w in wps]),
        "wp_left_marking": _obj([_MARKINGS.get(w.left_lane_marking_type) or _marking(w.left_lane_marking_type)
                                 for w in wps]),
        "wp_right_marking": _obj([_MARKINGS.get(w.right_lane_marking_type) or _marking(w.right_lane_marking_type)
                                  for w in wps]),
        "wp_lane_change": _obj([_enum(w.lane_change, _LANE_CHANGE_BY_INT) for w in wps]),
        "wp_is_junction": np.asarray([w.is_junction for w in wps], dtype=bool),
    }  # fmt: skip


def _validate(c: FrameColumns, accel_known: list[bool], omega_known: list[bool], value_known: list[bool]) -> None:
    """Whole-array checks of the data model's rules; any failure hands the clip to the object reader."""
    finite = [c.timestamp_s, c.position_m, c.heading_rad, c.velocity_mps, c.size_m, c.pitch_rad, c.roll_rad,
              c.acceleration_mps2[np.asarray(accel_known, bool)], c.angular_velocity_radps[np.asarray(omega_known, bool)],
              c.light_position_m, c.light_heading_rad, c.sign_position_m, c.sign_heading_rad,
              c.sign_value[np.asarray(value_known, bool)], c.wp_position_m, c.wp_width_m]  # fmt: skip
    if not all(np.isfinite(a).all() for a in finite):
        raise _Refused
    if (c.size_m <= 0).any() or (c.wp_width_m <= 0).any():
        raise _Refused
    lanes, ego_lane = np.diff(c.lane_ptr), c.ego_lane_index
    known = ego_lane != INT_NULL
    if (lanes[~c.has_layout] != 0).any() or (known & ~c.has_layout).any():
        raise _Refused
    if ((ego_lane[known] < 0) | (ego_lane[known] >= lanes[known])).any():
        raise _Refused  # the ego's lane outside its layout
    for name, known in (("kind", _KINDS), ("light_state", _STATES), ("sign_kind", _SIGN_KINDS)):
        if not set(c.first_seen_codes(name)[1]) <= known:
            raise _Refused
    for name, ptr in (("actor_id", c.actor_ptr), ("light_id", c.light_ptr), ("sign_id", c.sign_ptr)):
        # Ids unique within each frame: (frame, id code) pairs all distinct (no tuple per row).
        codes, distinct = c.first_seen_codes(name)
        pairs = np.repeat(np.arange(c.num_frames, dtype=np.int64), np.diff(ptr)) * max(len(distinct), 1) + codes
        if not _all_distinct(pairs) or "" in distinct:
            raise _Refused


def _all_distinct(values: np.ndarray) -> bool:
    """Whether the 1-D ``values`` are pairwise distinct.

    A sort and one comparison, not ``np.unique(values).size``: that call imports ``numpy.ma``
    the first time (17 ms, a twentieth of a first ingest of 100 clips) to check for a mask.
    """
    ordered = np.sort(values)
    return not (ordered[1:] == ordered[:-1]).any()


def _ints(values: list[int | None]) -> np.ndarray:
    """int64 array with ``None`` coded as :data:`INT_NULL` (refused where a value is that code)."""
    nulls = values.count(None)
    out = np.asarray([INT_NULL if v is None else v for v in values] if nulls else values, dtype=np.int64).reshape(-1)
    if np.count_nonzero(out == INT_NULL) != nulls:
        raise _Refused  # the one 64-bit integer kept as the null code
    return out


def _signals(flags: list[s.Flags]) -> np.ndarray:
    codes = [(_FLAG[f.left_blinker], _FLAG[f.right_blinker], _FLAG[f.brake]) for f in flags]
    return np.fromiter(chain.from_iterable(codes), dtype=np.int8, count=3 * len(codes)).reshape(-1, 3)


def _ptr(counts: list[int]) -> np.ndarray:
    return np.concatenate([[0], np.cumsum(np.asarray(counts, dtype=np.int64))]).astype(np.int64)


def _f1(values: list) -> np.ndarray:
    return np.asarray(values, dtype=np.float64).reshape(-1)


def _f3(values: list) -> np.ndarray:
    flat = np.fromiter(chain.from_iterable(values), dtype=np.float64, count=3 * len(values))
    return flat.reshape(-1, 3)


def _obj(values: list) -> np.ndarray:
    out = np.empty(len(values), dtype=object)
    out[:] = values
    return out
