"""Colours of the renders (BGR, OpenCV order): surface roles, per-kind palettes, lights, scenery.

Every actor's colours are drawn from its kind's palette by a stable hash of its id (BLAKE2b, not
Python's per-process salted ``hash``), plus a small per-channel jitter, so a clip looks the same on
every run and machine while actors of one kind still differ from each other.
"""

from __future__ import annotations

import hashlib
from enum import IntEnum
from functools import lru_cache

import numpy as np

from roadscene2vec.types import ActorKind, LightState, SignKind

BGR = tuple[int, int, int]


class Role(IntEnum):
    """What a surface of a 3-D primitive is made of; each actor maps roles to colours."""

    BODY = 0
    TRIM = 1
    GLASS = 2
    TYRE = 3
    TAIL = 4
    HEAD = 5
    BLINK_LEFT = 6
    BLINK_RIGHT = 7
    PLATE = 8
    CARGO = 9
    SKIN = 10
    SHIRT = 11
    TROUSERS = 12
    HAIR = 13
    FRAME = 14
    POLE = 15
    HOUSING = 16
    LAMP_RED = 17
    LAMP_YELLOW = 18
    LAMP_GREEN = 19
    SIGN_FACE = 20
    SIGN_BORDER = 21
    SIGN_BACK = 22


#: A face with this role is not drawn (it still decides whether its decals face the camera).
TRANSPARENT = -1
NUM_ROLES = len(Role)

# Scenery colours.
SKY_ZENITH: BGR = (196, 132, 72)
SKY_HORIZON: BGR = (238, 222, 204)
GRASS_NEAR: BGR = (58, 122, 72)
GRASS_FAR: BGR = (118, 150, 132)
TREES: BGR = (52, 84, 58)
TREES_FAR: BGR = (120, 140, 128)
ASPHALT: BGR = (92, 90, 88)
JUNCTION: BGR = (96, 94, 92)
SIDEWALK: BGR = (160, 164, 166)
KERB: BGR = (196, 198, 200)
MARKING: BGR = (222, 224, 226)
SHADOW: BGR = (46, 46, 48)
HAZE = np.array(SKY_HORIZON, dtype=np.float64)

# Per-kind body palettes with weights (roughly the colour mix of European traffic).
_CAR = (
    ((232, 232, 230), 20), ((32, 32, 34), 18), ((118, 118, 122), 15), ((182, 184, 188), 15),
    ((140, 66, 28), 9), ((36, 36, 170), 9), ((48, 82, 44), 3), ((140, 176, 198), 3),
    ((40, 62, 98), 3), ((36, 196, 228), 2), ((28, 118, 226), 2), ((206, 160, 110), 1),
)
_TRUCK_CAB = (((236, 236, 236), 5), ((40, 40, 180), 2), ((150, 80, 30), 2), ((70, 70, 74), 2),
              ((30, 180, 230), 1))
_TRUCK_CARGO = (((228, 230, 232), 5), ((190, 192, 196), 3), ((160, 150, 140), 1), ((60, 60, 150), 1),
                ((120, 110, 60), 1))
_BUS = (((40, 200, 236), 2), ((230, 230, 230), 3), ((40, 40, 190), 2), ((150, 100, 40), 2),
        ((60, 140, 60), 1))
_MOTO = (((30, 30, 30), 4), ((40, 40, 190), 2), ((160, 80, 30), 2), ((230, 230, 230), 1),
         ((40, 160, 230), 1))
_BIKE = (((40, 40, 200), 1), ((180, 90, 20), 1), ((40, 40, 40), 2), ((200, 200, 200), 1),
         ((60, 170, 60), 1), ((30, 160, 230), 1))
_SHIRT = (((40, 40, 180), 1), ((160, 90, 30), 2), ((230, 230, 230), 2), ((40, 40, 40), 2),
          ((60, 140, 60), 1), ((40, 170, 230), 1), ((130, 60, 130), 1), ((110, 110, 110), 1))
_TROUSERS = (((110, 60, 40), 4), ((30, 30, 34), 3), ((90, 90, 90), 2), ((120, 160, 180), 1))
_SKIN = (((150, 180, 226), 1), ((110, 150, 200), 1), ((70, 100, 150), 1), ((50, 70, 100), 1))
_HAIR = (((20, 20, 24), 3), ((30, 50, 80), 2), ((80, 150, 190), 1), ((150, 150, 150), 1))

_FIXED: dict[Role, BGR] = {
    Role.TRIM: (40, 40, 42), Role.GLASS: (70, 56, 46), Role.TYRE: (24, 24, 26),
    Role.TAIL: (40, 40, 150), Role.HEAD: (210, 230, 236), Role.BLINK_LEFT: (30, 90, 150),
    Role.BLINK_RIGHT: (30, 90, 150), Role.PLATE: (226, 228, 228), Role.POLE: (120, 122, 124),
    Role.HOUSING: (34, 36, 36), Role.SIGN_BACK: (150, 152, 154), Role.FRAME: (40, 40, 40),
    Role.LAMP_RED: (40, 32, 70), Role.LAMP_YELLOW: (30, 66, 84), Role.LAMP_GREEN: (44, 72, 44),
}
_LIT = {
    Role.TAIL: (70, 70, 255), Role.BLINK_LEFT: (40, 170, 255), Role.BLINK_RIGHT: (40, 170, 255),
    Role.LAMP_RED: (90, 80, 255), Role.LAMP_YELLOW: (60, 220, 255), Role.LAMP_GREEN: (150, 255, 90),
}
_SIGN = {  # (face, border)
    SignKind.STOP: ((40, 36, 200), (236, 236, 236)),
    SignKind.YIELD: ((236, 236, 236), (40, 36, 200)),
    SignKind.SPEED_LIMIT: ((236, 236, 236), (40, 36, 200)),
    SignKind.OTHER: ((170, 90, 20), (236, 236, 236)),
}
_LAMP_OF_STATE = {LightState.RED: Role.LAMP_RED, LightState.YELLOW: Role.LAMP_YELLOW,
                  LightState.GREEN: Role.LAMP_GREEN}


def stable_bytes(text: str) -> bytes:
    """Return 16 bytes derived from ``text``, identical on every run and machine."""
    return hashlib.blake2b(text.encode("utf-8"), digest_size=16).digest()


def _pick(options: tuple[tuple[BGR, int], ...], byte: int) -> BGR:
    total = sum(weight for _, weight in options)
    slot = byte * total // 256
    for colour, weight in options:
        if slot < weight:
            return colour
        slot -= weight
    return options[-1][0]


def _jitter(colour: BGR, seed: bytes) -> np.ndarray:
    # +-7 % brightness and +-4 % per channel: enough variety for a detector, still the same colour.
    gain = 1.0 + (seed[0] / 255.0 - 0.5) * 0.14
    tint = 1.0 + (np.frombuffer(seed[1:4], dtype=np.uint8) / 255.0 - 0.5) * 0.08
    return np.clip(np.asarray(colour, dtype=np.float64) * gain * tint, 0, 255)


def _base_table() -> np.ndarray:
    table = np.zeros((NUM_ROLES, 3))
    for role, colour in _FIXED.items():
        table[role] = colour
    return table


@lru_cache(maxsize=4096)
def actor_colours(actor_id: str, kind: ActorKind) -> np.ndarray:
    """Return the colour of every role for one actor.

    Args:
        actor_id: Actor identifier (the only source of variation).
        kind: Actor kind (selects the palettes).

    Returns:
        ``[NUM_ROLES, 3]`` float64 BGR (read-only; shared between calls).
    """
    seed = stable_bytes(f"{kind.value}:{actor_id}")
    table = _base_table()
    body = {
        ActorKind.CAR: _CAR, ActorKind.TRUCK: _TRUCK_CAB, ActorKind.BUS: _BUS,
        ActorKind.MOTORCYCLE: _MOTO, ActorKind.BICYCLE: _BIKE, ActorKind.PEDESTRIAN: _SHIRT,
    }[kind]
    table[Role.BODY] = _jitter(_pick(body, seed[4]), seed[0:4])
    table[Role.CARGO] = _jitter(_pick(_TRUCK_CARGO, seed[5]), seed[6:10])
    table[Role.FRAME] = table[Role.BODY] if kind is ActorKind.BICYCLE else table[Role.FRAME]
    table[Role.SHIRT] = _jitter(_pick(_SHIRT, seed[10]), seed[1:5])
    table[Role.TROUSERS] = _jitter(_pick(_TROUSERS, seed[11]), seed[2:6])
    table[Role.SKIN] = _jitter(_pick(_SKIN, seed[12]), seed[3:7])
    table[Role.HAIR] = _jitter(_pick(_HAIR, seed[13]), seed[7:11])
    if kind in (ActorKind.MOTORCYCLE, ActorKind.BICYCLE) and seed[14] < 160:
        table[Role.HAIR] = _jitter(_pick(_MOTO, seed[14]), seed[8:12])  # a helmet
    table.setflags(write=False)
    return table


def lit_colours(table: np.ndarray, lit: tuple[Role, ...]) -> np.ndarray:
    """Return a copy of ``table`` with the lamps in ``lit`` switched on."""
    if not lit:
        return table
    out = table.copy()
    for role in lit:
        out[role] = _LIT[role]
    return out


@lru_cache(maxsize=16)
def light_colours(state: LightState) -> tuple[np.ndarray, tuple[Role, ...]]:
    """Return ``(table, lit_roles)`` for a traffic light showing ``state``."""
    lamp = _LAMP_OF_STATE.get(state)
    lit = () if lamp is None else (lamp,)
    return lit_colours(_base_table(), lit), lit


@lru_cache(maxsize=16)
def sign_colours(kind: SignKind) -> np.ndarray:
    """Return the role table of a sign of ``kind``."""
    table = _base_table()
    face, border = _SIGN[kind]
    table[Role.SIGN_FACE] = face
    table[Role.SIGN_BORDER] = border
    table.setflags(write=False)
    return table


def kind_colour(actor_id: str, kind: ActorKind) -> BGR:
    """Return the main colour of an actor (body, or shirt for pedestrians) as an int BGR tuple."""
    table = actor_colours(actor_id, kind)
    row = table[Role.SHIRT] if kind is ActorKind.PEDESTRIAN else table[Role.BODY]
    return int(row[0]), int(row[1]), int(row[2])


def light_state_colour(state: LightState) -> BGR:
    """Return the colour of a lit lamp for ``state`` (grey when no lamp is lit)."""
    lamp = _LAMP_OF_STATE.get(state)
    return (90, 90, 90) if lamp is None else _LIT[lamp]
