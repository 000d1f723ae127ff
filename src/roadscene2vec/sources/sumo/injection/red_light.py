"""The ``red_light`` injection: the ego runs a red light against timed cross traffic."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from roadscene2vec.sources.sumo.injection.base import (
    LC_MODE_BLIND,
    LC_MODE_EGO,
    SPEED_MODE_DEFAULT,
    SPEED_MODE_INATTENTIVE,
    SPEED_MODE_RUN_RED,
    Injection,
    hold,
    release,
)
from roadscene2vec.sources.sumo.roadmap import NetInfo
from roadscene2vec.sources.sumo.scenarios.base import EgoState
from roadscene2vec.types.actor import EGO_ID


@dataclass(slots=True)
class RedLight(Injection):
    """The ego runs a red light; a cross vehicle (scenario-provided) is timed against it.

    Before the act the ego's light is kept green; when the ego is 2.5 s from the stop line the
    light turns yellow for 0.5 s, then red, and the ego keeps its speed. At severity 2 and 3 the
    cross vehicle's speed is controlled every step (it does not stop for its own red light) so
    that it reaches the crossing point of the two paths together with the ego (severity 3, and
    from the act on it does not look) or 0.4 s after the ego has cleared it (severity 2, it still
    respects vehicles inside the junction).
    """

    kind = "red_light"
    foe: str | None = None
    tls_id: str = ""
    passed: bool = False

    def configure(self, options: dict[str, Any]) -> None:
        Injection.configure(self, options)
        self.foe = self.key_vehicles.get("foe")

    def step(self, api, net: NetInfo, ego: EgoState, t_s: float) -> None:
        if self.finished:
            return
        found = api.vehicle.getNextTLS(EGO_ID)
        nxt = found[0] if found else None
        if not self.applied:
            if nxt is None:
                return
            tls_id, link, dist, state = nxt
            # the act is tied to the ego's approach, not to trigger_s (recorded as the act's time)
            if t_s < 0.0 or dist / max(ego.speed_mps, 0.1) > 2.5:
                self._keep_green(api, tls_id, link, state)
                if self.severity >= 2 and self._foe_alive(api):
                    api.vehicle.setSpeedMode(self.foe, SPEED_MODE_DEFAULT & ~16)  # will not stop for red
                    self._time_foe(api, ego)
                return
            self.tls_id = tls_id
            self.trigger_s = round(t_s, 3)
            if not self._switch_to_yellow(api, tls_id, link):
                self.log(t_s, "skipped", reason="no yellow phase for the ego's link")
                self.finished = True
                return
            speed = max(ego.speed_mps, 8.0)
            hold(api, EGO_ID, speed, SPEED_MODE_RUN_RED)
            self.applied = True
            self.log(t_s, "trigger", tls=tls_id, distance_m=round(dist, 2), ego_speed_mps=round(speed, 2))
            if self.severity >= 2 and self._foe_alive(api):
                self.target = self.foe
                mode = SPEED_MODE_INATTENTIVE if self.severity == 3 else SPEED_MODE_DEFAULT & ~16
                api.vehicle.setSpeedMode(self.foe, mode)
                api.vehicle.setLaneChangeMode(self.foe, LC_MODE_BLIND)
                self.log(t_s, "foe_timed", foe=self.foe, offset_s=0.0 if self.severity == 3 else 0.4)
            return
        if self.target is not None and self._foe_alive(api):
            self._time_foe(api, ego)
        if not self.passed and (nxt is None or nxt[0] != self.tls_id):
            self.passed = True
            self.log(t_s, "ego_passed_light")
            release(api, EGO_ID, lane_change_mode=LC_MODE_EGO)

    def _foe_alive(self, api) -> bool:
        return self.foe is not None and self.foe in api.vehicle.getIDList()

    @staticmethod
    def _keep_green(api, tls_id: str, link: int, state: str) -> None:
        if state in "Gg":
            return
        logic = api.trafficlight.getAllProgramLogics(tls_id)[0]
        for index, phase in enumerate(logic.phases):
            if phase.state[link] == "G":
                api.trafficlight.setPhase(tls_id, index)
                return

    @staticmethod
    def _switch_to_yellow(api, tls_id: str, link: int) -> bool:
        logic = api.trafficlight.getAllProgramLogics(tls_id)[0]
        for index, phase in enumerate(logic.phases):
            if phase.state[link] in "yY":
                api.trafficlight.setPhase(tls_id, index)
                api.trafficlight.setPhaseDuration(tls_id, 0.5)
                return True
        return False

    def _time_foe(self, api, ego: EgoState) -> None:
        """Set the cross vehicle's speed so that it meets (or just misses) the ego at the crossing."""
        point = _crossing_point(api, EGO_ID, self.foe)
        if point is None:
            api.vehicle.setSpeed(self.foe, -1.0)
            return
        ego_front = np.array(api.vehicle.getPosition(EGO_ID))
        foe_front = np.array(api.vehicle.getPosition(self.foe))
        ego_heading = _heading_vector(api, EGO_ID)
        d_ego = float((point - ego_front) @ ego_heading)
        d_foe = float((point - foe_front) @ _heading_vector(api, self.foe))
        if d_foe < 0.0 or d_ego < -api.vehicle.getLength(EGO_ID) - 2.0:
            api.vehicle.setSpeed(self.foe, -1.0)  # past the crossing: drive on
            self.target = None
            return
        speed = max(ego.speed_mps, 1.0)
        length = api.vehicle.getLength(EGO_ID)
        if self.severity == 3:
            eta = (d_ego + 0.5 * length) / speed  # meet the ego's side
        else:
            eta = (d_ego + length) / speed + 0.1  # arrive as the ego's rear clears (it may brake)
        api.vehicle.setSpeed(self.foe, min(max(d_foe / max(eta, 0.1), 1.0), 18.0))

    def on_collision(self, api) -> None:
        Injection.on_collision(self, api)
        if self._foe_alive(api):
            release(api, self.foe)


def _heading_vector(api, vehicle_id: str) -> np.ndarray:
    heading = math.radians(90.0 - api.vehicle.getAngle(vehicle_id))
    return np.array([math.cos(heading), math.sin(heading)])


def _crossing_point(api, a: str, b: str) -> np.ndarray | None:
    """Where the straight paths of two vehicles cross ``(x, y)`` [m]; ``None`` if (near) parallel."""
    pa, pb = np.array(api.vehicle.getPosition(a)), np.array(api.vehicle.getPosition(b))
    da, db = _heading_vector(api, a), _heading_vector(api, b)
    det = da[0] * (-db[1]) - da[1] * (-db[0])
    if abs(det) < 0.2:
        return None
    rhs = pb - pa
    t = (rhs[0] * (-db[1]) - rhs[1] * (-db[0])) / det
    return pa + t * da
