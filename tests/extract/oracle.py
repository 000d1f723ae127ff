"""A plain, per-pair reference implementation of both rule sets (the tests' oracle).

Written from docs/extraction-rules.md and the behaviour spec §3 without looking at the vectorised
code's structure: Python floats and ``math``, one pair at a time, world coordinates for the
default rules, networkx for compat's edge order. Slow on purpose; obviously correct is the goal.

Default rules work in float64 while the extractor uses float32, so a pair whose distance, angle or
lane offset lies within ``TOL`` of a decision boundary is reported in ``OracleGraph.ambiguous``;
the tests do not compare edges of such pairs (nor the lanes of a frame with an ambiguous lane).
"""

from __future__ import annotations

import itertools
import math
import re
from dataclasses import dataclass, field

import networkx as nx

from roadscene2vec.types import Frame

TOL = 1e-3  # metres, or degrees for angles


@dataclass
class Node:
    id: str
    kind: str
    x: float = math.nan  # world position [m]
    y: float = math.nan
    z: float = math.nan
    heading: float = math.nan
    vx: float = 0.0
    vy: float = 0.0
    width: float = 0.5
    lane_index: int | None = None


@dataclass
class OracleGraph:
    node_ids: list[str]
    node_kinds: list[str]
    values: dict[str, tuple[float, ...]]  # id -> (x_ego, y_ego, vx_ego, vy_ego, heading_ego, distance)
    edges: list[tuple[str, str, str]]  # (source id, relation name, target id)
    ambiguous: set[frozenset[str]] = field(default_factory=set)
    lanes_ambiguous: bool = False


# --------------------------------------------------------------------------- shared helpers


def ego_frame_values(node: Node, ego: Node) -> tuple[float, ...]:
    c, s = math.cos(ego.heading), math.sin(ego.heading)
    dx, dy = node.x - ego.x, node.y - ego.y
    dvx, dvy = node.vx - ego.vx, node.vy - ego.vy
    rel = node.heading - ego.heading
    rel = math.atan2(math.sin(rel), math.cos(rel))
    if rel <= -math.pi:
        rel = math.pi
    x, y = c * dx + s * dy, -s * dx + c * dy
    return (x, y, c * dvx + s * dvy, -s * dvx + c * dvy, rel, math.hypot(x, y))


def words(text):
    return " " + " ".join(w for w in re.split(r"[\s\-_.]+", text.lower()) if w) + " "


# --------------------------------------------------------------------------- default rules


def default_graph(frame: Frame, cfg) -> OracleGraph:
    unit = 0.3048 if cfg.units == "feet" else 1.0
    ego = frame.ego
    nodes = [Node("ego", cfg.ego_kind, *ego.position_m, ego.heading_rad, ego.velocity_mps[0], ego.velocity_mps[1],
                  ego.size_m[1], ego.lane_index)]
    for a in frame.actors:
        kind = None
        for k in cfg.node_kinds:
            if k in cfg.name_synonyms and a.name and any(
                    words(s) in words(a.name) for s in cfg.name_synonyms[k] if s.strip()):
                kind = k
                break
        if kind is None:
            kind = cfg.actor_kinds.get(a.kind.value)
        if kind is None:
            continue
        nodes.append(Node(f"{kind}_{a.actor_id}", kind, *a.position_m, a.heading_rad, a.velocity_mps[0],
                          a.velocity_mps[1], a.size_m[1], a.lane_index))
    if cfg.light_kind:
        for light in frame.lights:
            nodes.append(Node(f"{cfg.light_kind}_{light.light_id}", cfg.light_kind, *light.position_m, light.heading_rad))
    if cfg.sign_kind:
        for sign in frame.signs:
            nodes.append(Node(f"{cfg.sign_kind}_{sign.sign_id}", cfg.sign_kind, *sign.position_m, sign.heading_rad))
    e = nodes[0]
    values = {n.id: ego_frame_values(n, e) for n in nodes}
    graph = OracleGraph([n.id for n in nodes], [n.kind for n in nodes], values, [])

    lane_of, second_of, lane_count = default_lanes(frame, cfg, nodes, values, unit, graph)
    for n in nodes:
        for lane in (lane_of.get(n.id), second_of.get(n.id)):
            if lane is not None:
                graph.edges.append((n.id, cfg.lanes.relation, f"lane_{lane}"))
    for k in range(lane_count):
        graph.node_ids.append(f"lane_{k}")
        graph.node_kinds.append(cfg.lane_kind)
        graph.edges.append((f"lane_{k}", cfg.lanes.relation, "road"))
    graph.node_ids.append("road")
    graph.node_kinds.append(cfg.road_kind)

    def limit(family, ka, kb):
        for rule in cfg.pairs:
            a, b = rule.kinds
            ga = cfg.kind_groups.get(a, (a,))
            gb = cfg.kind_groups.get(b, (b,))
            if family in rule.relations and ((ka in ga and kb in gb) or (kb in ga and ka in gb)):
                return rule.max_distance * unit
        return None

    bins = [(b.relation, b.max_distance * unit) for b in cfg.proximity]
    gate = None
    for b in cfg.proximity:
        if b.relation == cfg.directional.gate_relation:
            gate = b.max_distance * unit

    def sector_of(ref, other):
        dx, dy = other.x - ref.x, other.y - ref.y
        u = dx * math.cos(ref.heading) + dy * math.sin(ref.heading)
        v = -dx * math.sin(ref.heading) + dy * math.cos(ref.heading)
        angle = math.degrees(math.atan2(v, u)) % 360.0
        near_bound = False
        found = None
        for sector in cfg.directional.sectors:
            for lo, hi in sector.ranges_deg:
                if lo <= angle < hi:
                    found = sector.relation
                for bound in (lo, hi):
                    gap = abs(angle - bound)
                    if min(gap, 360 - gap) < TOL:
                        near_bound = True
        return found, near_bound

    for a, b in itertools.combinations(nodes, 2):
        d = math.hypot(b.x - a.x, b.y - a.y)
        pair = frozenset((a.id, b.id))
        lim = limit("proximity", a.kind, b.kind)
        if lim is not None:
            if abs(d - lim) < TOL or any(abs(d - m) < TOL for _, m in bins):
                graph.ambiguous.add(pair)
            if d < lim:
                for rel, upper in bins:
                    if d < upper:
                        graph.edges += [(a.id, rel, b.id), (b.id, rel, a.id)]
                        break
        lim = limit("directional", a.kind, b.kind)
        if lim is not None:
            if gate is not None:
                lim = min(lim, gate)
            if abs(d - lim) < TOL or d < TOL:
                graph.ambiguous.add(pair)
            if 0 < d < lim:
                rel, unsure1 = sector_of(a, b)  # b seen from a: "b is rel of a"
                if rel:
                    graph.edges.append((b.id, rel, a.id))
                rel, unsure2 = sector_of(b, a)
                if rel:
                    graph.edges.append((a.id, rel, b.id))
                if unsure1 or unsure2:
                    graph.ambiguous.add(pair)
        lim = limit("lateral", a.kind, b.kind)
        if lim is not None:
            if abs(d - lim) < TOL:
                graph.ambiguous.add(pair)
            la, lb = lane_of.get(a.id), lane_of.get(b.id)
            if d < lim and la is not None and lb is not None and la != lb:
                graph.edges.append((b.id, cfg.lateral.left if lb < la else cfg.lateral.right, a.id))
                graph.edges.append((a.id, cfg.lateral.left if la < lb else cfg.lateral.right, b.id))
    return graph


def default_lanes(frame, cfg, nodes, values, unit, graph):
    """Lane per node id, second lane per node id, number of lanes."""
    lanes_cfg = cfg.lanes
    eligible = [n for n in nodes if n.kind in lanes_cfg.kinds]
    smax = (lanes_cfg.straddle_max_distance or 0.0) * unit
    ego = nodes[0]
    primary, second = {}, {}

    def unsure(value):
        if abs(value) < TOL:
            graph.lanes_ambiguous = True

    if frame.lanes is not None and frame.lanes.lanes:
        layout = frame.lanes.lanes
        count = len(layout)
        centres = []
        for lane in layout:
            px, py, _ = lane.current.position_m
            centres.append(-math.sin(ego.heading) * (px - ego.x) + math.cos(ego.heading) * (py - ego.y))
        ego_source = frame.lanes.ego_lane_index if frame.lanes.ego_lane_index is not None else ego.lane_index
        for n in eligible:
            y = values[n.id][1]
            source = ego_source if n.id == "ego" else n.lane_index
            if source is not None and 0 <= source < count:
                p = source
            else:
                p, best = None, math.inf
                for k, lane in enumerate(layout):
                    gap = abs(y - centres[k])
                    unsure(gap - lane.width_m / 2)
                    if gap <= lane.width_m / 2 and gap < best:
                        p, best = k, gap
            if p is None:
                continue
            primary[n.id] = p
            if lanes_cfg.straddle:
                unsure(values[n.id][5] - smax)
            if lanes_cfg.straddle and values[n.id][5] < smax:
                lean = y - centres[p]
                half = layout[p].width_m / 2 - n.width / 2
                unsure(lean - half)
                unsure(lean + half)
                if lean > half and p >= 1:
                    second[n.id] = p - 1
                elif lean < -half and p + 1 < count:
                    second[n.id] = p + 1
        invading = frame.ego_invading_lane
        if (lanes_cfg.straddle and "ego" in primary and invading is not None and 0 <= invading < count
                and invading != primary["ego"]):
            second["ego"] = invading
        return primary, second, count

    width = lanes_cfg.width * unit
    most = lanes_cfg.max_lanes_each_side
    offsets, extra = {}, {}
    for n in eligible:
        y = values[n.id][1]
        by_source = n.id != "ego" and n.lane_index is not None and ego.lane_index is not None
        if n.id == "ego":
            k = 0
        elif by_source:
            k = n.lane_index - ego.lane_index
        else:
            q = -y / width + 0.5
            unsure(q - round(q))
            k = math.floor(q)
        if abs(k) > most:
            continue
        offsets[n.id] = k
        if lanes_cfg.straddle and not by_source:
            unsure(values[n.id][5] - smax)
        if lanes_cfg.straddle and not by_source and values[n.id][5] < smax:
            lean = y + k * width
            half = width / 2 - n.width / 2
            unsure(lean - half)
            unsure(lean + half)
            k2 = k - 1 if lean > half else (k + 1 if lean < -half else None)
            if k2 is not None and abs(k2) <= most:
                extra[n.id] = k2
    invading = frame.ego_invading_lane
    if (lanes_cfg.straddle and "ego" in offsets and invading is not None and invading >= 0
            and ego.lane_index is not None and ego.lane_index >= 0 and invading != ego.lane_index and abs(invading - ego.lane_index) <= most):
        extra["ego"] = invading - ego.lane_index
    used = list(offsets.values()) + list(extra.values())
    if not used:
        return {}, {}, 0
    low = min(used)
    return ({i: k - low for i, k in offsets.items()}, {i: k - low for i, k in extra.items()}, max(used) - low + 1)


# --------------------------------------------------------------------------- compat rules


def snap(value):
    return float(round(value)) if abs(value - round(value)) < 1e-9 else value


def compat_type(name, cfg):
    for kind in cfg.node_kinds:
        if name == kind or name.lower() == kind:
            return kind
        for synonym in cfg.name_synonyms.get(kind, ()):
            if synonym in name or synonym in name.lower():
                return kind
    raise NameError(name)


def compat_graph(frame: Frame, cfg) -> OracleGraph:
    """The original's CARLA graph of ``frame``; edges in networkx order."""

    def carla(actor):  # (x, y, z) and yaw [deg] in CARLA's frame
        x, y, z = actor.position_m
        return (snap(x), snap(-y), snap(z)), snap(-math.degrees(actor.heading_rad))

    ego = frame.ego
    ego_lane = frame.lanes.ego_lane_index if frame.lanes is not None and frame.lanes.ego_lane_index is not None \
        else ego.lane_index
    g = nx.MultiDiGraph()
    info = {}
    g.add_node("Root Road")
    info["Root Road"] = ("road", None, None, None)
    loc, yaw = carla(ego)
    g.add_node("ego")
    info["ego"] = (cfg.ego_kind, loc, yaw, ego_lane)
    ego_cos, ego_sin = math.cos(math.radians(yaw)), math.sin(math.radians(yaw))
    for lane in ("lane_left", "lane_right", "lane_middle"):
        g.add_node(lane)
        info[lane] = ("lane", None, None, None)

    def add(s, rel, t):
        g.add_edge(s, t, label=rel)

    for lane in ("lane_left", "lane_right", "lane_middle"):
        add(lane, "isIn", "Root Road")
    add("ego", "isIn", "lane_middle")
    nodes_for_values = {"ego": ego}
    for a in frame.actors:
        if a.kind.value == "pedestrian":
            continue  # only the `actors` key (vehicles) becomes nodes
        kind = compat_type(a.name or a.kind.value, cfg)
        name = f"{kind.lower()}_{a.actor_id}"
        loc_a, yaw_a = carla(a)
        g.add_node(name)
        info[name] = (kind, loc_a, yaw_a, a.lane_index)
        nodes_for_values[name] = a
        new_y = (-loc_a[0]) * ego_sin + loc_a[1] * ego_cos
        ego_y = (-loc[0]) * ego_sin + loc[1] * ego_cos
        diff = new_y - ego_y
        threshold = cfg.lanes.threshold
        if diff < -threshold:
            add(name, "isIn", "lane_left")
        elif diff > threshold:
            add(name, "isIn", "lane_right")
        else:
            add(name, "isIn", "lane_middle")

    prox = {}
    dirs = {}
    for rule in cfg.pairs:
        for family in rule.relations:
            (prox if family == "proximity" else dirs)[tuple(rule.kinds)] = rule.max_distance

    def dist(a, b):
        la, lb = info[a][1], info[b][1]
        return math.sqrt((la[0] - lb[0]) ** 2 + (la[1] - lb[1]) ** 2 + (la[2] - lb[2]) ** 2)

    def direction(a, b):
        out = []
        yaw_a = info[a][2]
        x1, y1 = math.cos(math.radians(yaw_a)), math.sin(math.radians(yaw_a))
        x2, y2 = info[b][1][0] - info[a][1][0], info[b][1][1] - info[a][1][1]
        if x2 == 0 and y2 == 0:
            raise ZeroDivisionError((a, b))
        x2, y2 = x2 / math.sqrt(x2**2 + y2**2), y2 / math.sqrt(x2**2 + y2**2)
        degree = math.degrees(math.atan2(y2, x2)) - math.degrees(math.atan2(y1, x1))
        if degree < 0:
            degree += 360
        degree %= 360
        for sector in cfg.directional.sectors:
            for lo, hi in sector.ranges_deg:
                if lo <= degree <= hi:
                    out.append((b, sector.relation, a))
        lane_a, lane_b = info[a][3], info[b][3]
        if lane_a is not None and lane_b is not None:
            if lane_b < lane_a:
                out.append((b, cfg.lateral.left, a))
            elif lane_b > lane_a:
                out.append((b, cfg.lateral.right, a))
        return out

    for a, b in itertools.combinations(list(g.nodes), 2):
        if "Root Road" in (a, b):
            continue
        key = (info[a][0], info[b][0])
        if key in prox:
            d = dist(a, b)
            if d <= prox[key]:
                for s, t in ((a, b), (b, a)):
                    for bin_ in cfg.proximity:
                        if d <= bin_.max_distance:
                            add(s, bin_.relation, t)
                            break
        if key in dirs and dist(a, b) <= dirs[key]:
            for s, rel, t in direction(a, b) + direction(b, a):
                add(s, rel, t)
    ids = list(g.nodes)
    kinds = [info[i][0] for i in ids]
    values = {i: ego_frame_values(_as_node(nodes_for_values[i]), _as_node(ego)) for i in nodes_for_values}
    edges = [(s, data["label"], t) for s, t, data in g.edges(data=True)]
    return OracleGraph(ids, kinds, values, edges)


def _as_node(actor):
    return Node("", "", *actor.position_m, actor.heading_rad, actor.velocity_mps[0], actor.velocity_mps[1])
