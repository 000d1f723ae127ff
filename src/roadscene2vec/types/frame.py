"""One frame of a driving clip: the ego, the other road users and the scene around them."""

from __future__ import annotations

from dataclasses import dataclass

from roadscene2vec.errors import ValidationError
from roadscene2vec.types import _checks
from roadscene2vec.types.actor import Actor
from roadscene2vec.types.scene import LaneLayout, Sign, TrafficLight


@dataclass(frozen=True, slots=True)
class Frame:
    """The state of a scene at one instant (world frame, SI units).

    Attributes:
        frame_index: Frame number as given by the source (CARLA frame id, simulation step, image
            stem); strictly increasing within a clip but not necessarily contiguous.
        timestamp_s: Time since the start of the clip [s].
        ego: The recording vehicle.
        actors: Every other road user (vehicles, cyclists, pedestrians), ids unique and distinct
            from the ego's.
        lights: Traffic lights.
        signs: Traffic signs.
        lanes: Lane layout around the ego, if the source has it.
        ego_orig_lane_index: Ego lane index at the first frame of the clip (original recorder).
        ego_invading_lane: Lane index the ego is changing into while a lane change is active.
    """

    frame_index: int
    timestamp_s: float
    ego: Actor
    actors: tuple[Actor, ...] = ()
    lights: tuple[TrafficLight, ...] = ()
    signs: tuple[Sign, ...] = ()
    lanes: LaneLayout | None = None
    ego_orig_lane_index: int | None = None
    ego_invading_lane: int | None = None

    def __post_init__(self) -> None:
        if isinstance(self.frame_index, bool) or not isinstance(self.frame_index, int):
            raise ValidationError(f"Frame.frame_index: expected an integer, found {self.frame_index!r}")
        owner = f"Frame({self.frame_index})"
        object.__setattr__(self, "timestamp_s", _checks.finite(owner, "timestamp_s", self.timestamp_s))
        if not isinstance(self.ego, Actor):
            raise ValidationError(f"{owner}.ego: expected an Actor, found {type(self.ego).__name__}")
        for name, kind in (("actors", Actor), ("lights", TrafficLight), ("signs", Sign)):
            items = tuple(getattr(self, name))
            for item in items:
                if not isinstance(item, kind):
                    raise ValidationError(
                        f"{owner}.{name}: expected {kind.__name__} items, found {type(item).__name__}"
                    )
            object.__setattr__(self, name, items)
        seen = {self.ego.actor_id}
        for actor in self.actors:
            if actor.actor_id in seen:
                raise ValidationError(f"{owner}.actors: duplicate actor id {actor.actor_id!r}")
            seen.add(actor.actor_id)
        for name, ids in (
            ("lights", [light.light_id for light in self.lights]),
            ("signs", [sign.sign_id for sign in self.signs]),
        ):
            if len(set(ids)) != len(ids):
                repeated = next(i for i in ids if ids.count(i) > 1)
                raise ValidationError(f"{owner}.{name}: duplicate id {repeated!r}; expected unique ids")
        if self.lanes is not None and not isinstance(self.lanes, LaneLayout):
            raise ValidationError(f"{owner}.lanes: expected a LaneLayout or None, found {self.lanes!r}")
        _checks.optional_int(owner, "ego_orig_lane_index", self.ego_orig_lane_index)
        _checks.optional_int(owner, "ego_invading_lane", self.ego_invading_lane)

    def actor(self, actor_id: str) -> Actor:
        """Return the ego or actor with ``actor_id``; ``KeyError`` if absent."""
        if actor_id == self.ego.actor_id:
            return self.ego
        for actor in self.actors:
            if actor.actor_id == actor_id:
                return actor
        raise KeyError(actor_id)

