"""Static and semi-static scene elements: lanes, traffic lights and signs (world frame, metres)."""

from __future__ import annotations

from dataclasses import dataclass

from roadscene2vec.errors import ValidationError
from roadscene2vec.types import _checks
from roadscene2vec.types.actor import Vec3
from roadscene2vec.types.kinds import LaneMarking, LightState, SignKind

#: How far ahead of and behind the ego the waypoints of a lane layout are taken [m] (the original
#: recorders' distance; every simulator adapter uses it).
LOOKAHEAD_M = 100.0


@dataclass(frozen=True, slots=True)
class Waypoint:
    """A sample on a lane centre line.

    Attributes:
        position_m: ``(x, y, z)`` [m], world frame.
        lane_id: Source lane identifier (OpenDRIVE lane id; sign gives the direction).
        road_id: Source road identifier.
        width_m: Lane width at this point [m].
        lane_type: Source lane type (``"Driving"``, ``"Shoulder"``, ...).
        left_marking: Marking on the left border.
        right_marking: Marking on the right border.
        lane_change: Allowed lane changes (``"NONE"``, ``"Left"``, ``"Right"``, ``"Both"``).
        is_junction: Whether the point lies inside a junction.
    """

    position_m: Vec3
    lane_id: int | None = None
    road_id: int | None = None
    width_m: float = 3.5
    lane_type: str = "Driving"
    left_marking: LaneMarking = LaneMarking.BROKEN
    right_marking: LaneMarking = LaneMarking.BROKEN
    lane_change: str = "Both"
    is_junction: bool = False

    def __post_init__(self) -> None:
        owner = "Waypoint"
        set_ = object.__setattr__
        set_(self, "position_m", _checks.vector(owner, "position_m", self.position_m, 3))
        width = _checks.finite(owner, "width_m", self.width_m)
        if width <= 0:
            raise ValidationError(f"{owner}.width_m: expected a positive width, found {width!r}")
        set_(self, "width_m", width)
        _checks.optional_int(owner, "lane_id", self.lane_id)
        _checks.optional_int(owner, "road_id", self.road_id)
        for name in ("left_marking", "right_marking"):
            try:
                set_(self, name, LaneMarking(getattr(self, name)))
            except ValueError as exc:
                allowed = ", ".join(m.value for m in LaneMarking)
                raise ValidationError(
                    f"{owner}.{name}: expected one of {allowed}, found {getattr(self, name)!r}"
                ) from exc
        if not isinstance(self.is_junction, bool):
            raise ValidationError(f"{owner}.is_junction: expected a bool, found {self.is_junction!r}")
        _checks.text(owner, "lane_type", self.lane_type)
        _checks.text(owner, "lane_change", self.lane_change)


@dataclass(frozen=True, slots=True)
class Lane:
    """One lane of the ego's road in a frame, in the recorder's relative indexing.

    Attributes:
        index: Position among the lanes of the ego's driving direction, 0 = leftmost.
        current: Waypoint of the lane level with the ego.
        ahead: Waypoints further along the lane (the original records one 100 m ahead).
        behind: Waypoints behind.
    """

    index: int
    current: Waypoint
    ahead: tuple[Waypoint, ...] = ()
    behind: tuple[Waypoint, ...] = ()

    def __post_init__(self) -> None:
        if isinstance(self.index, bool) or not isinstance(self.index, int) or self.index < 0:
            raise ValidationError(f"Lane.index: expected an integer >= 0, found {self.index!r}")
        if not isinstance(self.current, Waypoint):
            raise ValidationError(f"Lane.current: expected a Waypoint, found {self.current!r}")
        for name in ("ahead", "behind"):
            items = tuple(getattr(self, name))
            for item in items:
                if not isinstance(item, Waypoint):
                    raise ValidationError(f"Lane.{name}: expected Waypoint items, found {item!r}")
            object.__setattr__(self, name, items)

    @property
    def width_m(self) -> float:
        """Width of the lane level with the ego [m]."""
        return self.current.width_m


@dataclass(frozen=True, slots=True)
class LaneLayout:
    """The lanes of the ego's road in one frame.

    Attributes:
        lanes: Lanes ordered left to right, with ``lanes[i].index == i``.
        ego_lane_index: Index of the lane the ego is in.
    """

    lanes: tuple[Lane, ...]
    ego_lane_index: int | None

    def __post_init__(self) -> None:
        lanes = tuple(self.lanes)
        object.__setattr__(self, "lanes", lanes)
        for position, lane in enumerate(lanes):
            if not isinstance(lane, Lane):
                raise ValidationError(f"LaneLayout.lanes: expected Lane items, found {lane!r}")
            if lane.index != position:
                raise ValidationError(
                    f"LaneLayout.lanes: lane at position {position} has index {lane.index}; "
                    "expected lanes ordered left to right with consecutive indices"
                )
        _checks.optional_int("LaneLayout", "ego_lane_index", self.ego_lane_index)
        if self.ego_lane_index is not None and not 0 <= self.ego_lane_index < len(lanes):
            expected = f"0..{len(lanes) - 1}" if lanes else "None (the layout has no lanes)"
            raise ValidationError(f"LaneLayout.ego_lane_index: expected {expected}, found {self.ego_lane_index}")


@dataclass(frozen=True, slots=True)
class TrafficLight:
    """A traffic light (pole position, state facing its controlled lanes)."""

    light_id: str
    position_m: Vec3
    state: LightState = LightState.UNKNOWN
    heading_rad: float = 0.0
    name: str = "Traffic Light"

    def __post_init__(self) -> None:
        owner = f"TrafficLight({self.light_id!r})"
        if not isinstance(self.light_id, str) or not self.light_id:
            raise ValidationError(f"TrafficLight.light_id: expected a non-empty str, found {self.light_id!r}")
        object.__setattr__(self, "position_m", _checks.vector(owner, "position_m", self.position_m, 3))
        object.__setattr__(self, "heading_rad", _checks.finite(owner, "heading_rad", self.heading_rad))
        _checks.text(owner, "name", self.name)
        try:
            object.__setattr__(self, "state", LightState(self.state))
        except ValueError as exc:
            allowed = ", ".join(s.value for s in LightState)
            raise ValidationError(f"{owner}.state: expected one of {allowed}, found {self.state!r}") from exc


@dataclass(frozen=True, slots=True)
class Sign:
    """A traffic sign; ``value`` carries e.g. the speed limit [km/h] of a speed-limit sign."""

    sign_id: str
    position_m: Vec3
    kind: SignKind = SignKind.OTHER
    value: float | None = None
    heading_rad: float = 0.0
    name: str = ""

    def __post_init__(self) -> None:
        owner = f"Sign({self.sign_id!r})"
        if not isinstance(self.sign_id, str) or not self.sign_id:
            raise ValidationError(f"Sign.sign_id: expected a non-empty str, found {self.sign_id!r}")
        object.__setattr__(self, "position_m", _checks.vector(owner, "position_m", self.position_m, 3))
        object.__setattr__(self, "heading_rad", _checks.finite(owner, "heading_rad", self.heading_rad))
        if self.value is not None:
            object.__setattr__(self, "value", _checks.finite(owner, "value", self.value))
        _checks.text(owner, "name", self.name)
        try:
            object.__setattr__(self, "kind", SignKind(self.kind))
        except ValueError as exc:
            allowed = ", ".join(s.value for s in SignKind)
            raise ValidationError(f"{owner}.kind: expected one of {allowed}, found {self.kind!r}") from exc
