""":class:`FrameBatch` straight from :class:`~roadscene2vec.types.columns.FrameColumns` (no Frame objects).

Gives exactly the batch :meth:`FrameBatch.from_frames` gives for ``columns.to_frames()`` (same
slots, same float64 arithmetic before the float32 cast; tested field by field), with numpy
operations over all entities of a clip instead of a loop over actors. Actor kinds are looked up
once per distinct ``(kind, display name)`` pair.
"""

from __future__ import annotations

__all__ = ["BATCH_FIELDS", "batch_from_columns", "concat_columns", "select_frames", "unread_components"]

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np

from roadscene2vec.extract.actor_types import ActorTyper
from roadscene2vec.extract.arrays import (
    FrameBatch,
    _carla,
    _wrap,
    static_slots,
    to_ego_frame,
    unknown_where_ego_unknown,
)
from roadscene2vec.extract.config import ExtractionConfig
from roadscene2vec.types import Actor, ActorKind
from roadscene2vec.types.columns import ARRAY_FIELDS, INT_NULL, FrameColumns, concat_columns
from roadscene2vec.util.codes import StringCodes, compact_codes

#: The :class:`FrameColumns` fields :func:`batch_from_columns` reads (the others may be left out
#: of a columns object built only to be extracted; tested by filling them with garbage).
BATCH_FIELDS = frozenset({
    "frame_index", "invading_lane", "has_layout", "ego_lane_index", "actor_ptr", "actor_id", "kind", "name",
    "position_m", "heading_rad", "velocity_mps", "size_m", "lane_index", "signals", "light_ptr", "light_id",
    "light_position_m", "light_heading_rad", "sign_ptr", "sign_id", "sign_position_m", "sign_heading_rad",
    "lane_ptr", "waypoint_ptr", "wp_position_m", "wp_width_m",
})  # fmt: skip
#: Components of vector fields that :func:`batch_from_columns` never reads (vertical velocity,
#: height, the brake light, waypoint heights; field -> component indices): a re-extraction does
#: not read their raw columns (tested by filling them with garbage).
_UNREAD_COMPONENTS = {"velocity_mps": (2,), "size_m": (2,), "signals": (2,), "wp_position_m": (2,),
                      "light_position_m": (2,), "sign_position_m": (2,)}  # fmt: skip


def unread_components(config: ExtractionConfig) -> dict[str, tuple[int, ...]]:
    """The components of :data:`BATCH_FIELDS`' vector fields that the batch of ``config`` does not read.

    Heights of road users are read by compat only (the original's CARLA coordinates); lights and
    signs are no nodes there, and no rule set reads their heights.
    """
    return dict(_UNREAD_COMPONENTS) if config.rules == "compat" else {**_UNREAD_COMPONENTS, "position_m": (2,)}


#: Body width and length given to lights and signs [m] (as ``FrameBatch.from_frames``).
_POLE_M = 0.5


def select_frames(columns: FrameColumns, positions: np.ndarray) -> FrameColumns:
    """The frames at ``positions`` (increasing positions into ``columns``), e.g. after ``frames_limit``."""
    positions = np.asarray(positions, dtype=np.int64)
    if positions.shape[0] == columns.num_frames:
        return columns
    picked = {}
    for group, ptr in (("actor", columns.actor_ptr), ("light", columns.light_ptr), ("sign", columns.sign_ptr)):
        picked[group] = _rows(ptr, positions)
    lanes = _rows(columns.lane_ptr, positions)
    points = _rows(columns.waypoint_ptr, lanes)
    values = {}
    coded: dict[str, StringCodes] = {}
    for name in ARRAY_FIELDS:
        if name in ("frame_index", "timestamp_s", "orig_lane", "invading_lane", "has_layout", "ego_lane_index"):
            rows = positions
        elif name.endswith("_ptr"):
            continue
        elif name.startswith("light_"):
            rows = picked["light"]
        elif name.startswith("sign_"):
            rows = picked["sign"]
        elif name.startswith("wp_"):
            rows = points
        else:
            rows = picked["actor"]
        kept = columns.coded(name)
        if kept is not None:  # the selected rows keep their codes
            coded[name] = kept.take(rows)
            values[name] = coded[name].strings
        else:
            values[name] = getattr(columns, name)[rows]
    for name, ptr, rows in (("actor_ptr", columns.actor_ptr, positions), ("light_ptr", columns.light_ptr, positions),
                            ("sign_ptr", columns.sign_ptr, positions), ("lane_ptr", columns.lane_ptr, positions),
                            ("waypoint_ptr", columns.waypoint_ptr, lanes)):  # fmt: skip
        values[name] = np.concatenate([[0], np.cumsum(np.diff(ptr)[rows])]).astype(np.int64)
    return FrameColumns(**values, string_codes=coded or None)


def _rows(ptr: np.ndarray, groups: np.ndarray) -> np.ndarray:
    """Row numbers of the selected groups of a ``*_ptr`` layout, in order."""
    counts = np.diff(ptr)[groups]
    starts = np.repeat(ptr[:-1][groups] - np.cumsum(counts) + counts, counts)
    return (starts + np.arange(int(counts.sum()))).astype(np.int64)


def _codes(columns: FrameColumns, name: str) -> tuple[np.ndarray, int]:
    """int64 code of each value of a string field (equal values, equal codes) and the number of codes."""
    codes, distinct = columns.first_seen_codes(name)
    return codes, len(distinct)


def _actor_kinds(columns: FrameColumns, config: ExtractionConfig, clip_id: str | None) -> np.ndarray:
    """int64 ``[A]`` node-kind index of every non-ego row (-1: not a node; egos -2)."""
    typer = ActorTyper(config)
    prefix = f"clip {clip_id!r}, " if clip_id else ""
    is_ego = np.zeros(columns.actor_id.shape[0], dtype=bool)
    is_ego[columns.ego_rows] = True
    frame_of = np.repeat(np.arange(columns.num_frames), np.diff(columns.actor_ptr))
    # One code per distinct (kind, name) pair: each column coded alone, then the pairs of codes.
    # No Python loop per row (or tuple per row): that was half of this function's time.
    kind_codes, num_kinds = _codes(columns, "kind")
    name_codes, num_names = _codes(columns, "name")
    num_codes = num_kinds * num_names  # a small space: the pair codes index it directly (no sort)
    codes = kind_codes * num_names + name_codes
    rows = np.flatnonzero(~is_ego)
    first_row = np.full(num_codes, rows.shape[0] and int(rows[-1]) + 1, dtype=np.int64)
    np.minimum.at(first_row, codes[rows], rows)  # each pair's first non-ego row
    seen = np.flatnonzero(first_row <= (int(rows[-1]) if rows.size else -1))
    first = dict(zip(seen.tolist(), first_row[seen].tolist(), strict=True))
    table = np.full(num_codes + 1, -1, dtype=np.int64)
    for code, row in sorted(first.items(), key=lambda item: item[1]):  # in file order: the first failure raises
        # Actor converts the kind's value string (and refuses a bad one) in __post_init__.
        actor = Actor(str(columns.actor_id[row]), cast(ActorKind, str(columns.kind[row])), (0.0, 0.0, 0.0), 0.0,
                      name=str(columns.name[row]))
        kind_index = typer(actor, where=f"{prefix}frame {int(columns.frame_index[frame_of[row]])}: ")
        table[code] = -1 if kind_index is None else kind_index
    out = table[codes]
    out[is_ego] = -2
    return out


def _node_ids(kinds: np.ndarray, actor_ids: tuple[np.ndarray, list[str]], is_ego: np.ndarray,
              names: np.ndarray) -> tuple[np.ndarray, list[str]]:  # fmt: skip
    """Node names of actor rows, as codes: ``"ego"``, else ``"<node kind>_<actor id>"`` (e.g. ``car_17``).

    ``actor_ids``: each row's actor id as ``(codes, distinct ids)`` (equal ids, equal codes).
    Each distinct (kind, id) pair is joined once: an actor keeps its id over a clip's frames,
    and joining strings row by row cost as much as the rest of the batch.

    Returns:
        ``(codes [A] int64, vocabulary)``: row ``i``'s name is ``vocabulary[codes[i]]``.
    """
    id_codes, distinct = actor_ids
    width = max(len(distinct), 1)
    space = (int(kinds.max()) + 1 if kinds.size else 0) * width
    if space <= 4 * kinds.shape[0] + 4096:
        pairs, inverse = compact_codes(kinds * width + id_codes, space)
    else:  # many distinct ids: a sort costs less than a table of the whole space
        pairs, inverse = np.unique(kinds * width + id_codes, return_inverse=True)
    kind_of, id_of = np.divmod(pairs, width)
    vocabulary = [names[k] + "_" + distinct[a] for k, a in zip(kind_of.tolist(), id_of.tolist(), strict=True)]
    vocabulary.append("ego")
    return np.where(is_ego, len(vocabulary) - 1, inverse.reshape(-1)), vocabulary


def _fixture_ids(kind_name: str, columns: FrameColumns, field: str) -> tuple[np.ndarray, list[str]]:
    """Node names ``"<kind>_<id>"`` of the lights or signs ``field`` (``light_id``/``sign_id``), as :func:`_node_ids`."""
    codes, distinct = columns.first_seen_codes(field)
    return codes, [kind_name + "_" + str(value) for value in distinct]


def _blinker(signals: np.ndarray) -> np.ndarray:
    """``[A, 3]`` int8 signals (-1 unknown, 0 off, 1 on) -> float64 ``[A]``: +1 left only, -1 right only, else 0."""
    left, right = signals[:, 0] == 1, signals[:, 1] == 1
    return np.where(left != right, left.astype(np.float64) - right, 0.0)


def batch_from_columns(columns: FrameColumns, config: ExtractionConfig, *, clip_id: str | None = None) -> FrameBatch:
    """The :class:`FrameBatch` of all frames of ``columns`` (select them first: :func:`select_frames`).

    Raises:
        roadscene2vec.errors.SceneGraphError: Compat cannot type an actor's display name.
    """
    F = columns.num_frames
    compat = config.rules == "compat"
    light = None if config.light_kind is None or compat else config.kind_index(config.light_kind)
    sign = None if config.sign_kind is None or compat else config.kind_index(config.sign_kind)
    kinds = _actor_kinds(columns, config, clip_id)
    kinds[kinds == -2] = config.kind_index(config.ego_kind)
    keep = slice(None) if bool((kinds >= 0).all()) else np.flatnonzero(kinds >= 0)
    actor_frame = np.repeat(np.arange(F), np.diff(columns.actor_ptr))[keep]
    names = np.asarray(config.node_kinds, dtype=object)
    ego_mask = np.zeros(columns.actor_id.shape[0], dtype=bool)
    ego_mask[columns.ego_rows] = True
    lane = columns.lane_index[keep]
    pos, size = columns.position_m[keep], columns.size_m[keep]
    id_codes, distinct_ids = columns.first_seen_codes("actor_id")
    actor_codes, vocabulary = _node_ids(kinds[keep], (id_codes[keep], distinct_ids), ego_mask[keep], names)
    vel = columns.velocity_mps[keep]
    # Each part's fields stay separate arrays (or constants) and are scattered straight into the
    # padded arrays: no [rows, 10] matrix of all parts, and no concatenation of the parts (two
    # copies of every value, a third of the batch's memory).
    parts = [_Part(actor_frame, kinds[keep], actor_codes,
                   (pos[:, 0], pos[:, 1], pos[:, 2], columns.heading_rad[keep], vel[:, 0], vel[:, 1], size[:, 1],
                    np.where(lane == INT_NULL, -1, lane), size[:, 0], _blinker(columns.signals[keep])))]  # fmt: skip
    for kind, ptr, field, position, heading in (
        (light, columns.light_ptr, "light_id", columns.light_position_m, columns.light_heading_rad),
        (sign, columns.sign_ptr, "sign_id", columns.sign_position_m, columns.sign_heading_rad),
    ):
        n = getattr(columns, field).shape[0]
        if kind is None or n == 0:
            continue
        fixture_codes, fixture_vocabulary = _fixture_ids(names[kind], columns, field)
        parts.append(_Part(np.repeat(np.arange(F), np.diff(ptr)), np.full(n, kind, np.int64),
                           fixture_codes + len(vocabulary),  # one vocabulary for every part
                           (position[:, 0], position[:, 1], position[:, 2], heading, *_FIXTURE_FIELDS)))  # fmt: skip
        vocabulary.extend(fixture_vocabulary)
    # Slots per frame: the actors (ego first), then lights, then signs, each in row order. Every
    # part's rows are frame-sorted, so a row's slot is its part's offset in the frame plus its
    # rank among the part's rows of that frame: scattered straight into the padded arrays, with
    # no sort of all rows and no reordered copies of them.
    counts = np.zeros(F, dtype=np.int64)
    slots = []
    for part in parts:
        per_frame = np.bincount(part.frame, minlength=F)
        rank = np.arange(part.frame.shape[0]) - (np.cumsum(per_frame) - per_frame)[part.frame]
        slots.append(counts[part.frame] + rank)
        counts += per_frame
    return _assemble_columns(columns, config, parts, slots, tuple(vocabulary), counts, clip_id)


@dataclass(frozen=True, slots=True)
class _Part:
    """Entity rows of one source (actors, lights or signs), frame-sorted: frame ``[n]``, node kind
    ``[n]``, the codes of their node names ``[n]``, and the 10 numeric fields of
    :data:`_NUMERIC_FIELDS` (arrays ``[n]`` or constants)."""

    frame: np.ndarray
    kind: np.ndarray
    codes: np.ndarray
    fields: tuple[np.ndarray | float, ...]


#: The numeric fields of a :class:`_Part`, in order.
_NUMERIC_FIELDS = ("x", "y", "z", "heading", "vx", "vy", "width", "lane_index", "length", "blinker")
#: vx, vy, width, lane index, length and blinker of lights and signs (at rest, poles, no lane).
_FIXTURE_FIELDS = (0.0, 0.0, _POLE_M, -1, _POLE_M, 0)


def _ground_speeds(parts: list[_Part], padded: Callable[[Sequence[object], float, type], np.ndarray]) -> np.ndarray:
    """float32 ``[F, M]`` :func:`~roadscene2vec.extract.arrays.ground_speeds` of the parts' velocities.

    The same values: ``hypot`` of each row, not of every padded slot (``hypot`` costs 13-36
    times as much as ``x * x + y * y``, see :func:`~roadscene2vec.util.fast_numpy.hypot_below`,
    and nearly half the slots of a part's batch are padding), then the same rule for frames whose
    ego velocity is unknown.
    """
    vx, vy = _NUMERIC_FIELDS.index("vx"), _NUMERIC_FIELDS.index("vy")
    return unknown_where_ego_unknown(padded([np.hypot(part.fields[vx], part.fields[vy]) for part in parts],
                                            np.nan, np.float32))  # fmt: skip


def _assemble_columns(columns: FrameColumns, config: ExtractionConfig, parts: list[_Part], slots: list[np.ndarray],
                      vocabulary: tuple[str, ...], counts: np.ndarray, clip_id: str | None) -> FrameBatch:  # fmt: skip
    """The batch of the ``parts``' rows, each row at its frame and slot (``slots``: int ``[n]`` per
    part), ``counts`` slots per frame (``vocabulary``: the names the parts' codes index)."""
    F = columns.num_frames
    M = int(counts.max()) if F else 1
    ats = [part.frame * M + slot for part, slot in zip(parts, slots, strict=True)]  # flat positions per part

    def padded(values: Sequence[object], fill: float, dtype: type) -> np.ndarray:
        out: np.ndarray = np.full((F, M), fill, dtype=dtype)
        flat = out.reshape(-1)
        for at, value in zip(ats, values, strict=True):
            flat[at] = value
        return out

    def field(name: str, fill: float, dtype: type) -> np.ndarray:
        k = _NUMERIC_FIELDS.index(name)
        return padded([part.fields[k] for part in parts], fill, dtype)

    valid = padded([True] * len(parts), False, bool)
    kind = padded([part.kind for part in parts], -1, np.int64)
    # No padded object array of the names: the codes are the batch's names (FrameBatch.node_id).
    node_code = padded([part.codes for part in parts], -1, np.int64)
    x, y, heading, vx, vy = (field(name, np.nan, np.float64) for name in ("x", "y", "heading", "vx", "vy"))
    # Straight to the batch's float32 (the same rounding as astype); heights only for compat.
    width, length = field("width", np.nan, np.float32), field("length", np.nan, np.float32)
    lane_index = field("lane_index", -1, np.int64)
    blinker = field("blinker", 0, np.int8)
    xy, v, cos_e, sin_e = to_ego_frame(x, y, vx, vy, heading, static_slots(kind, config), dtype=np.float32)
    lane_count = np.diff(columns.lane_ptr)
    L = int(lane_count.max()) if F and lane_count.size else 0
    centre, lane_width = np.full((F, L), np.nan), np.full((F, L), np.nan)
    lane_frame = np.repeat(np.arange(F), lane_count)
    lane_slot = np.arange(lane_frame.shape[0]) - np.repeat(columns.lane_ptr[:-1], lane_count)
    current = columns.waypoint_ptr[:-1]  # each lane's first waypoint is its current one
    px, py = columns.wp_position_m[current, 0], columns.wp_position_m[current, 1]
    centre[lane_frame, lane_slot] = (-sin_e[lane_frame, 0] * (px - x[lane_frame, 0])
                                     + cos_e[lane_frame, 0] * (py - y[lane_frame, 0]))  # fmt: skip
    lane_width[lane_frame, lane_slot] = columns.wp_width_m[current]
    layout_lane = np.where(columns.has_layout, columns.ego_lane_index, INT_NULL)
    ego_own = columns.lane_index[columns.ego_rows]
    ego_lane = np.where(layout_lane != INT_NULL, layout_lane, np.where(ego_own == INT_NULL, -1, ego_own))
    invading = np.where(columns.invading_lane == INT_NULL, -1, columns.invading_lane)
    carla = _carla(x, y, field("z", np.nan, np.float64), heading, valid) if config.rules == "compat" else None
    return FrameBatch(
        config_sha256=config.sha256, rules=config.rules, clip_id=clip_id,
        frame_index=columns.frame_index.astype(np.int64), num_entities=counts, valid=valid, kind=kind,
        xy_ego_m=xy, heading_ego_rad=_wrap(heading - heading[:, :1]).astype(np.float32),
        v_ego_mps=v, width_m=width, lane_index=lane_index,
        lane_count=lane_count.astype(np.int64), lane_center_y_m=centre.astype(np.float32),
        lane_width_m=lane_width.astype(np.float32), ego_lane=ego_lane.astype(np.int64),
        ego_invading_lane=invading.astype(np.int64), carla=carla,
        length_m=length, speed_mps=_ground_speeds(parts, padded), blinker=blinker,
        node_code=node_code, node_names=vocabulary,
    )  # fmt: skip
