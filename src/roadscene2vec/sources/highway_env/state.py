"""highway-env road and vehicles -> roadscene2vec frames, lane layouts and road maps.

Coordinates: highway-env draws its road in screen coordinates, ``x`` along the road and ``y``
pointing *down* the screen, which is to the *right* of traffic driving towards ``+x``; its
headings turn clockwise-positive in that frame. roadscene2vec's world frame is right-handed with
``y`` north, so the conversion is a mirror in ``y``::

    x_world = x_hw        y_world = -y_hw        heading_world = -heading_hw

A highway of the straight road network therefore runs east, its lane 0 lies at
``y_world = 0`` and lane ``k`` at ``y_world = -4 k`` (highway-env lanes are 4 m wide): lane
indices grow to the right of the driving direction, so highway-env's lane id is already
roadscene2vec's lane index (0 = leftmost).

Everything here works on the attributes of highway-env objects (duck typing); nothing imports
highway-env.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from roadscene2vec.types import Actor, ActorKind, Frame, Lane, LaneLayout, LaneMarking, Signals, Waypoint
from roadscene2vec.types.road import LaneShape, RoadMap
from roadscene2vec.types.scene import LOOKAHEAD_M

#: highway-env's ``LineType`` values (``highway_env.road.lane.LineType``).
LINE_NONE, LINE_STRIPED, LINE_CONTINUOUS, LINE_CONTINUOUS_LINE = 0, 1, 2, 3

#: Box heights [m] by kind (highway-env is 2-D and has none).
HEIGHT_M = {ActorKind.CAR: 1.5, ActorKind.TRUCK: 3.5}


#: After crossing into a new lane the ego is still "invading" it until its centre is this close
#: to the lane's centre line [m].
SETTLED_OFFSET_M = 0.5


def to_world_xy(x_hw: float, y_hw: float) -> tuple[float, float]:
    """highway-env position [m] -> world ``(x, y)`` [m] (mirror in ``y``)."""
    return float(x_hw), -float(y_hw)


def to_world_heading(heading_hw: float) -> float:
    """highway-env heading [rad, clockwise on screen] -> world heading [rad, CCW], in (-pi, pi]."""
    heading = -float(heading_hw)
    return math.atan2(math.sin(heading), math.cos(heading))


def boundary_marking(*line_types: int) -> LaneMarking:
    """Marking painted on a lane border from highway-env's line types of the lanes sharing it.

    A continuous line on either side wins over a striped one; no line on both sides is ``NONE``.
    """
    if any(t in (LINE_CONTINUOUS, LINE_CONTINUOUS_LINE) for t in line_types):
        return LaneMarking.SOLID
    if any(t == LINE_STRIPED for t in line_types):
        return LaneMarking.BROKEN
    return LaneMarking.NONE


def lane_markings(lanes: Sequence[Any]) -> list[tuple[LaneMarking, LaneMarking]]:
    """``(left, right)`` markings of side-by-side lanes ordered left to right (lane ids 0..n-1)."""
    out = []
    for k, lane in enumerate(lanes):
        left_types = [lane.line_types[0]] + ([lanes[k - 1].line_types[1]] if k > 0 else [])
        right_types = [lane.line_types[1]] + ([lanes[k + 1].line_types[0]] if k + 1 < len(lanes) else [])
        out.append((boundary_marking(*left_types), boundary_marking(*right_types)))
    return out


def _lane_change(k: int, count: int) -> str:
    left, right = k > 0, k + 1 < count
    return {(True, True): "Both", (True, False): "Left", (False, True): "Right"}.get((left, right), "NONE")


def lane_layout(lanes: Sequence[Any], ego_position_hw: np.ndarray, ego_lane: int) -> LaneLayout:
    """Lane layout level with the ego: one waypoint per lane, plus 100 m ahead and behind.

    Args:
        lanes: highway-env lanes of the ego's road, ordered by lane id (left to right).
        ego_position_hw: Ego position in highway-env coordinates [m].
        ego_lane: Ego lane id (= lane index).
    """
    marks = lane_markings(lanes)
    out = []
    for k, lane in enumerate(lanes):
        s, _ = lane.local_coordinates(np.asarray(ego_position_hw, dtype=float))

        def point(s_m: float, k: int = k, lane: Any = lane) -> Waypoint:
            x, y = to_world_xy(*lane.position(s_m, 0.0))
            return Waypoint(
                position_m=(x, y, 0.0),
                lane_id=k,
                road_id=0,
                width_m=float(lane.width_at(s_m)),
                lane_type="Driving",
                left_marking=marks[k][0],
                right_marking=marks[k][1],
                lane_change=_lane_change(k, len(lanes)),
            )

        ahead = (point(s + LOOKAHEAD_M),) if s + LOOKAHEAD_M <= lane.length else ()
        behind = (point(s - LOOKAHEAD_M),) if s - LOOKAHEAD_M >= 0.0 else ()
        out.append(Lane(index=k, current=point(s), ahead=ahead, behind=behind))
    return LaneLayout(lanes=tuple(out), ego_lane_index=int(ego_lane))


def road_map(lanes: Sequence[Any], x_range_m: tuple[float, float], *, step_m: float = 50.0) -> RoadMap:
    """Lane polygons of the straight highway between two world ``x`` values [m] (for renderers)."""
    marks = lane_markings(lanes)
    shapes = []
    for k, lane in enumerate(lanes):
        s0 = max(0.0, float(x_range_m[0]) - float(lane.start[0]))
        s1 = min(float(lane.length), float(x_range_m[1]) - float(lane.start[0]))
        s1 = max(s1, s0 + 1.0)
        samples = np.linspace(s0, s1, max(2, int(math.ceil((s1 - s0) / step_m)) + 1))
        line = np.array([to_world_xy(*lane.position(s, 0.0)) for s in samples])
        shapes.append(
            LaneShape(
                lane_id=f"lane{k}",
                centerline_m=line,
                width_m=float(lane.width),
                left_marking=marks[k][0],
                right_marking=marks[k][1],
            )
        )
    return RoadMap(lanes=tuple(shapes))


def yaw_rate_hw(vehicle: Any) -> float:
    """Yaw rate [rad/s] of highway-env's kinematic bicycle model, in its (clockwise) frame."""
    steering = float(vehicle.action.get("steering", 0.0))
    beta = math.atan(0.5 * math.tan(steering))
    return float(vehicle.speed) * math.sin(beta) / (float(vehicle.LENGTH) / 2.0)


def signals(vehicle: Any, brake_threshold_mps2: float) -> Signals:
    """Blinkers and brake lamps *derived* from a vehicle's intent (highway-env has no lights).

    A blinker is on while the vehicle's target lane differs from its current lane (towards the
    target); the brake lamps are on while the commanded acceleration is below
    ``-brake_threshold_mps2``.
    """
    lane = getattr(vehicle, "lane_index", None)
    target = getattr(vehicle, "target_lane_index", None)
    left = right = False
    if lane is not None and target is not None and int(target[2]) != int(lane[2]):
        left, right = int(target[2]) < int(lane[2]), int(target[2]) > int(lane[2])
    brake = float(vehicle.action.get("acceleration", 0.0)) < -brake_threshold_mps2
    return Signals(left_blinker=left, right_blinker=right, brake=bool(brake))


def vehicle_to_actor(
    vehicle: Any, actor_id: str, kind: ActorKind, *, brake_threshold_mps2: float = 1.0
) -> Actor:
    """Convert one highway-env vehicle to an :class:`Actor` (world frame, see module docstring).

    Velocity is ``speed`` along the heading (highway-env ignores slip for it); acceleration is the
    commanded longitudinal acceleration plus the centripetal term ``speed * yaw_rate``.
    """
    x, y = to_world_xy(*vehicle.position)
    heading = to_world_heading(vehicle.heading)
    speed = float(vehicle.speed)
    c, s = math.cos(heading), math.sin(heading)
    a_long = float(vehicle.action.get("acceleration", 0.0))
    yaw_rate = -yaw_rate_hw(vehicle)  # mirrored frame: clockwise-positive -> CCW-positive
    a_lat = speed * yaw_rate
    lane = getattr(vehicle, "lane_index", None)
    return Actor(
        actor_id=actor_id,
        kind=kind,
        position_m=(x, y, 0.0),
        heading_rad=heading,
        velocity_mps=(speed * c, speed * s, 0.0),
        size_m=(float(vehicle.LENGTH), float(vehicle.WIDTH), HEIGHT_M.get(kind, 1.5)),
        acceleration_mps2=(a_long * c - a_lat * s, a_long * s + a_lat * c, 0.0),
        angular_velocity_radps=(0.0, 0.0, yaw_rate),
        lane_index=None if lane is None else int(lane[2]),
        lane_id=None if lane is None else int(lane[2]),
        road_id=None if lane is None else 0,
        signals=signals(vehicle, brake_threshold_mps2),
        name="Truck" if kind is ActorKind.TRUCK else "Car",
    )


def nearby(vehicles: Iterable[Any], ego: Any, range_m: float) -> list[Any]:
    """The vehicles other than ``ego`` whose centre lies within ``range_m`` of the ego's [m]."""
    centre = np.asarray(ego.position, dtype=float)
    return [
        v
        for v in vehicles
        if v is not ego and float(np.linalg.norm(np.asarray(v.position, dtype=float) - centre)) <= range_m
    ]


def road_lanes(road: Any, ego: Any) -> list[Any]:
    """The lanes of the ego's road segment ordered by lane id (left to right)."""
    start, end, _ = ego.lane_index
    return list(road.network.graph[start][end])


def frame_from_road(
    road: Any,
    ego: Any,
    actor_ids: dict[int, str],
    kinds: dict[int, ActorKind],
    *,
    frame_index: int,
    timestamp_s: float,
    range_m: float,
    orig_lane_index: int | None,
    brake_threshold_mps2: float = 1.0,
) -> Frame:
    """Snapshot of a highway-env road as a :class:`Frame`.

    Args:
        road: highway-env ``Road``.
        ego: The ego vehicle (one of ``road.vehicles``).
        actor_ids: ``id(vehicle) -> actor id`` for every vehicle (stable over the clip).
        kinds: ``id(vehicle) -> kind``; vehicles not listed are cars.
        frame_index: Frame number.
        timestamp_s: Time since the start of the clip [s].
        range_m: Other vehicles farther than this from the ego are left out [m].
        orig_lane_index: Ego lane index at the first frame (``None`` at the first frame itself).

    ``ego_invading_lane`` is the ego's target lane while highway-env steers it towards another
    lane, and then its new lane until it is within :data:`SETTLED_OFFSET_M` of the centre line.
        brake_threshold_mps2: See :func:`signals`.
    """

    def convert(v: Any) -> Actor:
        return vehicle_to_actor(
            v, actor_ids[id(v)], kinds.get(id(v), ActorKind.CAR), brake_threshold_mps2=brake_threshold_mps2
        )

    ego_actor = convert(ego)
    others = tuple(convert(v) for v in nearby(road.vehicles, ego, range_m))
    lanes = road_lanes(road, ego)
    lane = int(ego.lane_index[2])
    target = getattr(ego, "target_lane_index", None)
    invading = int(target[2]) if target is not None and int(target[2]) != lane else None
    if invading is None and orig_lane_index is not None and lane != orig_lane_index:
        _, lateral = lanes[lane].local_coordinates(np.asarray(ego.position, dtype=float))
        invading = lane if abs(lateral) > SETTLED_OFFSET_M else None  # still moving into it
    return Frame(
        frame_index=frame_index,
        timestamp_s=timestamp_s,
        ego=ego_actor,
        actors=others,
        lanes=lane_layout(lanes, ego.position, lane),
        ego_orig_lane_index=lane if orig_lane_index is None else orig_lane_index,
        ego_invading_lane=invading,
    )
