"""A tiny fake of the ``carla`` module: enough of a world for the recorder's loop to run.

It does not imitate CARLA's physics; vehicles drive along +x at constant speed on the stand-in
road of :mod:`carla_fakes`, a forced lane change moves a vehicle sideways at 1.75 m/s towards the
neighbouring lane, and the collision sensor fires when the ego comes within 3 m of another
vehicle. Its purpose is to run every line of ``recorder.py``/``spawn.py`` against the API calls
they make, which catches wrong names and wrong plumbing, not wrong CARLA semantics.
"""

from __future__ import annotations

import types
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from carla_fakes import Actor, BoundingBox, Location, Rotation, Transform, lane_centre_y, waypoint_of

DRIVING, SHOULDER, SIDEWALK = 2, 8, 32


class Attribute:
    def __init__(self, value: str, recommended=()) -> None:
        self.value, self.recommended_values = str(value), list(recommended)

    def __int__(self) -> int:
        return int(self.value)


class Blueprint:
    def __init__(self, bp_id: str, **attrs: Any) -> None:
        self.id = bp_id
        self.attrs = {k: Attribute(*v) if isinstance(v, tuple) else Attribute(v) for k, v in attrs.items()}

    def has_attribute(self, name: str) -> bool:
        return name in self.attrs

    def get_attribute(self, name: str) -> Attribute:
        return self.attrs[name]

    def set_attribute(self, name: str, value: str) -> None:
        old = self.attrs.get(name)
        self.attrs[name] = Attribute(value, old.recommended_values if old else ())


class Library(list):
    def filter(self, pattern: str) -> list[Blueprint]:
        prefix = pattern.rstrip("*")
        return [bp for bp in self if bp.id.startswith(prefix)]

    def find(self, bp_id: str) -> Blueprint:
        return next(bp for bp in self if bp.id == bp_id)


@dataclass
class Response:
    actor_id: int = 0
    error: str = ""


@dataclass
class SpawnActor:
    blueprint: Blueprint
    transform: Transform
    parent: int | None = None
    chained: list[Any] = field(default_factory=list)

    def then(self, command: Any) -> SpawnActor:
        self.chained.append(command)
        return self


@dataclass
class SetAutopilot:
    actor: Any
    enabled: bool
    port: int = 8000


@dataclass
class DestroyActor:
    actor_id: int


class Vehicle(Actor):
    def __init__(self, actor_id: int, bp: Blueprint, transform: Transform, speed_mps: float) -> None:
        loc = transform.location
        super().__init__(
            actor_id,
            bp.id,
            x=loc.x,
            y=loc.y,
            velocity=(speed_mps, 0.0, 0.0),
            attributes={k: v.value for k, v in bp.attrs.items()},
            bounding_box=BoundingBox(Location(0.0, 0.0, 0.75)),
        )
        self.target_y: float | None = None

    def step(self, dt: float) -> None:
        loc = self._transform.location
        loc.x += self._velocity.x * dt
        if self.target_y is not None:
            dy = self.target_y - loc.y
            move = max(-1.75 * dt, min(1.75 * dt, dy))
            loc.y += move
            self._light_state = 0x20 if dy < 0 else 0x10
            if abs(dy) < 1e-6:
                self.target_y, self._light_state = None, 0


class Sensor(Actor):
    def __init__(self, actor_id: int, bp: Blueprint, parent: Actor) -> None:
        super().__init__(actor_id, bp.id)
        self.parent, self.callback, self.destroyed = parent, None, False
        self.width = int(bp.attrs["image_size_x"]) if "image_size_x" in bp.attrs else 0
        self.height = int(bp.attrs["image_size_y"]) if "image_size_y" in bp.attrs else 0

    def listen(self, callback) -> None:
        self.callback = callback

    def stop(self) -> None:
        self.callback = None

    def destroy(self) -> None:
        self.destroyed = True


class WalkerController(Actor):
    def start(self) -> None: ...
    def stop(self) -> None: ...
    def go_to_location(self, location) -> None: ...
    def set_max_speed(self, speed) -> None: ...


class Map:
    """Spawn points staggered over the three lanes 40 m apart, or three abreast (any lane change
    then hits the neighbour)."""

    name = "Carla/Maps/Town04"

    def __init__(self, abreast: bool = False) -> None:
        self.abreast = abreast

    def get_spawn_points(self) -> list[Transform]:
        if self.abreast:
            return [
                Transform(Location(40.0 * (k // 3), lane_centre_y(-1 - k % 3), 0.0), Rotation())
                for k in range(12)
            ]
        return [Transform(Location(40.0 * k, lane_centre_y(-1 - k % 3), 0.0), Rotation()) for k in range(12)]

    def get_waypoint(self, location, project_to_road=True, lane_type=DRIVING):
        return waypoint_of(location, lane_type == DRIVING)


class Settings:
    synchronous_mode = False
    fixed_delta_seconds = None


class World:
    def __init__(self, server: Server, abreast: bool) -> None:
        self.server = server
        self.settings = Settings()
        self.weather = types.SimpleNamespace(cloudiness=1.0, precipitation=0.0, sun_altitude_angle=60.0)
        self.library = Library(
            [
                Blueprint(
                    "vehicle.audi.tt",
                    number_of_wheels="4",
                    base_type="car",
                    color=("0,0,0", ["1,2,3", "4,5,6"]),
                ),
                Blueprint("vehicle.yamaha.yzf", number_of_wheels="2", base_type="motorcycle"),
                Blueprint(
                    "walker.pedestrian.0001", speed=("1.4", ["0.0", "1.4", "3.0"]), is_invincible="true"
                ),
                Blueprint("controller.ai.walker"),
                Blueprint(
                    "sensor.camera.rgb", image_size_x="1280", image_size_y="720", fov="90", gamma="2.2"
                ),
                Blueprint("sensor.other.collision"),
                Blueprint("sensor.other.lane_invasion"),
            ]
        )
        self.frame, self.elapsed = 1000, 0.0
        self.map = Map(abreast)

    def get_settings(self) -> Settings:
        copy = Settings()
        copy.synchronous_mode, copy.fixed_delta_seconds = (
            self.settings.synchronous_mode,
            self.settings.fixed_delta_seconds,
        )
        return copy

    def apply_settings(self, settings: Settings) -> None:
        self.settings = settings
        self.server.applied_settings.append((settings.synchronous_mode, settings.fixed_delta_seconds))

    def get_map(self) -> Map:
        return self.map

    def get_blueprint_library(self) -> Library:
        return self.library

    def get_actors(self, ids=None) -> list[Any]:
        actors = list(self.server.actors.values())
        return actors if ids is None else [a for a in actors if a.id in set(ids)]

    def set_weather(self, weather) -> None:
        self.server.weathers.append(weather)

    def get_weather(self):
        return self.weather

    def set_pedestrians_seed(self, seed) -> None: ...
    def set_pedestrians_cross_factor(self, factor) -> None: ...

    def get_random_location_from_navigation(self) -> Location:
        return Location(30.0, lane_centre_y(-5), 0.0)

    def spawn_actor(self, bp: Blueprint, transform: Transform, attach_to=None) -> Sensor:
        sensor = Sensor(self.server.next_id(), bp, attach_to)
        self.server.actors[sensor.id] = sensor
        return sensor

    def get_snapshot(self):
        return types.SimpleNamespace(timestamp=types.SimpleNamespace(elapsed_seconds=self.elapsed))

    def tick(self) -> int:
        dt = self.settings.fixed_delta_seconds or 0.05
        self.frame += 1
        self.elapsed += dt
        vehicles = [a for a in self.server.actors.values() if isinstance(a, Vehicle)]
        for v in vehicles:
            v.step(dt)
        for sensor in [a for a in self.server.actors.values() if isinstance(a, Sensor) and a.callback]:
            self._feed(sensor, vehicles)
        return self.frame

    def _feed(self, sensor: Sensor, vehicles: list[Vehicle]) -> None:
        ego = sensor.parent
        if sensor.type_id == "sensor.camera.rgb":
            raw = np.full((sensor.height, sensor.width, 4), self.frame % 256, dtype=np.uint8).tobytes()
            sensor.callback(
                types.SimpleNamespace(
                    frame=self.frame, raw_data=raw, width=sensor.width, height=sensor.height
                )
            )
        elif sensor.type_id == "sensor.other.collision":
            e = ego.get_transform().location
            for v in vehicles:
                o = v.get_transform().location
                if v is not ego and abs(o.x - e.x) < 3.0 and abs(o.y - e.y) < 1.5:
                    sensor.callback(
                        types.SimpleNamespace(
                            frame=self.frame, other_actor=v, normal_impulse=Location(100.0, 5.0, 0.0)
                        )
                    )
        elif sensor.type_id == "sensor.other.lane_invasion" and ego.target_y is not None:
            sensor.callback(
                types.SimpleNamespace(
                    frame=self.frame,
                    crossed_lane_markings=[types.SimpleNamespace(type=types.SimpleNamespace(name="Broken"))],
                )
            )


class TrafficManager:
    def __init__(self, server: Server) -> None:
        self.server, self.calls = server, []

    def __getattr__(self, name: str):
        def record(*args):
            self.calls.append((name, args))

        return record

    def force_lane_change(self, actor: Vehicle, direction: bool) -> None:
        self.calls.append(("force_lane_change", (actor, direction)))
        lane = waypoint_of(actor.get_transform().location, True)
        actor.target_y = lane_centre_y(lane.lane_id + (-1 if direction else 1))  # True = right


class Server:
    """Shared state of the fake: actors and what the recorder asked for."""

    def __init__(self, *, abreast: bool = False, npc_speed_mps: float = 20.0) -> None:
        self.actors: dict[int, Any] = {}
        self.ids = 100
        self.world = World(self, abreast)
        self.tm = TrafficManager(self)
        self.applied_settings: list[tuple[bool, float | None]] = []
        self.weathers: list[Any] = []
        self.destroyed: list[int] = []
        self.npc_speed_mps = npc_speed_mps

    def next_id(self) -> int:
        self.ids += 1
        return self.ids

    def apply_batch_sync(self, commands, do_tick=False):
        out = []
        for command in commands:
            if isinstance(command, DestroyActor):
                self.actors.pop(command.actor_id, None)
                self.destroyed.append(command.actor_id)
                out.append(Response(command.actor_id))
                continue
            actor_id = self.next_id()
            bp = command.blueprint
            if bp.id.startswith("vehicle."):
                self.actors[actor_id] = Vehicle(actor_id, bp, command.transform, self.npc_speed_mps)
            elif bp.id.startswith("walker."):
                self.actors[actor_id] = Actor(
                    actor_id, bp.id, x=command.transform.location.x, y=command.transform.location.y
                )
            else:
                self.actors[actor_id] = WalkerController(actor_id, bp.id)
            out.append(Response(actor_id))
        return out


def make_module(server: Server) -> types.ModuleType:
    """A module object standing in for ``carla``."""
    carla = types.ModuleType("carla")

    class Client:
        def __init__(self, host, port) -> None:
            self.host, self.port = host, port

        def set_timeout(self, seconds) -> None: ...
        def get_world(self):
            return server.world

        def get_client_version(self):
            return "0.9.16"

        def get_server_version(self):
            return "0.9.16"

        def get_trafficmanager(self, port=8000):
            return server.tm

        def load_world(self, town):
            return server.world

        def get_available_maps(self):
            return ["Carla/Maps/Town04"]

        def apply_batch_sync(self, commands, do_tick=False):
            return server.apply_batch_sync(commands, do_tick)

    carla.Client = Client
    carla.Transform = lambda location=None, rotation=None: Transform(
        location or Location(), rotation or Rotation()
    )
    carla.Location = Location
    carla.LaneType = types.SimpleNamespace(Driving=DRIVING, Shoulder=SHOULDER, Sidewalk=SIDEWALK)
    carla.WeatherParameters = types.SimpleNamespace(
        **{
            name: name
            for name in (
                "ClearNoon",
                "CloudyNoon",
                "WetNoon",
                "WetCloudyNoon",
                "MidRainyNoon",
                "HardRainNoon",
                "SoftRainNoon",
                "ClearSunset",
                "CloudySunset",
                "WetSunset",
                "WetCloudySunset",
                "MidRainSunset",
                "HardRainSunset",
                "SoftRainSunset",
            )
        }
    )
    carla.command = types.SimpleNamespace(
        SpawnActor=SpawnActor, SetAutopilot=SetAutopilot, FutureActor=object(), DestroyActor=DestroyActor
    )
    return carla
