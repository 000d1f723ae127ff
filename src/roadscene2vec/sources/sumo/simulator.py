"""``SumoSimulator``: one clip = one in-process libsumo run (implements ``ClipSimulator``).

Per clip: draw the scenario plan from the clip seed, build (or reuse) the network, start SUMO with
``--seed``, add the traffic, warm up unrecorded, then record ``duration_s × fps_hz`` frames with a
SUMO step of ``1 / fps_hz``. Collisions are SUMO's own reports (``simulation.getCollisions()``,
``--collision.action warn``); the colliding vehicles then stand still until the clip ends
(``--collision.stoptime``), so every clip has the requested length and the frames after the crash
show the wreck. The collision frame is the first recorded frame at or after the first collision
that involves the ego; other collisions are listed in the scenario record only.

Request options (all optional): ``severity`` 0..3, ``injection`` (a kind of
:data:`~roadscene2vec.sources.sumo.injection.KINDS`; drawn from the scenario's kinds when absent
and severity > 0), ``trigger_s``, plus scenario options (``lanes``, ``vehicles``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from roadscene2vec.errors import ConfigError, SimulationError
from roadscene2vec.safety.risk import safety_record, score_clip
from roadscene2vec.sources.protocol import ClipRequest, SimulatedClip
from roadscene2vec.sources.sumo._api import libsumo, sumo_version
from roadscene2vec.sources.sumo.injection import LC_MODE_EGO, TRIGGER_WINDOWS, Injection, make_injection
from roadscene2vec.sources.sumo.network import build_network
from roadscene2vec.sources.sumo.roadmap import NetInfo, load_net_info
from roadscene2vec.sources.sumo.scenarios import SCENARIOS
from roadscene2vec.sources.sumo.scenarios.base import Scenario, ScenarioRun, choose
from roadscene2vec.sources.sumo.state import StateReader
from roadscene2vec.types import Clip
from roadscene2vec.types.actor import EGO_ID

MAX_ATTEMPTS = 3


class _Retry(Exception):
    """This draw of the scenario cannot produce a clip (the ego never departed or left early)."""


def vtypes_file() -> Path:
    """The shipped vehicle-type file (package data next to this module)."""
    return Path(__file__).with_name("vtypes.add.xml")


class SumoSimulator:
    """Clips from SUMO through libsumo (one simulation per process at a time).

    Args:
        cache_dir: Network cache folder (see :func:`~roadscene2vec.sources.sumo.network.resolve_cache_dir`).
        radius_m: Actors, lights and signs within this distance of the ego are recorded [m].
        lane_change_duration_s: Duration of SUMO's continuous lane changes [s].
    """

    name = "sumo"

    def __init__(self, *, cache_dir: str | Path | None = None, radius_m: float = 100.0,
                 lane_change_duration_s: float = 2.0) -> None:
        if not radius_m > 0:
            raise ConfigError(f"radius_m: expected a positive distance, found {radius_m!r}")
        self.cache_dir = cache_dir
        self.radius_m = float(radius_m)
        self.lane_change_duration_s = float(lane_change_duration_s)

    def scenarios(self) -> tuple[str, ...]:
        """Names of the scenarios."""
        return tuple(SCENARIOS)

    def injection_kinds(self, scenario: str) -> tuple[str, ...]:
        """Kinds of unsafe behaviour ``scenario`` can inject (empty for an unknown scenario)."""
        cls = SCENARIOS.get(scenario)
        return tuple(cls.injection_kinds) if cls is not None else ()

    def simulate(self, request: ClipRequest) -> SimulatedClip:
        """Run one clip (deterministic for a given request).

        Raises:
            ConfigError: Unknown scenario or bad options.
            SimulationError: SUMO failed, or no draw of the scenario gave a full clip.
        """
        if request.scenario not in SCENARIOS:
            raise ConfigError(
                f"scenario: expected one of {', '.join(SCENARIOS)} for simulator 'sumo', found {request.scenario!r}"
            )
        if not request.fps_hz > 0 or not request.duration_s > 0:
            raise ConfigError(
                f"fps_hz/duration_s: expected positive numbers, found {request.fps_hz!r}/{request.duration_s!r}"
            )
        scenario = SCENARIOS[request.scenario]()
        seeds = np.random.SeedSequence(request.seed).spawn(MAX_ATTEMPTS)
        reasons = []
        for attempt, seq in enumerate(seeds):
            try:
                return self._run(request, scenario, np.random.default_rng(seq), attempt)
            except _Retry as exc:
                reasons.append(str(exc))
            except libsumo().TraCIException as exc:
                raise SimulationError(
                    f"clip {request.clip_number} ({request.scenario}, seed {request.seed}): SUMO refused a command: {exc}"
                ) from exc
            finally:
                _close()
        raise SimulationError(
            f"clip {request.clip_number} ({request.scenario}, seed {request.seed}): no usable run in "
            f"{MAX_ATTEMPTS} attempts: {'; '.join(reasons)}"
        )

    @staticmethod
    def _choose_injection(request: ClipRequest, scenario: Scenario, rng: np.random.Generator) -> dict[str, Any]:
        """Kind, severity and trigger time of the clip's injection (drawn before the plan)."""
        options = request.options
        severity = options.get("severity", 0)
        if isinstance(severity, bool) or not isinstance(severity, int) or not 0 <= severity <= 3:
            raise ConfigError(f"options.severity: expected an integer 0..3, found {severity!r}")
        if severity == 0:
            return {"injection": None, "severity": 0}
        kind = options.get("injection")
        if kind is None:
            kind = choose(rng, scenario.injection_kinds)
        elif kind not in scenario.injection_kinds:
            raise ConfigError(
                f"options.injection: scenario {scenario.name!r} supports {', '.join(scenario.injection_kinds)}, "
                f"found {kind!r}"
            )
        trigger = options.get("trigger_s")
        if trigger is None:
            low, high = TRIGGER_WINDOWS[kind]
            trigger = round(float(rng.uniform(low, high)) * request.duration_s, 2)
        return {"injection": kind, "severity": severity, "trigger_s": float(trigger)}

    def _start(self, api, net_file: Path, seed: int, step_s: float, total_s: float) -> None:
        args = [
            "sumo", "-n", str(net_file), "-a", str(vtypes_file()),
            "--seed", str(seed), "--step-length", f"{step_s:.6f}", "--begin", "0",
            "--no-step-log", "true", "--no-warnings", "true", "--duration-log.disable", "true",
            "--collision.action", "warn", "--collision.mingap-factor", "0",
            "--collision.stoptime", f"{total_s + 10.0:.1f}", "--collision.check-junctions", "true",
            "--lanechange.duration", f"{self.lane_change_duration_s:.2f}", "--lanechange.overtake-right", "true",
            "--time-to-teleport", "-1", "--eager-insert", "true", "--max-depart-delay", "2",
            "--xml-validation", "never",
        ]  # fmt: skip
        try:
            api.start(args)
        except Exception as exc:  # libsumo raises its own exception types
            raise SimulationError(f"SUMO did not start with {net_file}: {exc}") from exc

    def _run(self, request: ClipRequest, scenario: Scenario, rng: np.random.Generator, attempt: int) -> SimulatedClip:
        api = libsumo()
        chosen = self._choose_injection(request, scenario, rng)
        plan = scenario.plan(rng, {**request.options, **chosen, "duration_s": request.duration_s})
        plan.update(chosen)
        spec = scenario.network(plan)
        net_file = build_network(spec, self.cache_dir)
        net = load_net_info(net_file)
        step_s = 1.0 / request.fps_hz
        n_frames = max(1, int(round(request.duration_s * request.fps_hz)))
        warmup_steps = int(round(scenario.warmup_s(plan) / step_s))
        sumo_seed = int(rng.integers(0, 2**31 - 1))
        self._start(api, net_file, sumo_seed, step_s, scenario.warmup_s(plan) + request.duration_s)
        run = ScenarioRun(plan=plan)
        scenario.populate(api, net, run, rng)
        injection = None
        if chosen["injection"] is not None:
            injection = make_injection(chosen["injection"], chosen["severity"], chosen["trigger_s"], {
                "step_s": step_s,
                "key_vehicles": run.plan.get("key_vehicles"),
            })
        reader = StateReader(api, net, radius_m=self.radius_m)
        self._warm_up(api, net, scenario, run, injection, reader, warmup_steps, step_s)
        frames, collisions, collision_frame = self._record(api, net, scenario, run, injection, reader,
                                                           n_frames, step_s)
        return self._package(request, scenario, run, injection, net, spec, frames, collisions,
                             collision_frame, attempt, sumo_seed)

    def _warm_up(self, api, net, scenario, run, injection, reader, steps: int, step_s: float) -> None:
        """Unrecorded steps: traffic settles, injections stage their key vehicles."""
        for k in range(steps):
            if k > 0:
                self._control(api, net, scenario, run, injection, reader, (k - steps) * step_s, drive=False)
            api.simulationStep()
            if k == 0:
                if EGO_ID not in api.vehicle.getIDList():
                    raise _Retry("the ego could not be inserted")
                api.vehicle.setLaneChangeMode(EGO_ID, LC_MODE_EGO)
                scenario.start(api, net, run)
            if any(EGO_ID in (c.collider, c.victim) for c in api.simulation.getCollisions()):
                raise _Retry("the ego collided during warm-up")

    def _record(self, api, net, scenario, run, injection, reader, n_frames: int, step_s: float):
        """Recorded steps: frames, SUMO's collision reports (first per pair) and the ego's collision frame."""
        first_step = int(round(api.simulation.getTime() / step_s))
        frames, collisions, pairs = [], [], set()
        orig_lane = collision_frame = None
        for k in range(n_frames):
            if k > 0:
                self._control(api, net, scenario, run, injection, reader, (k - 1) * step_s, drive=True)
                api.simulationStep()
                for c in api.simulation.getCollisions():
                    if (c.collider, c.victim) in pairs:
                        continue
                    pairs.add((c.collider, c.victim))
                    ego_hit = EGO_ID in (c.collider, c.victim)
                    collisions.append({
                        "time_s": round(k * step_s, 3), "frame": first_step + k, "collider": c.collider,
                        "victim": c.victim, "type": c.type, "lane": c.lane, "ego_involved": ego_hit,
                        "collider_speed_mps": round(c.colliderSpeed, 3), "victim_speed_mps": round(c.victimSpeed, 3),
                    })
                    if ego_hit and collision_frame is None:
                        collision_frame = first_step + k
                        if injection is not None:
                            injection.on_collision(api)
            if EGO_ID not in api.vehicle.getIDList():
                raise _Retry(f"the ego left the network {k * step_s:.1f} s into the clip")
            if k == 0:
                ego = reader.ego_state(0.0)
                edge = net.edges.get(ego.edge_id)
                orig_lane = edge.relative_index(ego.lane_index) if edge is not None else None
            frames.append(reader.frame(first_step + k, k * step_s, orig_lane_index=orig_lane))
        return frames, collisions, collision_frame

    @staticmethod
    def _control(api, net: NetInfo, scenario: Scenario, run: ScenarioRun, injection: Injection | None,
                 reader: StateReader, t_s: float, *, drive: bool) -> None:
        ego = reader.ego_state(t_s)
        if drive:
            scenario.control(api, net, run, ego, t_s)
        if injection is not None:
            injection.step(api, net, ego, t_s)

    def _package(self, request, scenario, run, injection, net, spec, frames, collisions, collision_frame,
                 attempt, sumo_seed) -> SimulatedClip:
        period = 1.0 / request.fps_hz
        assessment = score_clip(frames, collision_frame=collision_frame, frame_period_s=period)
        plan = {k: v for k, v in run.plan.items() if not k.startswith("_")}
        record: dict[str, Any] = {
            "simulator": "sumo",
            "sumo_version": sumo_version(),
            "scenario": scenario.name,
            "seed": request.seed,
            "sumo_seed": sumo_seed,
            "attempt": attempt,
            "network": {"name": spec.name, "key": spec.key(), "file": net.path.name},
            "plan": plan,
            "severity": plan.get("severity", 0),
            "injection": injection.record() if injection is not None else None,
            "scenario_events": list(run.events),
            "collisions": collisions,
            "ego_collision": next((c for c in collisions if c["ego_involved"]), None),
            "road_ids": dict(net.road_ids),
        }
        metadata = {k: v for k, v in scenario.metadata(run).items() if v is not None}
        metadata.update(simulator="sumo", scenario=scenario.name, seed=int(request.seed),
                        severity=int(plan.get("severity", 0)), injection=plan.get("injection") or "none")
        clip = Clip(
            clip_id=f"{request.clip_number}_{request.scenario}",
            frames=tuple(frames),
            frame_period_s=period,
            labels=assessment.labels,
            metadata=metadata,
        )
        record["safety"] = safety_record(assessment)
        return SimulatedClip(clip=clip, road_map=net.road_map, scenario_record=record)


def _close() -> None:
    """Close the libsumo simulation if one is running (each clip starts a fresh one)."""
    api = libsumo()
    try:
        api.close()
    except Exception:  # nothing was running: libsumo raises its own FatalTraCIError type
        pass
