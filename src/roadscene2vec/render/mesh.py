"""Meshes of the 3-D primitives: hexahedra ("boxes", possibly tapered) carrying flat decals.

A mesh lives in its object's local frame (origin at the box centre on the ground, ``x`` forward,
``y`` left, ``z`` up, metres). Each hexahedron is a convex *part*; its six faces are drawn with
back-face culling, so the visible faces of one part never overlap. *Decals* (windows, lamps,
wheels, plates) are flat polygons lying in the plane of a face; they are drawn right after that
face and only when it faces the camera. Because a decal stays in its face's plane it may extend
beyond the face (wheels hanging below a body) without ever covering a neighbouring face.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from roadscene2vec.render.palette import TRANSPARENT, Role

#: Corner order of a hexahedron: bottom (z0) then top (z1) ring, each right-rear, right-front,
#: left-front, left-rear.
FACES: dict[str, tuple[int, int, int, int]] = {
    "bottom": (0, 3, 2, 1),
    "top": (4, 5, 6, 7),
    "front": (1, 2, 6, 5),
    "rear": (0, 4, 7, 3),
    "right": (0, 1, 5, 4),
    "left": (3, 7, 6, 2),
}
_ANGLES = np.deg2rad(22.5 + 45.0 * np.arange(8))


@dataclass(frozen=True, slots=True, eq=False)
class Mesh:
    """An object's geometry in its local frame.

    Attributes:
        vertices: ``[V, 3]`` polygon vertices [m], polygons back to back.
        starts: ``[P]`` first vertex of each polygon.
        counts: ``[P]`` vertex count of each polygon.
        normals: ``[P, 3]`` unit outward normals.
        roles: ``[P]`` :class:`Role` of each polygon, or ``TRANSPARENT``.
        parents: ``[P]`` polygon whose orientation decides visibility (itself for faces).
        parts: ``[P]`` part index of each polygon.
        detail: ``[P]`` polygon is a detail, skipped when the object is tiny in the image.
        part_corners: ``[S, 8, 3]`` corners of each part.
        part_layers: ``[S]`` stacking layer: parts are drawn by layer, then far to near.
        part_solid: ``[S]`` the part hides what is behind it (used for occlusion).
        part_label: ``[S]`` the part belongs to the labelled silhouette of the object.
        label_box: ``[8, 3]`` corners of the 3-D box whose projection is the ground-truth box.
        radius_m: Radius of a sphere around ``label_box``'s centre holding every vertex [m].
        label_lo: ``[3]`` lower corner of ``label_box``'s bounds [m].
        label_hi: ``[3]`` upper corner [m].
    """

    vertices: np.ndarray
    starts: np.ndarray
    counts: np.ndarray
    normals: np.ndarray
    roles: np.ndarray
    parents: np.ndarray
    parts: np.ndarray
    detail: np.ndarray
    part_corners: np.ndarray
    part_layers: np.ndarray
    part_solid: np.ndarray
    part_label: np.ndarray
    label_box: np.ndarray
    radius_m: float
    label_lo: np.ndarray
    label_hi: np.ndarray


def _normal(points: np.ndarray) -> np.ndarray:
    # Newell's method: robust for any planar polygon, whatever its vertex count.
    nxt = np.roll(points, -1, axis=0)
    n = np.array([
        np.sum((points[:, 1] - nxt[:, 1]) * (points[:, 2] + nxt[:, 2])),
        np.sum((points[:, 2] - nxt[:, 2]) * (points[:, 0] + nxt[:, 0])),
        np.sum((points[:, 0] - nxt[:, 0]) * (points[:, 1] + nxt[:, 1])),
    ])
    return n / max(float(np.linalg.norm(n)), 1e-12)


class MeshBuilder:
    """Collects parts and decals, then freezes them into a :class:`Mesh`."""

    def __init__(self) -> None:
        self._polys: list[np.ndarray] = []
        self._normals: list[np.ndarray] = []
        self._roles: list[int] = []
        self._parents: list[int] = []
        self._parts: list[int] = []
        self._detail: list[bool] = []
        self._corners: list[np.ndarray] = []
        self._layers: list[int] = []
        self._solid: list[bool] = []
        self._label: list[bool] = []
        self._faces: list[dict[str, int]] = []

    def box(
        self,
        x: tuple[float, float],
        y: tuple[float, float],
        z: tuple[float, float],
        roles: int | dict[str, int],
        *,
        taper: tuple[float, float, float] = (0.0, 0.0, 0.0),
        shear_x: float = 0.0,
        layer: int = 0,
        solid: bool = True,
        label: bool = True,
    ) -> int:
        """Add a hexahedron part and return its index.

        Args:
            x: ``(rear, front)`` extent of the bottom face [m].
            y: ``(right, left)`` extent of the bottom face [m].
            z: ``(bottom, top)`` heights [m].
            roles: One role for every face, or a mapping face name -> role with ``"*"`` as the
                default (face names as in :data:`FACES`).
            taper: Insets of the top face ``(front, rear, side)`` [m] (a car cabin's slope).
            shear_x: Forward shift of the top face [m] (a leaning rider).
            layer: Stacking layer (higher layers are drawn after lower ones).
            solid: The part hides what lies behind it.
            label: The part counts towards the object's labelled silhouette.
        """
        (x0, x1), (y0, y1), (z0, z1) = x, y, z
        front, rear, side = taper
        tx0, tx1 = x0 + rear + shear_x, x1 - front + shear_x
        corners = np.array([
            [x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0],
            [tx0, y0 + side, z1], [tx1, y0 + side, z1], [tx1, y1 - side, z1], [tx0, y1 - side, z1],
        ], dtype=np.float64)
        part = len(self._corners)
        centre = corners.mean(axis=0)
        faces: dict[str, int] = {}
        for name, index in FACES.items():
            if isinstance(roles, dict):
                role = roles.get(name, roles.get("*", TRANSPARENT))
            else:
                role = roles
            points = corners[list(index)]
            normal = _normal(points)
            if np.dot(normal, points.mean(axis=0) - centre) < 0:
                normal = -normal
            faces[name] = self._add(points, normal, int(role), None, part, False)
        self._corners.append(corners)
        self._layers.append(layer)
        self._solid.append(solid)
        self._label.append(label)
        self._faces.append(faces)
        return part

    def decal(self, part: int, face: str, points: np.ndarray, role: int, *, detail: bool = True) -> None:
        """Add a flat polygon lying in ``face`` of ``part`` (``points``: ``[N, 3]`` [m], convex)."""
        parent = self._faces[part][face]
        self._add(np.asarray(points, dtype=np.float64), self._normals[parent], int(role), parent, part, detail)

    def _add(self, points: np.ndarray, normal: np.ndarray, role: int, parent: int | None, part: int,
             detail: bool) -> int:
        index = len(self._polys)
        self._polys.append(points)
        self._normals.append(normal)
        self._roles.append(role)
        self._parents.append(index if parent is None else parent)
        self._parts.append(part)
        self._detail.append(detail)
        return index

    def build(self, label_box: np.ndarray) -> Mesh:
        """Freeze the collected geometry (arrays are made read-only).

        Args:
            label_box: ``[8, 3]`` corners of the object's labelled 3-D box (corner order of
                :data:`FACES`).
        """
        vertices = np.concatenate(self._polys, axis=0)
        label_box = np.asarray(label_box, dtype=np.float64)
        centre = label_box.mean(axis=0)
        radius = float(np.sqrt(((np.concatenate([vertices, label_box]) - centre) ** 2).sum(axis=1).max()))
        counts = np.array([len(p) for p in self._polys], dtype=np.int64)
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
        mesh = Mesh(
            vertices=vertices,
            starts=starts,
            counts=counts,
            normals=np.array(self._normals),
            roles=np.array(self._roles, dtype=np.int64),
            parents=np.array(self._parents, dtype=np.int64),
            parts=np.array(self._parts, dtype=np.int64),
            detail=np.array(self._detail, dtype=bool),
            part_corners=np.array(self._corners),
            part_layers=np.array(self._layers, dtype=np.int64),
            part_solid=np.array(self._solid, dtype=bool),
            part_label=np.array(self._label, dtype=bool),
            label_box=label_box,
            radius_m=radius,
            label_lo=label_box.min(axis=0),
            label_hi=label_box.max(axis=0),
        )
        for value in (mesh.vertices, mesh.starts, mesh.counts, mesh.normals, mesh.roles, mesh.parents,
                      mesh.parts, mesh.detail, mesh.part_corners, mesh.part_layers, mesh.part_solid,
                      mesh.part_label, mesh.label_box, mesh.label_lo, mesh.label_hi):
            value.setflags(write=False)
        return mesh


def box_corners(x: tuple[float, float], y: tuple[float, float], z: tuple[float, float]) -> np.ndarray:
    """Corners ``[8, 3]`` of an axis-aligned box in the corner order of :data:`FACES`."""
    (x0, x1), (y0, y1), (z0, z1) = x, y, z
    return np.array([[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0],
                     [x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]], dtype=np.float64)


def rect_x(x: float, y: tuple[float, float], z: tuple[float, float]) -> np.ndarray:
    """Rectangle in the plane ``x = const`` (front/rear faces): ``[4, 3]``."""
    return np.array([[x, y[0], z[0]], [x, y[1], z[0]], [x, y[1], z[1]], [x, y[0], z[1]]])


def rect_y(y: float, x: tuple[float, float], z: tuple[float, float]) -> np.ndarray:
    """Rectangle in the plane ``y = const`` (side faces): ``[4, 3]``."""
    return np.array([[x[0], y, z[0]], [x[1], y, z[0]], [x[1], y, z[1]], [x[0], y, z[1]]])


def disc_y(y: float, xc: float, zc: float, radius: float) -> np.ndarray:
    """Octagon in the plane ``y = const`` (a wheel seen from the side): ``[8, 3]``."""
    return np.stack([xc + radius * np.cos(_ANGLES), np.full(8, y), zc + radius * np.sin(_ANGLES)], axis=1)


def disc_x(x: float, yc: float, zc: float, radius: float, sides: int = 8) -> np.ndarray:
    """Regular polygon in the plane ``x = const`` (a lamp or sign plate): ``[sides, 3]``."""
    angles = np.deg2rad(180.0 / sides + 360.0 / sides * np.arange(sides))
    if sides == 3:  # yield sign: point down
        angles = np.deg2rad([90.0, 210.0, 330.0]) + np.pi
    return np.stack([np.full(sides, x), yc + radius * np.cos(angles), zc + radius * np.sin(angles)], axis=1)


def slab_y(y: float, a: tuple[float, float], b: tuple[float, float], width: float) -> np.ndarray:
    """A bar of ``width`` [m] from point ``a`` to ``b`` (``(x, z)`` pairs) in the plane ``y = const``."""
    ax, az = a
    bx, bz = b
    length = max(float(np.hypot(bx - ax, bz - az)), 1e-9)
    nx, nz = -(bz - az) / length * width / 2, (bx - ax) / length * width / 2
    return np.array([[ax + nx, y, az + nz], [bx + nx, y, bz + nz], [bx - nx, y, bz - nz], [ax - nx, y, az - nz]])


__all__ = ["FACES", "Mesh", "MeshBuilder", "Role", "box_corners", "disc_x", "disc_y", "rect_x", "rect_y", "slab_y"]
