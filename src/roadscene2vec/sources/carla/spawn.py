"""Populate a CARLA world for one clip: autopilot NPCs, walkers, the ego and its sensors.

Written against the CARLA 0.9.16 client API. **Untested against a live server** (none can run
where this package is developed); the pure parts (lane choice) are tested with stand-ins.
"""

from __future__ import annotations

import queue
import threading
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from roadscene2vec.errors import SimulationError
from roadscene2vec.sources.carla.lanes import enum_name, lane_type, same_direction_driving
from roadscene2vec.sources.carla.settings import RecorderSettings

_LANE_CHANGE = {0: "NONE", 1: "Right", 2: "Left", 3: "Both"}


def lane_change_options(waypoint: Any) -> list[str]:
    """Directions (``"left"``/``"right"``) in which a vehicle at ``waypoint`` may change lane.

    A direction counts when the road markings allow it (``lane_change``) and the neighbour is a
    driving lane of the same direction, and the waypoint is not in a junction.
    """
    if waypoint is None or bool(waypoint.is_junction) or lane_type(waypoint) != "Driving":
        return []
    allowed = enum_name(waypoint.lane_change, _LANE_CHANGE)
    out = []
    if allowed in ("Left", "Both") and same_direction_driving(waypoint.get_left_lane(), waypoint):
        out.append("left")
    if allowed in ("Right", "Both") and same_direction_driving(waypoint.get_right_lane(), waypoint):
        out.append("right")
    return out


@dataclass
class Population:
    """Actors spawned for one clip (ids, so they can be destroyed in one batch)."""

    vehicle_ids: list[int] = field(default_factory=list)
    walker_ids: list[int] = field(default_factory=list)
    controller_ids: list[int] = field(default_factory=list)
    sensors: list[Any] = field(default_factory=list)


def _blueprints(world: Any, settings: RecorderSettings) -> list[Any]:
    bps = list(world.get_blueprint_library().filter("vehicle.*"))
    if settings.four_wheels_only:
        bps = [bp for bp in bps if bp.has_attribute("number_of_wheels")
               and int(bp.get_attribute("number_of_wheels")) == 4]  # fmt: skip
    if not bps:
        raise SimulationError("CARLA offers no vehicle blueprints (vehicle.*) to spawn")
    return bps


def spawn_vehicles(
    carla: Any,
    client: Any,
    world: Any,
    tm: Any,
    settings: RecorderSettings,
    rng: np.random.Generator,
    population: Population,
) -> None:
    """Spawn up to ``settings.npcs + 1`` autopilot vehicles (one becomes the ego) and tune the TM."""
    bps = _blueprints(world, settings)
    points = list(world.get_map().get_spawn_points())
    order = rng.permutation(len(points))[: settings.npcs + 1]
    batch = []
    for k in order:
        bp = bps[int(rng.integers(len(bps)))]
        colours = list(bp.get_attribute("color").recommended_values) if bp.has_attribute("color") else []
        if colours:
            bp.set_attribute("color", colours[int(rng.integers(len(colours)))])
        bp.set_attribute("role_name", "autopilot")
        batch.append(
            carla.command.SpawnActor(bp, points[int(k)]).then(
                carla.command.SetAutopilot(carla.command.FutureActor, True, settings.tm_port)
            )
        )
    for response in client.apply_batch_sync(batch, True):
        if not response.error:
            population.vehicle_ids.append(response.actor_id)
    traffic = settings.traffic
    for vehicle in world.get_actors(population.vehicle_ids):
        tm.update_vehicle_lights(vehicle, True)  # so blinkers and brake lamps show real states
        tm.auto_lane_change(vehicle, traffic.auto_lane_change)
        tm.vehicle_percentage_speed_difference(vehicle, float(rng.uniform(*traffic.speed_difference_pct)))
        tm.distance_to_leading_vehicle(vehicle, float(rng.uniform(*traffic.following_distance_m)))
        tm.ignore_lights_percentage(vehicle, traffic.ignore_lights_pct)
    if len(population.vehicle_ids) < 2:
        raise SimulationError(f"CARLA spawned {len(population.vehicle_ids)} vehicles; expected at least 2")


def spawn_walkers(
    carla: Any,
    client: Any,
    world: Any,
    settings: RecorderSettings,
    rng: np.random.Generator,
    population: Population,
) -> None:
    """Spawn walkers on the navigation mesh with AI controllers walking to random points."""
    if settings.pedestrians == 0:
        return
    world.set_pedestrians_seed(int(settings.seed))
    world.set_pedestrians_cross_factor(0.0)  # as the original: walkers do not cross roads
    bps = list(world.get_blueprint_library().filter("walker.pedestrian.*"))
    if not bps:
        raise SimulationError("CARLA offers no walker blueprints (walker.pedestrian.*); use --pedestrians 0")
    batch, speeds = [], []
    for _ in range(settings.pedestrians):
        location = world.get_random_location_from_navigation()
        if location is None:
            continue
        bp = bps[int(rng.integers(len(bps)))]
        if bp.has_attribute("is_invincible"):
            bp.set_attribute("is_invincible", "false")
        speed = 1.4
        walking = list(bp.get_attribute("speed").recommended_values) if bp.has_attribute("speed") else []
        if len(walking) > 1:
            speed = float(walking[1])  # [still, walking, running]
        batch.append(carla.command.SpawnActor(bp, carla.Transform(location)))
        speeds.append(speed)
    kept_speeds = []
    for response, speed in zip(client.apply_batch_sync(batch, True), speeds, strict=True):
        if not response.error:
            population.walker_ids.append(response.actor_id)
            kept_speeds.append(speed)
    controller_bp = world.get_blueprint_library().find("controller.ai.walker")
    batch = [carla.command.SpawnActor(controller_bp, carla.Transform(), wid) for wid in population.walker_ids]
    walker_speed = {}
    responses = client.apply_batch_sync(batch, True)
    for response, speed in zip(responses, kept_speeds, strict=True):
        if not response.error:
            population.controller_ids.append(response.actor_id)
            walker_speed[response.actor_id] = speed
    world.tick()
    for controller in world.get_actors(population.controller_ids):
        controller.start()
        controller.go_to_location(world.get_random_location_from_navigation())
        controller.set_max_speed(walker_speed.get(controller.id, 1.4))


@dataclass
class SensorFeed:
    """Thread-safe buffers of the ego's sensors (callbacks run on CARLA's client threads)."""

    images: queue.Queue = field(default_factory=queue.Queue)
    collisions: list[dict[str, Any]] = field(default_factory=list)
    invasions: list[dict[str, Any]] = field(default_factory=list)
    lock: threading.Lock = field(default_factory=threading.Lock)

    def on_collision(self, event: Any) -> None:
        impulse = event.normal_impulse
        record = {
            "frame": int(event.frame),
            "other_actor_id": str(event.other_actor.id),
            "other_type_id": str(event.other_actor.type_id),
            "normal_impulse_Ns": [float(impulse.x), -float(impulse.y), float(impulse.z)],
        }
        with self.lock:
            self.collisions.append(record)

    def on_invasion(self, event: Any) -> None:
        names = [enum_name(m.type, {}) for m in event.crossed_lane_markings]
        with self.lock:
            self.invasions.append({"frame": int(event.frame), "markings": names})


def attach_sensors(
    carla: Any, world: Any, ego: Any, settings: RecorderSettings, feed: SensorFeed, population: Population
) -> None:
    """RGB camera (if enabled), collision and lane-invasion sensors on the ego."""
    library = world.get_blueprint_library()
    cam = settings.camera
    if cam.enabled:
        bp = library.find("sensor.camera.rgb")
        for name, value in (
            ("image_size_x", cam.width_px),
            ("image_size_y", cam.height_px),
            ("fov", cam.fov_deg),
            ("gamma", cam.gamma),
        ):
            if bp.has_attribute(name):
                bp.set_attribute(name, str(value))
        mount = carla.Transform(carla.Location(x=cam.mount_x_m, z=cam.mount_z_m))
        camera = world.spawn_actor(bp, mount, attach_to=ego)
        camera.listen(feed.images.put)
        population.sensors.append(camera)
    for blueprint, callback in (
        ("sensor.other.collision", feed.on_collision),
        ("sensor.other.lane_invasion", feed.on_invasion),
    ):
        sensor = world.spawn_actor(library.find(blueprint), carla.Transform(), attach_to=ego)
        sensor.listen(callback)
        population.sensors.append(sensor)


def image_to_bgr(image: Any) -> np.ndarray:
    """``carla.Image`` (BGRA bytes) -> ``[H, W, 3]`` uint8 BGR array."""
    data = np.frombuffer(image.raw_data, dtype=np.uint8).reshape(image.height, image.width, 4)
    return data[:, :, :3].copy()


def destroy(carla: Any, client: Any, world: Any, population: Population) -> None:
    """Stop sensors and controllers, then destroy everything spawned for the clip."""
    for sensor in population.sensors:
        sensor.stop()
        sensor.destroy()
    for controller in world.get_actors(population.controller_ids):
        controller.stop()
    ids = population.controller_ids + population.walker_ids + population.vehicle_ids
    client.apply_batch_sync([carla.command.DestroyActor(i) for i in ids], True)
    population.sensors.clear()
    population.vehicle_ids.clear()
    population.walker_ids.clear()
    population.controller_ids.clear()
