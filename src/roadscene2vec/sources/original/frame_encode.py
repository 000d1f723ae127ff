""":class:`Frame` -> CARLA frame dictionary that both the original tool and our reader accept.

Every record gets the original recorder's keys, computed the way the recorder computed them
(CARLA's left-handed frame, ``rotation`` = ``[yaw, roll, pitch]`` [deg], ``velocity_abs`` [km/h],
``ang_velocity`` [deg/s], all truncated to ``int``), so the original CARLA extractor can build its
graphs from our clips: display names, ``lane_idx`` and planar locations are chosen so that its
typing, lane comparison and angle computation succeed (:mod:`.writer_names`). Because truncation loses information, each record also carries an ``rs2v``
object with the exact state (the original tool ignores unknown keys):

* road users: ``actor_id``, ``kind``, ``position_m``, ``heading_rad``, ``pitch_rad``,
  ``roll_rad``, ``velocity_mps``, ``size_m``, ``acceleration_mps2``, ``angular_velocity_radps``,
  ``lane_index``, ``lane_id``, ``road_id``, ``signals`` (``left_blinker``/``right_blinker``/
  ``brake`` as true/false/null), ``name`` and ``index`` (position in :attr:`Frame.actors`, since
  pedestrians are stored under their own key);
* traffic lights: ``position_m``, ``heading_rad``, ``state``, ``name``;
* signs: ``position_m``, ``heading_rad``, ``kind``, ``value``, ``name``.

Lanes are written in the newer form (:func:`.lanes.encode_lanes`), whose float waypoints are
exact already. World-frame values in ``rs2v`` use roadscene2vec's frame and units.

What the original cannot represent (it reads only ``ego`` and ``actors``; pedestrians, lights,
signs, lane topology, extents, exact values, signals) is listed in ``docs/original-format.md``.
"""

from __future__ import annotations

import math
from typing import Any

from roadscene2vec.sources.original.coords import (
    KMH_PER_MPS,
    angular_velocity_to_carla,
    heading_rad_to_yaw_deg,
    pitch_rad_to_deg,
    roll_rad_to_deg,
    truncate,
    world_to_carla,
)
from roadscene2vec.sources.original.lanes import encode_lanes
from roadscene2vec.sources.original.writer_names import separated_location, written_lane_index, written_name
from roadscene2vec.types import Actor, ActorKind, Frame, LaneLayout, Sign, TrafficLight


def _original_attributes(position_m, heading_rad, velocity_mps=(0.0, 0.0, 0.0), pitch_rad=0.0,
                         roll_rad=0.0, omega_radps=None) -> dict[str, Any]:  # fmt: skip
    velocity = world_to_carla(velocity_mps)
    omega = (0.0, 0.0, 0.0) if omega_radps is None else angular_velocity_to_carla(omega_radps)
    return {
        "velocity_abs": int(KMH_PER_MPS * math.sqrt(sum(v * v for v in velocity))),
        "velocity": truncate(velocity),
        "location": truncate(world_to_carla(position_m)),
        "rotation": truncate(
            (heading_rad_to_yaw_deg(heading_rad), roll_rad_to_deg(roll_rad), pitch_rad_to_deg(pitch_rad))
        ),
        "ang_velocity": truncate(omega),
    }


def encode_actor(actor: Actor, index: int | None, *, ego: Actor | None = None, lanes: LaneLayout | None = None,
                 ego_location: list[int] | None = None) -> dict[str, Any]:  # fmt: skip
    """One road user with original keys and the exact ``rs2v`` state.

    Args:
        actor: The ego (``ego`` None) or another road user.
        index: Position in :attr:`Frame.actors` (``None`` for the ego).
        ego: The frame's ego, for the derived ``lane_idx`` and the location check.
        lanes: The frame's lane layout, for the derived ``lane_idx``.
        ego_location: The ego's written ``location`` (CARLA frame, truncated [m]).
    """
    record = _original_attributes(
        actor.position_m, actor.heading_rad, actor.velocity_mps, actor.pitch_rad, actor.roll_rad,
        actor.angular_velocity_radps,
    )  # fmt: skip
    bucket = "ego" if ego is None else ("pedestrians" if actor.kind is ActorKind.PEDESTRIAN else "actors")
    if ego is not None and ego_location is not None:
        record["location"] = separated_location(record["location"], ego_location, actor.position_m, ego.position_m)
    record["name"] = written_name(actor, bucket)
    if actor.lane_id is not None:
        record["lane_id"] = actor.lane_id
    if actor.road_id is not None:
        record["road_id"] = actor.road_id
    if actor.kind is not ActorKind.PEDESTRIAN:
        signals = actor.signals
        for key, value in (
            ("left_blinker_on", signals.left_blinker),
            ("right_blinker_on", signals.right_blinker),
            ("brake_light_on", signals.brake),
        ):
            if value is not None:
                record[key] = value
    record["lane_idx"] = written_lane_index(actor, actor if ego is None else ego, lanes)
    record["rs2v"] = {
        "actor_id": actor.actor_id,
        "kind": actor.kind.value,
        "position_m": list(actor.position_m),
        "heading_rad": actor.heading_rad,
        "pitch_rad": actor.pitch_rad,
        "roll_rad": actor.roll_rad,
        "velocity_mps": list(actor.velocity_mps),
        "size_m": list(actor.size_m),
        "acceleration_mps2": None if actor.acceleration_mps2 is None else list(actor.acceleration_mps2),
        "angular_velocity_radps": (
            None if actor.angular_velocity_radps is None else list(actor.angular_velocity_radps)
        ),
        "lane_index": actor.lane_index,
        "lane_id": actor.lane_id,
        "road_id": actor.road_id,
        "signals": {
            "left_blinker": actor.signals.left_blinker,
            "right_blinker": actor.signals.right_blinker,
            "brake": actor.signals.brake,
        },
        "name": actor.name,
        "index": index,
    }
    return record


def encode_light(light: TrafficLight) -> dict[str, Any]:
    """One traffic light."""
    record = _original_attributes(light.position_m, light.heading_rad)
    record["name"] = light.name or "Traffic Light"
    record["rs2v"] = {
        "position_m": list(light.position_m),
        "heading_rad": light.heading_rad,
        "state": light.state.value,
        "name": light.name,
    }
    return record


def encode_sign(sign: Sign) -> dict[str, Any]:
    """One traffic sign."""
    record = _original_attributes(sign.position_m, sign.heading_rad)
    record["name"] = sign.name or sign.kind.value.replace("_", " ").title()
    record["rs2v"] = {
        "position_m": list(sign.position_m),
        "heading_rad": sign.heading_rad,
        "kind": sign.kind.value,
        "value": sign.value,
        "name": sign.name,
    }
    return record


def encode_frame(frame: Frame) -> dict[str, Any]:
    """The frame dictionary of ``frame`` (keys ``ego``, ``actors``, ``pedestrians``,
    ``trafficlights``, ``signs``, ``lane``)."""
    ego = encode_actor(frame.ego, None, lanes=frame.lanes)
    if frame.ego_orig_lane_index is not None:
        ego["orig_lane_idx"] = frame.ego_orig_lane_index
    if frame.ego_invading_lane is not None:
        ego["invading_lane"] = frame.ego_invading_lane
    vehicles: dict[str, Any] = {}
    pedestrians: dict[str, Any] = {}
    for index, actor in enumerate(frame.actors):
        bucket = pedestrians if actor.kind is ActorKind.PEDESTRIAN else vehicles
        bucket[actor.actor_id] = encode_actor(actor, index, ego=frame.ego, lanes=frame.lanes,
                                              ego_location=ego["location"])
    return {
        "ego": ego,
        "actors": vehicles,
        "pedestrians": pedestrians,
        "trafficlights": {light.light_id: encode_light(light) for light in frame.lights},
        "signs": {sign.sign_id: encode_sign(sign) for sign in frame.signs},
        "lane": encode_lanes(frame.lanes),
    }
