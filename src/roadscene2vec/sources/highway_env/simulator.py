"""highway-env as a clip simulator: a straight multi-lane highway, natural collisions.

Scenarios:

* ``highway-lanechange``: the ego changes lane once (left or right, through highway-env's
  ``LANE_LEFT``/``LANE_RIGHT`` meta-actions) at a random time.
* ``highway-cruise``: the ego keeps its lane.

A clip is *risky* with probability ``risky_share`` (or when the request option ``risky`` is
true): the other drivers get aggressive IDM/MOBIL parameters, the ego cruises faster with a short
time gap and weak brakes and changes lane without looking. Collisions are whatever
highway-env's physics produces (``vehicle.crashed``); nothing is injected. highway-env has no
pedestrians, cyclists, traffic lights or signs.

Vehicles are highway-env's 5 m x 2 m boxes; a share ``truck_share`` of the others becomes trucks
by giving those instances a 10 m x 2.5 m box (highway-env reads ``LENGTH``/``WIDTH`` per instance
for drawing and collisions). Blinkers and brake lamps are derived from each vehicle's target lane
and commanded acceleration (see :func:`.state.signals`). Frames hold the ego and every vehicle
within ``range_m`` (100 m); coordinates are converted as described in :mod:`.state`.

Measured on the project's shared 2-core machine with the defaults (25 vehicles, 10 s at 10 fps,
2 substeps = 200 simulation steps): 0.85-1.3 s per clip (about 150-230 simulation steps/s,
depending on the load), almost all of it in highway-env's own vehicle models; ego collisions in
12 of 30 risky clips and 0 of 30 safe ones (seeds 0-29).
"""

from __future__ import annotations

import importlib.util
import math
import os
from typing import Any

import numpy as np

from roadscene2vec.errors import ConfigError, MissingExtraError, SimulationError, require_module
from roadscene2vec.sources.highway_env.config import HighwayEnvConfig, describe_options, forced_risk
from roadscene2vec.sources.highway_env.policy import IdmParams
from roadscene2vec.sources.highway_env.state import frame_from_road, road_lanes, road_map
from roadscene2vec.sources.protocol import ClipRequest, SimulatedClip
from roadscene2vec.types import ActorKind, Clip, Frame

SCENARIOS = ("highway-lanechange", "highway-cruise")
_ACTIONS = {"LANE_LEFT": 0, "IDLE": 1, "LANE_RIGHT": 2}
#: The cautious ego accepts a gap when, with a 0.6 s time gap, neither it nor its new follower
#: would have to brake harder than 4 m/s² (MOBIL's safety criterion).
_GAP_ACCEPTANCE = IdmParams(time_gap_s=0.6, min_gap_m=2.0)


def _make_env(cfg: HighwayEnvConfig, fps_hz: float, duration_s: float) -> Any:
    """Create highway-env's ``highway-v0`` (not ``highway-fast-v0``: it never flags NPC crashes)."""
    os.environ.setdefault("SDL_VIDEODRIVER", "offscreen")  # before pygame is imported
    gym = require_module("gymnasium", "highway")
    require_module("highway_env", "highway")  # registers the environments
    env_config = {
        "lanes_count": cfg.lanes_count,
        "vehicles_count": cfg.vehicles_count,
        "vehicles_density": cfg.vehicles_density,
        "policy_frequency": fps_hz,
        "simulation_frequency": fps_hz * cfg.substeps,
        "duration": duration_s + 60.0,
        "observation": {"type": "Kinematics"},
        "action": {"type": "DiscreteMetaAction"},
        "offscreen_rendering": True,
    }
    return gym.make("highway-v0", config=env_config, disable_env_checker=True).unwrapped


def _check_installed() -> None:
    """Raise :class:`MissingExtraError` now when highway-env is absent, not at the first clip.

    A run creates its adapter before planning clips (``generate.runner.check_run``); without this
    check every clip would fail on its own. ``find_spec`` looks without importing (1.8 s).
    """
    for module in ("highway_env", "gymnasium"):
        try:
            found = importlib.util.find_spec(module) is not None
        except (ImportError, ValueError):  # ValueError: a module in sys.modules without a spec
            found = False
        if not found:
            raise MissingExtraError(f"the optional dependency {module!r} is not installed: "
                                    "install it with `pip install 'roadscene2vec[highway]'`")


class HighwayEnvSimulator:
    """:class:`~roadscene2vec.sources.protocol.ClipSimulator` backed by highway-env.

    Args:
        config: Adapter defaults; a request's ``options`` override single fields.
    """

    name = "highway-env"

    def __init__(self, config: HighwayEnvConfig | None = None) -> None:
        _check_installed()
        self.config = config or HighwayEnvConfig()

    def scenarios(self) -> tuple[str, ...]:
        """Names of the scenarios: ``highway-lanechange``, ``highway-cruise``."""
        return SCENARIOS

    @staticmethod
    def describe_options() -> dict[str, str]:
        """The request options understood (for the CLI help)."""
        return describe_options()

    def simulate(self, request: ClipRequest) -> SimulatedClip:
        """Run one clip; the same request always gives the same frames.

        Raises:
            ConfigError: Unknown scenario or option, or a bad frame rate / duration.
            MissingExtraError: highway-env is not installed (extra ``highway``).
            SimulationError: highway-env failed.
        """
        if request.scenario not in SCENARIOS:
            raise ConfigError(
                f"ClipRequest.scenario: expected one of {list(SCENARIOS)}, found {request.scenario!r}"
            )
        if not (math.isfinite(request.fps_hz) and 0 < request.fps_hz <= 100):
            raise ConfigError(f"ClipRequest.fps_hz: expected 0 < fps <= 100, found {request.fps_hz!r}")
        n_frames = int(round(request.duration_s * request.fps_hz))
        if n_frames < 1:
            raise ConfigError(
                f"ClipRequest.duration_s: expected at least one frame, found {request.duration_s!r} s"
            )
        cfg = self.config.with_options(request.options)
        rng = np.random.default_rng(request.seed)
        forced = forced_risk(request.options)
        risky = bool(rng.random() < cfg.risky_share) if forced is None else forced
        env = _make_env(cfg, request.fps_hz, request.duration_s)
        try:
            return _Run(env, cfg, request, rng, risky, n_frames).run()
        except (ConfigError, SimulationError):
            raise
        except Exception as exc:  # highway-env raises assorted errors; report them as one kind
            raise SimulationError(
                f"highway-env failed on clip {request.clip_number} (seed {request.seed}): {exc!r}"
            ) from exc
        finally:
            env.close()


class _Run:
    """One clip: set the scene up, step it frame by frame, collect frames and events."""

    def __init__(
        self,
        env: Any,
        cfg: HighwayEnvConfig,
        request: ClipRequest,
        rng: np.random.Generator,
        risky: bool,
        n_frames: int,
    ) -> None:
        self.env, self.cfg, self.request, self.rng = env, cfg, request, rng
        self.risky, self.n_frames = risky, n_frames
        self.dt_s = 1.0 / request.fps_hz

    def setup(self) -> None:
        from highway_env import utils

        from roadscene2vec.sources.highway_env import _vehicles as hv

        env, cfg, rng = self.env, self.cfg, self.rng
        env.reset(seed=int(self.request.seed))
        road = env.road
        speeds = cfg.risky_ego_speed_mps if self.risky else cfg.safe_ego_speed_mps
        cruise = float(rng.uniform(*speeds))
        guard = (
            IdmParams(
                time_gap_s=cfg.risky_time_gap_s,
                min_gap_m=1.0,
                max_brake_mps2=cfg.risky_ego_max_brake_mps2,
                attention_m=cfg.risky_ego_attention_m,
            )
            if self.risky
            else IdmParams(time_gap_s=cfg.safe_time_gap_s)
        )
        old = env.vehicle
        ego = hv.make_ego(old, cruise, guard)
        road.vehicles[road.vehicles.index(old)] = ego
        env.controlled_vehicles = [ego]
        env.define_spaces()  # re-link the action and observation types to the new ego
        others = [v for v in road.vehicles if v is not ego]
        others += hv.place_behind(
            road, ego, cfg.vehicles_behind, rng, utils.class_from_path(env.config["other_vehicles_type"])
        )
        self.kinds: dict[int, ActorKind] = {}
        for v in others:
            if rng.random() < cfg.truck_share and not hv.overlaps_any(v, road.vehicles, hv.TRUCK_LENGTH_M):
                hv.make_truck(v, rng)
                self.kinds[id(v)] = ActorKind.TRUCK
            if self.risky:
                hv.make_aggressive(
                    v,
                    time_gap_s=cfg.risky_npc_time_gap_s,
                    max_brake_mps2=cfg.risky_npc_max_brake_mps2,
                    rng=rng,
                )
        self.ego, self.road = ego, road
        self.ids = {id(ego): "ego"} | {id(v): f"veh{k}" for k, v in enumerate(others)}
        self.guard, self.cruise = guard, cruise
        lane = int(ego.lane_index[2])
        choices = [d for d, ok in (("left", lane > 0), ("right", lane < cfg.lanes_count - 1)) if ok]
        self.direction = str(rng.choice(choices)) if self.request.scenario == "highway-lanechange" else None
        self.change_frame = int(math.ceil(rng.uniform(*cfg.lane_change_window_s) * self.request.fps_hz))
        self.patience_frames = int(round(cfg.lane_change_patience_s * self.request.fps_hz))

    def snapshot(self, k: int, orig_lane: int | None) -> Frame:
        return frame_from_road(
            self.road,
            self.ego,
            self.ids,
            self.kinds,
            frame_index=k,
            timestamp_s=k * self.dt_s,
            range_m=self.cfg.range_m,
            orig_lane_index=orig_lane,
            brake_threshold_mps2=self.cfg.brake_threshold_mps2,
        )

    def action(self, k: int) -> str:
        """Meta-action of the ego at frame ``k`` (records the lane-change command)."""
        lc = self.lane_change
        if (
            self.direction is None
            or lc["commanded_frame"] is not None
            or lc["gave_up"]
            or k < self.change_frame
        ):
            return "IDLE"
        if self.ego.crashed:
            lc["gave_up"] = True
            return "IDLE"
        start, end, lane = self.ego.lane_index
        target = (start, end, int(lane) + (-1 if self.direction == "left" else 1))
        if not self.risky and not self.ego.lane_change_safe(target, _GAP_ACCEPTANCE):
            lc["gave_up"] = k > self.change_frame + self.patience_frames
            return "IDLE"
        lc["commanded_frame"], lc["from_lane"], lc["to_lane"] = k, int(lane), target[2]
        return "LANE_LEFT" if self.direction == "left" else "LANE_RIGHT"

    def step(self, meta_action: str) -> None:
        """Advance one frame: the meta-action, then ``substeps`` steps of highway-env's dynamics.

        This is what highway-env's ``env.step`` does, minus the observation and reward it would
        compute (its pandas-based observation took ~40 % of the time).
        """
        env = self.env
        dt = 1.0 / (self.request.fps_hz * self.cfg.substeps)
        env.action_type.act(_ACTIONS[meta_action])
        for _ in range(self.cfg.substeps):
            env.road.act()
            env.road.step(dt)
            env.steps += 1
        env.time += 1.0 / self.request.fps_hz

    def record_crashes(self, k: int, crashed: set[int]) -> None:
        new = [v for v in self.road.vehicles if v.crashed and id(v) not in crashed]
        for v in new:
            crashed.add(id(v))
        for v in new:
            partners = [o for o in new if o is not v] or [
                o for o in self.road.vehicles if o is not v and o.crashed
            ]
            other = min(partners, key=lambda o: float(np.linalg.norm(o.position - v.position)), default=None)
            pair = sorted({self.ids[id(v)]} | ({self.ids[id(other)]} if other is not None else set()))
            if not any(e["frame"] == k and e["actors"] == pair for e in self.collisions):
                self.collisions.append(
                    {
                        "frame": k,
                        "time_s": round(k * self.dt_s, 6),
                        "actors": pair,
                        "involves_ego": "ego" in pair,
                    }
                )

    def run(self) -> SimulatedClip:
        self.setup()
        self.lane_change: dict[str, Any] = {
            "direction": self.direction,
            "scheduled_frame": self.change_frame,
            "commanded_frame": None,
            "from_lane": None,
            "to_lane": None,
            "completed_frame": None,
            "gave_up": False,
        }
        self.collisions: list[dict[str, Any]] = []
        crashed: set[int] = set()
        self.record_crashes(0, crashed)
        frames = [self.snapshot(0, None)]
        orig_lane = frames[0].ego.lane_index
        for k in range(1, self.n_frames):
            self.step(self.action(k))
            self.record_crashes(k, crashed)
            frames.append(self.snapshot(k, orig_lane))
            lc = self.lane_change
            if (
                lc["to_lane"] is not None
                and lc["completed_frame"] is None
                and frames[-1].ego.lane_index == lc["to_lane"]
                and frames[-1].ego_invading_lane is None
            ):
                lc["completed_frame"] = k
        return self.finish(frames)

    def finish(self, frames: list[Frame]) -> SimulatedClip:
        from roadscene2vec.safety.risk import safety_record, score_clip

        ego_hits = [e for e in self.collisions if e["involves_ego"]]
        collision_frame = ego_hits[0]["frame"] if ego_hits else None
        assessment = score_clip(tuple(frames), collision_frame=collision_frame, frame_period_s=self.dt_s)
        record = {
            "simulator": "highway-env",
            "scenario": self.request.scenario,
            "seed": int(self.request.seed),
            "risky": self.risky,
            "ego_cruise_speed_mps": round(self.cruise, 6),
            "ego_guard": {
                "time_gap_s": self.guard.time_gap_s,
                "min_gap_m": self.guard.min_gap_m,
                "max_brake_mps2": self.guard.max_brake_mps2,
                "attention_m": self.guard.attention_m,
            },
            "aggressive_npcs": self.risky,
            "trucks": sorted(self.ids[i] for i, kind in self.kinds.items() if kind is ActorKind.TRUCK),
            "lane_change": dict(self.lane_change),
            "collisions": list(self.collisions),
            "safety": safety_record(assessment),  # the sidecar as is: the clip is not scored twice
            "config": self.cfg.to_dict(),
        }
        metadata = {
            "simulator": "highway-env",
            "scenario": self.request.scenario,
            "seed": int(self.request.seed),
            "lane_change_direction": self.direction,
            "risky": self.risky,
        }
        metadata = {k: v for k, v in metadata.items() if v is not None}
        clip = Clip(
            clip_id=f"{self.request.clip_number}_{self.request.scenario}",
            frames=tuple(frames),
            frame_period_s=self.dt_s,
            labels=assessment.labels,
            metadata=metadata,
        )
        xs = [f.ego.position_m[0] for f in frames]
        lanes = road_lanes(self.road, self.ego)
        return SimulatedClip(
            clip=clip, road_map=road_map(lanes, (min(xs) - 300.0, max(xs) + 300.0)), scenario_record=record
        )
