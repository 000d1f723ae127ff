"""Record lane-change clips from a running CARLA 0.9.16 server (``rs2v record-carla``).

Per clip: a random weather preset; autopilot NPCs with per-vehicle Traffic Manager settings and
walkers; warm-up; a random moving NPC that may change lane becomes the ego; an RGB camera,
collision and lane-invasion sensors are attached; the lane change is requested through the
Traffic Manager (``force_lane_change``); every synchronous tick is recorded until the ego has
settled in its new lane, collides, or the time limit passes; the clip (frames, camera images,
labels with the collision frame, weather metadata, and a ``scenario`` sidecar with the collision
partner and lane invasions) is written with :func:`roadscene2vec.sources.original.write_clip`;
everything spawned is destroyed. The world's settings are restored at the end.

**This live path is untested**: no CARLA server can run where this package is developed. The
connection failure (:mod:`.client`), the conversion (:mod:`.convert`, :mod:`.lanes`) and the clip
bookkeeping (:mod:`.episode`) are tested with stand-in objects.
"""

from __future__ import annotations

import queue
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from roadscene2vec.errors import SimulationError, require_module
from roadscene2vec.sources.carla import spawn
from roadscene2vec.sources.carla.client import Connection, connect, version_warning
from roadscene2vec.sources.carla.convert import build_frame
from roadscene2vec.sources.carla.episode import (
    LaneChangeTracker,
    assemble_clip,
    next_clip_number,
    weather_dict,
)
from roadscene2vec.sources.carla.settings import RecorderSettings
from roadscene2vec.sources.original import write_clip
from roadscene2vec.sources.original.images import encode_image
from roadscene2vec.types import Frame

Notify = Callable[[str], None]

#: JPEG quality of the camera images (the clip writer's default).
JPEG_QUALITY = 90


class CarlaRecorder:
    """Records ``settings.clips`` clips into ``out_dir``.

    Args:
        settings: Recorder settings.
        out_dir: Dataset folder; clips are numbered after the largest number already there.
        notify: Receives one-line progress and warning messages.
    """

    def __init__(self, settings: RecorderSettings, out_dir: Path, *, notify: Notify | None = None) -> None:
        self.settings, self.out_dir = settings, Path(out_dir)
        self.notify = notify or (lambda message: None)

    def run(self) -> list[Path]:
        """Connect, record every clip, restore the world; return the clip folders written.

        Raises:
            MissingExtraError: The ``carla`` package is not installed.
            SimulationError: No server, or the server failed during recording.
        """
        s = self.settings
        carla = require_module("carla", "carla")
        conn = connect(s.host, s.port, timeout_s=s.timeout_s)
        warning = version_warning(conn)
        if warning:
            self.notify(f"warning: {warning}")
        world = self._load_town(carla, conn)
        original = world.get_settings()
        tm = conn.client.get_trafficmanager(s.tm_port)
        written: list[Path] = []
        try:
            sync = world.get_settings()
            sync.synchronous_mode = True
            sync.fixed_delta_seconds = 1.0 / s.fps_hz
            world.apply_settings(sync)
            tm.set_synchronous_mode(True)
            tm.set_random_device_seed(int(s.seed))
            tm.set_global_distance_to_leading_vehicle(s.traffic.global_distance_m)
            rng = np.random.default_rng(s.seed)
            self.out_dir.mkdir(parents=True, exist_ok=True)
            number = next_clip_number([p.name for p in self.out_dir.iterdir() if p.is_dir()])
            for k in range(s.clips):
                path = self._record_one(carla, conn.client, world, tm, rng, number + k)
                written.append(path)
                self.notify(f"clip {k + 1}/{s.clips}: {path}")
        except RuntimeError as exc:  # CARLA reports lost connections and time-outs this way
            raise SimulationError(f"CARLA at {s.address} failed while recording: {exc}") from exc
        finally:
            try:
                tm.set_synchronous_mode(False)
                world.apply_settings(original)
            except RuntimeError:
                self.notify("warning: could not restore the world's settings (server gone?)")
        return written

    def _load_town(self, carla: Any, conn: Connection) -> Any:
        world, s = conn.world, self.settings
        if world.get_map().name.split("/")[-1] == s.town:
            return world
        self.notify(f"loading {s.town} ...")
        conn.client.set_timeout(s.load_timeout_s)
        try:
            world = conn.client.load_world(s.town)
        except RuntimeError as exc:
            raise SimulationError(
                f"CARLA at {s.address} could not load {s.town!r}: {exc}; "
                f"available maps: {list(conn.client.get_available_maps())}"
            ) from exc
        finally:
            conn.client.set_timeout(s.timeout_s)
        return world

    def _choose_ego(
        self, world: Any, rng: np.random.Generator, ids: list[int], waypoint_of
    ) -> tuple[Any, str]:
        """A random moving vehicle that may change lane, and the direction of its change."""
        s = self.settings
        for _ in range(int(5 * s.fps_hz)):  # wait up to 5 s for a candidate
            candidates = []
            for vehicle in world.get_actors(ids):
                v = vehicle.get_velocity()
                if abs(v.x) <= 1.0 and abs(v.y) <= 1.0:  # the original's "moving" test
                    continue
                options = spawn.lane_change_options(waypoint_of(vehicle.get_transform().location, True))
                if options:
                    candidates.append((vehicle, options))
            if candidates:
                vehicle, options = candidates[int(rng.integers(len(candidates)))]
                return vehicle, options[int(rng.integers(len(options)))]
            world.tick()
        raise SimulationError("no moving vehicle on a lane that allows a lane change; try more --npcs")

    def _record_one(
        self, carla: Any, client: Any, world: Any, tm: Any, rng: np.random.Generator, number: int
    ) -> Path:
        s = self.settings
        preset = str(s.weather_presets[int(rng.integers(len(s.weather_presets)))])
        world.set_weather(getattr(carla.WeatherParameters, preset))
        population = spawn.Population()
        feed = spawn.SensorFeed()
        carla_map = world.get_map()
        around = carla.LaneType.Driving | carla.LaneType.Shoulder | carla.LaneType.Sidewalk

        def waypoint_of(location: Any, driving_only: bool) -> Any:
            return carla_map.get_waypoint(
                location, project_to_road=True, lane_type=carla.LaneType.Driving if driving_only else around
            )

        spool = tempfile.TemporaryDirectory(prefix="rs2v-carla-images-")
        try:
            spawn.spawn_vehicles(carla, client, world, tm, s, rng, population)
            spawn.spawn_walkers(carla, client, world, s, rng, population)
            for _ in range(int(round(s.warmup_s * s.fps_hz))):
                world.tick()
            ego, direction = self._choose_ego(world, rng, population.vehicle_ids, waypoint_of)
            traffic = s.traffic
            tm.auto_lane_change(ego, False)
            for rule in (
                "keep_slow_lane_rule_percentage",
                "random_left_lanechange_percentage",
                "random_right_lanechange_percentage",
            ):
                getattr(tm, rule)(ego, 0.0)  # only the requested lane change
            tm.vehicle_percentage_speed_difference(ego, traffic.ego_speed_difference_pct)
            tm.ignore_vehicles_percentage(ego, traffic.ego_ignore_vehicles_pct)
            spawn.attach_sensors(carla, world, ego, s, feed, population)
            scene = list(world.get_actors())  # vehicles, walkers, lights, signs (fixed for the clip)
            frames, images, tracker = self._loop(
                world, tm, ego, direction, scene, feed, waypoint_of, Path(spool.name)
            )
            with feed.lock:
                collisions, invasions = list(feed.collisions), list(feed.invasions)
            metadata = {
                **weather_dict(world.get_weather()),
                "simulator": "carla",
                "town": s.town,
                "weather_preset": preset,
                "seed": int(s.seed),
                "ego_type_id": str(ego.type_id),
            }
            record = {
                "simulator": "carla",
                "ego_actor_id": str(ego.id),
                "weather_preset": preset,
                "settings": s.to_dict(),
            }
            clip, scenario = assemble_clip(
                clip_number=number,
                frames=frames,
                frame_period_s=1.0 / s.fps_hz,
                tracker=tracker,
                collisions=collisions,
                invasions=invasions,
                metadata=metadata,
                record=record,
            )
            return write_clip(clip, self.out_dir, images=images, sidecars={"scenario": scenario})
        finally:
            spool.cleanup()
            spawn.destroy(carla, client, world, population)
            world.tick()

    def _loop(
        self,
        world: Any,
        tm: Any,
        ego: Any,
        direction: str,
        scene: list[Any],
        feed: spawn.SensorFeed,
        waypoint_of,
        spool: Path,
    ) -> tuple[list[Frame], dict[int, Path], LaneChangeTracker]:
        """Tick and record until the tracker says stop; camera images are spooled as JPEG files
        into ``spool`` (a 10 s clip at 20 Hz and 1280x720 would hold 0.5 GB of arrays)."""
        s = self.settings
        tracker = LaneChangeTracker(
            direction=direction,
            fps_hz=s.fps_hz,
            request_after_s=s.lane_change_after_s,
            settle_s=s.settle_s,
            max_ticks=s.max_ticks,
        )
        frames: list[Frame] = []
        images: dict[int, Path] = {}
        start_s = None
        for tick in range(s.max_ticks):
            if tracker.should_request(tick):
                # CARLA TM: True = change to the right lane, False = left (LocalizationStage).
                tm.force_lane_change(ego, direction == "right")
            frame_index = int(world.tick())
            elapsed = float(world.get_snapshot().timestamp.elapsed_seconds)
            start_s = elapsed if start_s is None else start_s
            if s.camera.enabled:
                bgr = spawn.image_to_bgr(self._image_of(feed, frame_index))
                images[frame_index] = spool / f"{frame_index:08d}.jpg"
                images[frame_index].write_bytes(encode_image(bgr, "jpg", JPEG_QUALITY))
            with feed.lock:
                invasion_frames = [e["frame"] for e in feed.invasions]
                collided = bool(feed.collisions)
            frame = build_frame(
                frame_index=frame_index,
                timestamp_s=elapsed - start_s,
                ego=ego,
                actors=scene,
                waypoint_of=waypoint_of,
                range_m=s.range_m,
                orig_lane_index=tracker.orig_lane,
                invading_lane=tracker.invading_lane(frame_index, invasion_frames),
            )
            frames.append(frame)
            if tracker.update(tick, frame, collided):
                break
        return frames, images, tracker

    def _image_of(self, feed: spawn.SensorFeed, frame_index: int) -> Any:
        """The camera image of ``frame_index`` (older images are dropped)."""
        while True:
            try:
                image = feed.images.get(timeout=self.settings.timeout_s)
            except queue.Empty as exc:
                raise SimulationError(
                    f"no camera image for frame {frame_index} within {self.settings.timeout_s} s"
                ) from exc
            if int(image.frame) >= frame_index:
                return image
