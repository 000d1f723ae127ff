"""The ``unsafe_lane_change`` injection (see the table in :mod:`roadscene2vec.sources.sumo.injection`)."""

from __future__ import annotations

from dataclasses import dataclass

from roadscene2vec.sources.sumo.injection.base import (
    LC_MODE_EGO,
    AdjacentLaneInjection,
    release,
    x_offset_m,
)
from roadscene2vec.sources.sumo.roadmap import NetInfo
from roadscene2vec.sources.sumo.scenarios.base import EgoState
from roadscene2vec.types.actor import EGO_ID


@dataclass(slots=True)
class UnsafeLaneChange(AdjacentLaneInjection):
    """The ego changes lanes in front of the follower of the next lane, or into it."""

    kind = "unsafe_lane_change"
    role = "follower"
    target_lane: int = -1
    done_at_s: float | None = None
    #: The ego's speed while the follower lines up and through the change [m/s] (``None``: not yet set).
    cruise_speed_mps: float | None = None

    def target_offset(self, api, ego: EgoState) -> tuple[float, float]:
        if self.severity == 3:
            return 0.0, 0.0
        gap_s, closing = {1: (0.9, 2.0), 2: (0.35, 6.0)}[self.severity]
        return -(gap_s * ego.speed_mps + api.vehicle.getLength(EGO_ID)), closing

    def cruise_mps(self, ego: EgoState) -> float:
        if self.cruise_speed_mps is None:
            self.cruise_speed_mps = ego.speed_mps
        return self.cruise_speed_mps

    def trigger(self, api, net: NetInfo, ego: EgoState, t_s: float) -> bool:
        if not self.beside(api, ego, self.target):
            return False
        self.target_lane = api.vehicle.getLaneIndex(self.target)
        api.vehicle.setLaneChangeMode(EGO_ID, self.act_lane_change_mode())
        if self.severity == 3:  # the ego changes into the follower alongside
            self.both_inattentive(api, ego, api.vehicle.getSpeed(self.target))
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
        if self.done_at_s is None and self.cruise_speed_mps is not None and self.severity < 3:
            api.vehicle.setSpeed(EGO_ID, self.cruise_speed_mps)
        if self.done_at_s is not None and t_s >= self.done_at_s + 1.5:
            release(api, EGO_ID, lane_change_mode=LC_MODE_EGO)
            if self.target is not None:
                release(api, self.target)
            self.finished = True
