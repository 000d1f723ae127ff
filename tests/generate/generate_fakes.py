"""Hand-built frames and a tiny in-process simulator for the generator tests (no SUMO)."""

from __future__ import annotations

import math

import numpy as np

from roadscene2vec.generate.protocol import ClipRequest, SimulatedClip
from roadscene2vec.types import Actor, ActorKind, Clip, Frame, Labels, Signals
from roadscene2vec.types.road import LaneShape, RoadMap


def car(actor_id: str, x: float, y: float, speed: float, heading: float = 0.0, *, kind=ActorKind.CAR,
        lane: int | None = 0, size=(4.5, 1.8, 1.5), signals: Signals | None = None) -> Actor:
    return Actor(actor_id=actor_id, kind=kind, position_m=(x, y, 0.0), heading_rad=heading,
                 velocity_mps=(speed * math.cos(heading), speed * math.sin(heading), 0.0), size_m=size,
                 lane_index=lane, signals=signals or Signals())


def following_frames(gap_m: float, ego_speed: float, lead_speed: float, n: int = 5, dt: float = 0.1,
                     lead_decel: float = 0.0) -> list[Frame]:
    """Ego at the origin heading +x, a leader ``gap_m`` bumper-to-bumper ahead in the same lane."""
    frames = []
    x_e, x_l, v_l = 0.0, gap_m + 4.5, lead_speed
    for k in range(n):
        frames.append(Frame(frame_index=k, timestamp_s=k * dt, ego=car("ego", x_e, 0.0, ego_speed),
                            actors=(car("lead", x_l, 0.0, v_l),)))
        x_e += ego_speed * dt
        x_l += v_l * dt
        v_l = max(v_l - lead_decel * dt, 0.0)
    return frames


def straight_road(length_m: float = 400.0) -> RoadMap:
    return RoadMap(lanes=(LaneShape("l0", np.array([[-50.0, 0.0], [length_m, 0.0]]), 3.5),))


class FakeSimulator:
    """Ego following a leader whose gap shrinks with the requested severity."""

    name = "fake"

    def scenarios(self) -> tuple[str, ...]:
        return ("straight",)

    def simulate(self, request: ClipRequest) -> SimulatedClip:
        rng = np.random.default_rng(request.seed)
        severity = int(request.options.get("severity", 0))
        gap = {0: 60.0, 1: 25.0, 2: 9.0, 3: 4.0}[severity] + float(rng.uniform(0.0, 1.0))
        n = max(1, int(round(request.duration_s * request.fps_hz)))
        frames = following_frames(gap, 20.0, 20.0 - 4.0 * severity, n=n, dt=1.0 / request.fps_hz)
        collision = severity == 3 and n > 2
        labels = Labels(collision=collision, collision_frame=frames[-1].frame_index if collision else None)
        clip = Clip(clip_id=f"{request.clip_number}_{request.scenario}", frames=tuple(frames),
                    frame_period_s=1.0 / request.fps_hz, labels=labels, metadata={"simulator": "fake"})
        record = {"simulator": "fake", "severity": severity, "seed": request.seed}
        return SimulatedClip(clip=clip, road_map=straight_road(), scenario_record=record)


class InjectingFakeSimulator(FakeSimulator):
    """The fake with two scenarios that can inject different kinds of unsafe behaviour."""

    def scenarios(self) -> tuple[str, ...]:
        return ("straight", "crossing")

    def injection_kinds(self, scenario: str) -> tuple[str, ...]:
        return {"straight": ("hard_brake",), "crossing": ("hard_brake", "red_light")}.get(scenario, ())
