"""The ``speeding`` injection (see the table in :mod:`roadscene2vec.sources.sumo.injection`)."""

from __future__ import annotations

from dataclasses import dataclass

from roadscene2vec.sources.sumo.injection.base import (
    LC_MODE_EGO,
    SPEED_MODE_INATTENTIVE,
    LeaderInjection,
    hold,
    leader_of_ego,
    release,
)
from roadscene2vec.sources.sumo.roadmap import NetInfo
from roadscene2vec.sources.sumo.scenarios.base import EgoState
from roadscene2vec.types.actor import EGO_ID


@dataclass(slots=True)
class Speeding(LeaderInjection):
    """The ego exceeds the speed limit; tailgates at severity 2; drives blind at severity 3."""

    kind = "speeding"

    def _factor(self) -> float:
        return {1: 1.25, 2: 1.4, 3: 1.6}[self.severity]

    def leader_headway_s(self) -> float:
        return 1.6

    def trigger(self, api, net: NetInfo, ego: EgoState, t_s: float) -> bool:
        factor = self._factor()
        limit = api.lane.getMaxSpeed(f"{ego.edge_id}_{ego.lane_index}")
        api.vehicle.setSpeedFactor(EGO_ID, factor)
        if self.severity >= 2:
            api.vehicle.setTau(EGO_ID, 0.4)
            api.vehicle.setMinGap(EGO_ID, 1.0)
        if self.target_alive(api):
            release(api, self.target, lane_change_mode=LC_MODE_EGO)  # the leader drives on at its own pace
        if self.severity == 3:
            # the scenario's leader (the ego may still be changing into its lane), else the current one
            leader = self.key(api, "leader")
            found = leader_of_ego(api)
            self.target = leader if leader is not None else (found[0] if found is not None else None)
            if self.target is not None:
                api.vehicle.setSpeed(self.target, 0.6 * api.vehicle.getSpeed(self.target))
            hold(api, EGO_ID, factor * limit, SPEED_MODE_INATTENTIVE)
        self.log(t_s, "ego_speeds", factor=factor, limit_mps=round(limit, 2), leader=self.target)
        return True
