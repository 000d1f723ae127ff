"""The data model: frozen, validated classes with SI units, numpy and the standard library only."""

from roadscene2vec.types.actor import UNKNOWN_VELOCITY, Actor, Signals, velocity_known
from roadscene2vec.types.clip import (
    CLIP_ID_PATTERN,
    DEFAULT_RISKY_THRESHOLD,
    OUTCOMES,
    Clip,
    Labels,
    outcome_class,
)
from roadscene2vec.types.frame import Frame
from roadscene2vec.types.kinds import ActorKind, LaneMarking, LightState, SignKind
from roadscene2vec.types.scene import Lane, LaneLayout, Sign, TrafficLight, Waypoint
from roadscene2vec.types.task import TASK_ALIASES, Task

__all__ = [
    "CLIP_ID_PATTERN",
    "DEFAULT_RISKY_THRESHOLD",
    "OUTCOMES",
    "TASK_ALIASES",
    "UNKNOWN_VELOCITY",
    "Actor",
    "ActorKind",
    "Clip",
    "Frame",
    "Labels",
    "Lane",
    "LaneLayout",
    "LaneMarking",
    "LightState",
    "Sign",
    "SignKind",
    "Signals",
    "Task",
    "TrafficLight",
    "Waypoint",
    "outcome_class",
    "velocity_known",
]
