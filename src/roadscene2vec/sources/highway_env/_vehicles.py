"""highway-env vehicle classes and tweaks used by the adapter (imports highway-env: load lazily).

Only :mod:`roadscene2vec.sources.highway_env.simulator` imports this module, after
``require_module("highway_env", "highway")`` succeeded.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from highway_env.vehicle.behavior import IDMVehicle
from highway_env.vehicle.controller import MDPVehicle

from roadscene2vec.sources.highway_env.policy import IdmParams, idm_acceleration, lane_change_is_safe

#: Truck box [m]: highway-env draws and collides boxes of ``LENGTH x WIDTH``; cars are 5 x 2.
TRUCK_LENGTH_M, TRUCK_WIDTH_M = 10.0, 2.5


def gap_to(vehicle: Any, other: Any) -> float:
    """Bumper-to-bumper gap [m] along ``vehicle``'s lane (negative when ``other`` is behind)."""
    centre = vehicle.lane_distance_to(other)
    half = (float(vehicle.LENGTH) + float(other.LENGTH)) / 2.0
    return centre - half if centre >= 0 else centre + half


class EgoVehicle(MDPVehicle):
    """highway-env's meta-action vehicle plus an IDM guard on its acceleration.

    Meta-actions (``LANE_LEFT``, ``IDLE``, ``LANE_RIGHT``) steer it as in highway-env; after
    highway-env's speed controller has chosen an acceleration towards ``target_speed``, the guard
    lowers it to the IDM acceleration behind the leader of the current and of the target lane.
    """

    guard: IdmParams | None = None

    def act(self, action: Any = None) -> None:  # noqa: D102 - highway-env API
        super().act(action)
        if self.crashed or self.guard is None:
            return
        accel = float(self.action["acceleration"])
        for lane_index in {tuple(self.lane_index), tuple(self.target_lane_index)}:
            front, _ = self.road.neighbour_vehicles(self, lane_index)
            if front is not None:
                closing = float(self.speed) - float(front.speed)
                accel = min(
                    accel,
                    idm_acceleration(self.speed, self.target_speed, gap_to(self, front), closing, self.guard),
                )
        self.action["acceleration"] = max(accel, -self.guard.max_brake_mps2)

    def lane_change_safe(self, lane_index: tuple[str, str, int], params: IdmParams) -> bool:
        """Whether moving into ``lane_index`` now meets MOBIL's safety criterion."""
        front, rear = self.road.neighbour_vehicles(self, lane_index)
        front_arg = None if front is None else (gap_to(self, front), float(front.speed))
        rear_arg = None
        if rear is not None:
            rear_desired = float(getattr(rear, "target_speed", rear.speed))
            rear_arg = (-gap_to(self, rear), float(rear.speed), max(rear_desired, 1.0))
        return lane_change_is_safe(self.speed, self.target_speed, front_arg, rear_arg, params=params)


def make_ego(old: Any, cruise_speed_mps: float, guard: IdmParams) -> EgoVehicle:
    """An :class:`EgoVehicle` in the place of highway-env's ego ``old`` (same pose and speed)."""
    ego = EgoVehicle(
        old.road,
        old.position,
        heading=old.heading,
        speed=old.speed,
        target_lane_index=old.target_lane_index,
        target_speeds=np.linspace(max(cruise_speed_mps - 10.0, 0.0), cruise_speed_mps + 10.0, 5),
    )
    ego.speed = ego.target_speed = float(cruise_speed_mps)
    ego.guard = guard
    return ego


def make_truck(vehicle: Any, rng: np.random.Generator) -> None:
    """Turn an IDM vehicle into a truck: a 10 m x 2.5 m box, a longer jam gap, a lower speed."""
    vehicle.LENGTH, vehicle.WIDTH = TRUCK_LENGTH_M, TRUCK_WIDTH_M
    vehicle.diagonal = math.hypot(TRUCK_LENGTH_M, TRUCK_WIDTH_M)  # highway-env's collision pre-check
    vehicle.DISTANCE_WANTED = 5.0 + TRUCK_LENGTH_M
    vehicle.target_speed = float(min(vehicle.target_speed, rng.uniform(20.0, 24.0)))


def overlaps_any(vehicle: Any, others: list[Any], length_m: float, margin_m: float = 1.0) -> bool:
    """Whether a box of ``length_m`` at ``vehicle``'s place would touch another vehicle in its lane."""
    for other in others:
        if other is vehicle or other.lane_index != vehicle.lane_index:
            continue
        if abs(vehicle.lane_distance_to(other)) < (length_m + float(other.LENGTH)) / 2.0 + margin_m:
            return True
    return False


def make_aggressive(
    vehicle: Any, *, time_gap_s: float, max_brake_mps2: float, rng: np.random.Generator
) -> None:
    """Aggressive IDM/MOBIL driver: short time gap, weak brakes, impolite cut-ins, higher speed."""
    vehicle.TIME_WANTED = time_gap_s
    vehicle.DISTANCE_WANTED = float(vehicle.LENGTH) + 2.0
    vehicle.ACC_MAX = max_brake_mps2  # highway-env clips IDM output to +-ACC_MAX
    vehicle.LANE_CHANGE_MAX_BRAKING_IMPOSED = 6.0
    vehicle.LANE_CHANGE_DELAY = 0.5
    vehicle.POLITENESS = 0.0
    vehicle.target_speed = float(vehicle.target_speed + rng.uniform(0.0, 6.0))


def place_behind(
    road: Any, ego: Any, count: int, rng: np.random.Generator, vehicle_class: type = IDMVehicle
) -> list[Any]:
    """Put ``count`` IDM vehicles behind the ego, about 25 m apart, on random lanes; return them."""
    start, end, _ = ego.lane_index
    lanes = road.network.graph[start][end]
    ego_s = lanes[0].local_coordinates(ego.position)[0]
    added = []
    s = ego_s
    for _ in range(count):
        s -= 25.0 * rng.uniform(0.9, 1.3)
        if s < 5.0:
            break
        lane = lanes[int(rng.integers(len(lanes)))]
        speed = float(rng.uniform(21.0, 27.0))
        vehicle = vehicle_class(road, lane.position(s, 0.0), lane.heading_at(s), speed)
        vehicle.randomize_behavior()
        road.vehicles.append(vehicle)
        added.append(vehicle)
    return added
