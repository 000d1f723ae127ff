"""The frame's ``lane`` entry in its three recorded forms, to and from :class:`LaneLayout`.

**Newer form** (roadscene2vec recorder, one ``<first>-<last>.json`` per clip)::

    {"lanes": [{"curr": [wp], "next": [wp, ...], "prev": [wp, ...]}, ...], "ego_lane_idx": 1}

``lanes`` lists the same-direction lanes left to right (far left first); ``ego_lane_idx`` is the
ego's position in that list. ``next``/``prev`` hold the waypoints 100 m ahead/behind. A waypoint
``wp`` has ``location_x/y/z`` (float m, CARLA frame), ``lane_id``, ``road_id`` (OpenDRIVE ids),
``lane_type`` (``"Driving"``...), ``lane_width`` (float m), ``left_lane_marking_type`` /
``right_lane_marking_type`` (``"Broken"``, ``"Solid"``...), ``lane_change`` (``"NONE"``,
``"Left"``, ``"Right"``, ``"Both"``) and ``is_junction``. Mapped one to one onto :class:`Lane`
(``curr[0]`` -> ``current``, ``next`` -> ``ahead``, ``prev`` -> ``behind``).

**Oldest form** (sg-risk-assessment's scenario-runner ``SceneGraphExtractor``, CARLA 0.9.6,
frames split over per-50-frame ``*.txt`` files)::

    {"Current": 2, "LaneWidth": 3.5, "Left": 1, "Right": 2}

Found by reading that repository's ``srunner/scenariomanager/sgextractor.py``: the recorder
projects the ego onto the road and stores, for **the ego's lane only**, ``Current`` = its
``carla.LaneType`` (``2`` = ``Driving``; the enums were serialised as their integer values),
``LaneWidth`` = its width [m], and ``Left``/``Right`` = the ``carla.LaneMarkingType`` of its
left/right border (``0`` Other, ``1`` Broken, ``2`` Solid, ``3`` SolidSolid, ``4`` SolidBroken,
``5`` BrokenSolid, ``6`` BrokenBroken, ``7`` BottsDots, ``8`` Grass, ``9`` Curb, ``10`` NONE).
Neighbouring lanes, waypoint positions and lane indices were not recorded. This maps onto a
one-lane :class:`LaneLayout` (the ego's lane, ``index 0``, ``ego_lane_index 0``: indices count
*known* lanes only) whose waypoint sits at the ego's position, with ``lane_change`` ``"unknown"``.

**Intermediate form** (sg-risk-assessment's CARLA 0.9.8 ``lane_change_recorder.py``, per-2-frame
``*.txt`` files, e.g. the DeepTL sample data)::

    {"left_lanes": [lane, ...], "ego_lane": lane, "right_lanes": [lane, ...], "road_id": 36}

with ``lane`` = ``{lane_id, lane_type, lane_width, left/right_lane_color,
left/right_lane_marking_type, lane_change, is_junction}`` (integer enums; ``lane_change`` ``0``
NONE, ``1`` Right, ``2`` Left, ``3`` Both). ``left_lanes`` starts at the ego's immediate left
neighbour. That recorder appends a neighbour *before* checking for a shoulder, sidewalk or
opposite-direction lane, so the outermost entries may be such lanes; they are kept as recorded
(their ``lane_type``/``lane_id`` tell). No positions were recorded: each lane's waypoint is
placed level with the ego, offset sideways by the recorded widths (the ego taken to be at its
lane's centre), which is an approximation.
"""

from __future__ import annotations

import math
from typing import Any

from roadscene2vec.errors import ValidationError
from roadscene2vec.sources.original import _fields as f
from roadscene2vec.sources.original._fields import Where
from roadscene2vec.sources.original.coords import carla_to_world, world_to_carla
from roadscene2vec.types import Actor, Lane, LaneLayout, LaneMarking, Waypoint

_MARKING_NAMES: dict[LaneMarking, str] = {
    LaneMarking.SOLID: "Solid",
    LaneMarking.BROKEN: "Broken",
    LaneMarking.SOLID_SOLID: "SolidSolid",
    LaneMarking.SOLID_BROKEN: "SolidBroken",
    LaneMarking.BROKEN_SOLID: "BrokenSolid",
    LaneMarking.BROKEN_BROKEN: "BrokenBroken",
    LaneMarking.NONE: "NONE",
    LaneMarking.OTHER: "Other",
}
_MARKING_BY_NAME = {name.lower(): marking for marking, name in _MARKING_NAMES.items()}
_MARKING_BY_INT = {
    0: LaneMarking.OTHER, 1: LaneMarking.BROKEN, 2: LaneMarking.SOLID, 3: LaneMarking.SOLID_SOLID,
    4: LaneMarking.SOLID_BROKEN, 5: LaneMarking.BROKEN_SOLID, 6: LaneMarking.BROKEN_BROKEN,
    7: LaneMarking.OTHER, 8: LaneMarking.OTHER, 9: LaneMarking.OTHER, 10: LaneMarking.NONE,
}  # fmt: skip
_LANE_TYPE_BY_INT = {
    1: "NONE", 2: "Driving", 4: "Stop", 8: "Shoulder", 16: "Biking", 32: "Sidewalk", 64: "Border",
    128: "Restricted", 256: "Parking", 512: "Bidirectional", 1024: "Median", 2048: "Special1",
    4096: "Special2", 8192: "Special3", 16384: "RoadWorks", 32768: "Tram", 65536: "Rail",
    131072: "Entry", 262144: "Exit", 524288: "OffRamp", 1048576: "OnRamp",
}  # fmt: skip
_LANE_CHANGE_BY_INT = {0: "NONE", 1: "Right", 2: "Left", 3: "Both"}

_WAYPOINT_KEYS = (
    "location_x", "location_y", "location_z", "lane_id", "road_id", "lane_type", "lane_width",
    "right_lane_marking_type", "left_lane_marking_type", "lane_change", "is_junction",
)  # fmt: skip


def _marking(where: Where, value: Any) -> LaneMarking:
    if isinstance(value, str):
        # Names CARLA may add later (and BottsDots, Grass, Curb) are "other" markings.
        return _MARKING_BY_NAME.get(value.lower(), LaneMarking.OTHER)
    code = f.integer(where, value)
    if code not in _MARKING_BY_INT:
        raise where.error(f"expected a carla.LaneMarkingType name or code 0..10, found {value!r}")
    return _MARKING_BY_INT[code]


def _enum_name(where: Where, value: Any, table: dict[int, str]) -> str:
    if isinstance(value, str):
        return value
    code = f.integer(where, value)
    return table.get(code, f"code {code}")


def _waypoint(where: Where, record: Any) -> Waypoint:
    record = f.obj(where, record)
    values = {key: f.field(where, record, key) for key in _WAYPOINT_KEYS}
    x, y, z = (f.number(*values[k]) for k in ("location_x", "location_y", "location_z"))
    try:
        return Waypoint(
            position_m=carla_to_world((x, y, z)),
            lane_id=f.optional_integer(*values["lane_id"]),
            road_id=f.optional_integer(*values["road_id"]),
            width_m=f.number(*values["lane_width"]),
            lane_type=_enum_name(*values["lane_type"], _LANE_TYPE_BY_INT),
            left_marking=_marking(*values["left_lane_marking_type"]),
            right_marking=_marking(*values["right_lane_marking_type"]),
            lane_change=_enum_name(*values["lane_change"], _LANE_CHANGE_BY_INT),
            is_junction=f.boolean(*values["is_junction"]),
        )
    except ValidationError as exc:
        raise where.error(str(exc)) from exc


def _waypoints(where: Where, value: Any) -> tuple[Waypoint, ...]:
    return tuple(_waypoint(where.child(i), item) for i, item in enumerate(f.array(where, value)))


def _newer(where: Where, record: Any) -> LaneLayout:
    lanes = []
    entries_where, entries = f.field(where, record, "lanes")
    for index, entry in enumerate(f.array(entries_where, entries)):
        lane_where = entries_where.child(index)
        entry = f.obj(lane_where, entry)
        curr_where, curr = f.field(lane_where, entry, "curr")
        current = _waypoints(curr_where, curr)
        if len(current) != 1:
            raise curr_where.error(f"expected a list of exactly 1 waypoint, found {len(current)}")
        ahead = _waypoints(*f.field(lane_where, entry, "next"))
        behind = _waypoints(*f.field(lane_where, entry, "prev"))
        lanes.append(Lane(index=index, current=current[0], ahead=ahead, behind=behind))
    ego_where, ego_index = f.field(where, record, "ego_lane_idx")
    try:
        return LaneLayout(tuple(lanes), f.optional_integer(ego_where, ego_index))
    except ValidationError as exc:
        raise ego_where.error(str(exc)) from exc


def _oldest(where: Where, record: Any, ego: Actor) -> LaneLayout:
    width = f.number(*f.field(where, record, "LaneWidth"))
    current_where, current = f.field(where, record, "Current")
    try:
        waypoint = Waypoint(
            position_m=ego.position_m,
            lane_id=ego.lane_id,
            road_id=ego.road_id,
            width_m=width,
            lane_type=_enum_name(current_where, current, _LANE_TYPE_BY_INT),
            left_marking=_marking(*f.field(where, record, "Left")),
            right_marking=_marking(*f.field(where, record, "Right")),
            lane_change="unknown",
        )
    except ValidationError as exc:
        raise where.child("LaneWidth").error(str(exc)) from exc
    return LaneLayout((Lane(index=0, current=waypoint),), 0)


def _intermediate_lane(
    where: Where, record: Any, road_id: int | None, position: tuple[float, ...]
) -> Waypoint:
    record = f.obj(where, record)
    try:
        return Waypoint(
            position_m=position,
            lane_id=f.optional_integer(*f.field(where, record, "lane_id")),
            road_id=road_id,
            width_m=f.number(*f.field(where, record, "lane_width")),
            lane_type=_enum_name(*f.field(where, record, "lane_type"), _LANE_TYPE_BY_INT),
            left_marking=_marking(*f.field(where, record, "left_lane_marking_type")),
            right_marking=_marking(*f.field(where, record, "right_lane_marking_type")),
            lane_change=_enum_name(*f.field(where, record, "lane_change"), _LANE_CHANGE_BY_INT),
            is_junction=f.boolean(*f.field(where, record, "is_junction")),
        )
    except ValidationError as exc:
        raise where.child("lane_width").error(str(exc)) from exc


def _intermediate(where: Where, record: Any, ego: Actor) -> LaneLayout:
    road_id = f.optional_integer(*f.field(where, record, "road_id"))
    ego_where, ego_lane = f.field(where, record, "ego_lane")
    left_where, left = f.field(where, record, "left_lanes")
    right_where, right = f.field(where, record, "right_lanes")
    left_items, right_items = f.array(left_where, left), f.array(right_where, right)
    x, y, z = ego.position_m
    normal = (-math.sin(ego.heading_rad), math.cos(ego.heading_rad))  # to the ego's left

    def at(offset_m: float) -> tuple[float, float, float]:
        return (x + offset_m * normal[0], y + offset_m * normal[1], z)

    centre = _intermediate_lane(ego_where, ego_lane, road_id, ego.position_m)
    sides: dict[int, Waypoint] = {0: centre}
    for sign, items, side_where in ((1, left_items, left_where), (-1, right_items, right_where)):
        offset, previous_width = 0.0, centre.width_m
        for i, item in enumerate(items):
            width = f.number(*f.field(side_where.child(i), f.obj(side_where.child(i), item), "lane_width"))
            offset += (previous_width + width) / 2.0
            previous_width = width
            sides[sign * (i + 1)] = _intermediate_lane(side_where.child(i), item, road_id, at(sign * offset))
    ordered = [sides[k] for k in sorted(sides, reverse=True)]  # far left first
    lanes = tuple(Lane(index=i, current=wp) for i, wp in enumerate(ordered))
    return LaneLayout(lanes, len(left_items))


def decode_lanes(where: Where, value: Any, ego: Actor) -> LaneLayout | None:
    """Decode a frame's ``lane`` entry (any of the three forms; JSON null -> ``None``).

    Args:
        where: Location of the entry.
        value: The decoded entry.
        ego: The frame's ego (its position places the waypoints of the two older forms).

    Raises:
        SourceFormatError: The entry matches none of the forms or has mistyped values.
    """
    if value is None:
        return None
    record = f.obj(where, value)
    if "lanes" in record:
        return _newer(where, record)
    if "Current" in record:
        return _oldest(where, record, ego)
    if "ego_lane" in record:
        return _intermediate(where, record, ego)
    raise where.error(
        "expected a lane record with 'lanes' and 'ego_lane_idx' (newer recorder), 'Current', "
        "'LaneWidth', 'Left', 'Right' (oldest) or 'left_lanes', 'ego_lane', 'right_lanes' "
        f"(intermediate), found keys {sorted(record)}"
    )


def _encode_waypoint(wp: Waypoint) -> dict[str, Any]:
    x, y, z = world_to_carla(wp.position_m)
    return {
        "location_x": x,
        "location_y": y,
        "location_z": z,
        "lane_id": wp.lane_id,
        "road_id": wp.road_id,
        "lane_type": wp.lane_type,
        "lane_width": wp.width_m,
        "right_lane_marking_type": _MARKING_NAMES[wp.right_marking],
        "left_lane_marking_type": _MARKING_NAMES[wp.left_marking],
        "lane_change": wp.lane_change,
        "is_junction": wp.is_junction,
    }


def encode_lanes(layout: LaneLayout | None) -> dict[str, Any] | None:
    """Encode a lane layout in the newer form (``None`` -> JSON null)."""
    if layout is None:
        return None
    return {
        "lanes": [
            {
                "curr": [_encode_waypoint(lane.current)],
                "next": [_encode_waypoint(wp) for wp in lane.ahead],
                "prev": [_encode_waypoint(wp) for wp in lane.behind],
            }
            for lane in layout.lanes
        ],
        "ego_lane_idx": layout.ego_lane_index,
    }
