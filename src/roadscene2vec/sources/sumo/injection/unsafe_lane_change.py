"""The ``unsafe_lane_change`` injection (see the table in :mod:`roadscene2vec.sources.sumo.injection`)."""

from __future__ import annotations

from dataclasses import dataclass

from roadscene2vec.sources.sumo.injection.base import (
    LC_MODE_AVOID_IMMEDIATE,
    LC_MODE_BLIND,
    LC_MODE_EGO,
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
class UnsafeLaneChange(Injection):
    """The ego changes lanes in front of the follower of the next lane, or into it."""

    kind = "unsafe_lane_change"
    target_lane: int = -1
    done_at_s: float | None = None
    cruise_mps: float | None = None

    def _target(self, ego_speed_mps: float, ego_length_m: float) -> tuple[float, float]:
        """Follower's front-to-front offset [m] and speed relative to the ego [m/s] at the trigger."""
        if self.severity == 3:
            return 0.0, 0.0
        gap_s, closing = {1: (0.9, 2.0), 2: (0.35, 6.0)}[self.severity]
        return -(gap_s * ego_speed_mps + ego_length_m), closing

    def stage(self, api, net: NetInfo, ego: EgoState, t_s: float) -> None:
        self.target = self.key(api, "follower")
        if self.target is None:
            return
        if in_ego_lane(api, ego, self.target):
            api.vehicle.setSpeed(self.target, -1.0)  # behind in the ego's lane: let it drive
            return
        if self.cruise_mps is None:
            self.cruise_mps = ego.speed_mps
        api.vehicle.setSpeed(EGO_ID, self.cruise_mps)  # cruise control while the follower lines up
        api.vehicle.setLaneChangeMode(self.target, LC_MODE_EGO)
        offset, relative = self._target(ego.speed_mps, api.vehicle.getLength(EGO_ID))
        steer(api, self.target, ego.speed_mps, x_offset_m(api, self.target), offset,
              relative_speed_mps=relative, time_to_trigger_s=self.trigger_s - t_s)

    def ready(self, api, net: NetInfo, ego: EgoState) -> bool:
        if not self.target_alive(api) or api.vehicle.getRoadID(self.target) != ego.edge_id:
            return False
        if abs(api.vehicle.getLaneIndex(self.target) - ego.lane_index) != 1:
            return False
        offset, _ = self._target(ego.speed_mps, api.vehicle.getLength(EGO_ID))
        return abs(x_offset_m(api, self.target) - offset) < 3.0

    def trigger(self, api, net: NetInfo, ego: EgoState, t_s: float) -> bool:
        if not self.target_alive(api) or api.vehicle.getRoadID(self.target) != ego.edge_id:
            return False
        lane = api.vehicle.getLaneIndex(self.target)
        if abs(lane - ego.lane_index) != 1:
            return False
        self.target_lane = lane
        api.vehicle.setLaneChangeMode(EGO_ID, LC_MODE_AVOID_IMMEDIATE if self.severity == 1 else LC_MODE_BLIND)
        if self.severity == 3:
            hold(api, EGO_ID, ego.speed_mps, SPEED_MODE_INATTENTIVE)
            hold(api, self.target, api.vehicle.getSpeed(self.target), SPEED_MODE_INATTENTIVE)
        else:
            # the ego keeps its speed through the change; the follower keeps its own (SUMO brakes it)
            api.vehicle.setSpeed(self.target, api.vehicle.getSpeed(self.target))
        api.vehicle.changeLane(EGO_ID, self.target_lane, 5.0)
        self.log(t_s, "ego_changes_lane", to_lane_sumo=self.target_lane, victim_offset_m=round(x_offset_m(api, self.target), 2))
        return True

    def follow_up(self, api, net: NetInfo, ego: EgoState, t_s: float) -> None:
        if self.done_at_s is None and ego.lane_index == self.target_lane and abs(ego.lateral_m) < 0.1:
            self.done_at_s = t_s
            self.log(t_s, "lane_change_done")
        if self.done_at_s is None and self.cruise_mps is not None and self.severity < 3:
            api.vehicle.setSpeed(EGO_ID, self.cruise_mps)
        if self.done_at_s is not None and t_s >= self.done_at_s + 1.5:
            release(api, EGO_ID, lane_change_mode=LC_MODE_EGO)
            if self.target is not None:
                release(api, self.target)
            self.finished = True
