"""What the writer puts in the fields the original tool reads: names, lane indices, locations.

The original CARLA extractor types every entry of a frame's ``actors`` by its display ``name``
(its ``get_actor_type``): it tries its types in ``ACTOR_NAMES`` order and takes the first one
that equals the name (or its lower case) or has a synonym that is a **substring** of the name
or of its lower case; with no match it raises ``NameError`` and drops the rest of the clip. Our
simulators give names such as ``"Delivery Van"`` or ``"Truck"`` that match nothing there.

So each written record gets a display name that (1) the original's default synonym lists map to
the type it would have given that kind and (2) our own reader (:mod:`.names`) maps back to the
same kind: a name the actor already has when it passes both, else :data:`DISPLAY_NAME`. The
actor's own name stays, exactly, in the record's ``rs2v`` object, which our reader prefers.

The original also compares ``lane_idx`` of ego/actor pairs (``None < int`` fails) and divides by
the ego-actor distance in the plane (zero when the truncated locations coincide), see
:func:`written_lane_index` and :func:`separated_location`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from roadscene2vec.sources.original._fields import Where
from roadscene2vec.sources.original.names import actor_kind_from_name
from roadscene2vec.types import Actor, ActorKind, LaneLayout

#: The original's default ``ACTOR_NAMES`` (type order of its matching rule).
ORIGINAL_TYPES: tuple[str, ...] = ("ego_car", "car", "moto", "bicycle", "ped", "lane", "light", "sign", "road")

#: The original's default ``<TYPE>_NAMES`` lists (its ``scenegraph_extraction_config.yaml``).
ORIGINAL_SYNONYMS: dict[str, tuple[str, ...]] = {
    "moto": ("moto", "Harley-Davidson", "Kawasaki", "Yamaha"),
    "bicycle": ("bicycle", "Gazelle", "Diamondback", "Bh"),
    "car": ("car", "TRUCK", "BUS", "Ford", "Bmw", "Toyota", "Nissan", "Mini", "Tesla", "Seat", "Lincoln",
            "Audi", "Carlamotors", "Citroen", "Mercedes-Benz", "Chevrolet", "Volkswagen", "Jeep", "Dodge",
            "Mustang"),
    "sign": ("sign",),
    "light": ("light",),
    "ped": (), "road": (), "lane": (),
}  # fmt: skip

#: The original type each of our kinds should get (it has no truck or bus type: its car list
#: holds "TRUCK" and "BUS", so those were meant to be cars).
ORIGINAL_TYPE_OF: dict[ActorKind, str] = {
    ActorKind.CAR: "car", ActorKind.TRUCK: "car", ActorKind.BUS: "car",
    ActorKind.MOTORCYCLE: "moto", ActorKind.BICYCLE: "bicycle", ActorKind.PEDESTRIAN: "ped",
}  # fmt: skip

#: CARLA blueprint display names written for actors whose own name fails either rule. CARLA's
#: only bus (``vehicle.mitsubishi.fusorosa``) matches none of the original's lists, so buses get
#: the original's own synonym appended. Pedestrians go under ``pedestrians``, which the original
#: never reads; their name only has to read back as a pedestrian.
DISPLAY_NAME: dict[ActorKind, str] = {
    ActorKind.CAR: "Tesla Model3",
    ActorKind.TRUCK: "Carlamotors Carlacola",
    ActorKind.BUS: "Mitsubishi Fusorosa BUS",
    ActorKind.MOTORCYCLE: "Harley-Davidson Low Rider",
    ActorKind.BICYCLE: "Gazelle Omafiets",
    ActorKind.PEDESTRIAN: "Pedestrian 0001",
}

_NOWHERE = Where(key="name")


def original_type(name: str) -> str | None:
    """The type the original's default config gives ``name`` (``None``: it raises ``NameError``)."""
    lower = name.lower()
    for kind in ORIGINAL_TYPES:
        if name == kind or lower == kind:
            return kind
        if any(s in name or s in lower for s in ORIGINAL_SYNONYMS.get(kind, ())):
            return kind
    return None


def _our_kind(name: str, bucket: str) -> ActorKind | None:
    try:
        return actor_kind_from_name(name, _NOWHERE, bucket=bucket)
    except ValueError:
        return None


def written_name(actor: Actor, bucket: str) -> str:
    """Display name to write for ``actor`` stored under ``bucket`` (``ego``, ``actors``, ``pedestrians``)."""
    name = actor.name
    if name and _our_kind(name, bucket) is actor.kind:
        if bucket != "actors" or original_type(name) == ORIGINAL_TYPE_OF[actor.kind]:
            return name
    return DISPLAY_NAME[actor.kind]


def _lateral_m(position_m: Sequence[float], ego: Actor) -> float:
    """Lateral offset of ``position_m`` (world frame [m]) from the ego, positive to its left [m]."""
    dx, dy = position_m[0] - ego.position_m[0], position_m[1] - ego.position_m[1]
    return -math.sin(ego.heading_rad) * dx + math.cos(ego.heading_rad) * dy


def written_lane_index(actor: Actor, ego: Actor, layout: LaneLayout | None) -> int:
    """``lane_idx`` to write: the actor's own, else one derived from the geometry.

    Derived indices count lanes of the ego's road left to right (0 = leftmost) from the lateral
    offset in the ego's heading frame: the nearest lane of ``layout``, extended beyond it by the
    mean lane width (so an actor one lane left of lane 0 gets -1, one on the opposite carriageway
    further left a lower number). Without a layout the ego's lane (or 0) is the reference and
    lanes are taken as 3.5 m wide. The original only compares these numbers (``toLeftOf`` /
    ``toRightOf``), so an extrapolated index gives it the right side.
    """
    if actor.lane_index is not None:
        return actor.lane_index
    if actor is ego and layout is not None and layout.ego_lane_index is not None:
        return layout.ego_lane_index
    lateral = _lateral_m(actor.position_m, ego)
    if layout is not None and layout.lanes:
        centres = [_lateral_m(lane.current.position_m, ego) for lane in layout.lanes]
        width = sum(lane.width_m for lane in layout.lanes) / len(layout.lanes)
        nearest = min(range(len(centres)), key=lambda k: abs(centres[k] - lateral))
        if abs(centres[nearest] - lateral) <= layout.lanes[nearest].width_m / 2.0:
            return nearest
        return round((centres[0] - lateral) / width)
    reference = ego.lane_index if ego.lane_index is not None else 0
    return reference + round(-lateral / 3.5)


def separated_location(location: Sequence[int], ego_location: Sequence[int],
                       exact_m: Sequence[float], ego_exact_m: Sequence[float]) -> list[int]:  # fmt: skip
    """``location`` (CARLA frame, truncated [m]) moved 1 m off the ego's where truncation merged them.

    The original divides by the planar ego-actor distance of the written integers. When they
    coincide but the exact positions differ, the written ``x`` or ``y`` (the axis of the larger
    exact difference) moves one metre toward the actor's true side. Exact coincidence (a
    collision of two points) is left as it is: it is data, not an artefact.
    """
    out = list(location)
    if out[0] != ego_location[0] or out[1] != ego_location[1]:
        return out
    dx = exact_m[0] - ego_exact_m[0]
    dy = -(exact_m[1] - ego_exact_m[1])  # CARLA's y is our -y
    if dx == 0.0 and dy == 0.0:
        return out
    axis, delta = (0, dx) if abs(dx) >= abs(dy) else (1, dy)
    out[axis] += 1 if delta > 0 else -1
    return out
