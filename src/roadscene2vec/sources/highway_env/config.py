"""Typed, validated settings of the highway-env simulator adapter.

A :class:`HighwayEnvConfig` holds the defaults of the adapter; a clip request's ``options``
override single fields (:meth:`HighwayEnvConfig.with_options`), and unknown option names are an
error that lists the valid ones.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

from roadscene2vec.errors import ConfigError

Range = tuple[float, float]

#: Option names shared with the SUMO simulator, mapped to this adapter's fields.
ALIASES = {"lanes": "lanes_count", "vehicles": "vehicles_count"}
#: Options that choose one clip's risk instead of a field: ``risky`` (bool) or ``severity``
#: (SUMO's 0..3 scale: 0 = safe, 1..3 = risky).
RISK_OPTIONS = ("risky", "severity")


def _range(name: str, value: Any, low: float, high: float) -> Range:
    try:
        a, b = (float(v) for v in value)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"HighwayEnvConfig.{name}: expected a pair (min, max), found {value!r}") from exc
    if not (math.isfinite(a) and math.isfinite(b) and low <= a <= b <= high):
        raise ConfigError(f"HighwayEnvConfig.{name}: expected {low} <= min <= max <= {high}, found {value!r}")
    return a, b


def _number(name: str, value: Any, low: float, high: float, *, integer: bool = False) -> float | int:
    kind = "an integer" if integer else "a number"
    if isinstance(value, bool) or (integer and not isinstance(value, int)):
        raise ConfigError(f"HighwayEnvConfig.{name}: expected {kind} in [{low}, {high}], found {value!r}")
    try:
        number = int(value) if integer else float(value)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"HighwayEnvConfig.{name}: expected {kind}, found {value!r}") from exc
    if not (math.isfinite(number) and low <= number <= high):
        raise ConfigError(f"HighwayEnvConfig.{name}: expected {kind} in [{low}, {high}], found {value!r}")
    return number


@dataclass(frozen=True, slots=True)
class HighwayEnvConfig:
    """Settings of the highway-env adapter (all speeds [m/s], distances [m], times [s]).

    Attributes:
        lanes_count: Number of lanes of the straight highway.
        vehicles_count: Vehicles highway-env spawns ahead of the ego (its ``vehicles_count``).
        vehicles_behind: Extra vehicles this adapter places behind the ego (highway-env spawns
            every other vehicle ahead of it).
        vehicles_density: highway-env's ``vehicles_density`` (higher = shorter gaps).
        truck_share: Share of the other vehicles turned into trucks (longer and wider boxes).
        range_m: Other vehicles farther than this from the ego are left out of a frame.
        substeps: Simulation steps per recorded frame (``simulation_frequency = fps * substeps``).
        risky_share: Probability that a clip is risky (aggressive drivers, blind lane change).
            A request option ``risky: true/false`` forces it.
        lane_change_window_s: The ego's lane change is commanded at a uniform time in this window.
        lane_change_patience_s: A cautious ego waits at most this long for a safe gap.
        safe_ego_speed_mps: Cruise-speed range of the ego in safe clips.
        risky_ego_speed_mps: Cruise-speed range of the ego in risky clips.
        safe_time_gap_s: Desired time gap of the ego's IDM guard in safe clips.
        risky_time_gap_s: Desired time gap of the ego's IDM guard in risky clips.
        risky_ego_max_brake_mps2: Strongest braking of the ego in risky clips.
        risky_ego_attention_m: In risky clips the ego notices its leader only this close (a
            distracted driver reacts late).
        risky_npc_time_gap_s: IDM ``TIME_WANTED`` of the other drivers in risky clips.
        risky_npc_max_brake_mps2: Strongest braking of the other drivers in risky clips.
        brake_threshold_mps2: A commanded deceleration stronger than this lights the brake lamps.
    """

    lanes_count: int = 4
    vehicles_count: int = 20
    vehicles_behind: int = 4
    vehicles_density: float = 1.0
    truck_share: float = 0.15
    range_m: float = 100.0
    substeps: int = 2
    risky_share: float = 0.5
    lane_change_window_s: Range = (2.0, 5.0)
    lane_change_patience_s: float = 5.0
    safe_ego_speed_mps: Range = (22.0, 28.0)
    risky_ego_speed_mps: Range = (31.0, 38.0)
    safe_time_gap_s: float = 1.5
    risky_time_gap_s: float = 0.4
    risky_ego_max_brake_mps2: float = 3.0
    risky_ego_attention_m: float = 25.0
    risky_npc_time_gap_s: float = 0.6
    risky_npc_max_brake_mps2: float = 3.0
    brake_threshold_mps2: float = 1.0

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "lanes_count", _number("lanes_count", self.lanes_count, 2, 8, integer=True))
        set_(self, "vehicles_count", _number("vehicles_count", self.vehicles_count, 0, 200, integer=True))
        set_(self, "vehicles_behind", _number("vehicles_behind", self.vehicles_behind, 0, 20, integer=True))
        set_(self, "vehicles_density", _number("vehicles_density", self.vehicles_density, 0.1, 5.0))
        set_(self, "truck_share", _number("truck_share", self.truck_share, 0.0, 1.0))
        set_(self, "range_m", _number("range_m", self.range_m, 1.0, 1000.0))
        set_(
            self,
            "risky_ego_attention_m",
            _number("risky_ego_attention_m", self.risky_ego_attention_m, 0.0, 1000.0),
        )
        set_(self, "substeps", _number("substeps", self.substeps, 1, 20, integer=True))
        set_(self, "risky_share", _number("risky_share", self.risky_share, 0.0, 1.0))
        set_(
            self,
            "lane_change_window_s",
            _range("lane_change_window_s", self.lane_change_window_s, 0.0, 600.0),
        )
        set_(
            self,
            "lane_change_patience_s",
            _number("lane_change_patience_s", self.lane_change_patience_s, 0.0, 600.0),
        )
        set_(self, "safe_ego_speed_mps", _range("safe_ego_speed_mps", self.safe_ego_speed_mps, 0.0, 40.0))
        set_(self, "risky_ego_speed_mps", _range("risky_ego_speed_mps", self.risky_ego_speed_mps, 0.0, 40.0))
        for name in ("safe_time_gap_s", "risky_time_gap_s", "risky_npc_time_gap_s"):
            set_(self, name, _number(name, getattr(self, name), 0.0, 10.0))
        for name in ("risky_ego_max_brake_mps2", "risky_npc_max_brake_mps2", "brake_threshold_mps2"):
            set_(self, name, _number(name, getattr(self, name), 0.1, 20.0))

    def with_options(self, options: Mapping[str, Any]) -> HighwayEnvConfig:
        """Return a copy with the fields named in ``options`` replaced.

        :data:`ALIASES` are accepted for field names; :data:`RISK_OPTIONS` are not fields and
        are ignored here (see :func:`forced_risk`).

        Raises:
            ConfigError: An option names no field, or a value is out of range.
        """
        names = {f.name for f in fields(self)}
        valid = names | set(ALIASES) | set(RISK_OPTIONS)
        unknown = sorted(set(options) - valid)
        if unknown:
            raise ConfigError(f"highway-env options: unknown {unknown}; expected some of {sorted(valid)}")
        changes = {}
        for key, value in options.items():
            name = ALIASES.get(key, key)
            if name in names:
                changes[name] = tuple(value) if isinstance(value, list) else value
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """JSON-compatible copy (ranges as lists)."""
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()}


def forced_risk(options: Mapping[str, Any]) -> bool | None:
    """``True``/``False`` when the options force a clip risky or safe, else ``None``.

    Raises:
        ConfigError: ``risky`` is not a bool or ``severity`` not an integer 0..3.
    """
    if "risky" in options:
        if not isinstance(options["risky"], bool):
            raise ConfigError(
                f"highway-env options.risky: expected true or false, found {options['risky']!r}"
            )
        return options["risky"]
    if "severity" in options:
        severity = options["severity"]
        if isinstance(severity, bool) or not isinstance(severity, int) or not 0 <= severity <= 3:
            raise ConfigError(f"highway-env options.severity: expected an integer 0..3, found {severity!r}")
        return severity > 0
    return None


def describe_options() -> dict[str, str]:
    """The request options the highway-env simulator understands (for the CLI help)."""
    out = {
        "risky": "true: aggressive drivers and a blind lane change; false: cautious (default: risky_share)",
        "severity": "SUMO-style 0..3: 0 = safe clip, 1-3 = risky clip",
        "lanes": "alias of lanes_count",
        "vehicles": "alias of vehicles_count",
    }
    for f in fields(HighwayEnvConfig):
        out.setdefault(f.name, f"default {getattr(HighwayEnvConfig(), f.name)!r}")
    return out
