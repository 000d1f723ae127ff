"""One CARLA frame dictionary (the original recorder's schema) -> :class:`Frame`.

A frame dictionary has exactly the keys ``ego``, ``actors``, ``pedestrians``, ``trafficlights``,
``signs`` and ``lane`` (all required). ``actors``/``pedestrians``/``trafficlights``/``signs`` map
CARLA actor ids (strings) to attribute records with ``name``, ``location`` [m], ``rotation``
(``[yaw, roll, pitch]`` [deg]), ``velocity`` [m/s], ``velocity_abs`` [km/h] and ``ang_velocity``
[deg/s], truncated to integers by the recorder, in CARLA's left-handed frame (see :mod:`.coords`).
The ego record adds ``lane_idx``, ``orig_lane_idx`` and, during a lane change, ``invading_lane``.

What the original never recorded gets documented defaults: extents come from the kind
(:data:`.names.DEFAULT_SIZE_M`), acceleration is ``None``, traffic-light states are ``unknown``,
and the blinker/brake booleans are read as **unknown** because the recorder computed them from
enum constants instead of the vehicle's light state (they are the same for every vehicle).
Integers are used as given (the truncation cannot be undone); the ego gets the id ``"ego"``.

Records written by roadscene2vec carry, next to these keys, an ``rs2v`` object with the exact
state (full-precision floats, kind, extents, signals, ids; see :mod:`.frame_encode`). When it is
present it is used and the original keys are ignored.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from typing import Any

from roadscene2vec.errors import ValidationError
from roadscene2vec.sources.original import _fields as f
from roadscene2vec.sources.original._fields import Where
from roadscene2vec.sources.original._json import duplicates_of
from roadscene2vec.sources.original.coords import (
    angular_velocity_to_world,
    carla_to_world,
    pitch_deg_to_rad,
    roll_deg_to_rad,
    yaw_deg_to_heading_rad,
)
from roadscene2vec.sources.original.lanes import decode_lanes
from roadscene2vec.sources.original.names import DEFAULT_SIZE_M, actor_kind_from_name, sign_kind_from_name
from roadscene2vec.types import Actor, Frame, Sign, Signals, TrafficLight
from roadscene2vec.types.actor import EGO_ID

FRAME_KEYS = ("ego", "actors", "pedestrians", "trafficlights", "signs", "lane")
_SIGNALS = ("left_blinker", "right_blinker", "brake")


def _entries(where: Where, value: Any) -> Mapping[str, Any]:
    repeated = duplicates_of(value)
    if repeated:
        raise where.child(repeated[0]).error("duplicate actor id; expected each id once per frame")
    return f.obj(where, value)


def _exact_actor(where: Where, extra: Mapping[str, Any]) -> tuple[Actor, int | None]:
    def req(key: str) -> tuple[Where, Any]:
        return f.field(where, extra, key)

    def opt(key: str) -> tuple[Where, Any]:
        return f.field(where, extra, key, None)

    signals_where, signals = req("signals")
    signals = f.obj(signals_where, signals)
    flags = {key: f.optional_boolean(*f.field(signals_where, signals, key, None)) for key in _SIGNALS}
    actor = Actor(
        actor_id=f.string(*req("actor_id")),
        kind=f.string(*req("kind")),
        position_m=f.vector(*req("position_m")),
        heading_rad=f.number(*req("heading_rad")),
        velocity_mps=f.vector(*req("velocity_mps")),
        size_m=f.vector(*req("size_m")),
        acceleration_mps2=f.optional_vector(*opt("acceleration_mps2")),
        pitch_rad=f.number(*req("pitch_rad")),
        roll_rad=f.number(*req("roll_rad")),
        angular_velocity_radps=f.optional_vector(*opt("angular_velocity_radps")),
        lane_index=f.optional_integer(*opt("lane_index")),
        lane_id=f.optional_integer(*opt("lane_id")),
        road_id=f.optional_integer(*opt("road_id")),
        signals=Signals(**flags),
        name=f.string(*req("name")),
    )
    return actor, f.optional_integer(*opt("index"))


@contextmanager
def _located(where: Where) -> Iterator[None]:
    """Turn the data model's :class:`ValidationError` into a :class:`SourceFormatError` at ``where``."""
    try:
        yield
    except ValidationError as exc:
        raise where.error(str(exc)) from exc


def _exact_record(where: Where, record: Mapping[str, Any]) -> tuple[Where, Mapping[str, Any]] | None:
    """The ``rs2v`` object of a record written by roadscene2vec (``None`` for original records)."""
    if "rs2v" not in record:
        return None
    extra_where, extra = f.field(where, record, "rs2v")
    return extra_where, f.obj(extra_where, extra)


def _placement(where: Where, record: Mapping[str, Any]) -> tuple[tuple[float, float, float], float]:
    """World position [m] and heading [rad] of an original record (``location``, yaw of ``rotation``)."""
    position = carla_to_world(f.vector(*f.field(where, record, "location")))
    yaw = f.vector(*f.field(where, record, "rotation"))[0]
    return position, yaw_deg_to_heading_rad(yaw)


def decode_actor(where: Where, value: Any, actor_id: str, bucket: str) -> tuple[Actor, int | None]:
    """Decode one road-user record found under ``bucket`` (``ego``, ``actors``, ``pedestrians``).

    Returns:
        The actor and its position in the frame's actor list when the record says (ours), else None.
    """
    record = f.obj(where, value)
    with _located(where):
        exact = _exact_record(where, record)
        if exact is not None:
            return _exact_actor(*exact)
        name_where, name = f.field(where, record, "name")
        kind = actor_kind_from_name(name, name_where, bucket=bucket)
        position, heading = _placement(where, record)
        _, roll, pitch = f.vector(*f.field(where, record, "rotation"))
        omega = f.optional_vector(*f.field(where, record, "ang_velocity", None))
        actor = Actor(
            actor_id=actor_id,
            kind=kind,
            position_m=position,
            heading_rad=heading,
            velocity_mps=carla_to_world(f.vector(*f.field(where, record, "velocity"))),
            size_m=DEFAULT_SIZE_M[kind],
            pitch_rad=pitch_deg_to_rad(pitch),
            roll_rad=roll_deg_to_rad(roll),
            angular_velocity_radps=None if omega is None else angular_velocity_to_world(omega),
            lane_index=f.optional_integer(*f.field(where, record, "lane_idx", None)),
            lane_id=f.optional_integer(*f.field(where, record, "lane_id", None)),
            road_id=f.optional_integer(*f.field(where, record, "road_id", None)),
            name=name,
        )
        return actor, None


def _light(where: Where, value: Any, light_id: str) -> TrafficLight:
    record = f.obj(where, value)
    with _located(where):
        exact = _exact_record(where, record)
        if exact is not None:
            ew, extra = exact
            return TrafficLight(
                light_id=light_id,
                position_m=f.vector(*f.field(ew, extra, "position_m")),
                state=f.string(*f.field(ew, extra, "state")),
                heading_rad=f.number(*f.field(ew, extra, "heading_rad")),
                name=f.string(*f.field(ew, extra, "name")),
            )
        position, heading = _placement(where, record)
        name = f.string(*f.field(where, record, "name", "Traffic Light"))
        return TrafficLight(light_id=light_id, position_m=position, heading_rad=heading, name=name)


def _sign(where: Where, value: Any, sign_id: str) -> Sign:
    record = f.obj(where, value)
    with _located(where):
        exact = _exact_record(where, record)
        if exact is not None:
            ew, extra = exact
            return Sign(
                sign_id=sign_id,
                position_m=f.vector(*f.field(ew, extra, "position_m")),
                kind=f.string(*f.field(ew, extra, "kind")),
                value=f.optional_number(*f.field(ew, extra, "value", None)),
                heading_rad=f.number(*f.field(ew, extra, "heading_rad")),
                name=f.string(*f.field(ew, extra, "name")),
            )
        name = f.string(*f.field(where, record, "name"))
        kind, number = sign_kind_from_name(name)
        position, heading = _placement(where, record)
        return Sign(sign_id=sign_id, position_m=position, kind=kind, value=number, heading_rad=heading, name=name)


def _road_users(where: Where, record: Mapping[str, Any]) -> tuple[Actor, ...]:
    decoded: list[tuple[int | None, int, Actor]] = []
    for bucket in ("actors", "pedestrians"):
        bucket_where, value = f.field(where, record, bucket)
        for actor_id, item in _entries(bucket_where, value).items():
            actor, index = decode_actor(bucket_where.child(actor_id), item, actor_id, bucket)
            decoded.append((index, len(decoded), actor))
    if decoded and all(index is not None for index, _, _ in decoded):
        decoded.sort(key=lambda item: (item[0], item[1]))  # our writer's original order
    return tuple(actor for _, _, actor in decoded)


def decode_frame(where: Where, frame_index: int, value: Any, timestamp_s: float) -> Frame:
    """Decode one frame dictionary.

    Args:
        where: Location of the frame (file and frame number; empty key).
        frame_index: The frame number (the dictionary's key in the file).
        value: The decoded frame dictionary.
        timestamp_s: Time of the frame since the start of the clip [s].

    Raises:
        SourceFormatError: A key is missing or mistyped, a number is NaN/inf, an id repeats, an
            actor's name cannot be typed, or the values break the data model's rules.
    """
    record = f.obj(where, value)
    for key in FRAME_KEYS:
        f.field(where, record, key)
    ego_where, ego_value = f.field(where, record, "ego")
    ego, _ = decode_actor(ego_where, ego_value, EGO_ID, "ego")
    ego_record = f.obj(ego_where, ego_value)
    orig = f.optional_integer(*f.field(ego_where, ego_record, "orig_lane_idx", None))
    invading = f.optional_integer(*f.field(ego_where, ego_record, "invading_lane", None))
    actors = _road_users(where, record)
    lights_where, lights_value = f.field(where, record, "trafficlights")
    lights = tuple(
        _light(lights_where.child(key), item, key)
        for key, item in _entries(lights_where, lights_value).items()
    )
    signs_where, signs_value = f.field(where, record, "signs")
    signs = tuple(
        _sign(signs_where.child(key), item, key) for key, item in _entries(signs_where, signs_value).items()
    )
    lanes = decode_lanes(where.child("lane"), record["lane"], ego)
    with _located(where):
        return Frame(
            frame_index=frame_index,
            timestamp_s=timestamp_s,
            ego=ego,
            actors=actors,
            lights=lights,
            signs=signs,
            lanes=lanes,
            ego_orig_lane_index=orig,
            ego_invading_lane=invading,
        )
