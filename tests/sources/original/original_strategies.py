"""Hypothesis strategies for random but valid clips (data-model objects)."""

from __future__ import annotations

from hypothesis import strategies as st

from roadscene2vec.types import (
    Actor,
    ActorKind,
    Clip,
    Frame,
    Labels,
    Lane,
    LaneLayout,
    LaneMarking,
    LightState,
    Sign,
    Signals,
    SignKind,
    TrafficLight,
    Waypoint,
)

coord = st.floats(min_value=-1e5, max_value=1e5, allow_nan=False, allow_infinity=False)
angle = st.floats(min_value=-10.0, max_value=10.0, allow_nan=False, allow_infinity=False)
positive = st.floats(min_value=0.01, max_value=50.0, allow_nan=False, allow_infinity=False)
vec3 = st.tuples(coord, coord, coord)
small_int = st.integers(min_value=-1000, max_value=1000)
text = st.text(max_size=12)
ident = st.text(alphabet="abcdefghij0123456789_-", min_size=1, max_size=6)


@st.composite
def actors(draw, actor_id: str) -> Actor:
    return Actor(
        actor_id=actor_id,
        kind=draw(st.sampled_from(ActorKind)),
        position_m=draw(vec3),
        heading_rad=draw(angle),
        velocity_mps=draw(vec3),
        size_m=draw(st.tuples(positive, positive, positive)),
        acceleration_mps2=draw(st.none() | vec3),
        pitch_rad=draw(angle),
        roll_rad=draw(angle),
        angular_velocity_radps=draw(st.none() | st.tuples(angle, angle, angle)),
        lane_index=draw(st.none() | st.integers(0, 5)),
        lane_id=draw(st.none() | small_int),
        road_id=draw(st.none() | small_int),
        signals=Signals(*(draw(st.none() | st.booleans()) for _ in range(3))),
        name=draw(text),
    )


waypoints = st.builds(
    Waypoint,
    position_m=vec3,
    lane_id=st.none() | small_int,
    road_id=st.none() | small_int,
    width_m=positive,
    lane_type=text,
    left_marking=st.sampled_from(LaneMarking),
    right_marking=st.sampled_from(LaneMarking),
    lane_change=text,
    is_junction=st.booleans(),
)


@st.composite
def layouts(draw) -> LaneLayout:
    count = draw(st.integers(0, 3))
    lanes = tuple(
        Lane(
            index=i,
            current=draw(waypoints),
            ahead=tuple(draw(st.lists(waypoints, max_size=2))),
            behind=tuple(draw(st.lists(waypoints, max_size=2))),
        )
        for i in range(count)
    )
    ego = draw(st.none() | st.integers(0, count - 1)) if count else None
    return LaneLayout(lanes, ego)


lights = st.builds(
    TrafficLight,
    light_id=ident,
    position_m=vec3,
    state=st.sampled_from(LightState),
    heading_rad=angle,
    name=text,
)
signs = st.builds(
    Sign, sign_id=ident, position_m=vec3, kind=st.sampled_from(SignKind),
    value=st.none() | positive, heading_rad=angle, name=text,
)  # fmt: skip


@st.composite
def frames(draw, frame_index: int, timestamp_s: float, ego_id: str) -> Frame:
    ids = draw(st.lists(ident.filter(lambda s: s != ego_id), max_size=4, unique=True))
    return Frame(
        frame_index=frame_index,
        timestamp_s=timestamp_s,
        ego=draw(actors(ego_id)),
        actors=tuple(draw(actors(i)) for i in ids),
        lights=tuple(draw(st.lists(lights, max_size=2, unique_by=lambda light: light.light_id))),
        signs=tuple(draw(st.lists(signs, max_size=2, unique_by=lambda sign: sign.sign_id))),
        lanes=draw(st.none() | layouts()),
        ego_orig_lane_index=draw(st.none() | st.integers(0, 5)),
        ego_invading_lane=draw(st.none() | st.integers(-1, 6)),
    )


json_scalars = st.none() | st.booleans() | st.integers(-(10**9), 10**9) | coord | text
json_values = st.recursive(
    json_scalars,
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(text, inner, max_size=3),
    max_leaves=8,
)


@st.composite
def labels(draw, frame_indices: list[int]) -> Labels:
    rated = draw(st.booleans())
    collision = draw(st.none() | st.booleans())
    return Labels(
        risk_mean=draw(st.floats(1.0, 5.0)) if rated else None,
        risk_count=draw(st.integers(1, 9)) if rated else 0,
        risky_threshold=draw(st.floats(1.0, 5.0)),
        collision=collision,
        collision_frame=draw(st.none() | st.sampled_from(frame_indices)) if collision else None,
    )


@st.composite
def clips(draw) -> Clip:
    number = draw(st.integers(0, 10**6))
    suffix = draw(
        st.none() | st.text(alphabet="abcdefghijklmnopqrstuvwxyz_0123456789", min_size=1, max_size=8)
    )
    clip_id = str(number) if suffix is None else f"{number}_{suffix}"
    indices = sorted(draw(st.sets(st.integers(0, 10**7), min_size=1, max_size=3)))
    period = draw(st.floats(0.001, 1.0))
    derived = draw(st.booleans())
    stamps = (
        [(i - indices[0]) * period for i in indices]
        if derived
        else sorted(draw(st.lists(coord, min_size=len(indices), max_size=len(indices))))
    )
    ego_id = draw(ident)
    return Clip(
        clip_id=clip_id,
        frames=tuple(draw(frames(i, t, ego_id)) for i, t in zip(indices, stamps, strict=True)),
        frame_period_s=period,
        labels=draw(labels(indices)),
        metadata=draw(st.dictionaries(text, json_values, max_size=3)),
        ignored=draw(st.booleans()),
    )
