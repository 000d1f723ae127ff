"""The injection kinds of :mod:`roadscene2vec.sources.sumo.injection` (see its table)."""

from __future__ import annotations

from dataclasses import dataclass

from roadscene2vec.sources.sumo.injection import (
    LC_MODE_AVOID_IMMEDIATE,
    LC_MODE_BLIND,
    LC_MODE_EGO,
    SPEED_MODE_DEFAULT,
    SPEED_MODE_INATTENTIVE,
    SPEED_MODE_NO_DECEL_LIMIT,
    Injection,
    release,
    steer,
    x_offset_m,
)
from roadscene2vec.sources.sumo.roadmap import NetInfo
from roadscene2vec.sources.sumo.scenarios.base import EgoState
from roadscene2vec.types.actor import EGO_ID


def _leader(api, distance_m: float = 150.0) -> tuple[str, float] | None:
    """Ego's leader and the bumper gap to it [m] (SUMO reports the gap minus the ego's minGap)."""
    found = api.vehicle.getLeader(EGO_ID, distance_m)
    if not found or not found[0]:
        return None
    return found[0], found[1] + api.vehicle.getMinGap(EGO_ID)


def _stage_leader(api, leader: str, ego: EgoState, headway_s: float) -> None:
    """Keep the leader in its lane, 2 s ahead until the ego is behind it, then ``headway_s``."""
    api.vehicle.setLaneChangeMode(leader, LC_MODE_EGO)
    behind = api.vehicle.getRoadID(leader) == ego.edge_id and api.vehicle.getLaneIndex(leader) == ego.lane_index
    headway = headway_s if behind else 2.0
    target = ego.speed_mps * headway + api.vehicle.getLength(leader)
    steer(api, leader, ego.speed_mps, x_offset_m(api, leader), target)


def _same_lane(api, ego: EgoState, vehicle_id: str) -> bool:
    return api.vehicle.getRoadID(vehicle_id) == ego.edge_id and api.vehicle.getLaneIndex(vehicle_id) == ego.lane_index


def _hold(api, vehicle_id: str, speed_mps: float, mode: int) -> None:
    api.vehicle.setSpeedMode(vehicle_id, mode)
    api.vehicle.setSpeed(vehicle_id, max(speed_mps, 0.0))


@dataclass(slots=True)
class HardBrake(Injection):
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

    def stage(self, api, net: NetInfo, ego: EgoState, t_s: float) -> None:
        self.target = self.key(api, "leader")
        if self.target is not None:
            _stage_leader(api, self.target, ego, self._params()[0])

    def trigger(self, api, net: NetInfo, ego: EgoState, t_s: float) -> bool:
        found = _leader(api)
        if found is None:
            return False
        self.target = found[0]
        _, decel, final, reaction = self._params()
        self.v_end_mps = final * api.vehicle.getSpeed(self.target)
        api.vehicle.setSpeedMode(self.target, SPEED_MODE_NO_DECEL_LIMIT)
        if reaction > 0:
            _hold(api, EGO_ID, ego.speed_mps, SPEED_MODE_INATTENTIVE)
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
        if _same_lane(api, ego, self.target):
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
            _hold(api, self.target, self.v_ref_mps, SPEED_MODE_INATTENTIVE)
            _hold(api, EGO_ID, ego.speed_mps, SPEED_MODE_INATTENTIVE)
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
        if _same_lane(api, ego, self.target):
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
            _hold(api, EGO_ID, ego.speed_mps, SPEED_MODE_INATTENTIVE)
            _hold(api, self.target, api.vehicle.getSpeed(self.target), SPEED_MODE_INATTENTIVE)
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


@dataclass(slots=True)
class Speeding(Injection):
    """The ego exceeds the speed limit; tailgates at severity 2; drives blind at severity 3."""

    kind = "speeding"

    def _factor(self) -> float:
        return {1: 1.25, 2: 1.4, 3: 1.6}[self.severity]

    def stage(self, api, net: NetInfo, ego: EgoState, t_s: float) -> None:
        self.target = self.key(api, "leader")
        if self.target is not None:
            _stage_leader(api, self.target, ego, 1.6)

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
            found = _leader(api)
            self.target = leader if leader is not None else (found[0] if found is not None else None)
            if self.target is not None:
                api.vehicle.setSpeed(self.target, 0.6 * api.vehicle.getSpeed(self.target))
            _hold(api, EGO_ID, factor * limit, SPEED_MODE_INATTENTIVE)
        self.log(t_s, "ego_speeds", factor=factor, limit_mps=round(limit, 2), leader=self.target)
        return True
