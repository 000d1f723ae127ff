"""Kind-specific meshes: cars, trucks, buses, motorcycles, bicycles (bike + rider), pedestrians,
traffic lights (pole + housing + lamps) and signs.

Every actor mesh is scaled to the actor's ``size_m`` ``(length, width, height)`` and fills its 3-D
box, which is the labelled box; details that do not scale (wheel radius, lamp size) are in metres.
Meshes are cached per (kind, size, lamp state), so a clip builds each mesh once.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from roadscene2vec.render.mesh import (
    Mesh,
    MeshBuilder,
    box_corners,
    disc_x,
    disc_y,
    rect_x,
    rect_y,
    slab_y,
)
from roadscene2vec.render.palette import TRANSPARENT, Role
from roadscene2vec.types import ActorKind, SignKind

#: Walking animation: the gait is quantised to this many leg poses.
GAIT_PHASES = 8


def _actor_box(length: float, width: float, height: float) -> np.ndarray:
    return box_corners((-length / 2, length / 2), (-width / 2, width / 2), (0.0, height))


def _lamps_rear(b: MeshBuilder, part: int, x: float, hw: float, z: tuple[float, float],
                blink_left: bool, blink_right: bool) -> None:
    inset = min(0.32, hw * 0.4)
    for side, blink, role in ((1.0, blink_left, Role.BLINK_LEFT), (-1.0, blink_right, Role.BLINK_RIGHT)):
        outer, inner = side * (hw - 0.05), side * (hw - 0.05 - inset)
        b.decal(part, "rear", rect_x(x, (min(outer, inner), max(outer, inner)), z), Role.TAIL, detail=False)
        if blink:
            edge = side * (hw - 0.05 - inset * 0.35)
            b.decal(part, "rear", rect_x(x, (min(outer, edge), max(outer, edge)), z), role, detail=False)


def _lamps_front(b: MeshBuilder, part: int, x: float, hw: float, z: tuple[float, float],
                 blink_left: bool, blink_right: bool) -> None:
    inset = min(0.34, hw * 0.4)
    for side, blink, role in ((1.0, blink_left, Role.BLINK_LEFT), (-1.0, blink_right, Role.BLINK_RIGHT)):
        outer, inner = side * (hw - 0.06), side * (hw - 0.06 - inset)
        b.decal(part, "front", rect_x(x, (min(outer, inner), max(outer, inner)), z), Role.HEAD)
        if blink:
            edge = side * (hw - 0.02)
            b.decal(part, "front", rect_x(x, (min(outer, edge), max(outer, edge)), z), role, detail=False)


def _wheels(b: MeshBuilder, part: int, hw: float, axles: tuple[float, ...], radius: float) -> None:
    for side, face in ((hw, "left"), (-hw, "right")):
        for axle in axles:
            b.decal(part, face, disc_y(side, axle, radius, radius), Role.TYRE, detail=False)
            b.decal(part, face, disc_y(side, axle, radius, radius * 0.45), Role.TRIM)


def car(length: float, width: float, height: float, blinkers: tuple[bool, bool] = (False, False)) -> Mesh:
    """A car: body with lamps, plates and wheels, and a tapered glass cabin with a roof."""
    b = MeshBuilder()
    hl, hw = length / 2, width / 2
    clearance, belt = 0.16, 0.58 * height
    radius = float(np.clip(0.2 * height + 0.03, 0.25, 0.36))
    body = b.box((-hl, hl), (-hw, hw), (clearance, belt), Role.BODY)
    cabin_y = (-hw + 0.05, hw - 0.05)
    b.box((-hl + 0.16 * length, hl - 0.28 * length), cabin_y, (belt, height),
          {"top": Role.BODY, "bottom": TRANSPARENT, "*": Role.GLASS},
          taper=(0.14 * length, 0.07 * length, min(0.14, hw * 0.2)), layer=1)
    lamp_z = (belt - 0.2, belt - 0.05)
    b.decal(body, "rear", rect_x(-hl, (-hw, hw), (0.02, clearance + 0.14)), Role.TRIM, detail=False)
    b.decal(body, "rear", rect_x(-hl, (-0.26, 0.26), (clearance + 0.2, clearance + 0.32)), Role.PLATE)
    _lamps_rear(b, body, -hl, hw, lamp_z, *blinkers)
    b.decal(body, "front", rect_x(hl, (-hw, hw), (0.02, clearance + 0.12)), Role.TRIM, detail=False)
    b.decal(body, "front", rect_x(hl, (-0.36, 0.36), (clearance + 0.16, belt - 0.08)), Role.TRIM)
    _lamps_front(b, body, hl, hw, lamp_z, *blinkers)
    axle = hl - min(0.19 * length, 0.95)
    _wheels(b, body, hw, (axle, -axle), radius)
    return b.build(_actor_box(length, width, height))


def truck(length: float, width: float, height: float, blinkers: tuple[bool, bool] = (False, False)) -> Mesh:
    """A truck: a cab in front of a cargo box on a dark chassis."""
    b = MeshBuilder()
    hl, hw = length / 2, width / 2
    cab_len = min(2.3, 0.4 * length)
    cab_top = min(height, max(2.6, 0.8 * height))
    radius = 0.5
    cab = b.box((hl - cab_len, hl), (-hw, hw), (0.45, cab_top), Role.BODY)
    cargo_front = hl - cab_len - 0.12
    cargo = b.box((-hl, cargo_front), (-hw, hw), (min(1.1, 0.35 * height), height), Role.CARGO)
    b.decal(cab, "front", rect_x(hl, (-hw + 0.12, hw - 0.12), (0.52 * cab_top, 0.92 * cab_top)), Role.GLASS,
            detail=False)
    b.decal(cab, "front", rect_x(hl, (-hw, hw), (0.2, 0.75)), Role.TRIM, detail=False)
    _lamps_front(b, cab, hl, hw, (0.8, 0.98), *blinkers)
    for side, face in ((hw, "left"), (-hw, "right")):
        b.decal(cab, face, rect_y(side, (hl - min(1.0, cab_len * 0.5), hl - 0.12),
                                  (0.55 * cab_top, 0.9 * cab_top)), Role.GLASS)
        b.decal(cargo, face, rect_y(side, (-hl + 0.2, cargo_front), (0.45, min(1.1, 0.35 * height))), Role.TRIM,
                detail=False)
    b.decal(cargo, "rear", rect_x(-hl, (-hw, hw), (0.3, min(1.1, 0.35 * height))), Role.TRIM, detail=False)
    b.decal(cargo, "rear", rect_x(-hl, (-0.03, 0.03), (1.2, height - 0.08)), Role.TRIM)
    _lamps_rear(b, cargo, -hl, hw, (0.5, 0.72), *blinkers)
    rear_axles = (-hl + 1.1, -hl + 2.2) if length > 7.0 else (-hl + 1.1,)
    _wheels(b, cab, hw, (hl - 0.9,), radius)
    _wheels(b, cargo, hw, rear_axles, radius)
    return b.build(_actor_box(length, width, height))


def bus(length: float, width: float, height: float, blinkers: tuple[bool, bool] = (False, False)) -> Mesh:
    """A bus: one tall body with a window band, windscreens, lamps and wheels."""
    b = MeshBuilder()
    hl, hw = length / 2, width / 2
    body = b.box((-hl, hl), (-hw, hw), (0.3, height), Role.BODY)
    for side, face in ((hw, "left"), (-hw, "right")):
        b.decal(body, face, rect_y(side, (-hl + 0.5, hl - 0.5), (0.45 * height, 0.86 * height)), Role.GLASS,
                detail=False)
    b.decal(body, "front", rect_x(hl, (-hw + 0.1, hw - 0.1), (0.32 * height, 0.86 * height)), Role.GLASS,
            detail=False)
    b.decal(body, "front", rect_x(hl, (-0.7, 0.7), (0.89 * height, 0.96 * height)), Role.TRIM)
    b.decal(body, "rear", rect_x(-hl, (-hw + 0.15, hw - 0.15), (0.6 * height, 0.86 * height)), Role.GLASS)
    b.decal(body, "rear", rect_x(-hl, (-hw, hw), (0.05, 0.5)), Role.TRIM, detail=False)
    b.decal(body, "front", rect_x(hl, (-hw, hw), (0.05, 0.45)), Role.TRIM, detail=False)
    _lamps_rear(b, body, -hl, hw, (0.6, 0.85), *blinkers)
    _lamps_front(b, body, hl, hw, (0.55, 0.75), *blinkers)
    _wheels(b, body, hw, (hl - min(2.6, 0.25 * length), -hl + min(3.0, 0.28 * length)), 0.5)
    return b.build(_actor_box(length, width, height))


def _rider(b: MeshBuilder, x_seat: float, seat_z: float, height: float, width: float, lean_m: float,
           helmet: bool) -> None:
    hw = min(0.21, width / 2)
    b.box((x_seat - 0.15, x_seat + 0.25), (-hw, hw), (seat_z - 0.45, seat_z + 0.05), Role.TROUSERS, layer=1)
    top = seat_z + 0.55 * (height - seat_z)
    b.box((x_seat - 0.2, x_seat + 0.08), (-hw, hw), (seat_z + 0.05, top), Role.SHIRT, shear_x=lean_m,
          taper=(0.0, 0.0, 0.03), layer=2)
    head = 0.12 if helmet else 0.1
    xc = x_seat - 0.06 + lean_m
    b.box((xc - head, xc + head), (-head, head), (top + 0.02, height),
          {"front": Role.HAIR if helmet else Role.SKIN, "*": Role.HAIR}, layer=3)


def _thin_wheel(b: MeshBuilder, xc: float, radius: float) -> int:
    part = b.box((xc - radius, xc + radius), (-0.035, 0.035), (0.0, 2 * radius),
                 {"front": Role.TYRE, "rear": Role.TYRE, "top": Role.TYRE, "*": TRANSPARENT})
    for side, face in ((0.035, "left"), (-0.035, "right")):
        b.decal(part, face, disc_y(side, xc, radius, radius), Role.TYRE, detail=False)
        b.decal(part, face, disc_y(side, xc, radius, radius * 0.8), Role.TRIM)
    return part


def bicycle(length: float, width: float, height: float) -> Mesh:
    """A bicycle with its rider."""
    b = MeshBuilder()
    hl = length / 2
    radius = min(0.34, length / 5)
    rear = _thin_wheel(b, -hl + radius, radius)
    front = _thin_wheel(b, hl - radius, radius)
    seat = (-0.12 * length, 0.55 * height)
    head_tube = (hl - radius - 0.08, 0.53 * height)
    crank = (0.0, radius * 0.9)
    for side, face in ((0.035, "left"), (-0.035, "right")):
        for a, c in ((( -hl + radius, radius), seat), (crank, head_tube), (seat, head_tube), (crank, seat)):
            b.decal(rear, face, slab_y(side, a, c, 0.05), Role.FRAME, detail=False)
        b.decal(front, face, slab_y(side, head_tube, (hl - radius, radius), 0.05), Role.FRAME, detail=False)
    _rider(b, seat[0], seat[1], height, width, lean_m=0.22, helmet=True)
    return b.build(_actor_box(length, width, height))


def motorcycle(length: float, width: float, height: float) -> Mesh:
    """A motorcycle (body between two wheels) with its rider."""
    b = MeshBuilder()
    hl = length / 2
    radius = min(0.31, length / 6)
    _thin_wheel(b, -hl + radius, radius)
    _thin_wheel(b, hl - radius, radius)
    body = b.box((-hl + 1.2 * radius, hl - 1.5 * radius), (-0.19, 0.19), (0.32, 0.82), Role.BODY)
    b.decal(body, "rear", rect_x(-hl + 1.2 * radius, (-0.08, 0.08), (0.62, 0.74)), Role.TAIL, detail=False)
    b.decal(body, "front", rect_x(hl - 1.5 * radius, (-0.09, 0.09), (0.6, 0.74)), Role.HEAD, detail=False)
    _rider(b, -0.1 * length, 0.85, height, width, lean_m=0.12, helmet=True)
    return b.build(_actor_box(length, width, height))


def pedestrian(length: float, width: float, height: float, phase: int) -> Mesh:
    """A pedestrian: two legs (in one of :data:`GAIT_PHASES` poses), torso with hands, head."""
    b = MeshBuilder()
    depth = max(length, 0.24)
    hd, hw = depth / 2, width / 2
    hip = 0.47 * height
    swing = 0.16 * math.sin(2 * math.pi * phase / GAIT_PHASES)
    leg_w = 0.36 * hw
    for side, sign in ((1.0, 1.0), (-1.0, -1.0)):
        y = (side * 0.05, side * (0.05 + leg_w))
        b.box((-0.3 * hd + sign * swing, 0.3 * hd + sign * swing), (min(y), max(y)), (0.0, hip),
              Role.TROUSERS, shear_x=-sign * swing)
    torso = b.box((-0.5 * hd, 0.5 * hd), (-0.8 * hw, 0.8 * hw), (hip, 0.82 * height), Role.SHIRT,
                  taper=(0.0, 0.0, 0.04), layer=1)
    for side, face in ((0.8 * hw, "left"), (-0.8 * hw, "right")):
        b.decal(torso, face, rect_y(side, (-0.25 * hd, 0.25 * hd), (hip, hip + 0.06)), Role.SKIN)
    head = min(0.11, 0.3 * hw)
    b.box((-head, head), (-head, head), (0.84 * height, height), {"front": Role.SKIN, "*": Role.HAIR}, layer=2)
    return b.build(_actor_box(length, width, height))


@lru_cache(maxsize=2048)
def actor_mesh(kind: ActorKind, size_m: tuple[float, float, float], blinkers: tuple[bool, bool] = (False, False),
               phase: int = 0) -> Mesh:
    """Return the (cached) mesh of an actor of ``kind`` and ``size_m`` ``(length, width, height)`` [m]."""
    length, width, height = size_m
    if kind is ActorKind.CAR:
        return car(length, width, height, blinkers)
    if kind is ActorKind.TRUCK:
        return truck(length, width, height, blinkers)
    if kind is ActorKind.BUS:
        return bus(length, width, height, blinkers)
    if kind is ActorKind.MOTORCYCLE:
        return motorcycle(length, width, height)
    if kind is ActorKind.BICYCLE:
        return bicycle(length, width, height)
    return pedestrian(length, width, height, phase % GAIT_PHASES)


@lru_cache(maxsize=1)
def traffic_light_mesh() -> Mesh:
    """A roadside traffic light; local ``+x`` is the direction the lamps face."""
    b = MeshBuilder()
    b.box((-0.06, 0.06), (-0.06, 0.06), (0.0, 2.55), Role.POLE, label=False)
    housing = b.box((-0.14, 0.14), (-0.17, 0.17), (2.55, 3.45), Role.HOUSING)
    for zc, role in ((3.27, Role.LAMP_RED), (3.0, Role.LAMP_YELLOW), (2.73, Role.LAMP_GREEN)):
        b.decal(housing, "front", disc_x(0.14, 0.0, zc, 0.11), role, detail=False)
    return b.build(box_corners((-0.14, 0.14), (-0.17, 0.17), (2.55, 3.45)))


@lru_cache(maxsize=8)
def sign_mesh(kind: SignKind) -> Mesh:
    """A sign on a post; local ``+x`` is the direction its face points."""
    b = MeshBuilder()
    b.box((-0.035, 0.035), (-0.035, 0.035), (0.0, 2.0), Role.POLE, label=False)
    zc = 2.36
    plate = b.box((-0.02, 0.02), (-0.4, 0.4), (zc - 0.4, zc + 0.4), TRANSPARENT)
    if kind is SignKind.STOP:
        shapes = ((8, 0.4, Role.SIGN_BORDER), (8, 0.35, Role.SIGN_FACE))
    elif kind is SignKind.YIELD:
        shapes = ((3, 0.44, Role.SIGN_BORDER), (3, 0.3, Role.SIGN_FACE))
    elif kind is SignKind.SPEED_LIMIT:
        shapes = ((16, 0.38, Role.SIGN_BORDER), (16, 0.3, Role.SIGN_FACE))
    else:
        shapes = ((4, 0.42, Role.SIGN_BORDER), (4, 0.37, Role.SIGN_FACE))
    for sides, radius, role in shapes:
        b.decal(plate, "front", disc_x(0.02, 0.0, zc, radius, sides), role, detail=False)
    b.decal(plate, "rear", disc_x(-0.02, 0.0, zc, shapes[0][1], shapes[0][0]), Role.SIGN_BACK, detail=False)
    if kind is SignKind.SPEED_LIMIT:
        b.decal(plate, "front", rect_x(0.02, (-0.13, 0.13), (zc - 0.08, zc + 0.08)), Role.TRIM)
    return b.build(box_corners((-0.02, 0.02), (-0.4, 0.4), (zc - 0.4, zc + 0.4)))
