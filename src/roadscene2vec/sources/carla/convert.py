"""CARLA actors of one tick -> a roadscene2vec :class:`Frame`.

Coordinates follow :mod:`roadscene2vec.sources.original.coords`: CARLA is left-handed (``y``
right, yaw clockwise in degrees), so positions, velocities and accelerations become
``(x, -y, z)``, ``heading_rad = -radians(yaw)``, pitch keeps its sign, roll flips, angular
velocity ``radians(-wx, wy, -wz)``. An actor's position is the centre of its bounding box on the
ground: the box offset (``bounding_box.location``, in the actor's frame) is turned by the yaw
(pitch and roll are ignored for it) and the box's half height is subtracted.

Unlike the original recorder this records

* blinkers and brake lamps from the **vehicle's** ``get_light_state()`` bit mask, testing each
  flag against the state (the original tested the enum constants themselves, and masked the
  right blinker with the left flag, so it wrote ``True, False, True`` for every car);
* traffic-light states from ``get_state()``;
* speed-limit values of signs;
* accelerations and bounding-box sizes.

Nothing here imports ``carla``; the functions read attributes of CARLA objects (plain stand-ins
in the tests). The map query is passed in as ``waypoint_of(location, driving_only)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from typing import Any

from roadscene2vec.sources.carla.lanes import lane_layout
from roadscene2vec.sources.original.coords import (
    angular_velocity_to_world,
    carla_to_world,
    pitch_deg_to_rad,
    roll_deg_to_rad,
    yaw_deg_to_heading_rad,
)
from roadscene2vec.sources.original.names import KNOWN_MODELS, normalise_name, sign_kind_from_name
from roadscene2vec.types import Actor, ActorKind, Frame, LightState, Sign, Signals, TrafficLight

#: ``carla.VehicleLightState`` flags (CARLA 0.9.16; a test checks them against the library).
LIGHT_BRAKE, LIGHT_RIGHT_BLINKER, LIGHT_LEFT_BLINKER = 0x08, 0x10, 0x20

#: ``carla.TrafficLightState`` values.
_LIGHT_STATES = {0: LightState.RED, 1: LightState.YELLOW, 2: LightState.GREEN, 3: LightState.OFF,
                 4: LightState.UNKNOWN}  # fmt: skip
_LIGHT_NAMES = {"red": LightState.RED, "yellow": LightState.YELLOW, "green": LightState.GREEN,
                "off": LightState.OFF, "unknown": LightState.UNKNOWN}  # fmt: skip

#: Blueprint ``base_type`` attribute (CARLA >= 0.9.14) -> kind.
_BASE_TYPES = {"car": ActorKind.CAR, "van": ActorKind.CAR, "truck": ActorKind.TRUCK, "bus": ActorKind.BUS,
               "motorcycle": ActorKind.MOTORCYCLE, "bicycle": ActorKind.BICYCLE}  # fmt: skip

WaypointOf = Callable[[Any, bool], Any]


def display_name(type_id: str) -> str:
    """The original's display name: ``vehicle.tesla.model3`` -> ``"Tesla Model3"``."""
    rest = ".".join(type_id.split(".")[1:]).replace("_", ".")
    return " ".join(part.title() for part in rest.split(".") if part)


def actor_kind(type_id: str, attributes: dict[str, str] | None = None) -> ActorKind | None:
    """Kind of a road user from its blueprint; ``None`` for anything that is not one."""
    attributes = attributes or {}
    if type_id.startswith("walker."):
        return ActorKind.PEDESTRIAN
    if not type_id.startswith("vehicle."):
        return None
    base = str(attributes.get("base_type", "")).lower()
    if base in _BASE_TYPES:
        return _BASE_TYPES[base]
    known = KNOWN_MODELS.get(normalise_name(display_name(type_id)))
    if known is not None:
        return known
    return ActorKind.MOTORCYCLE if str(attributes.get("number_of_wheels", "4")) == "2" else ActorKind.CAR


def signals_from_light_state(state: Any) -> Signals:
    """Blinkers and brake lamps from a ``carla.VehicleLightState`` bit mask."""
    bits = int(state)
    return Signals(
        left_blinker=bool(bits & LIGHT_LEFT_BLINKER),
        right_blinker=bool(bits & LIGHT_RIGHT_BLINKER),
        brake=bool(bits & LIGHT_BRAKE),
    )


def light_state(state: Any) -> LightState:
    """``carla.TrafficLightState`` -> :class:`LightState`."""
    name = getattr(state, "name", None)
    if isinstance(name, str) and name.lower() in _LIGHT_NAMES:
        return _LIGHT_NAMES[name.lower()]
    try:
        return _LIGHT_STATES.get(int(state), LightState.UNKNOWN)
    except (TypeError, ValueError):
        return LightState.UNKNOWN


def _xyz(v: Any) -> tuple[float, float, float]:
    return carla_to_world((v.x, v.y, v.z))


def ground_centre(transform: Any, bounding_box: Any) -> tuple[float, float, float]:
    """World position [m] of the bottom centre of an actor's bounding box."""
    loc, off = transform.location, bounding_box.location
    yaw = math.radians(transform.rotation.yaw)
    c, s = math.cos(yaw), math.sin(yaw)
    x = loc.x + c * off.x - s * off.y  # CARLA frame: the same rotation formula, left-handed axes
    y = loc.y + s * off.x + c * off.y
    z = loc.z + off.z - bounding_box.extent.z
    return carla_to_world((x, y, z))


def convert_actor(
    actor: Any, kind: ActorKind, *, waypoint: Any = None, lane_index: int | None = None
) -> Actor:
    """One CARLA vehicle or walker -> :class:`Actor` (lane ids from ``waypoint`` if given)."""
    transform, box = actor.get_transform(), actor.bounding_box
    rot = transform.rotation
    signals = (
        signals_from_light_state(actor.get_light_state())
        if kind.is_vehicle and hasattr(actor, "get_light_state")
        else Signals()
    )
    omega = actor.get_angular_velocity()
    name = (
        f"Pedestrian {actor.type_id.split('.')[-1]}"
        if kind is ActorKind.PEDESTRIAN
        else display_name(actor.type_id)
    )
    return Actor(
        actor_id=str(actor.id),
        kind=kind,
        position_m=ground_centre(transform, box),
        heading_rad=yaw_deg_to_heading_rad(rot.yaw),
        velocity_mps=_xyz(actor.get_velocity()),
        size_m=(2.0 * box.extent.x, 2.0 * box.extent.y, 2.0 * box.extent.z),
        acceleration_mps2=_xyz(actor.get_acceleration()),
        pitch_rad=pitch_deg_to_rad(rot.pitch),
        roll_rad=roll_deg_to_rad(rot.roll),
        angular_velocity_radps=angular_velocity_to_world((omega.x, omega.y, omega.z)),
        lane_index=lane_index,
        lane_id=None if waypoint is None else int(waypoint.lane_id),
        road_id=None if waypoint is None else int(waypoint.road_id),
        signals=signals,
        name=name,
    )


def convert_light(actor: Any) -> TrafficLight:
    """``carla.TrafficLight`` -> :class:`TrafficLight` with its real state."""
    transform = actor.get_transform()
    return TrafficLight(
        light_id=str(actor.id),
        position_m=_xyz(transform.location),
        state=light_state(actor.get_state()),
        heading_rad=yaw_deg_to_heading_rad(transform.rotation.yaw),
    )


def convert_sign(actor: Any) -> Sign:
    """``carla.TrafficSign`` (``traffic.stop``, ``traffic.speed_limit.30``, ...) -> :class:`Sign`."""
    transform = actor.get_transform()
    name = display_name(actor.type_id)
    kind, value = sign_kind_from_name(name)
    return Sign(
        sign_id=str(actor.id),
        position_m=_xyz(transform.location),
        kind=kind,
        value=value,
        heading_rad=yaw_deg_to_heading_rad(transform.rotation.yaw),
        name=name,
    )


def _id_key(actor: Actor) -> tuple[int, int, str]:
    return (0, int(actor.actor_id), "") if actor.actor_id.isdigit() else (1, 0, actor.actor_id)


def _distance_m(a: Any, b: Any) -> float:
    la, lb = a.get_transform().location, b.get_transform().location
    return math.sqrt((la.x - lb.x) ** 2 + (la.y - lb.y) ** 2 + (la.z - lb.z) ** 2)


def build_frame(
    *,
    frame_index: int,
    timestamp_s: float,
    ego: Any,
    actors: Iterable[Any],
    waypoint_of: WaypointOf,
    range_m: float = 100.0,
    orig_lane_index: int | None = None,
    invading_lane: int | None = None,
) -> Frame:
    """The frame of one tick.

    Args:
        frame_index: CARLA frame number of the tick.
        timestamp_s: Time since the clip's first tick [s].
        ego: The ego vehicle.
        actors: Every other actor of the world (vehicles, walkers, lights, signs, others ignored).
        waypoint_of: ``(location, driving_only) -> carla.Waypoint | None``: the map's waypoint
            nearest to a location, projected onto driving lanes only (ego) or onto driving,
            shoulder and sidewalk lanes (others), as the original did.
        range_m: Actors farther than this from the ego (3-D) are left out [m].
        orig_lane_index: Ego lane index at the clip's first frame (``None``: this is the first).
        invading_lane: Lane index the ego is changing into, while its change is under way.
    """
    ego_wp = waypoint_of(ego.get_transform().location, True)
    layout, lookup = lane_layout(ego_wp) if ego_wp is not None else (None, {})
    ego_lane = None if layout is None else layout.ego_lane_index
    others, lights, signs = [], [], []
    for actor in actors:
        if actor.id == ego.id or _distance_m(actor, ego) > range_m:
            continue
        type_id = actor.type_id
        if type_id == "traffic.traffic_light":
            lights.append(convert_light(actor))
        elif type_id.startswith("traffic.") and type_id != "traffic.unknown":
            signs.append(convert_sign(actor))
        else:
            kind = actor_kind(type_id, getattr(actor, "attributes", {}))
            if kind is None:
                continue
            wp = waypoint_of(actor.get_transform().location, False)
            index = None if wp is None else lookup.get((int(wp.road_id), int(wp.lane_id)))
            others.append(convert_actor(actor, kind, waypoint=wp, lane_index=index))
    ego_kind = actor_kind(ego.type_id, getattr(ego, "attributes", {})) or ActorKind.CAR
    return Frame(
        frame_index=int(frame_index),
        timestamp_s=float(timestamp_s),
        ego=convert_actor(ego, ego_kind, waypoint=ego_wp, lane_index=ego_lane),
        actors=tuple(sorted(others, key=_id_key)),
        lights=tuple(lights),
        signs=tuple(signs),
        lanes=layout,
        ego_orig_lane_index=ego_lane if orig_lane_index is None else orig_lane_index,
        ego_invading_lane=invading_lane,
    )
