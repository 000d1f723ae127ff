"""Plain stand-ins for the parts of the CARLA 0.9.16 client API the recorder reads.

A uniquely named module (not ``conftest``) so test files can import it. The world is a straight
road along CARLA's +x axis (left-handed frame: +y is to the *right* of a car driving along +x):

* road 1 for x < 100 m, road 2 beyond;
* driving lanes -1, -2, -3 (OpenDRIVE: negative ids drive along the reference line, -1 next to
  the centre line, i.e. leftmost), 3.5 m wide, centres at y = 1.75, 5.25, 8.75;
* a shoulder (-4) right of lane -3 and a sidewalk (-5) right of it;
* opposite-direction lanes 1 and 2 at y = -1.75, -5.25.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

LANE_WIDTH_M = 3.5


@dataclass
class Named:
    """An enum value with a ``name`` (what CARLA's Boost.Python enums offer)."""

    name: str


@dataclass
class Vector3D:
    x: float = 0.0
    y: float = 0.0
    z: float = 0.0


Location = Vector3D


@dataclass
class Rotation:
    pitch: float = 0.0
    yaw: float = 0.0
    roll: float = 0.0


@dataclass
class Transform:
    location: Location = field(default_factory=Location)
    rotation: Rotation = field(default_factory=Rotation)


@dataclass
class BoundingBox:
    location: Location = field(default_factory=Location)
    extent: Vector3D = field(default_factory=lambda: Vector3D(2.4, 1.0, 0.75))


@dataclass
class LaneMarking:
    type: Any


def lane_centre_y(lane_id: int) -> float:
    """Centre of a lane [m, CARLA y]."""
    return (abs(lane_id) - 0.5) * LANE_WIDTH_M * (1.0 if lane_id < 0 else -1.0)


_LANE_TYPES = {-4: "Shoulder", -5: "Sidewalk"}
_LANE_CHANGE = {-1: "Right", -2: "Both", -3: "Left", 1: "Right", 2: "Left"}


class Waypoint:
    """A waypoint on the stand-in road."""

    def __init__(self, x: float, lane_id: int) -> None:
        self.x, self.lane_id = float(x), int(lane_id)
        self.road_id = 1 if self.x < 100.0 else 2
        self.lane_width = LANE_WIDTH_M
        self.lane_type = Named(_LANE_TYPES.get(self.lane_id, "Driving"))
        self.lane_change = Named(_LANE_CHANGE.get(self.lane_id, "NONE"))
        self.is_junction = False
        left = "SolidSolid" if abs(self.lane_id) == 1 else "Broken"
        right = "Solid" if self.lane_id in (-3, 2) else ("NONE" if self.lane_id <= -4 else "Broken")
        self.left_lane_marking = LaneMarking(Named(left))
        self.right_lane_marking = LaneMarking(Named(right))
        self.transform = Transform(
            Location(self.x, lane_centre_y(self.lane_id), 0.0),
            Rotation(yaw=0.0 if self.lane_id < 0 else 180.0),
        )

    def _neighbour(self, lane_id: int | None) -> Waypoint | None:
        return None if lane_id is None or lane_id < -5 or lane_id > 2 else Waypoint(self.x, lane_id)

    def get_left_lane(self) -> Waypoint | None:
        if self.lane_id < 0:
            return self._neighbour(self.lane_id + 1 if self.lane_id < -1 else 1)
        return self._neighbour(self.lane_id + 1 if self.lane_id < 2 else None)

    def get_right_lane(self) -> Waypoint | None:
        if self.lane_id < 0:
            return self._neighbour(self.lane_id - 1)
        return self._neighbour(self.lane_id - 1 if self.lane_id > 1 else -1)

    def next(self, distance: float) -> list[Waypoint]:
        step = distance if self.lane_id < 0 else -distance
        return [Waypoint(self.x + step, self.lane_id)]

    def previous(self, distance: float) -> list[Waypoint]:
        return [Waypoint(self.x - (distance if self.lane_id < 0 else -distance), self.lane_id)]


def waypoint_of(location: Location, driving_only: bool) -> Waypoint | None:
    """Nearest waypoint, like ``Map.get_waypoint(location, True, lane_type)``."""
    lanes = [-1, -2, -3, 1, 2] + ([] if driving_only else [-4, -5])
    best = min(lanes, key=lambda lane: abs(lane_centre_y(lane) - location.y))
    return Waypoint(location.x, best)


class Actor:
    """A vehicle, walker or other actor (the read-only surface the converter uses)."""

    def __init__(
        self,
        actor_id: int,
        type_id: str,
        *,
        x: float = 0.0,
        y: float = 0.0,
        z: float = 0.0,
        yaw: float = 0.0,
        pitch: float = 0.0,
        roll: float = 0.0,
        velocity=(0.0, 0.0, 0.0),
        acceleration=(0.0, 0.0, 0.0),
        angular_velocity=(0.0, 0.0, 0.0),
        light_state: int = 0,
        attributes: dict[str, str] | None = None,
        bounding_box: BoundingBox | None = None,
    ) -> None:
        self.id, self.type_id = actor_id, type_id
        self.attributes = attributes or {}
        self._transform = Transform(Location(x, y, z), Rotation(pitch, yaw, roll))
        self._velocity, self._acceleration = Vector3D(*velocity), Vector3D(*acceleration)
        self._omega = Vector3D(*angular_velocity)
        self._light_state = light_state
        self.bounding_box = bounding_box or BoundingBox(Location(0.0, 0.0, 0.75))

    def get_transform(self) -> Transform:
        return self._transform

    def get_velocity(self) -> Vector3D:
        return self._velocity

    def get_acceleration(self) -> Vector3D:
        return self._acceleration

    def get_angular_velocity(self) -> Vector3D:
        return self._omega

    def get_light_state(self) -> int:
        return self._light_state


class Walker(Actor):
    """A walker: no ``get_light_state``."""

    get_light_state = property()  # type: ignore[assignment]  # hasattr() is False


class TrafficLight(Actor):
    def __init__(self, actor_id: int, state: Any, **kwargs: Any) -> None:
        super().__init__(actor_id, "traffic.traffic_light", **kwargs)
        self._state = state

    def get_state(self) -> Any:
        return self._state
