"""The ``hard_brake`` injection (see the table in :mod:`roadscene2vec.sources.sumo.injection`)."""

from __future__ import annotations

from dataclasses import dataclass

from roadscene2vec.sources.sumo.injection.base import (
    LC_MODE_EGO,
    SPEED_MODE_INATTENTIVE,
    SPEED_MODE_NO_DECEL_LIMIT,
    LeaderInjection,
    hold,
    leader_of_ego,
    release,
)
from roadscene2vec.sources.sumo.roadmap import NetInfo
from roadscene2vec.sources.sumo.scenarios.base import EgoState
from roadscene2vec.types.actor import EGO_ID


@dataclass(slots=True)
class HardBrake(LeaderInjection):
    """The ego's leader brakes hard; at higher severity the ego reacts late or not at all."""

    kind = "hard_brake"
    v_end_mps: float = 0.0
    react_at_s: float = 0.0
    ego_held: bool = False
    released_at_s: float | None = None

    def _params(self) -> tuple[float, float, float, float]:
        headway = {1: 1.5, 2: 1.6, 3: 1.6}[self.severity]  # at least the ego's own tau (1.4 s)
        decel = {1: 4.5, 2: 7.0, 3: 8.0}[self.severity]
        final = {1: 0.45, 2: 0.2, 3: 0.0}[self.severity]
        reaction = {1: 0.0, 2: 1.2, 3: 6.0}[self.severity]
        return headway, decel, final, reaction

    def leader_headway_s(self) -> float:
        return self._params()[0]

    def trigger(self, api, net: NetInfo, ego: EgoState, t_s: float) -> bool:
        found = leader_of_ego(api)
        if found is None:
            return False
        self.target = found[0]
        _, decel, final, reaction = self._params()
        self.v_end_mps = final * api.vehicle.getSpeed(self.target)
        api.vehicle.setSpeedMode(self.target, SPEED_MODE_NO_DECEL_LIMIT)
        if reaction > 0:
            hold(api, EGO_ID, ego.speed_mps, SPEED_MODE_INATTENTIVE)
            self.ego_held = True
            self.react_at_s = t_s + reaction
        self.log(t_s, "leader_brakes", decel_mps2=decel, to_mps=round(self.v_end_mps, 2), ego_reaction_s=reaction,
                 gap_m=round(found[1], 2))
        return True

    def follow_up(self, api, net: NetInfo, ego: EgoState, t_s: float) -> None:
        if self.ego_held and t_s >= self.react_at_s:
            release(api, EGO_ID, lane_change_mode=LC_MODE_EGO)
            self.ego_held = False
            self.log(t_s, "ego_reacts")
        if not self.target_alive(api):
            return
        decel = self._params()[1]
        speed = api.vehicle.getSpeed(self.target)
        api.vehicle.setSpeed(self.target, max(self.v_end_mps, speed - decel * self.step_s))
        if speed <= self.v_end_mps + 0.05 and self.severity == 1:
            if self.released_at_s is None:
                self.released_at_s = t_s + 1.0
            elif t_s >= self.released_at_s:
                release(api, self.target)
                self.finished = not self.ego_held
