"""CARLA waypoints -> the lane layout of the ego's road (the original recorder's bookkeeping).

From the ego's waypoint the recorder walks left with ``get_left_lane()`` and right with
``get_right_lane()`` while the neighbour is a driving lane of the same direction (the sign of
the OpenDRIVE ``lane_id`` flips across the centre line). Lanes are ordered left to right, so
index 0 is the leftmost lane of the ego's direction and the ego's index is the number of lanes
to its left. Each lane keeps its waypoint level with the ego plus those 100 m ahead and behind
(``next(100)``/``previous(100)``, a list because roads branch), as the original wrote them.

Other actors get the index of the lane whose ``(road_id, lane_id)`` matches their nearest
waypoint. The original compared only against the three waypoints it stored, so an actor 40 m
ahead on the next road segment got no lane and was dropped; here each lane is also sampled every
10 m up to 100 m ahead and behind for the match (not stored), and actors with no match are kept
with ``lane_index = None``.

Nothing here imports ``carla``: the functions read the attributes of waypoint objects.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from roadscene2vec.sources.original.coords import carla_to_world
from roadscene2vec.types import Lane, LaneLayout, LaneMarking, Waypoint
from roadscene2vec.types.scene import LOOKAHEAD_M

#: Spacing of the extra samples used to match actors to lanes [m].
MATCH_STEP_M = 10.0

# carla.LaneMarkingType values -> names (used when an object has no ``name``).
_MARKING_BY_VALUE = {0: "other", 1: "broken", 2: "solid", 3: "solidsolid", 4: "solidbroken",
                     5: "brokensolid", 6: "brokenbroken", 10: "none"}  # fmt: skip
_LANE_TYPE_BY_VALUE = {2: "Driving", 8: "Shoulder", 16: "Biking", 32: "Sidewalk", 64: "Border",
                       128: "Restricted", 256: "Parking", 512: "Bidirectional", 1024: "Median"}  # fmt: skip
_LANE_CHANGE_BY_VALUE = {0: "NONE", 1: "Right", 2: "Left", 3: "Both"}


def enum_name(value: Any, by_value: dict[int, str]) -> str:
    """Name of a CARLA enum value (``.name`` when the object has one, else looked up by value)."""
    name = getattr(value, "name", None)
    if isinstance(name, str):
        return name
    if isinstance(value, str):
        return value
    return by_value.get(int(value), str(value))


def marking(lane_marking: Any) -> LaneMarking:
    """``carla.LaneMarking`` (or its ``type``) -> :class:`LaneMarking`; unknown kinds are OTHER."""
    kind = getattr(lane_marking, "type", lane_marking)
    name = enum_name(kind, _MARKING_BY_VALUE).lower()
    try:
        return LaneMarking(name)
    except ValueError:  # BottsDots, Grass, Curb
        return LaneMarking.OTHER


def lane_type(waypoint: Any) -> str:
    """Lane type name of a waypoint (``"Driving"``, ``"Shoulder"``, ...)."""
    return enum_name(waypoint.lane_type, _LANE_TYPE_BY_VALUE)


def convert_waypoint(waypoint: Any) -> Waypoint:
    """``carla.Waypoint`` -> :class:`Waypoint` (world frame)."""
    loc = waypoint.transform.location
    return Waypoint(
        position_m=carla_to_world((loc.x, loc.y, loc.z)),
        lane_id=int(waypoint.lane_id),
        road_id=int(waypoint.road_id),
        width_m=float(waypoint.lane_width),
        lane_type=lane_type(waypoint),
        left_marking=marking(waypoint.left_lane_marking),
        right_marking=marking(waypoint.right_lane_marking),
        lane_change=enum_name(waypoint.lane_change, _LANE_CHANGE_BY_VALUE),
        is_junction=bool(waypoint.is_junction),
    )


def same_direction_driving(candidate: Any, reference: Any) -> bool:
    return (
        candidate is not None
        and lane_type(candidate) == "Driving"
        and (int(candidate.lane_id) > 0) == (int(reference.lane_id) > 0)
    )


def _walk(start: Any, step: str, limit: int = 16) -> list[Any]:
    out, current = [], start
    for _ in range(limit):
        neighbour = getattr(current, step)()
        if not same_direction_driving(neighbour, start):
            break
        out.append(neighbour)
        current = neighbour
    return out


def ego_lanes(ego_waypoint: Any) -> list[Any]:
    """Waypoints of the lanes of the ego's direction, left to right, level with the ego."""
    left = _walk(ego_waypoint, "get_left_lane")
    right = _walk(ego_waypoint, "get_right_lane")
    return [*reversed(left), ego_waypoint, *right]


def _flat(groups: Iterable[Iterable[Any]]) -> list[Any]:
    return [item for group in groups for item in group]


def lane_layout(ego_waypoint: Any) -> tuple[LaneLayout, dict[tuple[int, int], int]]:
    """The ego's lane layout and a ``(road_id, lane_id) -> lane index`` lookup for matching.

    Returns:
        The layout (``ego_lane_index`` = number of lanes left of the ego) and the lookup.
    """
    lanes_wp = ego_lanes(ego_waypoint)
    lanes, lookup = [], {}
    for index, wp in enumerate(lanes_wp):
        ahead = list(wp.next(LOOKAHEAD_M))
        behind = list(wp.previous(LOOKAHEAD_M))
        lanes.append(
            Lane(
                index=index,
                current=convert_waypoint(wp),
                ahead=tuple(convert_waypoint(w) for w in ahead),
                behind=tuple(convert_waypoint(w) for w in behind),
            )
        )
        steps = [MATCH_STEP_M * k for k in range(1, int(LOOKAHEAD_M / MATCH_STEP_M))]
        samples = [
            wp,
            *ahead,
            *behind,
            *_flat(wp.next(d) for d in steps),
            *_flat(wp.previous(d) for d in steps),
        ]
        for sample in samples:
            lookup.setdefault((int(sample.road_id), int(sample.lane_id)), index)
    ego_index = lanes_wp.index(ego_waypoint)
    return LaneLayout(lanes=tuple(lanes), ego_lane_index=ego_index), lookup
