"""Categorical vocabularies of the data model, as ``str`` enums so they serialise as plain text.

They stay ``(str, Enum)`` (the project convention) rather than ``StrEnum``: ``StrEnum`` would
change what ``str()`` and f-strings give for a member (``"car"`` instead of ``"ActorKind.CAR"``)
under code of every later stage; JSON and ``.value`` are the same either way.
"""

from __future__ import annotations

from enum import Enum


class ActorKind(str, Enum):  # noqa: UP042 (see the module docstring)
    """Kind of a road user. The ego is an actor of one of these kinds (usually ``CAR``)."""

    CAR = "car"
    TRUCK = "truck"
    BUS = "bus"
    MOTORCYCLE = "motorcycle"
    BICYCLE = "bicycle"
    PEDESTRIAN = "pedestrian"

    @property
    def is_vehicle(self) -> bool:
        """True for every kind except pedestrians."""
        return self is not ActorKind.PEDESTRIAN


class LightState(str, Enum):  # noqa: UP042 (see the module docstring)
    """State of a traffic light as seen by the approaching road user."""

    RED = "red"
    YELLOW = "yellow"
    GREEN = "green"
    OFF = "off"
    UNKNOWN = "unknown"


class SignKind(str, Enum):  # noqa: UP042 (see the module docstring)
    """Kind of a traffic sign."""

    STOP = "stop"
    YIELD = "yield"
    SPEED_LIMIT = "speed_limit"
    OTHER = "other"


class LaneMarking(str, Enum):  # noqa: UP042 (see the module docstring)
    """Painted marking on one side of a lane (CARLA's names, lower-cased)."""

    SOLID = "solid"
    BROKEN = "broken"
    SOLID_SOLID = "solidsolid"
    SOLID_BROKEN = "solidbroken"
    BROKEN_SOLID = "brokensolid"
    BROKEN_BROKEN = "brokenbroken"
    NONE = "none"
    OTHER = "other"
