"""``highway-lanechange``: the paper's setting. The ego changes lanes in 2-5-lane motorway traffic.

Network: a 3 km divided motorway with a gentle S-curve (radius about 1.6 km), 2-5 lanes per
direction, 100-130 km/h, built with netconvert. Traffic: 16-24 vehicles around the ego in its
direction (cars, vans, trucks on the right lanes, motorcycles) and a few in the opposite one.
The ego (no dawdling, changes lanes only on request) asks for one lane change, left or right,
early in the clip; SUMO carries it out when the gap is safe. With an ``unsafe_lane_change``
injection the injection performs the change instead.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from roadscene2vec.sources.sumo.network import NetworkSpec
from roadscene2vec.sources.sumo.roadmap import NetInfo
from roadscene2vec.sources.sumo.scenarios.base import (
    EgoState,
    Scenario,
    ScenarioRun,
    choose,
    plain_file,
    shape_attr,
    xml_element,
)
from roadscene2vec.types.actor import EGO_ID

ROAD_LENGTH_M = 3000.0
EGO_START_M = 800.0
MEDIAN_M = 3.0
_CURVE_AMPLITUDE_M = 40.0
_CURVE_WAVELENGTH_M = 2500.0
_BEHIND_M = 220.0
_AHEAD_M = 380.0


def _centre_line() -> np.ndarray:
    x = np.linspace(0.0, ROAD_LENGTH_M, 61)
    y = _CURVE_AMPLITUDE_M * np.sin(2.0 * math.pi * x / _CURVE_WAVELENGTH_M)
    return np.stack([x, y], axis=1)


def _offset(line: np.ndarray, right_m: float) -> np.ndarray:
    d = np.gradient(line, axis=0)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    normal_right = np.stack([d[:, 1], -d[:, 0]], axis=1)
    return line + right_m * normal_right


def highway_network(lanes: int, speed_kmh: float) -> NetworkSpec:
    """The motorway with ``lanes`` lanes per direction and speed limit ``speed_kmh``."""
    centre = _centre_line()
    east = _offset(centre, 0.5 * MEDIAN_M)
    west = _offset(centre[::-1], 0.5 * MEDIAN_M)
    nodes = [
        xml_element("node", {"id": "e0", "x": east[0, 0], "y": east[0, 1], "type": "dead_end"}),
        xml_element("node", {"id": "e1", "x": east[-1, 0], "y": east[-1, 1], "type": "dead_end"}),
        xml_element("node", {"id": "w0", "x": west[0, 0], "y": west[0, 1], "type": "dead_end"}),
        xml_element("node", {"id": "w1", "x": west[-1, 0], "y": west[-1, 1], "type": "dead_end"}),
    ]
    speed = round(speed_kmh / 3.6, 2)
    common = {"numLanes": lanes, "speed": speed, "priority": 10, "width": 3.75}
    edges = [
        xml_element("edge", {"id": "east", "from": "e0", "to": "e1", **common, "shape": shape_attr(east)}),
        xml_element("edge", {"id": "west", "from": "w0", "to": "w1", **common, "shape": shape_attr(west)}),
    ]
    return NetworkSpec(f"highway-{lanes}l-{int(speed_kmh)}", plain_file("nodes", nodes), plain_file("edges", edges))


class HighwayLaneChange(Scenario):
    """The ego changes lanes on a multi-lane motorway."""

    name = "highway-lanechange"
    injection_kinds = ("hard_brake", "cut_in", "unsafe_lane_change", "speeding")

    def plan(self, rng: np.random.Generator, options: Mapping[str, Any]) -> dict[str, Any]:
        lanes = int(options.get("lanes") or choose(rng, [2, 3, 4, 5]))
        duration = float(options.get("duration_s", 10.0))
        ego_lane = int(rng.integers(lanes))
        if ego_lane == 0:
            direction = "left"
        elif ego_lane == lanes - 1:
            direction = "right"
        else:
            direction = choose(rng, ["left", "right"])
        return {
            "lanes": lanes,
            "speed_kmh": float(choose(rng, [100.0, 110.0, 120.0, 130.0])),
            "vehicles": int(options.get("vehicles") or rng.integers(16, 25)),
            "opposite_vehicles": int(rng.integers(3, 8)),
            "ego_lane_sumo": ego_lane,
            "lane_change_direction": direction,
            "lane_change_s": round(float(rng.uniform(0.05, 0.2)) * duration, 2),
            "warmup_s": 4.0,
        }

    def network(self, plan: Mapping[str, Any]) -> NetworkSpec:
        return highway_network(int(plan["lanes"]), float(plan["speed_kmh"]))

    def populate(self, api, net: NetInfo, run: ScenarioRun, rng: np.random.Generator) -> None:
        plan = run.plan
        lanes, limit = int(plan["lanes"]), float(plan["speed_kmh"]) / 3.6
        api.route.add("east_r", ["east"])
        api.route.add("west_r", ["west"])
        ego_lane = int(plan["ego_lane_sumo"])
        target = ego_lane + (1 if plan["lane_change_direction"] == "left" else -1)
        api.vehicle.add(EGO_ID, "east_r", typeID="ego", depart="0", departLane=str(ego_lane),
                        departPos=f"{EGO_START_M:.1f}", departSpeed=f"{0.9 * limit:.2f}")
        occupied: dict[int, list[float]] = {lane: [] for lane in range(lanes)}
        occupied[ego_lane].append(EGO_START_M)
        count = 0

        def lane_speed(lane: int, vtype: str) -> float:
            speed = limit * (0.78 + 0.17 * lane / max(lanes - 1, 1))
            return min(speed, 24.0) if vtype == "truck" else speed

        def place(lane: int, pos: float, vtype: str, clearance_m: float, speed: str = "desired") -> bool:
            nonlocal count
            if any(abs(pos - other) < clearance_m for other in occupied[lane]):
                return False
            # "desired": the vehicle's own desired speed; "max": the highest speed that is safe there
            api.vehicle.add(f"v{count}", "east_r", typeID=vtype, depart="0", departLane=str(lane),
                            departPos=f"{pos:.1f}", departSpeed=speed)
            occupied[lane].append(pos)
            count += 1
            return True

        # Key vehicles, present in every clip so that risky and safe clips look alike: a leader and
        # a follower in the lane the ego changes into, and a neighbour beside that lane.
        side_lane = target + (target - ego_lane) if 0 <= target + (target - ego_lane) < lanes else ego_lane
        keys = {}
        beside = side_lane != ego_lane  # else the neighbour starts right behind the ego in its lane
        for role, lane, offset, clearance in (
            ("leader", target, rng.uniform(35.0, 60.0), 25.0),
            ("follower", target, -rng.uniform(25.0, 40.0), 25.0),
            ("neighbour", side_lane, rng.uniform(5.0, 20.0) if beside else -rng.uniform(12.0, 18.0),
             25.0 if beside else 11.0),
        ):
            vehicle_id = f"v{count}"
            if place(lane, EGO_START_M + float(offset), "car", clearance, "max"):
                keys[role] = vehicle_id
        plan["key_vehicles"] = keys
        per_lane = max(1.0, plan["vehicles"] / lanes)
        spacing = (_AHEAD_M + _BEHIND_M) / per_lane
        for lane in range(lanes):
            pos = EGO_START_M - _BEHIND_M + float(rng.uniform(0.0, spacing))
            while pos < EGO_START_M + _AHEAD_M:
                vtype = self._vehicle_type(rng, lane)
                clear = max(lane_speed(lane, vtype) * 1.4 + 12.0, 35.0)
                place(lane, pos, vtype, clear)
                pos += max(spacing * float(rng.uniform(0.6, 1.4)), clear)
        for k in range(int(plan["opposite_vehicles"])):
            pos = ROAD_LENGTH_M - EGO_START_M + float(rng.uniform(-250.0, 250.0))
            vtype = self._vehicle_type(rng, 0)
            speed = min(0.85 * limit, 24.0) if vtype == "truck" else 0.85 * limit
            api.vehicle.add(f"o{k}", "west_r", typeID=vtype, depart="0",
                            departLane=str(int(rng.integers(lanes))), departPos=f"{pos:.1f}",
                            departSpeed=f"{speed:.2f}")

    @staticmethod
    def _vehicle_type(rng: np.random.Generator, lane: int) -> str:
        weights = [0.74, 0.08, 0.12 if lane <= 1 else 0.0, 0.06]
        return choose(rng, ["car", "van", "truck", "motorcycle"], weights)

    def control(self, api, net: NetInfo, run: ScenarioRun, ego: EgoState, t_s: float) -> None:
        plan = run.plan
        run.lane_change_direction = plan["lane_change_direction"]
        if plan.get("injection") == "unsafe_lane_change":
            return  # the injection changes lanes itself
        state = run.state.setdefault("lane_change", {"requested": False, "done": False})
        if state["done"] or t_s < plan["lane_change_s"]:
            return
        side = 1 if plan["lane_change_direction"] == "left" else -1
        target = int(plan["ego_lane_sumo"]) + side
        if not state["requested"]:
            state["requested"] = True
            run.events.append({"time_s": round(t_s, 3), "event": "lane_change_requested", "to_lane_sumo": target})
        if ego.lane_index == target and abs(ego.lateral_m) < 0.1:
            state["done"] = True
            run.events.append({"time_s": round(t_s, 3), "event": "lane_change_done"})
        elif ego.lane_index != target and ego.edge_id == "east":
            api.vehicle.changeLane(EGO_ID, target, 3.0)
