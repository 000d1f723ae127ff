"""3-D scene assembly: every actor, light and sign of a frame as a posed, coloured mesh, and the
per-view work of culling, back-face tests, shading, painter's ordering and projection.

Painter's order: objects are sorted far to near by the distance from the camera to the nearest
point of their 3-D box (better than centre distance for long vehicles in a neighbouring lane);
inside an object, parts are drawn by stacking layer (a cabin after the body it sits on), then far
to near; inside a part, faces before their decals. Back-face culling makes the faces of one
convex part disjoint in the image, so no per-pixel depth is needed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from roadscene2vec.render import palette
from roadscene2vec.render.clipping import View, project_polygons
from roadscene2vec.render.mesh import Mesh
from roadscene2vec.render.palette import NUM_ROLES, Role
from roadscene2vec.render.templates import GAIT_PHASES, actor_mesh, sign_mesh, traffic_light_mesh
from roadscene2vec.types import ActorKind, Frame

#: Direction towards the sun (world frame, unit): from the south-west, 55 deg above the horizon.
SUN = np.array([-0.40, -0.40, 0.82]) / np.linalg.norm([-0.40, -0.40, 0.82])
AMBIENT, DIFFUSE = 0.5, 0.58
#: Objects smaller than this in the image [px] are drawn without their detail decals.
DETAIL_MIN_PX = 26.0
#: Haze: colours blend towards the horizon colour from ``FOG_START_M`` up to ``FOG_MAX`` at the far plane.
FOG_START_M, FOG_MAX = 45.0, 0.55
BLINK_HZ = 1.5
STRIDE_M = 1.4

_EMISSIVE_BASE = np.zeros(NUM_ROLES, dtype=bool)
_EMISSIVE_BASE[Role.HEAD] = True


@dataclass(frozen=True, slots=True, eq=False)
class SceneObject:
    """One drawable, labelled object of a frame.

    Attributes:
        object_id: Actor, light or sign id.
        kind: ``ActorKind`` value, ``"traffic_light"`` or ``"sign"``.
        subtype: Light state or sign kind value (``""`` for actors).
        mesh: Geometry in the local frame.
        position_m: ``(x, y, z)`` of the local origin [m], world frame.
        heading_rad: Yaw of the local ``+x`` axis [rad].
        colours: ``[NUM_ROLES, 3]`` BGR per role.
        emissive: ``[NUM_ROLES]`` roles that glow (not shaded).
    """

    object_id: str
    kind: str
    subtype: str
    mesh: Mesh
    position_m: tuple[float, float, float]
    heading_rad: float
    colours: np.ndarray
    emissive: np.ndarray


@lru_cache(maxsize=8192)
def _actor_look(actor_id: str, kind: ActorKind, lit: tuple[Role, ...]) -> tuple[np.ndarray, np.ndarray]:
    emissive = _EMISSIVE_BASE.copy()
    emissive[list(lit)] = True
    emissive.setflags(write=False)
    return palette.lit_colours(palette.actor_colours(actor_id, kind), lit), emissive


def scene_objects(frame: Frame) -> list[SceneObject]:
    """Build the objects of ``frame`` (every actor except the ego, every light and sign)."""
    objects = []
    blink_on = (frame.timestamp_s * BLINK_HZ) % 1.0 < 0.5
    for actor in frame.actors:
        lit: list[Role] = []
        signals = actor.signals
        blinkers = (bool(signals.left_blinker) and blink_on, bool(signals.right_blinker) and blink_on)
        if signals.brake:
            lit.append(Role.TAIL)
        lit += [role for role, on in zip((Role.BLINK_LEFT, Role.BLINK_RIGHT), blinkers, strict=True) if on]
        phase = 0
        if actor.kind is ActorKind.PEDESTRIAN and actor.speed_mps > 0.2:
            x, y, _ = actor.position_m
            walked = x * math.cos(actor.heading_rad) + y * math.sin(actor.heading_rad)
            phase = int(math.floor(walked / STRIDE_M * GAIT_PHASES)) % GAIT_PHASES
        mesh = actor_mesh(actor.kind, actor.size_m, blinkers, phase)
        colours, emissive = _actor_look(actor.actor_id, actor.kind, tuple(lit))
        objects.append(SceneObject(actor.actor_id, actor.kind.value, "", mesh, actor.position_m,
                                   actor.heading_rad, colours, emissive))
    for light in frame.lights:
        colours, lit_roles = palette.light_colours(light.state)
        emissive = _EMISSIVE_BASE.copy()
        emissive[list(lit_roles)] = True
        objects.append(SceneObject(light.light_id, "traffic_light", light.state.value, traffic_light_mesh(),
                                   light.position_m, light.heading_rad, colours, emissive))
    for sign in frame.signs:
        objects.append(SceneObject(sign.sign_id, "sign", sign.kind.value, sign_mesh(sign.kind), sign.position_m,
                                   sign.heading_rad, palette.sign_colours(sign.kind), _EMISSIVE_BASE))
    return objects


@dataclass(frozen=True, slots=True, eq=False)
class Assembly:
    """The objects of one frame as seen by one view, ready to paint and to label.

    Attributes:
        objects: Objects in view, far to near (painter's order).
        distance_m: ``[N]`` distance from the optical centre to each object's box centre [m].
        polygons: Projected polygons in painter's order (fixed-point int32 ``[M, 2]`` each).
        colours: BGR colour of each polygon.
        part_object: ``[S]`` index into ``objects`` of each solid part, in painter's order.
        part_label: ``[S]`` the part belongs to its object's labelled silhouette.
        part_corners_cam: ``[S, 8, 3]`` corners of each solid part, camera frame [m].
        label_corners_cam: ``[N, 8, 3]`` corners of each object's labelled 3-D box, camera frame [m].
    """

    objects: tuple[SceneObject, ...]
    distance_m: np.ndarray
    polygons: list[np.ndarray]
    colours: list[tuple[int, int, int]]
    part_object: np.ndarray
    part_label: np.ndarray
    part_corners_cam: np.ndarray
    label_corners_cam: np.ndarray


def _pose(objects: list[SceneObject]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    position = np.array([o.position_m for o in objects], dtype=np.float64).reshape(-1, 3)
    heading = np.array([o.heading_rad for o in objects], dtype=np.float64)
    return position, np.cos(heading), np.sin(heading)


def _to_world(local: np.ndarray, owner: np.ndarray, position: np.ndarray, cos: np.ndarray,
              sin: np.ndarray) -> np.ndarray:
    c, s = cos[owner], sin[owner]
    out = np.empty_like(local)
    out[:, 0] = c * local[:, 0] - s * local[:, 1] + position[owner, 0]
    out[:, 1] = s * local[:, 0] + c * local[:, 1] + position[owner, 1]
    out[:, 2] = local[:, 2] + position[owner, 2]
    return out


def _cull_and_sort(objects: list[SceneObject], view: View) -> tuple[list[int], np.ndarray]:
    """Return indices of objects possibly in view, far to near, and their centre distances."""
    if not objects:
        return [], np.zeros(0)
    position, cos, sin = _pose(objects)
    lo = np.array([o.mesh.label_lo for o in objects])
    hi = np.array([o.mesh.label_hi for o in objects])
    centres_local = (lo + hi) / 2
    radius = np.array([o.mesh.radius_m for o in objects])
    owner = np.arange(len(objects))
    centres = _to_world(centres_local, owner, position, cos, sin)
    cam = view.to_camera(centres)
    camera = view.camera
    half_w = math.atan2(max(view.cx_px, camera.width_px - 1 - view.cx_px) + 1.0, view.focal_px)
    half_h = math.atan2(max(view.cy_px, camera.height_px - 1 - view.cy_px) + 1.0, view.focal_px)
    distance = np.linalg.norm(cam, axis=1)
    keep = (cam[:, 2] + radius > camera.near_m) & (distance - radius < camera.far_m)
    for axis, half in ((0, half_w), (1, half_h)):
        keep &= cam[:, axis] * math.cos(half) - cam[:, 2] * math.sin(half) <= radius
        keep &= -cam[:, axis] * math.cos(half) - cam[:, 2] * math.sin(half) <= radius
    # Nearest point of each labelled box to the camera, in the box's own frame.
    rel = view.centre_world_m - position
    cam_local = np.stack([cos * rel[:, 0] + sin * rel[:, 1], -sin * rel[:, 0] + cos * rel[:, 1], rel[:, 2]], 1)
    nearest = np.linalg.norm(cam_local - np.clip(cam_local, lo, hi), axis=1)
    kept = np.flatnonzero(keep)
    order = kept[np.lexsort((-distance[kept], -nearest[kept]))]
    return order.tolist(), distance[order]


@dataclass(frozen=True, slots=True, eq=False)
class _Packed:
    """The meshes of a list of objects concatenated, with indices made global."""

    meshes: tuple[Mesh, ...]
    vertices: np.ndarray
    vert_owner: np.ndarray
    starts: np.ndarray
    counts: np.ndarray
    normals: np.ndarray
    parents: np.ndarray
    roles: np.ndarray
    detail: np.ndarray
    parts: np.ndarray
    poly_owner: np.ndarray
    corners: np.ndarray
    corner_owner: np.ndarray
    part_owner: np.ndarray
    layers: np.ndarray
    solid: np.ndarray
    part_label: np.ndarray
    label: np.ndarray
    label_owner: np.ndarray
    radius: np.ndarray


_PACKED: dict[tuple[int, ...], _Packed] = {}


def _pack(meshes: list[Mesh]) -> _Packed:
    # The same actors stay in view for many frames; packing their meshes once saves most of the
    # per-frame array building. The cache keeps the meshes alive, so their ids stay unique.
    key = tuple(id(m) for m in meshes)
    hit = _PACKED.get(key)
    if hit is not None:
        return hit
    count = len(meshes)
    n_vert = np.array([len(m.vertices) for m in meshes])
    n_poly = np.array([len(m.starts) for m in meshes])
    n_part = np.array([len(m.part_layers) for m in meshes])
    vert_base = np.cumsum(n_vert) - n_vert
    poly_base = np.cumsum(n_poly) - n_poly
    part_base = np.cumsum(n_part) - n_part
    poly_owner = np.repeat(np.arange(count), n_poly)
    part_owner = np.repeat(np.arange(count), n_part)
    packed = _Packed(
        meshes=tuple(meshes),
        vertices=np.concatenate([m.vertices for m in meshes]),
        vert_owner=np.repeat(np.arange(count), n_vert),
        starts=np.concatenate([m.starts for m in meshes]) + vert_base[poly_owner],
        counts=np.concatenate([m.counts for m in meshes]),
        normals=np.concatenate([m.normals for m in meshes]),
        parents=np.concatenate([m.parents for m in meshes]) + poly_base[poly_owner],
        roles=np.concatenate([m.roles for m in meshes]),
        detail=np.concatenate([m.detail for m in meshes]),
        parts=np.concatenate([m.parts for m in meshes]) + part_base[poly_owner],
        poly_owner=poly_owner,
        corners=np.concatenate([m.part_corners for m in meshes]).reshape(-1, 3),
        corner_owner=np.repeat(part_owner, 8),
        part_owner=part_owner,
        layers=np.concatenate([m.part_layers for m in meshes]),
        solid=np.concatenate([m.part_solid for m in meshes]),
        part_label=np.concatenate([m.part_label for m in meshes]),
        label=np.concatenate([m.label_box for m in meshes]),
        label_owner=np.repeat(np.arange(count), 8),
        radius=np.array([m.radius_m for m in meshes]),
    )
    if len(_PACKED) >= 16:
        _PACKED.pop(next(iter(_PACKED)))
    _PACKED[key] = packed
    return packed


def assemble(objects: list[SceneObject], view: View) -> Assembly:
    """Cull, shade, order and project ``objects`` for ``view``."""
    order, distance = _cull_and_sort(objects, view)
    kept = [objects[i] for i in order]
    if not kept:
        empty = np.zeros((0, 8, 3))
        return Assembly((), np.zeros(0), [], [], np.zeros(0, np.int64), np.zeros(0, bool), empty, empty)
    pk = _pack([o.mesh for o in kept])
    position, cos, sin = _pose(kept)
    world = _to_world(pk.vertices, pk.vert_owner, position, cos, sin)
    c, s = cos[pk.poly_owner], sin[pk.poly_owner]
    nl = pk.normals
    normals = np.stack([c * nl[:, 0] - s * nl[:, 1], s * nl[:, 0] + c * nl[:, 1], nl[:, 2]], axis=1)

    facing = np.einsum("ij,ij->i", world[pk.starts] - view.centre_world_m, normals) < 0.0
    apparent_px = view.focal_px * 2.0 * pk.radius / np.maximum(distance, 1e-3)
    drawable = facing[pk.parents] & (pk.roles >= 0) & (~pk.detail | (apparent_px[pk.poly_owner] >= DETAIL_MIN_PX))

    corners = _to_world(pk.corners, pk.corner_owner, position, cos, sin).reshape(-1, 8, 3)
    part_distance = np.linalg.norm(corners.mean(axis=1) - view.centre_world_m, axis=1)
    part_order = np.lexsort((-part_distance, pk.layers, pk.part_owner))
    part_rank = np.empty_like(part_order)
    part_rank[part_order] = np.arange(len(part_order))
    poly_order = np.lexsort((np.arange(len(pk.parts)), part_rank[pk.parts]))
    poly_order = poly_order[drawable[poly_order]]

    tables = np.stack([o.colours for o in kept])
    glow = np.stack([o.emissive for o in kept])
    sel_owner, sel_roles = pk.poly_owner[poly_order], pk.roles[poly_order]
    shade = AMBIENT + DIFFUSE * np.clip(normals[poly_order] @ SUN, 0.0, 1.0)
    shade = np.where(glow[sel_owner, sel_roles], 1.0, shade)
    fog = np.clip((distance - FOG_START_M) / (view.camera.far_m - FOG_START_M), 0.0, 1.0) * FOG_MAX
    fog_sel = fog[sel_owner][:, None]
    colour = tables[sel_owner, sel_roles] * shade[:, None] * (1.0 - fog_sel) + palette.HAZE * fog_sel
    colours = [tuple(c) for c in np.clip(np.rint(colour), 0, 255).astype(np.int64).tolist()]

    projected = project_polygons(view, view.to_camera(world), pk.starts, pk.counts, poly_order)
    polygons, kept_colours = [], []
    for points, col in zip(projected, colours, strict=True):
        if points is not None:
            polygons.append(points)
            kept_colours.append(col)

    solid_order = part_order[pk.solid[part_order]]
    label_world = _to_world(pk.label, pk.label_owner, position, cos, sin)
    return Assembly(
        objects=tuple(kept),
        distance_m=distance,
        polygons=polygons,
        colours=kept_colours,
        part_object=pk.part_owner[solid_order],
        part_label=pk.part_label[solid_order],
        part_corners_cam=view.to_camera(corners[solid_order].reshape(-1, 3)).reshape(-1, 8, 3),
        label_corners_cam=view.to_camera(label_world).reshape(-1, 8, 3),
    )
