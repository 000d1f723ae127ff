"""What every injection shares: the SUMO mode bits, steering helpers and the :class:`Injection` base.

The kinds live one per module next to this one; the table is in the package docstring.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from roadscene2vec.sources.sumo.roadmap import NetInfo
from roadscene2vec.sources.sumo.scenarios.base import EgoState
from roadscene2vec.types.actor import EGO_ID

KINDS: tuple[str, ...] = ("hard_brake", "cut_in", "unsafe_lane_change", "speeding", "red_light")
#: When the unsafe act happens, as fractions of the clip duration (drawn uniformly).
TRIGGER_WINDOWS: dict[str, tuple[float, float]] = {
    "hard_brake": (0.35, 0.5),
    "cut_in": (0.35, 0.5),
    "unsafe_lane_change": (0.35, 0.5),
    "speeding": (0.15, 0.25),  # a behaviour: it needs time to close up on the traffic ahead
    "red_light": (0.15, 0.3),  # earliest time; the act waits until the ego nears a light
}
SPEED_MODE_DEFAULT = 31
#: Bit 6 lets a commanded speed exceed the lane speed limit (SUMO >= 1.19 behaviour).
SPEED_MODE_IGNORE_LIMIT = 64
SPEED_MODE_STEER = SPEED_MODE_DEFAULT | SPEED_MODE_IGNORE_LIMIT
SPEED_MODE_NO_DECEL_LIMIT = 27  # safe speed, accel limit, right of way, red lights; no decel bound
SPEED_MODE_RUN_RED = 7  # safe speed, accel and decel limits only
SPEED_MODE_INATTENTIVE = 6 | 64  # accel/decel limits only: ignores the vehicle ahead and the limit
#: How long an act waits past its trigger time for the key actor to be in place [s].
MAX_WAIT_S = 3.0
LC_MODE_DEFAULT = 1621
LC_MODE_BLIND = 0
LC_MODE_AVOID_IMMEDIATE = 256
#: The ego only changes lanes on request, respecting other drivers' gaps.
LC_MODE_EGO = 512


def x_offset_m(api, vehicle_id: str) -> float:
    """Longitudinal offset of a vehicle's front from the ego's front along the ego heading [m]."""
    ex, ey = api.vehicle.getPosition(EGO_ID)
    vx, vy = api.vehicle.getPosition(vehicle_id)
    heading = math.radians(90.0 - api.vehicle.getAngle(EGO_ID))
    return (vx - ex) * math.cos(heading) + (vy - ey) * math.sin(heading)


def steer(api, vehicle_id: str, ego_speed_mps: float, offset_m: float, target_m: float, *,
          relative_speed_mps: float = 0.0, time_to_trigger_s: float = 0.0, approach_s: float = 5.0) -> None:
    """Command a speed that brings the vehicle to ``target_m`` ahead of the ego at the trigger.

    Safety checks stay on (SUMO may still brake). With ``relative_speed_mps`` the vehicle also
    arrives at that speed relative to the ego: during the last ``approach_s`` before the trigger
    it aims at a point that moves towards the target at that relative speed.
    """
    approach = min(max(time_to_trigger_s, 0.0), approach_s)
    relative = relative_speed_mps if time_to_trigger_s < approach_s else 0.0
    aim = target_m - relative_speed_mps * approach
    speed = ego_speed_mps + relative + 1.0 * (aim - offset_m)
    speed = min(max(speed, 0.5 * ego_speed_mps), 1.5 * ego_speed_mps + 3.0)
    api.vehicle.setSpeedMode(vehicle_id, SPEED_MODE_STEER)
    api.vehicle.setSpeed(vehicle_id, max(speed, 0.0))


def release(api, vehicle_id: str, *, lane_change_mode: int = LC_MODE_DEFAULT) -> None:
    """Give a vehicle back to SUMO's driver model (no-op if it has left)."""
    if vehicle_id in api.vehicle.getIDList():
        api.vehicle.setSpeed(vehicle_id, -1.0)
        api.vehicle.setSpeedMode(vehicle_id, SPEED_MODE_DEFAULT)
        api.vehicle.setLaneChangeMode(vehicle_id, lane_change_mode)


@dataclass(slots=True)
class Injection:
    """Base class: timing, bookkeeping and the record.

    Attributes:
        severity: 1 mild, 2 near miss, 3 collision level.
        trigger_s: Time of the unsafe act, relative to the first recorded frame [s].
        target: Id of the actor the injection acts on or with, once chosen.
        applied: Whether the unsafe act was carried out (a key actor was found).
    """

    severity: int
    trigger_s: float
    target: str | None = None
    applied: bool = False
    events: list[dict[str, Any]] = field(default_factory=list)
    finished: bool = False
    step_s: float = 0.1
    kind = ""

    key_vehicles: dict[str, str] = field(default_factory=dict)

    def configure(self, options: dict[str, Any]) -> None:
        """Take scenario-provided options; unknown keys are ignored.

        ``step_s`` is the simulation step [s]; ``key_vehicles`` maps roles (``leader``,
        ``neighbour``, ``follower``, ``foe``) to the ids of vehicles the scenario placed for them.
        """
        self.step_s = float(options.get("step_s", self.step_s))
        self.key_vehicles = dict(options.get("key_vehicles") or {})

    def key(self, api, role: str) -> str | None:
        """The scenario's vehicle for ``role`` if it is still in the simulation."""
        vehicle_id = self.key_vehicles.get(role)
        return vehicle_id if vehicle_id is not None and vehicle_id in api.vehicle.getIDList() else None

    def step(self, api, net: NetInfo, ego: EgoState, t_s: float) -> None:
        """Called before every simulation step (``t_s`` relative to recording, negative in warm-up)."""
        if self.finished:
            return
        if t_s < self.trigger_s or (not self.applied and t_s < self.trigger_s + MAX_WAIT_S
                                    and not self.ready(api, net, ego)):
            self.stage(api, net, ego, t_s)
        elif not self.applied:
            if self.trigger(api, net, ego, t_s):
                self.applied = True
                self.log(t_s, "trigger", target=self.target)
            else:
                self.log(t_s, "skipped", reason="no key actor in place")
                self.finished = True
        else:
            self.follow_up(api, net, ego, t_s)

    def ready(self, api, net: NetInfo, ego: EgoState) -> bool:
        """Whether the key actor is in place; the act waits for it up to :data:`MAX_WAIT_S`."""
        return True

    def stage(self, api, net: NetInfo, ego: EgoState, t_s: float) -> None:
        """Choose and position the key actor."""

    def trigger(self, api, net: NetInfo, ego: EgoState, t_s: float) -> bool:
        """Carry out the unsafe act; return False if it could not be done."""
        return False

    def follow_up(self, api, net: NetInfo, ego: EgoState, t_s: float) -> None:
        """Keep forcing the behaviour after the trigger."""

    def on_collision(self, api) -> None:
        """The ego crashed: hand every controlled vehicle back to SUMO."""
        for vehicle_id in {self.target, EGO_ID} - {None}:
            release(api, vehicle_id, lane_change_mode=LC_MODE_EGO if vehicle_id == EGO_ID else LC_MODE_DEFAULT)
        self.finished = True

    def log(self, t_s: float, what: str, **details: Any) -> None:
        """Append an event to the record."""
        self.events.append({"time_s": round(t_s, 3), "event": what, **details})

    def target_alive(self, api) -> bool:
        """Whether the key actor is still in the simulation."""
        return self.target is not None and self.target in api.vehicle.getIDList()

    def record(self) -> dict[str, Any]:
        """JSON-compatible description of what was injected, when and to whom."""
        return {
            "kind": self.kind,
            "severity": self.severity,
            "trigger_s": self.trigger_s,
            "target": self.target,
            "applied": self.applied,
            "events": list(self.events),
        }


def leader_of_ego(api, distance_m: float = 150.0) -> tuple[str, float] | None:
    """Ego's leader and the bumper gap to it [m] (SUMO reports the gap minus the ego's minGap)."""
    found = api.vehicle.getLeader(EGO_ID, distance_m)
    if not found or not found[0]:
        return None
    return found[0], found[1] + api.vehicle.getMinGap(EGO_ID)


def stage_leader(api, leader: str, ego: EgoState, headway_s: float) -> None:
    """Keep the leader in its lane, 2 s ahead until the ego is behind it, then ``headway_s``."""
    api.vehicle.setLaneChangeMode(leader, LC_MODE_EGO)
    behind = api.vehicle.getRoadID(leader) == ego.edge_id and api.vehicle.getLaneIndex(leader) == ego.lane_index
    headway = headway_s if behind else 2.0
    target = ego.speed_mps * headway + api.vehicle.getLength(leader)
    steer(api, leader, ego.speed_mps, x_offset_m(api, leader), target)


def in_ego_lane(api, ego: EgoState, vehicle_id: str) -> bool:
    """True when ``vehicle_id`` drives in the ego's lane (same edge and lane index)."""
    return api.vehicle.getRoadID(vehicle_id) == ego.edge_id and api.vehicle.getLaneIndex(vehicle_id) == ego.lane_index


def hold(api, vehicle_id: str, speed_mps: float, mode: int) -> None:
    """Set ``vehicle_id``'s speed mode and hold it at ``speed_mps`` [m/s] (negative -> 0)."""
    api.vehicle.setSpeedMode(vehicle_id, mode)
    api.vehicle.setSpeed(vehicle_id, max(speed_mps, 0.0))


@dataclass(slots=True)
class LeaderInjection(Injection):
    """Base of the kinds whose key vehicle is the ego's leader (``hard_brake``, ``speeding``).

    Staging keeps the scenario's leader in its lane ahead of the ego (:func:`stage_leader`),
    at :meth:`leader_headway_s` once the ego is behind it.
    """

    def leader_headway_s(self) -> float:
        """Time gap to hold the leader at before the trigger [s]."""
        raise NotImplementedError

    def stage(self, api, net: NetInfo, ego: EgoState, t_s: float) -> None:
        self.target = self.key(api, "leader")
        if self.target is not None:
            stage_leader(api, self.target, ego, self.leader_headway_s())


@dataclass(slots=True)
class AdjacentLaneInjection(Injection):
    """Base of the kinds whose key vehicle drives in a lane next to the ego's.

    ``cut_in`` (the scenario's ``neighbour``) and ``unsafe_lane_change`` (its ``follower``)
    stage the same way: the ego is held at a cruise speed while the key vehicle is steered to
    :meth:`target_offset` relative to the ego, arriving there at the trigger; the act waits until
    the vehicle is beside the ego's lane and within 3 m of that offset.
    """

    #: Key-vehicle role in the scenario's ``key_vehicles``.
    role = ""

    def target_offset(self, api, ego: EgoState) -> tuple[float, float]:
        """Key vehicle's front-to-front offset [m] and speed relative to the ego [m/s] at the trigger."""
        raise NotImplementedError

    def cruise_mps(self, ego: EgoState) -> float:
        """Speed the ego is held at while the key vehicle lines up [m/s] (fixed at the first call)."""
        raise NotImplementedError

    def act_lane_change_mode(self) -> int:
        """Lane-change mode of the vehicle that changes lanes at the act.

        At severity 1 it still avoids an immediate collision (the change is merely rude); above,
        it changes blind.
        """
        return LC_MODE_AVOID_IMMEDIATE if self.severity == 1 else LC_MODE_BLIND

    def both_inattentive(self, api, ego: EgoState, target_speed_mps: float) -> None:
        """Severity 3: neither driver looks; the key vehicle and the ego hold their speeds [m/s]."""
        hold(api, self.target, target_speed_mps, SPEED_MODE_INATTENTIVE)
        hold(api, EGO_ID, ego.speed_mps, SPEED_MODE_INATTENTIVE)

    def beside(self, api, ego: EgoState, vehicle_id: str | None) -> bool:
        """True when ``vehicle_id`` is in the simulation, on the ego's edge, one lane off the ego's."""
        return (vehicle_id is not None and vehicle_id in api.vehicle.getIDList()
                and api.vehicle.getRoadID(vehicle_id) == ego.edge_id
                and abs(api.vehicle.getLaneIndex(vehicle_id) - ego.lane_index) == 1)

    def stage(self, api, net: NetInfo, ego: EgoState, t_s: float) -> None:
        self.target = self.key(api, self.role)
        if self.target is None:
            return
        if in_ego_lane(api, ego, self.target):
            # already in the ego's lane (the neighbour ahead, the follower behind): SUMO drives it
            # until it is beside the ego again, as steering a vehicle ahead would slow the ego
            api.vehicle.setSpeed(self.target, -1.0)
            return
        api.vehicle.setSpeed(EGO_ID, self.cruise_mps(ego))
        api.vehicle.setLaneChangeMode(self.target, LC_MODE_EGO)
        offset, relative = self.target_offset(api, ego)
        steer(api, self.target, ego.speed_mps, x_offset_m(api, self.target), offset,
              relative_speed_mps=relative, time_to_trigger_s=self.trigger_s - t_s)

    def ready(self, api, net: NetInfo, ego: EgoState) -> bool:
        if not self.beside(api, ego, self.target):
            return False
        return abs(x_offset_m(api, self.target) - self.target_offset(api, ego)[0]) < 3.0
