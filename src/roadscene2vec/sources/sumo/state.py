"""libsumo state -> :class:`~roadscene2vec.types.Frame` (world frame, SI units).

Conversions: SUMO reports a vehicle's *front bumper* position and a compass angle (degrees,
0 = north, clockwise); actors carry the box centre and a heading counter-clockwise from east in
radians. Lane indices: SUMO counts lanes from the right (0 = rightmost, sidewalks and parking
strips included); actors and the lane layout count driving lanes from the left of the ego's
direction (0 = leftmost), as the original recorder did. Sizes come from each vehicle's vType.
"""

from __future__ import annotations

import math

from roadscene2vec.sources.sumo.roadmap import EdgeInfo, NetInfo, point_along
from roadscene2vec.sources.sumo.scenarios.base import EgoState
from roadscene2vec.types import (
    Actor,
    ActorKind,
    Frame,
    Lane,
    LaneLayout,
    LaneMarking,
    LightState,
    Signals,
    TrafficLight,
    Waypoint,
)
from roadscene2vec.types.actor import EGO_ID
from roadscene2vec.types.scene import LOOKAHEAD_M

#: SUMO vehicle classes -> actor kinds (classes not listed are cars).
VCLASS_KINDS: dict[str, ActorKind] = {
    "truck": ActorKind.TRUCK,
    "trailer": ActorKind.TRUCK,
    "bus": ActorKind.BUS,
    "coach": ActorKind.BUS,
    "motorcycle": ActorKind.MOTORCYCLE,
    "moped": ActorKind.MOTORCYCLE,
    "bicycle": ActorKind.BICYCLE,
    "pedestrian": ActorKind.PEDESTRIAN,
}
TYPE_NAMES: dict[str, str] = {
    "ego": "Ego Car",
    "car": "Passenger Car",
    "van": "Delivery Van",
    "truck": "Truck",
    "bus": "Bus",
    "motorcycle": "Motorcycle",
    "bicycle": "Bicycle",
    "parked": "Parked Car",
    "pedestrian": "Pedestrian",
}
_SIGNAL_RIGHT, _SIGNAL_LEFT, _SIGNAL_EMERGENCY, _SIGNAL_BRAKE = 1, 2, 4, 8
_LIGHT_CHARS = {"G": LightState.GREEN, "g": LightState.GREEN, "s": LightState.GREEN, "y": LightState.YELLOW,
                "Y": LightState.YELLOW, "r": LightState.RED, "R": LightState.RED, "u": LightState.RED,
                "o": LightState.OFF, "O": LightState.OFF}


def heading_from_compass(angle_deg: float) -> float:
    """SUMO compass angle [deg] -> heading counter-clockwise from +x [rad], in (-pi, pi]."""
    heading = math.radians(90.0 - angle_deg)
    return math.atan2(math.sin(heading), math.cos(heading))


def lane_layout(edge: EdgeInfo, lane_pos_m: float, ego_lane_sumo: int) -> LaneLayout:
    """Driving lanes of ``edge`` level with ``lane_pos_m``, ordered left to right."""
    ordered = list(reversed(edge.drive_lanes))
    n = len(ordered)
    lanes = []
    for j, sumo_index in enumerate(ordered):
        shape = edge.lane_shapes[sumo_index]
        width = edge.lane_widths_m[sumo_index]
        left = LaneMarking.SOLID if j == 0 else LaneMarking.BROKEN
        right = LaneMarking.SOLID if j == n - 1 else LaneMarking.BROKEN
        change = "NONE" if n == 1 else "Right" if j == 0 else "Left" if j == n - 1 else "Both"

        def waypoint(s_m: float, shape=shape, width=width, left=left, right=right, change=change,
                     sumo_index=sumo_index) -> Waypoint:
            (x, y), _ = point_along(shape, s_m)
            return Waypoint((float(x), float(y), 0.0), sumo_index, edge.road_id, width, "Driving",
                            left, right, change, edge.internal)

        ahead = (waypoint(lane_pos_m + LOOKAHEAD_M),) if lane_pos_m + 1.0 < edge.length_m else ()
        behind = (waypoint(lane_pos_m - LOOKAHEAD_M),) if lane_pos_m > 1.0 else ()
        lanes.append(Lane(j, waypoint(lane_pos_m), ahead, behind))
    return LaneLayout(tuple(lanes), edge.relative_index(ego_lane_sumo))


class StateReader:
    """Reads frames from a running libsumo simulation (one reader per clip).

    Args:
        api: The libsumo module.
        net: Static network facts.
        radius_m: Actors, lights and signs farther than this from the ego are left out [m].
    """

    def __init__(self, api, net: NetInfo, *, radius_m: float = 100.0) -> None:
        self.api = api
        self.net = net
        self.radius_m = radius_m
        self._static: dict[str, tuple[ActorKind, tuple[float, float, float], str]] = {}

    def _vehicle_static(self, vehicle_id: str):
        info = self._static.get(vehicle_id)
        if info is None:
            v = self.api.vehicle
            vtype = v.getTypeID(vehicle_id)
            kind = VCLASS_KINDS.get(v.getVehicleClass(vehicle_id), ActorKind.CAR)
            size = (v.getLength(vehicle_id), v.getWidth(vehicle_id), v.getHeight(vehicle_id))
            info = (kind, size, TYPE_NAMES.get(vtype, vtype.title()))
            self._static[vehicle_id] = info
        return info

    def _person_static(self, person_id: str):
        info = self._static.get(person_id)
        if info is None:
            t = self.api.vehicletype
            vtype = self.api.person.getTypeID(person_id)
            size = (t.getLength(vtype), t.getWidth(vtype), t.getHeight(vtype))
            info = (ActorKind.PEDESTRIAN, size, "Pedestrian")
            self._static[person_id] = info
        return info

    def ego_state(self, time_s: float) -> EgoState:
        """The ego's lane and motion (raises the simulator's error if the ego has left)."""
        v = self.api.vehicle
        return EgoState(
            time_s=time_s,
            edge_id=v.getRoadID(EGO_ID),
            lane_index=v.getLaneIndex(EGO_ID),
            lane_pos_m=v.getLanePosition(EGO_ID),
            speed_mps=v.getSpeed(EGO_ID),
            lateral_m=v.getLateralLanePosition(EGO_ID),
        )

    def _vehicle(self, vehicle_id: str, edge: EdgeInfo | None, front_xy, angle_deg: float) -> Actor:
        v = self.api.vehicle
        kind, size, name = self._vehicle_static(vehicle_id)
        heading = heading_from_compass(angle_deg)
        c, s = math.cos(heading), math.sin(heading)
        x, y = front_xy[0] - 0.5 * size[0] * c, front_xy[1] - 0.5 * size[0] * s
        speed, accel = v.getSpeed(vehicle_id), v.getAcceleration(vehicle_id)
        bits = v.getSignals(vehicle_id)
        emergency = bool(bits & _SIGNAL_EMERGENCY)
        road = v.getRoadID(vehicle_id)
        sumo_lane = v.getLaneIndex(vehicle_id)
        lane_index = edge.relative_index(sumo_lane) if edge is not None and road == edge.edge_id else None
        return Actor(
            actor_id=vehicle_id,
            kind=kind,
            position_m=(x, y, 0.0),
            heading_rad=heading,
            velocity_mps=(speed * c, speed * s, 0.0),
            size_m=size,
            acceleration_mps2=(accel * c, accel * s, 0.0),
            lane_index=lane_index,
            lane_id=sumo_lane if sumo_lane >= 0 else None,
            road_id=self.net.road_ids.get(road),
            signals=Signals(
                left_blinker=bool(bits & _SIGNAL_LEFT) or emergency,
                right_blinker=bool(bits & _SIGNAL_RIGHT) or emergency,
                brake=bool(bits & _SIGNAL_BRAKE),
            ),
            name=name,
        )

    def _person(self, person_id: str, xy) -> Actor:
        p = self.api.person
        kind, size, name = self._person_static(person_id)
        heading = heading_from_compass(p.getAngle(person_id))
        speed = p.getSpeed(person_id)
        return Actor(
            actor_id=person_id,
            kind=kind,
            position_m=(xy[0], xy[1], 0.0),
            heading_rad=heading,
            velocity_mps=(speed * math.cos(heading), speed * math.sin(heading), 0.0),
            size_m=size,
            road_id=self.net.road_ids.get(p.getRoadID(person_id)),
            name=name,
        )

    def _lights(self, ex: float, ey: float, ego_edge: str) -> tuple[TrafficLight, ...]:
        api = self.api
        states: dict[str, str] = {}
        ego_next = api.vehicle.getNextTLS(EGO_ID)
        out = []
        r2 = self.radius_m * self.radius_m
        for light in self.net.lights:
            if (light.position_m[0] - ex) ** 2 + (light.position_m[1] - ey) ** 2 > r2:
                continue
            if light.tls_id not in states:
                states[light.tls_id] = api.trafficlight.getRedYellowGreenState(light.tls_id)
            if light.edge_id == ego_edge and ego_next and ego_next[0][0] == light.tls_id:
                char = ego_next[0][3]
            else:
                char = states[light.tls_id][light.link_indices[0]] if light.link_indices else "?"
            out.append(TrafficLight(light.light_id, light.position_m, _LIGHT_CHARS.get(char, LightState.UNKNOWN),
                                    light.heading_rad))
        return tuple(out)

    def frame(self, frame_index: int, timestamp_s: float, *, orig_lane_index: int | None) -> Frame:
        """Snapshot of the simulation around the ego."""
        v = self.api.vehicle
        ego_front = v.getPosition(EGO_ID)
        ego_edge_id = v.getRoadID(EGO_ID)
        edge = self.net.edges.get(ego_edge_id)
        ego = self._vehicle(EGO_ID, edge, ego_front, v.getAngle(EGO_ID))
        ex, ey = ego.position_m[0], ego.position_m[1]
        r2 = self.radius_m * self.radius_m
        actors = []
        for vehicle_id in v.getIDList():
            if vehicle_id == EGO_ID:
                continue
            front = v.getPosition(vehicle_id)
            if (front[0] - ex) ** 2 + (front[1] - ey) ** 2 <= r2:
                actors.append(self._vehicle(vehicle_id, edge, front, v.getAngle(vehicle_id)))
        p = self.api.person
        for person_id in p.getIDList():
            xy = p.getPosition(person_id)
            if (xy[0] - ex) ** 2 + (xy[1] - ey) ** 2 <= r2:
                actors.append(self._person(person_id, xy))
        signs = tuple(
            s for s in self.net.signs if (s.position_m[0] - ex) ** 2 + (s.position_m[1] - ey) ** 2 <= r2
        )
        lanes = None
        invading = None
        if edge is not None:
            sumo_lane = v.getLaneIndex(EGO_ID)
            lanes = lane_layout(edge, v.getLanePosition(EGO_ID), sumo_lane)
            invading = self._invading(edge, sumo_lane, v.getLateralLanePosition(EGO_ID), ego.signals)
        return Frame(
            frame_index=frame_index,
            timestamp_s=timestamp_s,
            ego=ego,
            actors=tuple(actors),
            lights=self._lights(ex, ey, ego_edge_id),
            signs=signs,
            lanes=lanes,
            ego_orig_lane_index=orig_lane_index,
            ego_invading_lane=invading,
        )

    @staticmethod
    def _invading(edge: EdgeInfo, sumo_lane: int, lateral_m: float, signals: Signals) -> int | None:
        """Our index of the lane the ego is moving into during a (continuous) lane change."""
        if abs(lateral_m) <= 0.05:
            return None
        if signals.left_blinker and not signals.right_blinker:
            target = sumo_lane + 1 if lateral_m > 0 else sumo_lane
        elif signals.right_blinker and not signals.left_blinker:
            target = sumo_lane - 1 if lateral_m < 0 else sumo_lane
        else:
            return None
        return edge.relative_index(target)
