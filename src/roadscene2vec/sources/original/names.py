"""CARLA display names -> actor, sign and light kinds (fixing the original's substring typing).

The recorder stores each actor's *display name*: the blueprint id without its first component,
``_`` turned into ``.``, title-cased and joined with spaces (``vehicle.tesla.model3`` ->
``"Tesla Model3"``, ``vehicle.harley-davidson.low_rider`` -> ``"Harley-Davidson Low Rider"``,
``walker.pedestrian.0001`` -> ``"Pedestrian 0001"``). The original typed actors by substring
(any name containing "car" became a car, everything else raised ``NameError``).

Here a name is normalised (lower case; ``-``, ``_`` and ``.`` read as spaces) and typed by, in order:

1. the table :data:`KNOWN_MODELS` of CARLA's vehicle blueprints (0.9.6 - 0.9.16);
2. keywords (``bus``; ``truck``/``lorry``/``hgv``; ``motorcycle``/``motorbike``/``scooter``;
   ``bicycle``/``bike``; ``pedestrian``/``walker``/``person``);
3. the fallback for the record's key: entries of ``actors`` hold only ``vehicle.*`` blueprints in
   every recorder version, so an unknown make or model there is a **car** (the most common
   class; CARLA adds car models with every release). Entries of ``pedestrians`` are pedestrians
   whatever their name.

A name that cannot be a road user (empty, no letters, or a traffic light, sign, sensor, prop or
spectator) raises :class:`~roadscene2vec.errors.SourceFormatError` naming the file, frame and key.
"""

from __future__ import annotations

import re

from roadscene2vec.sources.original._fields import Where
from roadscene2vec.types import ActorKind, SignKind

_C, _T, _B = ActorKind.CAR, ActorKind.TRUCK, ActorKind.BUS
_M, _BI = ActorKind.MOTORCYCLE, ActorKind.BICYCLE

#: CARLA vehicle blueprints (normalised ``make model``) -> kind. Vans count as cars, as in the
#: original's ``car`` type; box-bodied emergency and delivery vehicles count as trucks.
KNOWN_MODELS: dict[str, ActorKind] = {
    "audi a2": _C, "audi etron": _C, "audi tt": _C,
    "bmw grandtourer": _C, "bmw isetta": _C,
    "chevrolet impala": _C, "citroen c3": _C,
    "dodge charger police": _C, "dodge charger 2020": _C, "dodge charger police 2020": _C,
    "dodge charger": _C,
    "ford mustang": _C, "ford crown": _C, "jeep wrangler rubicon": _C,
    "lincoln mkz2017": _C, "lincoln mkz 2017": _C, "lincoln mkz 2020": _C,
    "mercedes benz coupe": _C, "mercedes coupe": _C, "mercedes coupe 2020": _C,
    "mercedes sprinter": _C,
    "micro microlino": _C, "mini cooperst": _C, "mini cooper s": _C, "mini cooper s 2021": _C,
    "nissan micra": _C, "nissan patrol": _C, "nissan patrol 2021": _C,
    "seat leon": _C, "tesla model3": _C, "tesla cybertruck": _C, "toyota prius": _C,
    "volkswagen t2": _C, "volkswagen t2 2021": _C,
    "carlamotors carlacola": _T, "carlamotors firetruck": _T, "carlamotors european hgv": _T,
    "ford ambulance": _T,
    "mitsubishi fusorosa": _B,
    "harley davidson low rider": _M, "kawasaki ninja": _M, "yamaha yzf": _M, "vespa zx125": _M,
    "bh crossbike": _BI, "diamondback century": _BI, "gazelle omafiets": _BI,
}  # fmt: skip

_KEYWORDS: tuple[tuple[ActorKind, tuple[str, ...]], ...] = (
    (ActorKind.PEDESTRIAN, ("pedestrian", "walker", "person")),
    (ActorKind.BUS, ("bus",)),
    (ActorKind.TRUCK, ("truck", "firetruck", "lorry", "hgv")),
    (ActorKind.MOTORCYCLE, ("motorcycle", "motorbike", "scooter", "moped")),
    (ActorKind.BICYCLE, ("bicycle", "bike", "cyclist")),
    (ActorKind.CAR, ("car", "sedan", "suv", "van", "taxi")),
)

#: First words of names that are scene objects, not road users.
_NOT_ROAD_USERS = ("traffic", "static", "sensor", "spectator", "controller", "prop")

#: Typical bounding boxes (length, width, height) [m] per kind; the original records no extents.
DEFAULT_SIZE_M: dict[ActorKind, tuple[float, float, float]] = {
    ActorKind.CAR: (4.5, 1.8, 1.5),
    ActorKind.TRUCK: (8.0, 2.5, 3.5),
    ActorKind.BUS: (11.0, 2.6, 3.2),
    ActorKind.MOTORCYCLE: (2.2, 0.8, 1.5),
    ActorKind.BICYCLE: (1.8, 0.6, 1.7),
    ActorKind.PEDESTRIAN: (0.5, 0.5, 1.8),
}

_SEPARATORS = re.compile(r"[\s\-_.]+")
_SPEED = re.compile(r"\b(?:speed\s*limit|speedlimit|speed)\s*(\d+(?:\.\d+)?)\b")


def normalise_name(name: str) -> str:
    """Lower-case ``name`` and read ``-``, ``_`` and ``.`` as single spaces."""
    return _SEPARATORS.sub(" ", name.lower()).strip()


def _keyword_kind(words: list[str]) -> ActorKind | None:
    for kind, keys in _KEYWORDS:
        if any(word in keys for word in words):
            return kind
    return None


def actor_kind_from_name(name: object, where: Where, *, bucket: str = "actors") -> ActorKind:
    """Kind of the actor called ``name`` found under the frame key ``bucket``.

    Args:
        name: The record's ``name`` (a CARLA display name).
        where: Location of the name, for error messages.
        bucket: ``"actors"``, ``"pedestrians"`` or ``"ego"``.

    Returns:
        The actor kind (see the module docstring for the rules).

    Raises:
        SourceFormatError: ``name`` is not a string, has no letters, or names a scene object.
    """
    if bucket == "pedestrians":
        if not isinstance(name, str):
            raise where.error(f"expected a display name (string), found {type(name).__name__} {name!r}")
        return ActorKind.PEDESTRIAN
    if not isinstance(name, str) or not re.search(r"[A-Za-z]", name):
        raise where.error(
            f"expected a CARLA display name such as 'Tesla Model3' to type the actor, found {name!r}"
        )
    key = normalise_name(name)
    words = key.split()
    if words[0] in _NOT_ROAD_USERS:
        raise where.error(
            f"expected a road user (vehicle, cyclist or pedestrian), found {name!r}, "
            "which names a scene object"
        )
    known = KNOWN_MODELS.get(key)
    if known is not None:
        return known
    by_keyword = _keyword_kind(words)
    if by_keyword is not None:
        return by_keyword
    return ActorKind.CAR


def sign_kind_from_name(name: str) -> tuple[SignKind, float | None]:
    """Kind and value of a traffic sign from its display name.

    ``"Stop"`` -> ``(STOP, None)``, ``"Yield"`` -> ``(YIELD, None)``, ``"Speed Limit 30"`` ->
    ``(SPEED_LIMIT, 30.0)`` [km/h]; anything else -> ``(OTHER, None)``.
    """
    key = normalise_name(name)
    match = _SPEED.search(key)
    if match is not None:
        return SignKind.SPEED_LIMIT, float(match.group(1))
    words = key.split()
    if "stop" in words:
        return SignKind.STOP, None
    if "yield" in words:
        return SignKind.YIELD, None
    return SignKind.OTHER, None
