"""`FrameColumns`: the frames of one clip as structure-of-arrays (world frame, SI, exact float64).

The same content as a tuple of :class:`Frame` objects, laid out for vectorised work: one row per
road user (the ego first in each frame), per light, per sign, per lane and per lane waypoint,
with ``*_ptr`` offsets ``[F + 1]`` giving each frame's rows. Missing optional values are coded:

* integers (lane index, lane/road ids, orig/invading lanes): :data:`INT_NULL`;
* float vectors and numbers (acceleration, angular velocity, sign value): NaN;
* signals: int8 ``-1`` unknown, ``0`` off, ``1`` on.

:meth:`FrameColumns.to_frames` and :meth:`FrameColumns.from_frames` convert exactly both ways, so
``Frame`` objects stay the convenient view while readers and the extractor use the arrays.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from enum import Enum
from typing import Any, TypeVar, cast

import numpy as np

from roadscene2vec.errors import ValidationError
from roadscene2vec.types.actor import Actor, Signals
from roadscene2vec.types.frame import Frame
from roadscene2vec.types.kinds import ActorKind, LaneMarking, LightState, SignKind
from roadscene2vec.types.scene import Lane, LaneLayout, Sign, TrafficLight, Waypoint
from roadscene2vec.util.codes import StringCodes, concat_string_codes, first_seen_codes

_E = TypeVar("_E", bound=Enum)

#: Code of a missing integer.
INT_NULL = int(np.iinfo(np.int64).min)

#: Waypoint roles within a lane: level with the ego, ahead, behind.
ROLE_CURRENT, ROLE_AHEAD, ROLE_BEHIND = 0, 1, 2


@dataclass(frozen=True, slots=True, eq=False)
class FrameColumns:
    """``F`` frames, ``A`` road-user rows (``F`` of them egos), ``T`` lights, ``S`` signs,
    ``N`` lanes and ``W`` waypoints.

    Attributes:
        frame_index: int64 ``[F]`` source frame numbers, strictly increasing.
        timestamp_s: float64 ``[F]`` time since the clip start [s].
        orig_lane: int64 ``[F]`` ego lane at the clip's first frame (original recorder).
        invading_lane: int64 ``[F]`` lane the ego is changing into.
        actor_ptr: int64 ``[F + 1]`` road-user rows per frame; row ``actor_ptr[f]`` is the ego.
        actor_id, kind, name: object ``[A]`` strings (``kind`` an ``ActorKind`` value).
        position_m: float64 ``[A, 3]`` world position [m]; ``velocity_mps`` ``[A, 3]`` [m/s];
            ``size_m`` ``[A, 3]`` length, width, height [m]; ``acceleration_mps2`` ``[A, 3]``
            [m/s²]; ``angular_velocity_radps`` ``[A, 3]`` [rad/s].
        heading_rad, pitch_rad, roll_rad: float64 ``[A]`` [rad].
        lane_index, lane_id, road_id: int64 ``[A]``.
        signals: int8 ``[A, 3]`` left blinker, right blinker, brake.
        light_ptr: int64 ``[F + 1]``; ``light_id``, ``light_name``, ``light_state`` object ``[T]``;
            ``light_position_m`` float64 ``[T, 3]``; ``light_heading_rad`` ``[T]``.
        sign_ptr: int64 ``[F + 1]``; ``sign_id``, ``sign_name``, ``sign_kind`` object ``[S]``;
            ``sign_position_m`` ``[S, 3]``; ``sign_heading_rad``, ``sign_value`` float64 ``[S]``.
        has_layout: bool ``[F]`` the frame has a lane layout; ``ego_lane_index`` int64 ``[F]``.
        lane_ptr: int64 ``[F + 1]`` lanes per frame (left to right); ``waypoint_ptr`` int64
            ``[N + 1]`` waypoints per lane, ordered current, ahead..., behind...
        wp_role: int8 ``[W]``; ``wp_position_m`` float64 ``[W, 3]``; ``wp_width_m`` ``[W]``;
            ``wp_lane_id``, ``wp_road_id`` int64 ``[W]``; ``wp_lane_type``, ``wp_left_marking``,
            ``wp_right_marking``, ``wp_lane_change`` object ``[W]``; ``wp_is_junction`` bool ``[W]``.
        string_codes: Optional codes of string fields (field -> :class:`StringCodes` of that
            very array), kept by readers that have them so that later stages need not hash the
            strings again; read them through :meth:`first_seen_codes`, which ignores codes that
            no longer belong to the field's array. Like every array here, the strings are not
            to be changed in place.
    """

    frame_index: np.ndarray
    timestamp_s: np.ndarray
    orig_lane: np.ndarray
    invading_lane: np.ndarray
    actor_ptr: np.ndarray
    actor_id: np.ndarray
    kind: np.ndarray
    name: np.ndarray
    position_m: np.ndarray
    heading_rad: np.ndarray
    velocity_mps: np.ndarray
    size_m: np.ndarray
    acceleration_mps2: np.ndarray
    pitch_rad: np.ndarray
    roll_rad: np.ndarray
    angular_velocity_radps: np.ndarray
    lane_index: np.ndarray
    lane_id: np.ndarray
    road_id: np.ndarray
    signals: np.ndarray
    light_ptr: np.ndarray
    light_id: np.ndarray
    light_name: np.ndarray
    light_state: np.ndarray
    light_position_m: np.ndarray
    light_heading_rad: np.ndarray
    sign_ptr: np.ndarray
    sign_id: np.ndarray
    sign_name: np.ndarray
    sign_kind: np.ndarray
    sign_position_m: np.ndarray
    sign_heading_rad: np.ndarray
    sign_value: np.ndarray
    has_layout: np.ndarray
    ego_lane_index: np.ndarray
    lane_ptr: np.ndarray
    waypoint_ptr: np.ndarray
    wp_role: np.ndarray
    wp_position_m: np.ndarray
    wp_width_m: np.ndarray
    wp_lane_id: np.ndarray
    wp_road_id: np.ndarray
    wp_lane_type: np.ndarray
    wp_left_marking: np.ndarray
    wp_right_marking: np.ndarray
    wp_lane_change: np.ndarray
    wp_is_junction: np.ndarray
    string_codes: Mapping[str, StringCodes] | None = None

    def coded(self, name: str) -> StringCodes | None:
        """The kept codes of the string field ``name``, if they describe its array (else ``None``)."""
        coded = self.string_codes.get(name) if self.string_codes else None
        return coded if coded is not None and coded.strings is getattr(self, name) else None

    def first_seen_codes(self, name: str) -> tuple[np.ndarray, list[str]]:
        """``util.codes.first_seen_codes`` of the string field ``name``, from its kept codes if any."""
        coded = self.coded(name)
        return coded.first_seen() if coded is not None else first_seen_codes(getattr(self, name))

    @property
    def num_frames(self) -> int:
        """Number of frames ``F``."""
        return int(self.frame_index.shape[0])

    @property
    def ego_rows(self) -> np.ndarray:
        """int64 ``[F]`` row of each frame's ego."""
        return self.actor_ptr[:-1]

    def to_frames(self) -> tuple[Frame, ...]:
        """The frames as :class:`Frame` objects (validated by their constructors).

        Raises:
            ValidationError: The arrays break a rule of the data model.
        """
        actors = [_actor(self, row) for row in range(self.actor_id.shape[0])]
        lights = [
            TrafficLight(str(self.light_id[t]), _vec(self.light_position_m[t]), _coerced(LightState, self.light_state[t]),
                         float(self.light_heading_rad[t]), str(self.light_name[t]))
            for t in range(self.light_id.shape[0])
        ]  # fmt: skip
        signs = [
            Sign(str(self.sign_id[s]), _vec(self.sign_position_m[s]), _coerced(SignKind, self.sign_kind[s]),
                 _opt_float(self.sign_value[s]), float(self.sign_heading_rad[s]), str(self.sign_name[s]))
            for s in range(self.sign_id.shape[0])
        ]  # fmt: skip
        frames = []
        for f in range(self.num_frames):
            a0, a1 = int(self.actor_ptr[f]), int(self.actor_ptr[f + 1])
            frames.append(Frame(
                frame_index=int(self.frame_index[f]), timestamp_s=float(self.timestamp_s[f]),
                ego=actors[a0], actors=tuple(actors[a0 + 1 : a1]),
                lights=tuple(lights[self.light_ptr[f] : self.light_ptr[f + 1]]),
                signs=tuple(signs[self.sign_ptr[f] : self.sign_ptr[f + 1]]),
                lanes=_layout(self, f), ego_orig_lane_index=_opt_int(self.orig_lane[f]),
                ego_invading_lane=_opt_int(self.invading_lane[f]),
            ))  # fmt: skip
        return tuple(frames)

    @staticmethod
    def from_frames(frames: Sequence[Frame]) -> FrameColumns:
        """The columns of ``frames`` (exact: :meth:`to_frames` gives them back).

        Raises:
            ValidationError: An integer does not fit 64 bits.
        """
        return _from_frames(frames)


def _opt_int(value: Any) -> int | None:
    return None if int(value) == INT_NULL else int(value)


def _opt_float(value: Any) -> float | None:
    return None if np.isnan(value) else float(value)


def _vec(row: np.ndarray) -> tuple[float, float, float]:
    return (float(row[0]), float(row[1]), float(row[2]))


def _opt_vec(row: np.ndarray) -> tuple[float, float, float] | None:
    return None if np.isnan(row[0]) else _vec(row)


_FLAG = {-1: None, 0: False, 1: True}


def _coerced(kind: type[_E], value: object) -> _E:
    """``value`` as text, typed as the enum ``kind``: the data-model classes convert and validate
    it in ``__post_init__`` (a bad value raises their ``ValidationError`` naming the field)."""
    return cast(_E, str(value))


def _actor(c: FrameColumns, row: int) -> Actor:
    s = c.signals[row]
    return Actor(
        actor_id=str(c.actor_id[row]), kind=_coerced(ActorKind, c.kind[row]), position_m=_vec(c.position_m[row]),
        heading_rad=float(c.heading_rad[row]), velocity_mps=_vec(c.velocity_mps[row]), size_m=_vec(c.size_m[row]),
        acceleration_mps2=_opt_vec(c.acceleration_mps2[row]), pitch_rad=float(c.pitch_rad[row]),
        roll_rad=float(c.roll_rad[row]), angular_velocity_radps=_opt_vec(c.angular_velocity_radps[row]),
        lane_index=_opt_int(c.lane_index[row]), lane_id=_opt_int(c.lane_id[row]), road_id=_opt_int(c.road_id[row]),
        signals=Signals(_FLAG[int(s[0])], _FLAG[int(s[1])], _FLAG[int(s[2])]), name=str(c.name[row]),
    )  # fmt: skip


def _waypoint(c: FrameColumns, w: int) -> Waypoint:
    return Waypoint(
        position_m=_vec(c.wp_position_m[w]), lane_id=_opt_int(c.wp_lane_id[w]), road_id=_opt_int(c.wp_road_id[w]),
        width_m=float(c.wp_width_m[w]), lane_type=str(c.wp_lane_type[w]), left_marking=_coerced(LaneMarking, c.wp_left_marking[w]),
        right_marking=_coerced(LaneMarking, c.wp_right_marking[w]), lane_change=str(c.wp_lane_change[w]),
        is_junction=bool(c.wp_is_junction[w]),
    )  # fmt: skip


def _layout(c: FrameColumns, f: int) -> LaneLayout | None:
    if not c.has_layout[f]:
        return None
    lanes = []
    for position, n in enumerate(range(int(c.lane_ptr[f]), int(c.lane_ptr[f + 1]))):
        points = [_waypoint(c, w) for w in range(int(c.waypoint_ptr[n]), int(c.waypoint_ptr[n + 1]))]
        roles = c.wp_role[c.waypoint_ptr[n] : c.waypoint_ptr[n + 1]]
        if roles.size == 0 or roles[0] != ROLE_CURRENT:
            raise ValidationError(f"FrameColumns: lane {position} of frame {int(c.frame_index[f])} has no current waypoint")
        ahead = tuple(p for p, r in zip(points, roles, strict=True) if r == ROLE_AHEAD)
        behind = tuple(p for p, r in zip(points, roles, strict=True) if r == ROLE_BEHIND)
        lanes.append(Lane(position, points[0], ahead, behind))
    return LaneLayout(tuple(lanes), _opt_int(c.ego_lane_index[f]))


def _code(value: int | None) -> int:
    return INT_NULL if value is None else value


def _ints(values: list[int], what: str) -> np.ndarray:
    try:
        return np.asarray(values, dtype=np.int64).reshape(-1)
    except OverflowError as exc:
        raise ValidationError(f"{what}: expected integers that fit 64 bits ({exc})") from None


def _ptr(counts: list[int]) -> np.ndarray:
    return np.concatenate([[0], np.cumsum(np.asarray(counts, dtype=np.int64))]).astype(np.int64)


def _floats(rows: list, width: int) -> np.ndarray:
    return np.asarray(rows, dtype=np.float64).reshape(-1, width) if width > 1 else np.asarray(rows, np.float64).reshape(-1)


_NAN3 = (np.nan, np.nan, np.nan)
_SIG = {None: -1, False: 0, True: 1}


def _from_frames(frames: Sequence[Frame]) -> FrameColumns:
    people = [(fr.ego, *fr.actors) for fr in frames]
    flat = [a for group in people for a in group]
    lights = [t for fr in frames for t in fr.lights]
    signs = [s for fr in frames for s in fr.signs]
    layouts = [fr.lanes for fr in frames]
    lanes = [lane for lay in layouts if lay is not None for lane in lay.lanes]
    points = [(r, wp) for lane in lanes for r, wp in ((ROLE_CURRENT, lane.current), *((ROLE_AHEAD, w) for w in lane.ahead),
                                                      *((ROLE_BEHIND, w) for w in lane.behind))]  # fmt: skip
    obj = lambda values: np.asarray(list(values) + [None], dtype=object)[:-1]  # noqa: E731 (1-D even for tuples)
    return FrameColumns(
        frame_index=_ints([fr.frame_index for fr in frames], "frame_index"),
        timestamp_s=_floats([fr.timestamp_s for fr in frames], 1),
        orig_lane=_ints([_code(fr.ego_orig_lane_index) for fr in frames], "ego_orig_lane_index"),
        invading_lane=_ints([_code(fr.ego_invading_lane) for fr in frames], "ego_invading_lane"),
        actor_ptr=_ptr([len(g) for g in people]),
        actor_id=obj(a.actor_id for a in flat), kind=obj(a.kind.value for a in flat), name=obj(a.name for a in flat),
        position_m=_floats([a.position_m for a in flat], 3), heading_rad=_floats([a.heading_rad for a in flat], 1),
        velocity_mps=_floats([a.velocity_mps for a in flat], 3), size_m=_floats([a.size_m for a in flat], 3),
        acceleration_mps2=_floats([a.acceleration_mps2 or _NAN3 for a in flat], 3),
        pitch_rad=_floats([a.pitch_rad for a in flat], 1), roll_rad=_floats([a.roll_rad for a in flat], 1),
        angular_velocity_radps=_floats([a.angular_velocity_radps or _NAN3 for a in flat], 3),
        lane_index=_ints([_code(a.lane_index) for a in flat], "Actor.lane_index"),
        lane_id=_ints([_code(a.lane_id) for a in flat], "Actor.lane_id"),
        road_id=_ints([_code(a.road_id) for a in flat], "Actor.road_id"),
        signals=np.asarray([(_SIG[a.signals.left_blinker], _SIG[a.signals.right_blinker], _SIG[a.signals.brake])
                            for a in flat], dtype=np.int8).reshape(-1, 3),  # fmt: skip
        light_ptr=_ptr([len(fr.lights) for fr in frames]), light_id=obj(t.light_id for t in lights),
        light_name=obj(t.name for t in lights), light_state=obj(t.state.value for t in lights),
        light_position_m=_floats([t.position_m for t in lights], 3), light_heading_rad=_floats([t.heading_rad for t in lights], 1),
        sign_ptr=_ptr([len(fr.signs) for fr in frames]), sign_id=obj(s.sign_id for s in signs),
        sign_name=obj(s.name for s in signs), sign_kind=obj(s.kind.value for s in signs),
        sign_position_m=_floats([s.position_m for s in signs], 3), sign_heading_rad=_floats([s.heading_rad for s in signs], 1),
        sign_value=_floats([np.nan if s.value is None else s.value for s in signs], 1),
        has_layout=np.asarray([lay is not None for lay in layouts], dtype=bool).reshape(-1),
        ego_lane_index=_ints([_code(None if lay is None else lay.ego_lane_index) for lay in layouts], "ego_lane_index"),
        lane_ptr=_ptr([0 if lay is None else len(lay.lanes) for lay in layouts]),
        waypoint_ptr=_ptr([1 + len(lane.ahead) + len(lane.behind) for lane in lanes]),
        wp_role=np.asarray([r for r, _ in points], dtype=np.int8).reshape(-1),
        wp_position_m=_floats([w.position_m for _, w in points], 3), wp_width_m=_floats([w.width_m for _, w in points], 1),
        wp_lane_id=_ints([_code(w.lane_id) for _, w in points], "Waypoint.lane_id"),
        wp_road_id=_ints([_code(w.road_id) for _, w in points], "Waypoint.road_id"),
        wp_lane_type=obj(w.lane_type for _, w in points), wp_left_marking=obj(w.left_marking.value for _, w in points),
        wp_right_marking=obj(w.right_marking.value for _, w in points), wp_lane_change=obj(w.lane_change for _, w in points),
        wp_is_junction=np.asarray([w.is_junction for _, w in points], dtype=bool).reshape(-1),
    )  # fmt: skip


#: Offsets fields of :class:`FrameColumns` (``ptr[-1]``: the rows they count).
_PTRS = frozenset({"actor_ptr", "light_ptr", "sign_ptr", "lane_ptr", "waypoint_ptr"})
#: The array fields of :class:`FrameColumns` (every slot but ``string_codes``).
ARRAY_FIELDS: tuple[str, ...] = tuple(name for name in FrameColumns.__slots__ if name != "string_codes")
#: Its string fields (object arrays).
STRING_FIELDS: tuple[str, ...] = ("actor_id", "kind", "name", "light_id", "light_name", "light_state", "sign_id",
                                  "sign_name", "sign_kind", "wp_lane_type", "wp_left_marking", "wp_right_marking",
                                  "wp_lane_change")  # fmt: skip


#: Its fields with one value per frame (the others follow an offsets field, see ``frame_range``).
_PER_FRAME = frozenset({"frame_index", "timestamp_s", "orig_lane", "invading_lane", "has_layout", "ego_lane_index"})


def _row_group(name: str) -> str:
    if name in _PER_FRAME:
        return "frame"
    return next((group for group in ("light", "sign", "wp") if name.startswith(group + "_")), "actor")


#: Non-offset field -> the rows it follows: ``frame``, ``actor``, ``light``, ``sign`` or ``wp`` (waypoints).
_ROW_GROUPS: dict[str, str] = {name: _row_group(name) for name in ARRAY_FIELDS if name not in _PTRS}


def concat_columns(parts: Sequence[FrameColumns]) -> FrameColumns:
    """The frames of several :class:`FrameColumns` one after the other (offsets rebased).

    Frame numbers may repeat across parts (each clip counts its own): the result is an
    extraction input for frame-independent rules, split again by frame counts, not a clip.
    """
    if len(parts) == 1:
        return parts[0]
    values = {name: concat_field(parts, name) for name in ARRAY_FIELDS}
    coded = {}
    for name in STRING_FIELDS:  # kept codes survive when every part has them
        kept = [p.coded(name) for p in parts]
        if all(k is not None for k in kept):
            coded[name] = concat_string_codes(cast(list[StringCodes], kept), values[name])
    return FrameColumns(**values, string_codes=coded or None)


def concat_field(parts: Sequence[FrameColumns], name: str) -> np.ndarray:
    """One field of :func:`concat_columns` (``parts`` not empty): offsets rebased, other arrays joined."""
    arrays = [getattr(p, name) for p in parts]
    if name not in _PTRS:
        return np.concatenate(arrays)
    shift = np.cumsum([0, *(int(a[-1]) for a in arrays[:-1])])
    return np.concatenate([arrays[0][:1]] + [a[1:] + s for a, s in zip(arrays, shift, strict=True)])


def frame_range(columns: FrameColumns, start: int, stop: int) -> FrameColumns:
    """Frames ``start`` to ``stop - 1`` of ``columns`` as views of its arrays (offsets rebased).

    E.g. one clip of a :func:`concat_columns` concatenation, without copying its rows: only the
    five offset arrays are new. Kept string codes are kept (on the whole vocabulary).
    """
    def rows(ptr: np.ndarray, a: int, b: int) -> slice:
        return slice(int(ptr[a]), int(ptr[b]))

    lanes = rows(columns.lane_ptr, start, stop)
    picked = {"frame": slice(start, stop), "actor": rows(columns.actor_ptr, start, stop),
              "light": rows(columns.light_ptr, start, stop), "sign": rows(columns.sign_ptr, start, stop),
              "wp": rows(columns.waypoint_ptr, lanes.start, lanes.stop)}  # fmt: skip
    values: dict[str, Any] = {name: getattr(columns, name)[picked[group]] for name, group in _ROW_GROUPS.items()}
    coded: dict[str, StringCodes] = {}
    for name in STRING_FIELDS if columns.string_codes else ():
        kept = columns.coded(name)
        if kept is not None:
            coded[name] = StringCodes(values[name], kept.codes[picked[_ROW_GROUPS[name]]], kept.vocabulary)
    for name in ("actor_ptr", "light_ptr", "sign_ptr", "lane_ptr"):
        ptr = getattr(columns, name)
        values[name] = ptr[start : stop + 1] - ptr[start]
    values["waypoint_ptr"] = columns.waypoint_ptr[lanes.start : lanes.stop + 1] - columns.waypoint_ptr[lanes.start]
    return FrameColumns(**values, string_codes=coded or None)


def _no_join() -> None:
    return None


@dataclass(frozen=True, slots=True, eq=False)
class JoinedColumns:
    """Several clips' columns one after the other (:func:`concat_columns` of them, in order).

    A reader that checks and extracts a group of clips at once builds this concatenation anyway;
    the clips' records share it, so that the raw-frames tables of a part holding exactly those
    clips are built from it instead of from a second concatenation (``store.raw``).

    Attributes:
        columns: The concatenation.
        clip_ids: The clips, in order.
        frames_per_clip: Each clip's frame count (``columns.num_frames`` is their sum).
    """

    columns: FrameColumns
    clip_ids: tuple[str, ...]
    frames_per_clip: tuple[int, ...]

    def __reduce__(self) -> tuple[Any, tuple[()]]:
        # A join does not cross processes (a worker's results): pickled with each clip's views of
        # it, it would be sent twice. The receiving side gets None, and builds its tables clip by clip.
        return _no_join, ()

    def __post_init__(self) -> None:
        if len(self.clip_ids) != len(self.frames_per_clip) or sum(self.frames_per_clip) != self.columns.num_frames:
            raise ValidationError(
                f"JoinedColumns: {len(self.clip_ids)} clips with {sum(self.frames_per_clip)} frames in all, "
                f"columns of {self.columns.num_frames} frames"
            )


@dataclass(frozen=True, slots=True, eq=False)
class ColumnarClip:
    """A clip whose frames are :class:`FrameColumns` (what :class:`~roadscene2vec.types.Clip`
    holds, without image paths).

    Attributes:
        clip_id: Folder name, ``<integer>`` or ``<integer>_<suffix>``.
        columns: The frames.
        frame_period_s: Time between consecutive source frames [s].
        labels: Risk and collision labels.
        metadata: JSON-compatible metadata.
        ignored: The clip is flagged to be left out.
    """

    clip_id: str
    columns: FrameColumns
    frame_period_s: float
    labels: Any
    metadata: Any
    ignored: bool

    @property
    def sequence_number(self) -> int:
        """The integer before the first ``_`` of the folder name."""
        return int(self.clip_id.split("_", 1)[0])

    @property
    def action(self) -> str:
        """The folder-name suffix, ``""`` for a bare integer."""
        return self.clip_id.split("_", 1)[1] if "_" in self.clip_id else ""

    @property
    def num_frames(self) -> int:
        """Number of frames."""
        return self.columns.num_frames

    def to_clip(self) -> Any:
        """The :class:`~roadscene2vec.types.Clip` view (frames built from the columns)."""
        from roadscene2vec.types.clip import Clip

        return Clip(self.clip_id, self.columns.to_frames(), self.frame_period_s, self.labels,
                    self.metadata, self.ignored)  # fmt: skip

    @staticmethod
    def from_clip(clip: Any) -> ColumnarClip:
        """The columnar form of a :class:`~roadscene2vec.types.Clip`."""
        return ColumnarClip(clip.clip_id, FrameColumns.from_frames(clip.frames), clip.frame_period_s,
                            clip.labels, dict(clip.metadata), clip.ignored)  # fmt: skip
