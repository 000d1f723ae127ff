"""Road users: the ego and every other actor of a frame.

Coordinate convention (used everywhere inside roadscene2vec): a right-handed world frame with
``x`` east, ``y`` north and ``z`` up, in metres; headings are counter-clockwise from ``+x`` in
radians. Sources with other conventions (CARLA's left-handed frame, SUMO's compass angles) are
converted by their readers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from roadscene2vec.errors import ValidationError
from roadscene2vec.types import _checks
from roadscene2vec.types.kinds import ActorKind

Vec3 = tuple[float, float, float]
#: Actor id (and scene-graph node id) of the ego vehicle, in every source and graph.
EGO_ID = "ego"
#: ``Actor.velocity_mps`` of a road user whose velocity is not known [m/s].
UNKNOWN_VELOCITY: Vec3 = (math.nan, math.nan, math.nan)


@dataclass(frozen=True, slots=True)
class Signals:
    """Light signals of a vehicle; ``None`` in a field means "not known by the source"."""

    left_blinker: bool | None = None
    right_blinker: bool | None = None
    brake: bool | None = None

    def __post_init__(self) -> None:
        for name in ("left_blinker", "right_blinker", "brake"):
            value = getattr(self, name)
            if value is not None and not isinstance(value, bool):
                raise ValidationError(f"Signals.{name}: expected a bool or None, found {value!r}")


def _is_nan(value: object) -> bool:
    if isinstance(value, bool | str | bytes):
        return False
    try:
        return math.isnan(float(value))  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return False


def _velocity(owner: str, value: Vec3) -> Vec3:
    """Three finite numbers, or :data:`UNKNOWN_VELOCITY` (all NaN); anything else raises."""
    try:
        raw = tuple(value)
    except TypeError:
        raw = ()
    if len(raw) == 3 and all(_is_nan(v) for v in raw):
        return UNKNOWN_VELOCITY
    velocity = _checks.vector(owner, "velocity_mps", value, 3)
    return (velocity[0], velocity[1], velocity[2])


def velocity_known(actor: Actor) -> bool:
    """Whether ``actor.velocity_mps`` is known (not :data:`UNKNOWN_VELOCITY`)."""
    return not math.isnan(actor.velocity_mps[0])


@dataclass(frozen=True, slots=True)
class Actor:
    """One road user at one instant.

    Attributes:
        actor_id: Identifier, unique within a frame and stable across the frames of a clip.
        kind: Kind of road user.
        position_m: Centre of the bounding box on the ground, ``(x, y, z)`` [m], world frame.
        heading_rad: Yaw [rad], counter-clockwise from world ``+x``.
        velocity_mps: Velocity ``(vx, vy, vz)`` [m/s], world frame; all three NaN when unknown
            (:data:`UNKNOWN_VELOCITY`: image sources, for a track too short to measure one or an
            ego whose speed was not recorded). A frame whose ego velocity is unknown gives the
            other actors' velocities relative to the ego (the only ones a camera measures):
            see :func:`velocity_known`.
        size_m: Bounding-box ``(length, width, height)`` [m].
        acceleration_mps2: Acceleration ``(ax, ay, az)`` [m/s²], world frame; ``None`` if unknown.
        pitch_rad: Pitch [rad] (0 on flat ground).
        roll_rad: Roll [rad].
        angular_velocity_radps: ``(wx, wy, wz)`` [rad/s]; ``None`` if unknown.
        lane_index: Index of the lane in the frame's lane layout (0 = leftmost lane of the ego's
            driving direction); ``None`` when the source gives none.
        lane_id: The source's own lane identifier (OpenDRIVE lane id, SUMO lane index), if any.
        road_id: The source's own road identifier, if any.
        signals: Blinker and brake lights, where known.
        name: Display name given by the source (``"Tesla Model3"``); informative only.
    """

    actor_id: str
    kind: ActorKind
    position_m: Vec3
    heading_rad: float
    velocity_mps: Vec3 = (0.0, 0.0, 0.0)
    size_m: Vec3 = (4.5, 1.8, 1.5)
    acceleration_mps2: Vec3 | None = None
    pitch_rad: float = 0.0
    roll_rad: float = 0.0
    angular_velocity_radps: Vec3 | None = None
    lane_index: int | None = None
    lane_id: int | None = None
    road_id: int | None = None
    signals: Signals = field(default_factory=Signals)
    name: str = ""

    def __post_init__(self) -> None:
        owner = f"Actor({self.actor_id!r})"
        if not isinstance(self.actor_id, str) or not self.actor_id:
            raise ValidationError(f"Actor.actor_id: expected a non-empty str, found {self.actor_id!r}")
        try:
            kind = ActorKind(self.kind)
        except ValueError as exc:
            allowed = ", ".join(k.value for k in ActorKind)
            raise ValidationError(
                f"{owner}.kind: expected one of {allowed}, found {self.kind!r}"
            ) from exc
        set_ = object.__setattr__
        set_(self, "kind", kind)
        set_(self, "position_m", _checks.vector(owner, "position_m", self.position_m, 3))
        set_(self, "velocity_mps", _velocity(owner, self.velocity_mps))
        size = _checks.vector(owner, "size_m", self.size_m, 3)
        if min(size) <= 0.0:
            raise ValidationError(f"{owner}.size_m: expected positive sizes, found {size!r}")
        set_(self, "size_m", size)
        if self.acceleration_mps2 is not None:
            set_(
                self,
                "acceleration_mps2",
                _checks.vector(owner, "acceleration_mps2", self.acceleration_mps2, 3),
            )
        if self.angular_velocity_radps is not None:
            set_(
                self,
                "angular_velocity_radps",
                _checks.vector(owner, "angular_velocity_radps", self.angular_velocity_radps, 3),
            )
        for name in ("heading_rad", "pitch_rad", "roll_rad"):
            set_(self, name, _checks.finite(owner, name, getattr(self, name)))
        for name in ("lane_index", "lane_id", "road_id"):
            _checks.optional_int(owner, name, getattr(self, name))
        if not isinstance(self.signals, Signals):
            raise ValidationError(f"{owner}.signals: expected Signals, found {self.signals!r}")
        if not isinstance(self.name, str):
            raise ValidationError(f"{owner}.name: expected a str, found {self.name!r}")

    @property
    def speed_mps(self) -> float:
        """Horizontal speed [m/s] (NaN when the velocity is unknown)."""
        vx, vy, _ = self.velocity_mps
        return float((vx * vx + vy * vy) ** 0.5)

    @property
    def xy_m(self) -> tuple[float, float]:
        """Ground position ``(x, y)`` [m], world frame."""
        return self.position_m[0], self.position_m[1]
