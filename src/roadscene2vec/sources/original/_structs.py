"""msgspec types of a clip file (the newer frame schema, our ``rs2v`` records included; internal).

Decoding into these checks JSON types in C as it parses (numbers are not booleans, strings are
strings, vectors have three numbers, every required key is there). Keys the fast path does not
know are skipped, as the object reader skips them. Anything these types refuse, including the
two older ``lane`` forms, is handed to the object reader (:mod:`.frame_json`), which either reads
it or raises the precise error.
"""

from __future__ import annotations

import msgspec
from msgspec import UNSET, Struct, UnsetType

Vec3 = tuple[float, float, float]


class Flags(Struct):
    """``rs2v.signals``: unknown (null/missing), on or off."""

    left_blinker: bool | None = None
    right_blinker: bool | None = None
    brake: bool | None = None


class ExactActor(Struct):
    """``rs2v`` object of a road user (exact state, world frame, SI)."""

    actor_id: str
    kind: str
    position_m: Vec3
    heading_rad: float
    velocity_mps: Vec3
    size_m: Vec3
    pitch_rad: float
    roll_rad: float
    signals: Flags
    name: str
    acceleration_mps2: Vec3 | None = None
    angular_velocity_radps: Vec3 | None = None
    lane_index: int | None = None
    lane_id: int | None = None
    road_id: int | None = None
    index: int | None = None


class ExactLight(Struct):
    """``rs2v`` object of a traffic light."""

    position_m: Vec3
    state: str
    heading_rad: float
    name: str


class ExactSign(Struct):
    """``rs2v`` object of a sign."""

    position_m: Vec3
    kind: str
    heading_rad: float
    name: str
    value: float | None = None


class _Record(Struct):
    """Keys of the recorder that every record has. ``velocity_abs`` is required here so that
    counting its key in the file detects repeated ids (JSON decoders keep the last one)."""

    velocity_abs: float
    location: Vec3 | UnsetType = UNSET
    rotation: Vec3 | UnsetType = UNSET


class ActorRecord(_Record):
    """A road-user record (``ego``, ``actors``, ``pedestrians``)."""

    rs2v: ExactActor | UnsetType = UNSET
    name: str | UnsetType = UNSET
    velocity: Vec3 | UnsetType = UNSET
    ang_velocity: Vec3 | None = None
    lane_idx: int | None = None
    lane_id: int | None = None
    road_id: int | None = None
    orig_lane_idx: int | None = None
    invading_lane: int | None = None


class LightRecord(_Record):
    """A traffic-light record."""

    rs2v: ExactLight | UnsetType = UNSET
    name: str | UnsetType = UNSET


class SignRecord(_Record):
    """A sign record."""

    rs2v: ExactSign | UnsetType = UNSET
    name: str | UnsetType = UNSET


class WaypointRecord(Struct):
    """A lane waypoint (CARLA frame; enums as names or integer codes)."""

    location_x: float
    location_y: float
    location_z: float
    lane_id: int | None
    road_id: int | None
    lane_type: str | int
    lane_width: float
    right_lane_marking_type: str | int
    left_lane_marking_type: str | int
    lane_change: str | int
    is_junction: bool


class LaneRecord(Struct):
    """One lane entry: ``curr`` (one waypoint), ``next``, ``prev``."""

    curr: list[WaypointRecord]
    next: list[WaypointRecord]
    prev: list[WaypointRecord]


class LaneLayoutRecord(Struct):
    """The newer ``lane`` entry."""

    lanes: list[LaneRecord]
    ego_lane_idx: int | None


class FrameRecord(Struct):
    """One frame dictionary (all six keys required)."""

    ego: ActorRecord
    actors: dict[str, ActorRecord]
    pedestrians: dict[str, ActorRecord]
    trafficlights: dict[str, LightRecord]
    signs: dict[str, SignRecord]
    lane: LaneLayoutRecord | None


#: Decoder of one frame file: frame number (string) -> frame.
CLIP_DECODER = msgspec.json.Decoder(dict[str, FrameRecord])
#: Bytes of the key that every record holds exactly once, with its colon: a string *value* equal
#: to the key (a vehicle named "velocity_abs") is then not counted. A file written with a space
#: before the colon counts too few and goes to the one-by-one reader, as any doubt does.
RECORD_KEY = b'"velocity_abs":'
#: Bytes of the key of a record's exact-values object (counted the same way).
EXACT_KEY = b'"rs2v":'
