"""The ``cut_in`` injection (see the table in :mod:`roadscene2vec.sources.sumo.injection`)."""

from __future__ import annotations

from dataclasses import dataclass

from roadscene2vec.sources.sumo.injection.base import (
    LC_MODE_AVOID_IMMEDIATE,
    LC_MODE_BLIND,
    LC_MODE_EGO,
    SPEED_MODE_DEFAULT,
    SPEED_MODE_INATTENTIVE,
    Injection,
    hold,
    in_ego_lane,
    release,
    steer,
    x_offset_m,
)
from roadscene2vec.sources.sumo.roadmap import NetInfo
from roadscene2vec.sources.sumo.scenarios.base import EgoState
from roadscene2vec.types.actor import EGO_ID


@dataclass(slots=True)
class CutIn(Injection):
    """The neighbour (a vehicle in a lane next to the ego's) cuts into the ego's lane."""

    kind = "cut_in"
    changed_at_s: float | None = None
    v_ref_mps: float = 0.0

    def _target(self, api) -> tuple[float, float]:
        """Front-to-front offset [m] and speed relative to the ego [m/s] at the trigger."""
        if self.severity == 3:
            return 0.0, 0.0
        gap_s, closing = {1: (0.9, 2.0), 2: (0.45, 5.0)}[self.severity]
        speed = api.vehicle.getSpeed(EGO_ID)
        return speed * gap_s + api.vehicle.getLength(self.target), -closing

    def stage(self, api, net: NetInfo, ego: EgoState, t_s: float) -> None:
        self.target = self.key(api, "neighbour")
        if self.target is None:
            return
        if in_ego_lane(api, ego, self.target):
            api.vehicle.setSpeed(self.target, -1.0)  # ahead in the ego's lane: steering it would slow the ego
            return
        if self.v_ref_mps == 0.0:
            self.v_ref_mps = ego.speed_mps
        api.vehicle.setSpeed(EGO_ID, self.v_ref_mps)  # cruise control while the neighbour lines up
        api.vehicle.setLaneChangeMode(self.target, LC_MODE_EGO)
        offset, relative = self._target(api)
        steer(api, self.target, ego.speed_mps, x_offset_m(api, self.target), offset,
              relative_speed_mps=relative, time_to_trigger_s=self.trigger_s - t_s)

    def ready(self, api, net: NetInfo, ego: EgoState) -> bool:
        if not self._adjacent(api, ego, self.target):
            return False
        return abs(x_offset_m(api, self.target) - self._target(api)[0]) < 3.0

    def _adjacent(self, api, ego: EgoState, vehicle_id: str | None) -> bool:
        return (vehicle_id is not None and vehicle_id in api.vehicle.getIDList()
                and api.vehicle.getRoadID(vehicle_id) == ego.edge_id
                and abs(api.vehicle.getLaneIndex(vehicle_id) - ego.lane_index) == 1)

    def _fallback(self, api, net: NetInfo, ego: EgoState) -> str | None:
        """Nearest suitable vehicle in a lane next to the ego when the neighbour is not there."""
        edge = net.edges.get(ego.edge_id)
        if edge is None:
            return None
        best = None
        for lane in (ego.lane_index - 1, ego.lane_index + 1):
            if lane not in edge.drive_lanes:
                continue
            for vehicle_id in api.lane.getLastStepVehicleIDs(f"{ego.edge_id}_{lane}"):
                if api.vehicle.getVehicleClass(vehicle_id) not in ("passenger", "delivery", "motorcycle"):
                    continue
                offset = x_offset_m(api, vehicle_id)
                if -20.0 < offset < 80.0 and (best is None or abs(offset) < best[0]):
                    best = (abs(offset), vehicle_id)
        return None if best is None else best[1]

    def trigger(self, api, net: NetInfo, ego: EgoState, t_s: float) -> bool:
        if not self._adjacent(api, ego, self.target):
            self.target = self._fallback(api, net, ego)
            if self.target is None:
                return False
        api.vehicle.setLaneChangeMode(self.target, LC_MODE_AVOID_IMMEDIATE if self.severity == 1 else LC_MODE_BLIND)
        api.vehicle.setSpeed(EGO_ID, -1.0)
        self.v_ref_mps = api.vehicle.getSpeed(self.target)
        if self.severity == 3:  # neither driver looks: the cutter swerves into the ego
            hold(api, self.target, self.v_ref_mps, SPEED_MODE_INATTENTIVE)
            hold(api, EGO_ID, ego.speed_mps, SPEED_MODE_INATTENTIVE)
        else:
            api.vehicle.setSpeedMode(self.target, SPEED_MODE_DEFAULT)
        api.vehicle.changeLane(self.target, ego.lane_index, 5.0)
        self.log(t_s, "cut_in", from_lane_sumo=api.vehicle.getLaneIndex(self.target),
                 offset_m=round(x_offset_m(api, self.target), 2))
        return True

    def follow_up(self, api, net: NetInfo, ego: EgoState, t_s: float) -> None:
        if not self.target_alive(api):
            self.finished = True
            return
        if self.changed_at_s is None and api.vehicle.getLaneIndex(self.target) == ego.lane_index:
            self.changed_at_s = t_s
            self.log(t_s, "in_ego_lane")
        if self.changed_at_s is None:
            return
        if self.severity == 1:
            api.vehicle.setSpeed(self.target, 0.95 * self.v_ref_mps)
        elif self.severity == 2:
            speed = api.vehicle.getSpeed(self.target)
            api.vehicle.setSpeed(self.target, max(0.6 * self.v_ref_mps, speed - 4.0 * self.step_s))
        if t_s - self.changed_at_s >= 3.0:
            release(api, self.target)
            if self.severity == 3:
                release(api, EGO_ID, lane_change_mode=LC_MODE_EGO)
            self.finished = True
