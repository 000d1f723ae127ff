"""Scene builders and graph comparisons shared by the extraction tests."""

from __future__ import annotations

import math
from collections import Counter

import numpy as np
from hypothesis import strategies as st

from roadscene2vec.types import Actor, ActorKind, Frame, Lane, LaneLayout, Sign, TrafficLight, Waypoint
from roadscene2vec.types.graph import FrameGraph

CARLA_NAMES = ("Tesla Model3", "Audi Tt", "Carlamotors Carlacola", "Harley-Davidson Low Rider", "Bh Crossbike",
               "Kawasaki Ninja", "Dodge Charger Police", "Gazelle Omafiets", "Nissan Micra")


def car(actor_id: str, x: float, y: float, heading: float = 0.0, **kw) -> Actor:
    """A car at ``(x, y)`` [m] (world frame)."""
    kw.setdefault("kind", ActorKind.CAR)
    return Actor(actor_id, position_m=(x, y, kw.pop("z", 0.0)), heading_rad=heading, **kw)


def ego(x: float = 0.0, y: float = 0.0, heading: float = 0.0, **kw) -> Actor:
    """The ego (a car) at ``(x, y)``."""
    return car("ego", x, y, heading, **kw)


#: The timing relations of presets "risk" and "risk-path".
TIMING = ("TTC_Critical", "TTC_Short", "TTC_Long", "Headway_Critical", "Headway_Short", "Headway_Medium", "Headway_Long")


def moving(actor_id: str, x: float, y: float, speed: float, heading: float = 0.0, **kw) -> Actor:
    """A car at ``(x, y)`` [m] driving ``speed`` [m/s] along ``heading`` [rad]."""
    v = (speed * math.cos(heading), speed * math.sin(heading), 0.0)
    return car(actor_id, x, y, heading, velocity_mps=v, **kw)


def timing_edges(extractor, frame: Frame) -> dict:
    """The timing edges of one frame's graph, ``(source, relation, target) -> count``."""
    graph = extractor.extract_frames([frame]).frame(0)
    return {k: v for k, v in triples(graph, extractor.config.relations).items() if k[1] in TIMING}


def layout(centres_y: list[float], ego_lane: int, width: float = 3.5, x: float = 0.0) -> LaneLayout:
    """Straight lanes along world +x with centres at ``centres_y`` (left to right = decreasing y)."""
    return LaneLayout(tuple(Lane(i, Waypoint((x, y, 0.0), width_m=width)) for i, y in enumerate(centres_y)), ego_lane)


def lanes3() -> LaneLayout:
    """Three 3.5 m lanes along world +x, the ego in the middle one (index 1)."""
    return layout([3.5, 0.0, -3.5], ego_lane=1)


def triples(graph: FrameGraph, relations: tuple[str, ...]) -> Counter:
    """The graph's edges as a multiset of ``(source id, relation name, target id)``."""
    src, dst = graph.edge_index
    return Counter((graph.node_ids[s], relations[r], graph.node_ids[t])
                   for s, t, r in zip(src.tolist(), dst.tolist(), graph.edge_type.tolist(), strict=True))


def ordered_triples(graph: FrameGraph, relations: tuple[str, ...]) -> list[tuple[str, str, str]]:
    src, dst = graph.edge_index
    return [(graph.node_ids[s], relations[r], graph.node_ids[t])
            for s, t, r in zip(src.tolist(), dst.tolist(), graph.edge_type.tolist(), strict=True)]


def comparable(edges, oracle, cfg) -> Counter:
    """Edges minus those the oracle marks as numerically ambiguous."""
    lane_rels = {cfg.lanes.relation, cfg.lateral.left, cfg.lateral.right}

    def keep(edge):
        s, rel, t = edge
        if frozenset((s, t)) in oracle.ambiguous:
            return False
        return not (oracle.lanes_ambiguous and rel in lane_rels)

    return Counter(e for e in edges.elements() if keep(e)) if isinstance(edges, Counter) else \
        Counter(e for e in edges if keep(e))


def world(ego_actor_xy: tuple[float, float], heading: float, x: float, y: float) -> tuple[float, float]:
    """World position of the ego-frame point ``(x, y)``."""
    c, s = math.cos(heading), math.sin(heading)
    return ego_actor_xy[0] + c * x - s * y, ego_actor_xy[1] + s * x + c * y


@st.composite
def random_frames(draw, *, index: int = 0, max_actors: int = 8) -> Frame:
    """A generic frame (continuous random positions) with actors of every kind, lights and signs."""
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    kinds = draw(st.lists(st.sampled_from(list(ActorKind)), max_size=max_actors))
    has_layout = draw(st.booleans())
    heading = float(rng.uniform(-math.pi, math.pi))
    origin = tuple(float(v) for v in rng.uniform(-200, 200, 2))
    n_lanes = int(rng.integers(2, 5))
    ego_lane = int(rng.integers(0, n_lanes))
    ego_offset = float(rng.uniform(-1.2, 1.2))  # ego off its lane centre (lane changes)

    def lane_index(y_ego):
        k = ego_lane + math.floor(-(y_ego + ego_offset) / 3.5 + 0.5)
        return k if 0 <= k < n_lanes and rng.random() < 0.7 else None

    known = rng.random() < 0.5
    e = Actor("ego", ActorKind.CAR, (*origin, 0.0), heading, velocity_mps=tuple(rng.normal(0, 10, 2)) + (0.0,),
              lane_index=ego_lane if known or has_layout else None)
    actors = []
    for i, kind in enumerate(kinds):
        x, y = rng.uniform(-14, 14), rng.uniform(-11, 11)
        wx, wy = world(origin, heading, x, y)
        actors.append(Actor(str(100 + i), kind, (wx, wy, float(rng.uniform(-1, 1))),
                            heading + float(rng.normal(0, 0.6 if rng.random() < 0.7 else 3)),
                            velocity_mps=(*rng.normal(0, 10, 2), 0.0), size_m=(4.0, float(rng.uniform(0.5, 2.5)), 1.5),
                            lane_index=lane_index(y) if known or has_layout else None,
                            name=str(rng.choice(["", "Kawasaki Ninja", "Tesla Model3", "Bh Crossbike"]))))
    lights = tuple(TrafficLight(f"L{i}", (*world(origin, heading, *rng.uniform(-8, 8, 2)), 4.0),
                                heading_rad=float(rng.uniform(-3, 3))) for i in range(int(rng.integers(0, 3))))
    signs = tuple(Sign(f"S{i}", (*world(origin, heading, *rng.uniform(-8, 8, 2)), 2.0),
                       heading_rad=float(rng.uniform(-3, 3))) for i in range(int(rng.integers(0, 3))))
    lanes = None
    if has_layout:
        centres = [(ego_lane - k) * 3.5 - ego_offset for k in range(n_lanes)]
        lanes = LaneLayout(tuple(Lane(k, Waypoint((*world(origin, heading, 0.0, c), 0.0), width_m=3.5))
                                 for k, c in enumerate(centres)), ego_lane)
    invading = None
    if rng.random() < 0.3:
        invading = ego_lane + int(rng.choice([-1, 1]))
    return Frame(index, 0.1 * index, e, tuple(actors), lights, signs, lanes, ego_lane, invading)


@st.composite
def carla_frames(draw, *, index: int = 0, max_actors: int = 7) -> Frame:
    """A frame as the original recorder's integer data would give (our world frame, y = -y_carla)."""
    n = draw(st.integers(0, max_actors))
    cells = draw(st.lists(st.tuples(st.integers(-14, 14), st.integers(-14, 14)), min_size=n + 1, max_size=n + 1,
                          unique=True))
    yaw = st.one_of(st.sampled_from([0, 45, 90, 135, 180, -45, -90, -135, -180]), st.integers(-180, 180))
    lanes = st.one_of(st.none(), st.integers(0, 3))
    ex, ey = cells[0]
    e = Actor("ego", ActorKind.CAR, (ex, -ey, draw(st.integers(0, 1))), -math.radians(draw(yaw)),
              lane_index=draw(lanes), name="Tesla Model3")
    actors = []
    for i, (x, y) in enumerate(cells[1:]):
        kind = draw(st.sampled_from([ActorKind.CAR, ActorKind.CAR, ActorKind.PEDESTRIAN]))
        actors.append(Actor(str(1000 + i), kind, (x, -y, draw(st.integers(0, 2))), -math.radians(draw(yaw)),
                            lane_index=draw(lanes), name=draw(st.sampled_from(CARLA_NAMES))))
    return Frame(index, 0.05 * index, e, tuple(actors))
