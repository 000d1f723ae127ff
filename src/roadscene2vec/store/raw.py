"""The raw-frames tables: every source frame of a clip, exact, so a store can be re-extracted.

Written at first ingest next to the graph tables (same part numbers, same commit protocol), one
Parquet file per table per part; rows are in clip order, then frame order:

=================  ==========================================================================
``raw_frames``     one row per source frame (all frames, before ``frames_limit``): time [s],
                   the ego's original/invading lane, whether it has a lane layout, the ego's
                   lane in it
``raw_actors``     one row per road user per frame, the ego first (``row`` 0): id, kind,
                   display name, position [m], heading/pitch/roll [rad], velocity [m/s],
                   size [m], acceleration [m/s²], angular velocity [rad/s], lane index and
                   ids, signals (null: unknown); world frame, float64
``raw_lights``     one row per traffic light per frame (id, name, state, position, heading)
``raw_signs``      one row per sign per frame (id, name, kind, value, position, heading)
``raw_waypoints``  one row per lane waypoint per frame: lane position (left to right), role
                   (0 current, 1 ahead, 2 behind), position [m], width [m], ids, lane type,
                   markings, allowed changes, junction flag
=================  ==========================================================================

Missing values are Parquet nulls. :func:`raw_tables` and :func:`columns_of_part` convert
:class:`~roadscene2vec.types.columns.FrameColumns` to and from these tables exactly.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Mapping, Sequence
from typing import cast

import numpy as np
import pyarrow as pa

from roadscene2vec.errors import SourceFormatError
from roadscene2vec.store import arrow_arrays as arrow
from roadscene2vec.types.columns import INT_NULL, FrameColumns, JoinedColumns, concat_field
from roadscene2vec.util.codes import StringCodes, concat_first_seen

RAW_TABLES: tuple[str, ...] = ("raw_frames", "raw_actors", "raw_lights", "raw_signs", "raw_waypoints")

_XYZ = ("x_m", "y_m", "z_m")
#: Table -> ((column, FrameColumns field, component or None, kind), ...); kind: f float64,
#: n float64 null where NaN, i int64 null where INT_NULL, s string, b bool, g signal (int8 -> bool).
_LAYOUT: dict[str, tuple[tuple[str, str, int | None, str], ...]] = {
    "raw_frames": (("frame_index", "frame_index", None, "i"), ("timestamp_s", "timestamp_s", None, "f"),
                   ("orig_lane", "orig_lane", None, "i"), ("invading_lane", "invading_lane", None, "i"),
                   ("has_layout", "has_layout", None, "b"), ("ego_lane_index", "ego_lane_index", None, "i")),
    "raw_actors": (("actor_id", "actor_id", None, "s"), ("kind", "kind", None, "s"), ("name", "name", None, "s"),
                   *((c, "position_m", k, "f") for k, c in enumerate(_XYZ)), ("heading_rad", "heading_rad", None, "f"),
                   *((c, "velocity_mps", k, "f") for k, c in enumerate(("vx_mps", "vy_mps", "vz_mps"))),
                   *((c, "size_m", k, "f") for k, c in enumerate(("length_m", "width_m", "height_m"))),
                   *((c, "acceleration_mps2", k, "n") for k, c in enumerate(("ax_mps2", "ay_mps2", "az_mps2"))),
                   ("pitch_rad", "pitch_rad", None, "f"), ("roll_rad", "roll_rad", None, "f"),
                   *((c, "angular_velocity_radps", k, "n") for k, c in enumerate(("wx_radps", "wy_radps", "wz_radps"))),
                   ("lane_index", "lane_index", None, "i"), ("lane_id", "lane_id", None, "i"),
                   ("road_id", "road_id", None, "i"),
                   *((c, "signals", k, "g") for k, c in enumerate(("left_blinker", "right_blinker", "brake")))),
    "raw_lights": (("light_id", "light_id", None, "s"), ("name", "light_name", None, "s"),
                   ("state", "light_state", None, "s"),
                   *((c, "light_position_m", k, "f") for k, c in enumerate(_XYZ)),
                   ("heading_rad", "light_heading_rad", None, "f")),
    "raw_signs": (("sign_id", "sign_id", None, "s"), ("name", "sign_name", None, "s"), ("kind", "sign_kind", None, "s"),
                  ("value", "sign_value", None, "n"), *((c, "sign_position_m", k, "f") for k, c in enumerate(_XYZ)),
                  ("heading_rad", "sign_heading_rad", None, "f")),
    "raw_waypoints": (("role", "wp_role", None, "r"), *((c, "wp_position_m", k, "f") for k, c in enumerate(_XYZ)),
                      ("width_m", "wp_width_m", None, "f"), ("lane_id", "wp_lane_id", None, "i"),
                      ("road_id", "wp_road_id", None, "i"), ("lane_type", "wp_lane_type", None, "s"),
                      ("left_marking", "wp_left_marking", None, "s"), ("right_marking", "wp_right_marking", None, "s"),
                      ("lane_change", "wp_lane_change", None, "s"), ("is_junction", "wp_is_junction", None, "b")),
}  # fmt: skip
#: Table -> the offsets field whose groups its rows follow (per frame, or per lane for waypoints).
_GROUPS = {"raw_actors": "actor_ptr", "raw_lights": "light_ptr", "raw_signs": "sign_ptr", "raw_waypoints": "waypoint_ptr"}


def _arrow(values: np.ndarray, kind: str) -> pa.Array:
    if kind == "f":
        return arrow.numeric(values, pa.float64())
    if kind == "n":
        return arrow.numeric(values, pa.float64(), np.isnan(values))
    if kind == "i":
        return arrow.numeric(values, pa.int64(), values == INT_NULL)
    if kind == "g":
        return arrow.numeric(values == 1, pa.bool_(), values < 0)
    if kind == "r":
        return arrow.numeric(values, pa.int8())
    if kind == "b":
        return arrow.numeric(values, pa.bool_())
    return arrow.encode_strings(values)


def _numpy(column: pa.ChunkedArray | pa.Array, kind: str) -> np.ndarray:
    """One column of a whole part as numpy (missing values coded as in :class:`FrameColumns`)."""
    if kind == "s":
        return arrow.decode_strings(column)
    values = arrow.to_numpy(column)
    # Without nulls, float64 and int64 columns are returned as views of the Arrow
    # buffers (``FrameColumns`` arrays are never changed in place): copying them was a third of
    # the memory a re-extraction touches.
    if kind in ("f", "n"):
        if column.null_count == 0 and values.dtype == np.float64:
            return values
        values = values.astype(np.float64)
        values[arrow.null_mask(column)] = np.nan  # nulls come back as NaN
        return values
    if kind == "i":
        if column.null_count == 0:
            return values.astype(np.int64, copy=False)
        return np.where(arrow.null_mask(column), INT_NULL, values).astype(np.int64)
    if kind == "g":
        return np.where(arrow.null_mask(column), -1, values).astype(np.int8)
    if kind == "r":
        return values.astype(np.int8)
    return values.astype(bool)


def raw_tables(clips: Sequence[tuple[str, FrameColumns]]) -> dict[str, pa.Table]:
    """The five raw tables of one part (``clips`` = ``(clip_id, columns)`` in write order).

    Each column is built in one pass over the part's clips joined (``concat_field``), string
    columns from the readers' codes alone when every clip has them: row keys and strings clip
    by clip cost half of the build (100 highway clips, 2026-12-25).
    """
    parts = [columns for _, columns in clips] or [FrameColumns.from_frames([])]
    return _tables([cid for cid, _ in clips], [p.num_frames for p in parts[: len(clips)]], parts, chunked=False)


def raw_tables_joined(groups: Sequence[JoinedColumns]) -> dict[str, pa.Table]:
    """:func:`raw_tables` of the clips of ``groups`` (one after the other), from the groups'
    concatenations: the same tables (tested). A value column is one chunk per group, made from
    the group's array itself (no copy where its dtype is the column's), so the part's frames are
    not joined a second time; the offsets and keys are (they are small)."""
    ids = [cid for g in groups for cid in g.clip_ids]
    frames = [n for g in groups for n in g.frames_per_clip]
    return _tables(ids, frames, [g.columns for g in groups], chunked=True)


def _tables(ids: list[str], frames_per_clip: list[int], parts: Sequence[FrameColumns], *,
            chunked: bool) -> dict[str, pa.Table]:  # fmt: skip
    """The raw tables of clips ``ids`` (``frames_per_clip`` each) whose frames are ``parts`` one after
    the other; ``chunked``: each value column is one chunk per part, not built from their join."""
    joined: dict[str, np.ndarray] = {}

    def field(name: str) -> np.ndarray:
        if name not in joined:
            joined[name] = concat_field(parts, name) if len(parts) > 1 else getattr(parts[0], name)
        return joined[name]

    def codes(name: str) -> tuple[np.ndarray, list[str]] | None:
        coded = [p.coded(name) for p in parts]
        if all(k is not None for k in coded):  # the readers' codes: no string hashed
            return concat_first_seen(cast(list[StringCodes], coded))
        return None

    def pieces(name: str) -> list[np.ndarray]:
        return [getattr(p, name) for p in parts] if chunked else [field(name)]

    F = sum(frames_per_clip)
    frame_clip = np.repeat(np.arange(len(ids)), frames_per_clip)
    lane_frame = np.repeat(np.arange(F), np.diff(field("lane_ptr")))
    tables = {}
    for table, layout in _LAYOUT.items():
        if table == "raw_frames":
            row_frame = np.arange(F)
        elif table == "raw_waypoints":
            row_frame = np.repeat(lane_frame, np.diff(field("waypoint_ptr")))
        else:
            row_frame = np.repeat(np.arange(F), np.diff(field(_GROUPS[table])))
        arrays = [arrow.dictionary(frame_clip[row_frame], ids), arrow.numeric(field("frame_index")[row_frame], pa.int64())]
        names = ["clip_id", "frame_index"]
        if table != "raw_frames":
            arrays.append(arrow.numeric(_position_in_group(field, table).astype(np.int32), pa.int32()))
            names.append("lane" if table == "raw_waypoints" else "row")
        for column, name, component, kind in layout:
            if table == "raw_frames" and column == "frame_index":
                continue
            names.append(column)
            known = codes(name) if kind == "s" else None
            if known is not None:
                arrays.append(arrow.dictionary(*known))
                continue
            if kind == "s":  # strings coded over the whole part: one dictionary
                values = field(name)
                arrays.append(_arrow(values if component is None else values[:, component], kind))
                continue
            chunks = [_arrow(v if component is None else v[:, component], kind) for v in pieces(name)]
            arrays.append(chunks[0] if len(chunks) == 1 else pa.chunked_array(chunks, type=chunks[0].type))
        tables[table] = pa.Table.from_arrays(arrays, names=names)
    return tables


def _position_in_group(field: Callable[[str], np.ndarray], table: str) -> np.ndarray:
    """Row within the frame (actors, lights, signs) or lane position within the frame (waypoints);
    ``field``: a ``FrameColumns`` field by name."""
    if table == "raw_waypoints":
        lane_ptr = field("lane_ptr")
        lanes = np.diff(lane_ptr)
        lane_pos = np.arange(int(lanes.sum())) - np.repeat(lane_ptr[:-1], lanes)
        return np.repeat(lane_pos, np.diff(field("waypoint_ptr")))
    ptr = field(_GROUPS[table])
    return np.arange(int(ptr[-1])) - np.repeat(ptr[:-1], np.diff(ptr))


def _clip_slices(table: pa.Table) -> dict[str, slice]:
    ids = arrow.one_chunk(table.column("clip_id"))
    if not isinstance(ids, pa.DictionaryArray):
        ids = arrow.encode_strings(arrow.decode_strings(ids))
    codes = arrow.to_numpy(ids.indices)
    names = ids.dictionary.to_pylist()
    out: dict[str, slice] = {}
    if codes.size:
        starts = np.flatnonzero(np.r_[True, codes[1:] != codes[:-1]])
        ends = np.r_[starts[1:], codes.size]
        for a, b in zip(starts.tolist(), ends.tolist(), strict=True):
            out[names[codes[a]]] = slice(a, b)
    return out


def columns_of_part(tables: dict[str, pa.Table], clip_ids: Sequence[str], *, where: str) -> dict[str, FrameColumns]:
    """Inverse of :func:`raw_tables`: the columns of each clip of one part.

    Every column is converted to numpy once for the whole part; each clip's arrays are slices
    (views) of those.

    Raises:
        SourceFormatError: A clip has no rows in ``raw_frames`` (``where`` names the part), or a
            string column holds nulls.
    """
    slices = {name: _clip_slices(table) for name, table in tables.items()}
    coded: dict[str, StringCodes] = {}
    try:
        part = {table: _part_fields(tables[table], layout, coded=coded) for table, layout in _LAYOUT.items()}
    except ValueError as exc:
        raise SourceFormatError(f"damaged raw table: {exc}", path=where) from None
    numbers = {table: arrow.to_numpy(tables[table].column("frame_index")) for table in RAW_TABLES}
    wp_lanes = arrow.to_numpy(tables["raw_waypoints"].column("lane")).astype(np.int64)
    out = {}
    empty = slice(0, 0)
    for clip_id in clip_ids:
        if clip_id not in slices["raw_frames"]:
            raise SourceFormatError(f"clip {clip_id!r} has no rows in raw_frames; expected its source frames", path=where)
        rows = {table: slices[table].get(clip_id, empty) for table in RAW_TABLES}
        kept = {name: coded[name].take(rows[table]) for table, fields in part.items() for name in fields if name in coded}
        values = {name: kept[name].strings if name in kept else array[rows[table]]
                  for table, fields in part.items() for name, array in fields.items()}  # fmt: skip
        frames = values["frame_index"]
        for table, ptr_name in (("raw_actors", "actor_ptr"), ("raw_lights", "light_ptr"), ("raw_signs", "sign_ptr")):
            of = np.searchsorted(frames, numbers[table][rows[table]])  # frames increase strictly
            values[ptr_name] = np.concatenate([[0], np.cumsum(np.bincount(of, minlength=frames.size))]).astype(np.int64)
        wp_frame = np.searchsorted(frames, numbers["raw_waypoints"][rows["raw_waypoints"]])
        wp_lane = wp_lanes[rows["raw_waypoints"]]
        new_lane = np.r_[True, (wp_frame[1:] != wp_frame[:-1]) | (wp_lane[1:] != wp_lane[:-1])][: wp_frame.size]
        starts = np.flatnonzero(new_lane)
        values["waypoint_ptr"] = np.r_[starts, wp_frame.size].astype(np.int64)
        lanes_per_frame = np.bincount(wp_frame[starts], minlength=frames.size)
        values["lane_ptr"] = np.concatenate([[0], np.cumsum(lanes_per_frame)]).astype(np.int64)
        out[clip_id] = FrameColumns(**values, string_codes=kept or None)
    return out


def raw_columns(fields: Collection[str], unread: Mapping[str, Collection[int]] | None = None) -> dict[str, list[str]]:
    """The raw tables' columns that :func:`part_columns` needs for the ``FrameColumns`` ``fields``.

    Table -> column names: the keys of every row (clip, frame, and a waypoint's lane) and the
    columns of the fields asked for: all components of a vector field but those ``unread`` names
    (field -> component indices, e.g. ``{"velocity_mps": (2,)}``: no vertical velocity).
    """
    unread = unread or {}
    out = {}
    for table, layout in _LAYOUT.items():
        keys = ["clip_id", "frame_index"] + (["lane"] if table == "raw_waypoints" else [])
        out[table] = keys + [c for c, field, k, _ in layout
                             if field in fields and c not in keys and k not in unread.get(field, ())]  # fmt: skip
    return out


def part_columns(tables: dict[str, pa.Table], clip_ids: Sequence[str], *, fields: Collection[str] | None = None,
                 unread: Mapping[str, Collection[int]] | None = None) -> tuple[FrameColumns, np.ndarray] | None:  # fmt: skip
    """All frames of a part's clips as one :class:`FrameColumns`, the clips one after the other.

    The re-extraction of a whole part extracts this at once instead of clip by clip: no
    per-clip slicing, offsets or concatenation (``columns_of_part`` then ``concat_columns`` give
    the same arrays; tested). Frame numbers repeat across clips, so the result is an extraction
    input split again by the frame counts, not one clip.

    ``fields`` (default: all) limits the conversion to those ``FrameColumns`` fields, e.g. what
    an extraction reads; the tables need only their :func:`raw_columns`. Every other field is a
    read-only placeholder of the right shape and dtype (NaN, :data:`INT_NULL`, ``""``, -1 or
    ``False``, as for a missing value) that costs no memory: such columns serve that use only.
    ``unread`` components of vector fields (as for :func:`raw_columns`) hold that placeholder too.

    Returns:
        ``(columns, frames_per_clip)`` (int64 ``[C]``), or ``None`` when the tables are not
        exactly ``clip_ids``' rows, each clip in one run, in that order, with frames increasing
        (or a column cannot be converted): :func:`columns_of_part` then reads them clip by clip
        and raises its precise error.
    """
    frames = tables["raw_frames"]
    if frames.num_rows == 0 or not clip_ids:
        return None
    fields = None if fields is None else {*fields, "frame_index"}
    coded: dict[str, StringCodes] = {}
    try:
        part = {table: _part_fields(tables[table], layout, fields, coded, unread or {})
                for table, layout in _LAYOUT.items()}  # fmt: skip
        clip_pos = {table: _clip_positions(tables[table], clip_ids) for table in RAW_TABLES}
    except ValueError:
        return None
    values = {name: array for fields in part.values() for name, array in fields.items()}
    numbers = values["frame_index"].astype(np.int64, copy=False)
    frame_clip = clip_pos["raw_frames"]
    if frame_clip is None or np.any(np.diff(frame_clip) < 0):
        return None
    frames_per_clip = np.bincount(frame_clip, minlength=len(clip_ids)).astype(np.int64)
    if np.any(frames_per_clip == 0):
        return None  # a clip without frames: columns_of_part names it
    first = np.cumsum(frames_per_clip) - frames_per_clip
    within = np.ones(max(numbers.size - 1, 0), dtype=bool)
    within[first[1:] - 1] = False  # a step from one clip's last frame to the next clip's first
    if np.any(np.diff(numbers)[within] <= 0):
        return None  # frames must increase strictly within a clip
    # One increasing key over the part: a clip's frame numbers shifted past the previous clips'.
    low, high = numbers[first], numbers[first + frames_per_clip - 1]
    spans = [int(h) - int(lo) + 1 for lo, h in zip(low.tolist(), high.tolist(), strict=True)]
    if sum(spans) >= 2**62:
        return None  # frame numbers too spread for one int64 key: clip by clip instead
    base = np.cumsum([0, *spans[:-1]]).astype(np.int64)
    keys = numbers - low[frame_clip] + base[frame_clip]
    positions = {}
    for table in RAW_TABLES[1:]:
        pos = _frame_positions(tables[table], clip_pos[table], keys, low, high, base)
        if pos is None:
            return None
        positions[table] = pos
    F = numbers.size
    for table, ptr_name in (("raw_actors", "actor_ptr"), ("raw_lights", "light_ptr"), ("raw_signs", "sign_ptr")):
        values[ptr_name] = np.concatenate([[0], np.cumsum(np.bincount(positions[table], minlength=F))]).astype(np.int64)
    wp_frame = positions["raw_waypoints"]
    wp_lane = arrow.to_numpy(tables["raw_waypoints"].column("lane")).astype(np.int64)
    new_lane = np.r_[True, (wp_frame[1:] != wp_frame[:-1]) | (wp_lane[1:] != wp_lane[:-1])][: wp_frame.size]
    starts = np.flatnonzero(new_lane)
    values["waypoint_ptr"] = np.r_[starts, wp_frame.size].astype(np.int64)
    values["lane_ptr"] = np.concatenate([[0], np.cumsum(np.bincount(wp_frame[starts], minlength=F))]).astype(np.int64)
    return FrameColumns(**values, string_codes=coded or None), frames_per_clip


def _clip_positions(table: pa.Table, clip_ids: Sequence[str]) -> np.ndarray | None:
    """int64 ``[rows]``: position in ``clip_ids`` of each row's clip (``None``: a clip not listed)."""
    ids = arrow.one_chunk(table.column("clip_id"))
    if not isinstance(ids, pa.DictionaryArray):
        ids = arrow.encode_strings(arrow.decode_strings(ids))
    if ids.null_count:
        return None
    order = {clip_id: k for k, clip_id in enumerate(clip_ids)}
    lookup = np.asarray([order.get(name, -1) for name in ids.dictionary.to_pylist()], dtype=np.int64)
    codes = arrow.to_numpy(ids.indices).astype(np.int64)
    if codes.size and (codes.min() < 0 or codes.max() >= lookup.size):
        return None
    pos = lookup[codes]
    return None if np.any(pos < 0) else pos


def _frame_positions(table: pa.Table, clip: np.ndarray | None, keys: np.ndarray, low: np.ndarray, high: np.ndarray,
                     base: np.ndarray) -> np.ndarray | None:  # fmt: skip
    """int64 ``[rows]``: the part-wide frame of each row, non-decreasing (``None``: no such frame, or out of order)."""
    if clip is None:
        return None
    numbers = arrow.to_numpy(table.column("frame_index")).astype(np.int64)
    if table.column("frame_index").null_count or np.any((numbers < low[clip]) | (numbers > high[clip])):
        return None
    row_keys = numbers - low[clip] + base[clip]
    if keys.size and keys[0] == 0 and keys[-1] == keys.size - 1:
        # Each clip's frames numbered without gaps (as written by rs2v): the increasing keys are
        # 0..F-1, so a row's key is its frame's position, and in range (checked above).
        pos = row_keys
    else:
        pos = np.searchsorted(keys, row_keys)
        if np.any(pos >= keys.size) or np.any(keys[np.minimum(pos, keys.size - 1)] != row_keys):
            return None
    return None if np.any(np.diff(pos) < 0) else pos


#: Placeholder value of a field not converted, by column kind (a missing value's code).
_MISSING: dict[str, tuple[object, type]] = {"f": (np.nan, np.float64), "n": (np.nan, np.float64),
                                            "i": (INT_NULL, np.int64), "s": ("", object), "g": (-1, np.int8),
                                            "r": (0, np.int8), "b": (False, bool)}  # fmt: skip


def _part_fields(table: pa.Table, layout: tuple[tuple[str, str, int | None, str], ...],
                 fields: Collection[str] | None = None, coded: dict[str, StringCodes] | None = None,
                 unread: Mapping[str, Collection[int]] | None = None) -> dict[str, np.ndarray]:  # fmt: skip
    """``FrameColumns`` field -> its array over all rows of one raw table of a part (placeholders
    for the fields not in ``fields``, see :func:`part_columns`); ``coded`` receives the codes of
    the dictionary-coded string columns (the array given for such a field is their ``strings``);
    the ``unread`` components of vector fields hold their placeholder value."""
    values: dict[str, np.ndarray] = {}
    grouped: dict[str, list[np.ndarray]] = {}
    for column, field, component, kind in layout:
        if fields is not None and field not in fields:
            if field not in values:
                value, dtype = _MISSING[kind]
                width = sum(1 for _, f, _, _ in layout if f == field)
                shape = (table.num_rows, width) if component is not None else (table.num_rows,)
                values[field] = np.broadcast_to(np.asarray(value, dtype=dtype), shape)
            continue
        if unread and component in unread.get(field, ()):
            value, dtype = _MISSING[kind]
            array: np.ndarray = np.broadcast_to(np.asarray(value, dtype=dtype), (table.num_rows,))
        elif kind == "s" and coded is not None and (kept := arrow.coded_strings(table.column(column))) is not None:
            coded[field] = kept
            array = kept.strings
        else:
            array = _numpy(table.column(column), kind)
        if component is None:
            values[field] = array
        else:
            grouped.setdefault(field, []).append(array)
    for field, arrays in grouped.items():
        values[field] = _components(arrays)
    return values


def _components(arrays: Sequence[np.ndarray]) -> np.ndarray:
    """The ``[rows]`` component arrays as one ``[rows, k]`` array (``np.stack(arrays, axis=1)``'s
    values and dtype), laid out component by component: a column-major view.

    Each component is one contiguous copy (or fill, for a placeholder) instead of ``np.stack``'s
    element-by-element interleave, and the batch reads the fields component by component.
    """
    out = np.empty((len(arrays), arrays[0].shape[0]), dtype=np.result_type(*arrays))
    for k, array in enumerate(arrays):
        out[k] = array
    return out.T
