"""Hand-made scenes for the render examples, tests and benchmark: a curved six-lane highway with
traffic, and an urban crossroads with traffic lights, signs, pedestrians and a cyclist.
Deterministic: the same arguments always give the same scene.
"""

from __future__ import annotations

import math

import numpy as np

from roadscene2vec.types import (
    Actor,
    ActorKind,
    Frame,
    LaneMarking,
    LightState,
    Sign,
    Signals,
    SignKind,
    TrafficLight,
)
from roadscene2vec.types.road import LaneShape, RoadMap

#: Typical ``(length, width, height)`` [m] per kind (SUMO's default vehicle types).
SIZES: dict[ActorKind, tuple[float, float, float]] = {
    ActorKind.CAR: (4.5, 1.8, 1.5),
    ActorKind.TRUCK: (7.1, 2.4, 3.2),
    ActorKind.BUS: (12.0, 2.5, 3.2),
    ActorKind.MOTORCYCLE: (2.2, 0.9, 1.5),
    ActorKind.BICYCLE: (1.6, 0.65, 1.7),
    ActorKind.PEDESTRIAN: (0.3, 0.5, 1.75),
}
LANE_M = 3.6
_RADIUS_M = 900.0  # highway curve radius


def _curve(s: np.ndarray, offset_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Point ``[K, 2]`` and heading ``[K]`` at arc length ``s`` of a left curve, offset to the left."""
    angle = s / _RADIUS_M
    r = _RADIUS_M - offset_m
    points = np.stack([r * np.sin(angle), _RADIUS_M - r * np.cos(angle)], axis=1)
    return points, angle


def highway_road(length_m: float = 900.0) -> RoadMap:
    """Three lanes each way on a gentle left curve, with a grass median (eastbound starts at x=0)."""
    s = np.linspace(-length_m / 2, length_m / 2, 181)
    lanes = []
    for index in range(3):  # 0 = leftmost (fast) lane
        offset = -(1.5 + LANE_M * (index + 0.5))
        line, _ = _curve(s, offset)
        left = LaneMarking.SOLID if index == 0 else LaneMarking.BROKEN
        right = LaneMarking.SOLID if index == 2 else LaneMarking.BROKEN
        lanes.append(LaneShape(f"east_{index}", line, LANE_M, left, right))
        back, _ = _curve(s[::-1], -offset)
        lanes.append(LaneShape(f"west_{index}", back, LANE_M, left, right))
    return RoadMap(tuple(lanes))


def _on_highway(s_m: float, lane: int, eastbound: bool) -> tuple[tuple[float, float, float], float]:
    offset = -(1.5 + LANE_M * (lane + 0.5))
    point, heading = _curve(np.array([s_m]), offset if eastbound else -offset)
    yaw = float(heading[0]) + (0.0 if eastbound else math.pi)
    return (float(point[0, 0]), float(point[0, 1]), 0.0), yaw


def _traffic(num_vehicles: int, seed: int, ego_s_m: float) -> list[tuple[str, ActorKind, int, bool, float, Signals]]:
    """Seeded placements ``(id, kind, lane, eastbound, arc length [m], signals)`` without overlaps."""
    rng = np.random.default_rng(seed)
    kinds = [ActorKind.CAR] * 14 + [ActorKind.TRUCK] * 3 + [ActorKind.BUS, ActorKind.MOTORCYCLE]
    taken: list[tuple[int, bool, float]] = [(1, True, ego_s_m)]
    out = []
    while len(out) < num_vehicles:
        eastbound = bool(rng.random() < 0.7)
        lane = int(rng.integers(0, 3))
        s = ego_s_m + float(rng.uniform(-30.0, 140.0))
        kind = kinds[int(rng.integers(0, len(kinds)))]
        if any(lt == lane and e == eastbound and abs(st - s) < SIZES[kind][0] + 6.0 for lt, e, st in taken):
            continue
        taken.append((lane, eastbound, s))
        signals = Signals(left_blinker=bool(rng.random() < 0.1), right_blinker=False, brake=bool(rng.random() < 0.3))
        out.append((f"veh{len(out)}", kind, lane, eastbound, s, signals))
    return out


def _highway_frame(index: int, t: float, ego_s_m: float, traffic, speeds_mps) -> Frame:
    position, heading = _on_highway(ego_s_m, 1, True)
    ego = Actor("ego", ActorKind.CAR, position, heading, velocity_mps=(30.0, 0.0, 0.0), size_m=SIZES[ActorKind.CAR])
    actors = []
    for (actor_id, kind, lane, eastbound, s, signals), speed in zip(traffic, speeds_mps, strict=True):
        pos, yaw = _on_highway(s + (speed if eastbound else -speed) * t, lane, eastbound)
        actors.append(Actor(actor_id, kind, pos, yaw, velocity_mps=(speed * math.cos(yaw), speed * math.sin(yaw), 0.0),
                            size_m=SIZES[kind], signals=signals))
    return Frame(index, t, ego, tuple(actors))


def highway_scene(num_vehicles: int = 20, seed: int = 0, ego_s_m: float = 0.0) -> tuple[Frame, RoadMap]:
    """Ego in the middle eastbound lane with ``num_vehicles`` others around it."""
    traffic = _traffic(num_vehicles, seed, ego_s_m)
    return _highway_frame(0, 0.0, ego_s_m, traffic, [0.0] * len(traffic)), highway_road()


def highway_clip(num_frames: int = 100, num_vehicles: int = 20, seed: int = 0,
                 fps_hz: float = 10.0) -> tuple[list[Frame], RoadMap]:
    """Frames of :func:`highway_scene` with everybody driving along their lanes (ego at 30 m/s,
    the others at seeded 22-34 m/s); blinkers flash with time."""
    traffic = _traffic(num_vehicles, seed, 0.0)
    speeds = np.random.default_rng(seed + 1).uniform(22.0, 34.0, len(traffic)).tolist()
    frames = [_highway_frame(i, i / fps_hz, 30.0 * i / fps_hz, traffic, speeds) for i in range(num_frames)]
    return frames, highway_road()


def _arm(name: str, start: tuple[float, float], end: tuple[float, float], width: float,
         left: LaneMarking, right: LaneMarking, **flags: bool) -> LaneShape:
    return LaneShape(name, np.array([start, end], dtype=np.float64), width, left, right, **flags)


def urban_road(arm_m: float = 120.0) -> RoadMap:
    """A crossroads at the origin: one lane each way (3.4 m), 2.5 m sidewalks, zebra crossings."""
    w, walk, half = 3.4, 2.5, 3.4
    inner = half + 4.5  # where the arms meet the junction square
    lanes = []
    for axis in ("x", "y"):
        for sign in (1.0, -1.0):
            def p(a: float, b: float, axis: str = axis) -> tuple[float, float]:
                return (a, b) if axis == "x" else (b, a)
            far, near = sign * arm_m, sign * inner
            tag = f"{axis}{'+' if sign > 0 else '-'}"
            # Outbound lane (away from the junction) and inbound lane, right-hand traffic.
            lanes.append(_arm(f"{tag}_out", p(near, -sign * w / 2), p(far, -sign * w / 2), w,
                              LaneMarking.BROKEN, LaneMarking.SOLID))
            lanes.append(_arm(f"{tag}_in", p(far, sign * w / 2), p(near, sign * w / 2), w,
                              LaneMarking.BROKEN, LaneMarking.SOLID))
            for side in (1.0, -1.0):
                lanes.append(_arm(f"{tag}_walk{int(side)}", p(sign * half, side * (half + walk / 2)),
                                  p(far, side * (half + walk / 2)), walk, LaneMarking.NONE, LaneMarking.NONE,
                                  is_sidewalk=True))
            lanes.append(_arm(f"{tag}_cross", p(sign * (inner - 2.2), -half), p(sign * (inner - 2.2), half), 3.0,
                              LaneMarking.NONE, LaneMarking.NONE, is_crossing=True))
    corner = inner
    junction = np.array([[-corner, -half], [-half, -half], [-half, -corner], [half, -corner], [half, -half],
                         [corner, -half], [corner, half], [half, half], [half, corner], [-half, corner],
                         [-half, half], [-corner, half]])
    return RoadMap(tuple(lanes), (junction,))


def urban_scene(light_state: LightState = LightState.RED, timestamp_s: float = 0.0) -> tuple[Frame, RoadMap]:
    """Ego approaching the crossroads from the west, with lights, signs, pedestrians and a cyclist."""
    size = SIZES
    ego = Actor("ego", ActorKind.CAR, (-29.0, -1.7, 0.0), 0.0, velocity_mps=(6.0, 0.0, 0.0), size_m=size[ActorKind.CAR])
    cross = {LightState.RED: LightState.GREEN, LightState.GREEN: LightState.RED}.get(light_state, light_state)
    actors = [
        Actor("car_lead", ActorKind.CAR, (-12.5, -1.7, 0.0), 0.0, size_m=size[ActorKind.CAR],
              signals=Signals(brake=True)),
        Actor("bus_oncoming", ActorKind.BUS, (22.0, 1.7, 0.0), math.pi, size_m=size[ActorKind.BUS]),
        Actor("car_cross", ActorKind.CAR, (1.7, -14.0, 0.0), math.pi / 2, size_m=size[ActorKind.CAR],
              signals=Signals(left_blinker=True)),
        Actor("truck_cross", ActorKind.TRUCK, (-1.7, 15.0, 0.0), -math.pi / 2, size_m=size[ActorKind.TRUCK]),
        Actor("car_parked", ActorKind.CAR, (-40.0, 1.7, 0.0), math.pi, size_m=size[ActorKind.CAR]),
        Actor("cyclist", ActorKind.BICYCLE, (-19.0, -2.8, 0.0), 0.0, velocity_mps=(4.0, 0.0, 0.0),
              size_m=size[ActorKind.BICYCLE]),
        Actor("moto", ActorKind.MOTORCYCLE, (40.0, 1.6, 0.0), math.pi, size_m=size[ActorKind.MOTORCYCLE]),
    ]
    walkers = [((-5.6, -2.0), math.pi / 2, 1.2), ((-5.4, 1.2), -math.pi / 2, 1.1), ((-12.0, -4.7), 0.0, 1.3),
               ((-18.0, 4.6), math.pi, 1.0), ((6.0, -5.2), math.pi / 2, 0.0), ((9.0, 4.8), 0.0, 1.4),
               ((-30.0, -4.4), 0.0, 1.2)]
    for index, ((x, y), yaw, speed) in enumerate(walkers):
        actors.append(Actor(f"ped{index}", ActorKind.PEDESTRIAN, (x, y, 0.0), yaw,
                            velocity_mps=(speed * math.cos(yaw), speed * math.sin(yaw), 0.0),
                            size_m=size[ActorKind.PEDESTRIAN]))
    lights = (
        TrafficLight("tl_west", (-8.6, -4.2, 0.0), light_state, math.pi),
        TrafficLight("tl_east", (8.6, 4.2, 0.0), light_state, 0.0),
        TrafficLight("tl_south", (4.2, -8.6, 0.0), cross, -math.pi / 2),
        TrafficLight("tl_north", (-4.2, 8.6, 0.0), cross, math.pi / 2),
        TrafficLight("tl_far", (4.6, -4.6, 0.0), light_state, math.pi),
    )
    signs = (
        Sign("speed30", (-32.0, -4.6, 0.0), SignKind.SPEED_LIMIT, 30.0, math.pi),
        Sign("stop1", (-4.8, 13.0, 0.0), SignKind.STOP, None, math.pi / 2),
        Sign("yield1", (13.0, 4.9, 0.0), SignKind.YIELD, None, 0.0),
        Sign("info", (-48.0, -4.6, 0.0), SignKind.OTHER, None, math.pi),
    )
    return Frame(0, timestamp_s, ego, tuple(actors), lights, signs), urban_road()

