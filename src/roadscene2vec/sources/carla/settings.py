"""Typed, validated settings of the CARLA lane-change recorder.

Defaults follow the original recorder (AICPS roadscene2vec, ``spawn_npc.py`` +
``LaneChangeRecorder``): Town04, 20 Hz synchronous mode, Traffic Manager leading distance 2 m,
per-vehicle speed difference U(-20, 30) % and leading distance U(0.5, 50) m, random noon and
sunset weather presets, a 1280x720 hood camera with gamma 2.2 at x = 1.6 m, z = 1.7 m.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

from roadscene2vec.errors import ConfigError

#: The original's 14 weather presets (``carla.WeatherParameters`` attribute names).
ORIGINAL_WEATHER_PRESETS: tuple[str, ...] = (
    "ClearNoon", "CloudyNoon", "WetNoon", "WetCloudyNoon", "MidRainyNoon", "HardRainNoon", "SoftRainNoon",
    "ClearSunset", "CloudySunset", "WetSunset", "WetCloudySunset", "MidRainSunset", "HardRainSunset",
    "SoftRainSunset",
)  # fmt: skip

#: Every preset of CARLA 0.9.16's ``WeatherParameters``.
KNOWN_WEATHER_PRESETS: frozenset[str] = frozenset(ORIGINAL_WEATHER_PRESETS) | {
    "Default", "ClearNight", "CloudyNight", "WetNight", "WetCloudyNight", "SoftRainNight",
    "MidRainyNight", "HardRainNight", "DustStorm",
}  # fmt: skip


def _fail(owner: str, name: str, expected: str, found: Any) -> ConfigError:
    return ConfigError(f"{owner}.{name}: expected {expected}, found {found!r}")


def _num(owner: str, name: str, value: Any, low: float, high: float, *, integer: bool = False) -> float | int:
    kind = "an integer" if integer else "a number"
    if isinstance(value, bool) or (integer and not isinstance(value, int)):
        raise _fail(owner, name, f"{kind} in [{low}, {high}]", value)
    try:
        number = int(value) if integer else float(value)
    except (TypeError, ValueError) as exc:
        raise _fail(owner, name, kind, value) from exc
    if not (math.isfinite(number) and low <= number <= high):
        raise _fail(owner, name, f"{kind} in [{low}, {high}]", value)
    return number


def _pair(owner: str, name: str, value: Any, low: float, high: float) -> tuple[float, float]:
    try:
        a, b = (float(v) for v in value)
    except (TypeError, ValueError) as exc:
        raise _fail(owner, name, "a pair (min, max)", value) from exc
    if not (math.isfinite(a) and math.isfinite(b) and low <= a <= b <= high):
        raise _fail(owner, name, f"{low} <= min <= max <= {high}", value)
    return a, b


@dataclass(frozen=True, slots=True)
class CameraSettings:
    """The RGB hood camera (``sensor.camera.rgb``), mounted in the ego's frame.

    Attributes:
        width_px, height_px: Image size [px].
        fov_deg: Horizontal field of view [deg].
        gamma: Target gamma of the image.
        mount_x_m, mount_z_m: Mount point forward of and above the ego's origin [m].
        enabled: Record images at all.
    """

    width_px: int = 1280
    height_px: int = 720
    fov_deg: float = 90.0
    gamma: float = 2.2
    mount_x_m: float = 1.6
    mount_z_m: float = 1.7
    enabled: bool = True

    def __post_init__(self) -> None:
        o, set_ = "CameraSettings", object.__setattr__
        set_(self, "width_px", _num(o, "width_px", self.width_px, 16, 8192, integer=True))
        set_(self, "height_px", _num(o, "height_px", self.height_px, 16, 8192, integer=True))
        set_(self, "fov_deg", _num(o, "fov_deg", self.fov_deg, 1.0, 179.0))
        set_(self, "gamma", _num(o, "gamma", self.gamma, 0.1, 10.0))
        set_(self, "mount_x_m", _num(o, "mount_x_m", self.mount_x_m, -20.0, 20.0))
        set_(self, "mount_z_m", _num(o, "mount_z_m", self.mount_z_m, -5.0, 20.0))
        if not isinstance(self.enabled, bool):
            raise _fail(o, "enabled", "a bool", self.enabled)


@dataclass(frozen=True, slots=True)
class TrafficSettings:
    """Traffic Manager behaviour of the NPC vehicles (percentages as CARLA takes them).

    Attributes:
        global_distance_m: ``set_global_distance_to_leading_vehicle`` [m].
        speed_difference_pct: Per-vehicle ``vehicle_percentage_speed_difference`` range [%]
            (positive = slower than the speed limit).
        following_distance_m: Per-vehicle ``distance_to_leading_vehicle`` range [m].
        ignore_lights_pct: Per-vehicle ``ignore_lights_percentage`` [%].
        auto_lane_change: Let NPCs change lanes on their own.
        ego_ignore_vehicles_pct: ``ignore_vehicles_percentage`` of the ego [%] (100 makes it
            drive through other vehicles: a way to get collisions).
        ego_speed_difference_pct: Speed difference of the ego [%] (negative = faster).
    """

    global_distance_m: float = 2.0
    speed_difference_pct: tuple[float, float] = (-20.0, 30.0)
    following_distance_m: tuple[float, float] = (0.5, 50.0)
    ignore_lights_pct: float = 0.0
    auto_lane_change: bool = False
    ego_ignore_vehicles_pct: float = 0.0
    ego_speed_difference_pct: float = 0.0

    def __post_init__(self) -> None:
        o, set_ = "TrafficSettings", object.__setattr__
        set_(self, "global_distance_m", _num(o, "global_distance_m", self.global_distance_m, 0.0, 100.0))
        set_(
            self,
            "speed_difference_pct",
            _pair(o, "speed_difference_pct", self.speed_difference_pct, -100.0, 100.0),
        )
        set_(
            self,
            "following_distance_m",
            _pair(o, "following_distance_m", self.following_distance_m, 0.0, 200.0),
        )
        set_(self, "ignore_lights_pct", _num(o, "ignore_lights_pct", self.ignore_lights_pct, 0.0, 100.0))
        set_(
            self,
            "ego_ignore_vehicles_pct",
            _num(o, "ego_ignore_vehicles_pct", self.ego_ignore_vehicles_pct, 0.0, 100.0),
        )
        set_(
            self,
            "ego_speed_difference_pct",
            _num(o, "ego_speed_difference_pct", self.ego_speed_difference_pct, -100.0, 100.0),
        )
        if not isinstance(self.auto_lane_change, bool):
            raise _fail(o, "auto_lane_change", "a bool", self.auto_lane_change)


@dataclass(frozen=True, slots=True)
class RecorderSettings:
    """What and how to record.

    Attributes:
        host, port: CARLA server address (``CarlaUE4.sh`` listens on 2000 by default).
        timeout_s: Client timeout of connecting and of every call [s].
        load_timeout_s: Timeout while a town loads (slow on first start) [s].
        tm_port: Traffic Manager port.
        town: Map to record on (loaded if another one is running).
        clips: Number of clips to record.
        npcs: Autopilot vehicles spawned for each clip (besides the ego).
        pedestrians: Walkers spawned for each clip (they keep to sidewalks).
        seed: Seed of every random choice (and of the Traffic Manager).
        fps_hz: Simulation and recording rate (synchronous mode, fixed time step 1/fps) [Hz].
        warmup_s: Time the traffic runs before the ego is chosen [s].
        max_seconds: A clip ends after this long at the latest [s].
        settle_s: A clip ends this long after the lane change completed [s].
        lane_change_after_s: The lane change is requested this long into the clip [s].
        range_m: Actors, lights and signs farther than this from the ego are left out [m].
        weather_presets: Presets drawn at random for each clip.
        four_wheels_only: Spawn only 4-wheeled vehicles (the original's ``--safe``).
        camera: Camera settings.
        traffic: Traffic Manager settings.
    """

    host: str = "127.0.0.1"
    port: int = 2000
    timeout_s: float = 5.0
    load_timeout_s: float = 60.0
    tm_port: int = 8000
    town: str = "Town04"
    clips: int = 1
    npcs: int = 30
    pedestrians: int = 20
    seed: int = 0
    fps_hz: float = 20.0
    warmup_s: float = 3.0
    max_seconds: float = 10.0
    settle_s: float = 1.0
    lane_change_after_s: float = 1.0
    range_m: float = 100.0
    weather_presets: tuple[str, ...] = ORIGINAL_WEATHER_PRESETS
    four_wheels_only: bool = True
    camera: CameraSettings = field(default_factory=CameraSettings)
    traffic: TrafficSettings = field(default_factory=TrafficSettings)

    def __post_init__(self) -> None:
        o, set_ = "RecorderSettings", object.__setattr__
        if not isinstance(self.host, str) or not self.host.strip():
            raise _fail(o, "host", "a host name or address", self.host)
        for name in ("port", "tm_port"):
            set_(self, name, _num(o, name, getattr(self, name), 1, 65535, integer=True))
        set_(self, "timeout_s", _num(o, "timeout_s", self.timeout_s, 0.1, 600.0))
        set_(self, "load_timeout_s", _num(o, "load_timeout_s", self.load_timeout_s, 1.0, 3600.0))
        if not isinstance(self.town, str) or not self.town.strip():
            raise _fail(o, "town", "a map name such as 'Town04'", self.town)
        set_(self, "clips", _num(o, "clips", self.clips, 1, 100_000, integer=True))
        set_(self, "npcs", _num(o, "npcs", self.npcs, 1, 500, integer=True))
        set_(self, "pedestrians", _num(o, "pedestrians", self.pedestrians, 0, 500, integer=True))
        set_(self, "seed", _num(o, "seed", self.seed, 0, 2**32 - 1, integer=True))
        set_(self, "fps_hz", _num(o, "fps_hz", self.fps_hz, 1.0, 100.0))
        for name in ("warmup_s", "settle_s", "lane_change_after_s"):
            set_(self, name, _num(o, name, getattr(self, name), 0.0, 600.0))
        set_(self, "max_seconds", _num(o, "max_seconds", self.max_seconds, 0.1, 600.0))
        if self.lane_change_after_s >= self.max_seconds:
            raise ConfigError(
                f"{o}.lane_change_after_s: expected less than max_seconds ({self.max_seconds}), "
                f"found {self.lane_change_after_s}"
            )
        set_(self, "range_m", _num(o, "range_m", self.range_m, 1.0, 10_000.0))
        presets = tuple(self.weather_presets)
        unknown = sorted(set(presets) - KNOWN_WEATHER_PRESETS)
        if not presets or unknown:
            raise _fail(
                o, "weather_presets", f"names among {sorted(KNOWN_WEATHER_PRESETS)}", unknown or presets
            )
        set_(self, "weather_presets", presets)
        if not isinstance(self.four_wheels_only, bool):
            raise _fail(o, "four_wheels_only", "a bool", self.four_wheels_only)
        if not isinstance(self.camera, CameraSettings):
            raise _fail(o, "camera", "CameraSettings", self.camera)
        if not isinstance(self.traffic, TrafficSettings):
            raise _fail(o, "traffic", "TrafficSettings", self.traffic)

    @property
    def address(self) -> str:
        """``host:port``."""
        return f"{self.host}:{self.port}"

    @property
    def max_ticks(self) -> int:
        """Largest number of recorded ticks per clip."""
        return max(1, int(round(self.max_seconds * self.fps_hz)))

    def to_dict(self) -> dict[str, Any]:
        """JSON-compatible copy (saved beside the clips)."""

        def plain(value: Any) -> Any:
            if isinstance(value, dict):
                return {k: plain(v) for k, v in value.items()}
            if isinstance(value, tuple | list):
                return [plain(v) for v in value]
            return value

        return plain(asdict(self))
