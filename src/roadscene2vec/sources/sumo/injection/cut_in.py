"""The ``cut_in`` injection (see the table in :mod:`roadscene2vec.sources.sumo.injection`)."""

from __future__ import annotations

from dataclasses import dataclass

from roadscene2vec.sources.sumo.injection.base import (
    LC_MODE_EGO,
    SPEED_MODE_DEFAULT,
    AdjacentLaneInjection,
    release,
    x_offset_m,
)
from roadscene2vec.sources.sumo.roadmap import NetInfo
from roadscene2vec.sources.sumo.scenarios.base import EgoState
from roadscene2vec.types.actor import EGO_ID


@dataclass(slots=True)
class CutIn(AdjacentLaneInjection):
    """The neighbour (a vehicle in a lane next to the ego's) cuts into the ego's lane."""

    kind = "cut_in"
    role = "neighbour"
    changed_at_s: float | None = None
    #: The ego's cruise speed while staging, then the cutter's speed at the act [m/s] (0: not yet set).
    v_ref_mps: float = 0.0

    def target_offset(self, api, ego: EgoState) -> tuple[float, float]:
        if self.severity == 3:
            return 0.0, 0.0
        gap_s, closing = {1: (0.9, 2.0), 2: (0.45, 5.0)}[self.severity]
        speed = api.vehicle.getSpeed(EGO_ID)
        return speed * gap_s + api.vehicle.getLength(self.target), -closing

    def cruise_mps(self, ego: EgoState) -> float:
        if self.v_ref_mps == 0.0:  # a standing ego is not a cruise speed: read it again next step
            self.v_ref_mps = ego.speed_mps
        return self.v_ref_mps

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
        if not self.beside(api, ego, self.target):
            self.target = self._fallback(api, net, ego)
            if self.target is None:
                return False
        api.vehicle.setLaneChangeMode(self.target, self.act_lane_change_mode())
        api.vehicle.setSpeed(EGO_ID, -1.0)
        self.v_ref_mps = api.vehicle.getSpeed(self.target)
        if self.severity == 3:  # the cutter swerves into the ego
            self.both_inattentive(api, ego, self.v_ref_mps)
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
