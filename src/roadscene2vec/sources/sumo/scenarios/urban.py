"""``urban``: a town grid with traffic lights, stop/yield junctions, parking, pedestrians and cyclists.

Network (netconvert, one fixed layout): 3 × 3 junctions, 160 m apart east-west and 140 m
north-south. East-west main streets: 2 lanes per direction at 50 km/h, a parking strip and a
2.5 m sidewalk. North-south side streets: 1 lane per direction at 30 km/h and a 2 m sidewalk.
Junctions: six traffic lights, one ``priority`` (yield signs on the side street), two
``priority_stop`` (stop signs on the side street), one ``allway_stop``; pedestrian crossings at
every junction. Traffic around the ego: cars, vans, buses, trucks, motorcycles and bicycles on
random routes, parked cars on the parking strips and pedestrians walking between streets (they
use the crossings). The ego starts 70-110 m before a junction (3 s before recording) and drives on
for at least two more blocks; it keeps its lane.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from roadscene2vec.sources.sumo.network import NetworkSpec
from roadscene2vec.sources.sumo.roadmap import NetInfo
from roadscene2vec.sources.sumo.scenarios.base import (
    Scenario,
    ScenarioRun,
    choose,
    plain_file,
    xml_element,
)
from roadscene2vec.types.actor import EGO_ID

COLUMNS_X_M = (0.0, 160.0, 320.0)
ROWS_Y_M = (0.0, 140.0, 280.0)
FRINGE_M = 110.0
#: Junction types by (column, row).
JUNCTION_TYPES: dict[tuple[int, int], str] = {
    (0, 0): "traffic_light", (1, 0): "priority_stop", (2, 0): "traffic_light",
    (0, 1): "traffic_light", (1, 1): "traffic_light", (2, 1): "priority",
    (0, 2): "allway_stop", (1, 2): "traffic_light", (2, 2): "priority_stop",
}  # fmt: skip
_MAIN = {"numLanes": 3, "speed": 13.89, "priority": 3, "sidewalkWidth": 2.5}
_SIDE = {"numLanes": 1, "speed": 8.33, "priority": 2, "sidewalkWidth": 2.0}
PARKING_LANE = '<lane index="0" allow="custom1" width="2.30"/>'


def _street_nodes(kind: str, index: int) -> list[str]:
    """Node ids along one street from west to east (rows) or south to north (columns)."""
    if kind == "r":
        return [f"W{index}", *(f"J{c}{index}" for c in range(3)), f"E{index}"]
    return [f"S{index}", *(f"J{index}{r}" for r in range(3)), f"N{index}"]


def urban_edges() -> dict[str, tuple[str, str, str]]:
    """Edge id -> (from node, to node, kind ``"main"``/``"side"``).

    Ids: ``r<row>_<segment><e|w>`` for main streets, ``c<column>_<segment><n|s>`` for side streets.
    """
    edges = {}
    for kind, count, forward, backward in (("r", 3, "e", "w"), ("c", 3, "n", "s")):
        for index in range(count):
            nodes = _street_nodes(kind, index)
            for seg, (a, b) in enumerate(zip(nodes, nodes[1:], strict=False)):
                street = "main" if kind == "r" else "side"
                edges[f"{kind}{index}_{seg}{forward}"] = (a, b, street)
                edges[f"{kind}{index}_{seg}{backward}"] = (b, a, street)
    return edges


def urban_network() -> NetworkSpec:
    """The town grid."""
    nodes = []
    for (c, r), kind in JUNCTION_TYPES.items():
        nodes.append(xml_element("node", {"id": f"J{c}{r}", "x": COLUMNS_X_M[c], "y": ROWS_Y_M[r], "type": kind}))
    for r, y in enumerate(ROWS_Y_M):
        nodes.append(xml_element("node", {"id": f"W{r}", "x": -FRINGE_M, "y": y, "type": "dead_end"}))
        nodes.append(xml_element("node", {"id": f"E{r}", "x": COLUMNS_X_M[-1] + FRINGE_M, "y": y, "type": "dead_end"}))
    for c, x in enumerate(COLUMNS_X_M):
        nodes.append(xml_element("node", {"id": f"S{c}", "x": x, "y": -FRINGE_M, "type": "dead_end"}))
        nodes.append(xml_element("node", {"id": f"N{c}", "x": x, "y": ROWS_Y_M[-1] + FRINGE_M, "type": "dead_end"}))
    edges = []
    for edge_id, (a, b, street) in urban_edges().items():
        attrs = {"id": edge_id, "from": a, "to": b, **(_MAIN if street == "main" else _SIDE)}
        edges.append(xml_element("edge", attrs, PARKING_LANE if street == "main" else ""))
    options = ("--crossings.guess", "true", "--walkingareas", "true", "--junctions.corner-detail", "5",
               "--tls.default-type", "static")
    return NetworkSpec("urban-grid", plain_file("nodes", nodes), plain_file("edges", edges), options)


def straight_on(edge_id: str) -> str | None:
    """The edge straight ahead after ``edge_id`` (``None`` at the edge of the town)."""
    kind, rest = edge_id[0], edge_id[1:]
    index, seg_dir = rest.split("_")
    seg, direction = int(seg_dir[:-1]), seg_dir[-1]
    nxt = seg + 1 if direction in "en" else seg - 1
    return f"{kind}{index}_{nxt}{direction}" if 0 <= nxt <= 3 else None


class Urban(Scenario):
    """Town traffic around an ego on a main street."""

    name = "urban"
    injection_kinds = ("hard_brake", "cut_in", "unsafe_lane_change", "speeding", "red_light")

    def plan(self, rng: np.random.Generator, options: Mapping[str, Any]) -> dict[str, Any]:
        edges = urban_edges()
        starts = []
        for edge_id, (_, to_node, street) in edges.items():
            ahead = [e for e in (straight_on(edge_id),) if e]
            if street != "main" or not to_node.startswith("J") or not ahead or straight_on(ahead[0]) is None:
                continue
            junction = JUNCTION_TYPES[(int(to_node[1]), int(to_node[2]))]
            if options.get("injection") == "red_light" and junction != "traffic_light":
                continue
            starts.append(edge_id)
        start = choose(rng, sorted(starts))
        route = [start]
        while (nxt := straight_on(route[-1])) is not None:
            route.append(nxt)
        return {
            "ego_route": route,
            "ego_lane": int(rng.integers(2)),  # 0 right, 1 left driving lane
            "ego_to_junction_m": round(float(rng.uniform(70.0, 110.0)), 1),  # at insertion, before warm-up
            "vehicles": int(options.get("vehicles") or rng.integers(12, 19)),
            "parked": int(rng.integers(3, 8)),
            "pedestrians": int(rng.integers(6, 14)),
            "warmup_s": 3.0,
        }

    def network(self, plan: Mapping[str, Any]) -> NetworkSpec:
        return urban_network()

    def populate(self, api, net: NetInfo, run: ScenarioRun, rng: np.random.Generator) -> None:
        plan = run.plan
        route = list(plan["ego_route"])
        start = net.edges[route[0]]
        drive = start.drive_lanes
        ego_lane = drive[int(plan["ego_lane"])]
        ego_pos = max(start.length_m - float(plan["ego_to_junction_m"]), 32.0)
        api.route.add("ego_r", route)
        api.vehicle.add(EGO_ID, "ego_r", typeID="ego", depart="0", departLane=str(ego_lane),
                        departPos=f"{ego_pos:.1f}", departSpeed="desired")
        placer = _Placer(api, net, rng)
        placer.occupied[(route[0], ego_lane)] = [ego_pos]
        other = drive[1 - int(plan["ego_lane"])]
        keys = {}
        roles = [("leader", ego_lane, rng.uniform(25.0, 35.0)), ("neighbour", other, rng.uniform(18.0, 28.0)),
                 ("follower", other, -rng.uniform(10.0, 20.0))]
        if plan.get("injection") == "red_light":
            roles = roles[1:]  # a leader would stop at the light and hold the ego back
        for role, lane, offset in roles:
            pos = ego_pos + float(offset)
            if 2.0 < pos < start.length_m - 5.0:
                vehicle_id = placer.vehicle(route[0], lane, pos, "car", route=route, clearance_m=12.0)
                if vehicle_id is not None:
                    keys[role] = vehicle_id
        if plan.get("injection") == "red_light":
            foe = self._foe(api, net, placer, route[0], rng)
            if foe is not None:
                keys["foe"] = foe
        plan["key_vehicles"] = keys
        nearby = self._nearby_edges(net, start)
        for _ in range(int(plan["vehicles"])):
            edge_id = choose(rng, nearby)
            info = net.edges[edge_id]
            vtype = choose(rng, ["car", "van", "bus", "truck", "motorcycle", "bicycle"],
                           [0.68, 0.08, 0.04, 0.03, 0.09, 0.08])
            lane = info.drive_lanes[0] if vtype in ("bicycle", "bus", "truck") else choose(rng, info.drive_lanes)
            placer.vehicle(edge_id, lane, float(rng.uniform(5.0, info.length_m - 10.0)), vtype)
        for _ in range(int(plan["parked"])):
            edge_id = choose(rng, [e for e in nearby if e.startswith("r")])
            info = net.edges[edge_id]
            placer.parked(edge_id, float(rng.uniform(10.0, info.length_m - 15.0)))
        for _ in range(int(plan["pedestrians"])):
            placer.pedestrian(choose(rng, nearby), choose(rng, nearby))
        run.state["parked"] = placer.parked_ids

    def start(self, api, net: NetInfo, run: ScenarioRun) -> None:
        """Park the parked cars (stops can only be set once they are on the road)."""
        for vehicle_id, edge_id, lane, pos in run.state.get("parked", []):
            if vehicle_id in api.vehicle.getIDList():
                api.vehicle.setStop(vehicle_id, edge_id, pos=pos, laneIndex=lane, duration=100000.0)

    @staticmethod
    def _nearby_edges(net: NetInfo, start) -> list[str]:
        origin = start.lane_shapes[start.drive_lanes[0]][-1]
        out = []
        for edge_id, info in sorted(net.edges.items()):
            if info.internal or info.length_m < 30.0:
                continue
            shape = info.lane_shapes[info.drive_lanes[0]]
            if float(np.min(np.hypot(*(shape - origin).T))) < 220.0:
                out.append(edge_id)
        return out

    @staticmethod
    def _foe(api, net: NetInfo, placer: _Placer, ego_edge: str, rng: np.random.Generator) -> str | None:
        """A vehicle on a side approach of the ego's next junction, driving straight across."""
        junction = urban_edges()[ego_edge][1]
        approaches = [e for e, (_, to, street) in urban_edges().items()
                      if to == junction and street != urban_edges()[ego_edge][2] and straight_on(e)]
        if not approaches:
            approaches = [e for e, (frm, to, _) in urban_edges().items()
                          if to == junction and e[0] != ego_edge[0] and straight_on(e)]
        if not approaches:
            return None
        edge_id = choose(rng, sorted(approaches))
        info = net.edges[edge_id]
        route = [edge_id, straight_on(edge_id)]
        pos = max(info.length_m - float(rng.uniform(45.0, 65.0)), 2.0)
        return placer.vehicle(edge_id, info.drive_lanes[-1], pos, "car", route=route, clearance_m=10.0)


class _Placer:
    """Adds vehicles, parked cars and pedestrians, keeping vehicles apart on each lane."""

    def __init__(self, api, net: NetInfo, rng: np.random.Generator) -> None:
        self.api, self.net, self.rng = api, net, rng
        self.occupied: dict[tuple[str, int], list[float]] = {}
        self.count = 0
        self.parked_ids: list[tuple[str, str, int, float]] = []
        self.fringe = sorted(e for e, (_, to, _) in urban_edges().items() if not to.startswith("J"))

    def _free(self, edge_id: str, lane: int, pos: float, clearance_m: float) -> bool:
        taken = self.occupied.setdefault((edge_id, lane), [])
        if any(abs(pos - other) < clearance_m for other in taken):
            return False
        taken.append(pos)
        return True

    def vehicle(self, edge_id: str, lane: int, pos: float, vtype: str, *, route: list[str] | None = None,
                clearance_m: float = 20.0) -> str | None:
        """Add a vehicle (on a random route to the town's edge unless ``route`` is given)."""
        if not self._free(edge_id, lane, pos, clearance_m):
            return None
        if route is None:
            destination = self.fringe[int(self.rng.integers(len(self.fringe)))]
            found = self.api.simulation.findRoute(edge_id, destination, vType=vtype)
            if not found.edges:
                return None
            route = list(found.edges)
        vehicle_id = f"v{self.count}"
        self.count += 1
        self.api.route.add(f"{vehicle_id}_r", route)
        self.api.vehicle.add(vehicle_id, f"{vehicle_id}_r", typeID=vtype, depart="0", departLane=str(lane),
                             departPos=f"{pos:.1f}", departSpeed="desired")
        return vehicle_id

    def parked(self, edge_id: str, pos: float) -> None:
        """A car standing on the parking strip (SUMO lane 1, next to the sidewalk)."""
        if not self._free(edge_id, 1, pos, 7.0):
            return
        vehicle_id = f"p{len(self.parked_ids)}"
        self.api.route.add(f"{vehicle_id}_r", [edge_id])
        self.api.vehicle.add(vehicle_id, f"{vehicle_id}_r", typeID="parked", depart="0", departLane="1",
                             departPos=f"{pos:.1f}", departSpeed="0")
        self.parked_ids.append((vehicle_id, edge_id, 1, pos + 0.5))

    def pedestrian(self, from_edge: str, to_edge: str) -> None:
        """A pedestrian walking along sidewalks (and crossings) between two streets."""
        info = self.net.edges[from_edge]
        stages = self.api.simulation.findIntermodalRoute(from_edge, to_edge, modes="", vType="pedestrian")
        if not stages:
            return
        person_id = f"ped{self.count}"
        self.count += 1
        self.api.person.add(person_id, from_edge, float(self.rng.uniform(5.0, info.length_m - 5.0)), depart=0,
                            typeID="pedestrian")
        for stage in stages:
            self.api.person.appendStage(person_id, stage)
