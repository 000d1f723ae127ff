"""Tiny hand-built scenes for the render tests (a straight road along +x, ego at the origin)."""

from __future__ import annotations

import numpy as np

from roadscene2vec.render import CameraModel
from roadscene2vec.types import Actor, ActorKind, Frame, LaneMarking
from roadscene2vec.types.road import LaneShape, RoadMap

CAR = (4.5, 1.8, 1.5)
BUS = (12.0, 2.5, 3.2)
LANE_M = 3.6

#: Pitch 0, principal point at the image centre: easy closed forms.
FLAT = CameraModel(pitch_rad=0.0, mount_forward_m=0.0, mount_height_m=1.4)


def straight_road(lanes: int = 3, length_m: float = 600.0) -> RoadMap:
    """``lanes`` eastbound lanes from x = -length/2 to +length/2; lane 0 centred on y = 0."""
    shapes = []
    for index in range(lanes):
        y = -index * LANE_M
        left = LaneMarking.SOLID if index == 0 else LaneMarking.BROKEN
        right = LaneMarking.SOLID if index == lanes - 1 else LaneMarking.BROKEN
        line = np.array([[-length_m / 2, y], [length_m / 2, y]])
        shapes.append(LaneShape(f"lane{index}", line, LANE_M, left, right))
    return RoadMap(tuple(shapes))


def ego(x: float = 0.0, y: float = 0.0, heading: float = 0.0) -> Actor:
    return Actor("ego", ActorKind.CAR, (x, y, 0.0), heading, size_m=CAR)


def car(actor_id: str, x: float, y: float = 0.0, heading: float = 0.0, kind: ActorKind = ActorKind.CAR,
        size: tuple[float, float, float] = CAR) -> Actor:
    return Actor(actor_id, kind, (x, y, 0.0), heading, size_m=size)


def frame(*actors: Actor, ego_actor: Actor | None = None, **extra) -> Frame:
    return Frame(0, 0.0, ego_actor or ego(), tuple(actors), **extra)
