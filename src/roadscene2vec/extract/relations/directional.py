"""Directional relations: which angular sector of a reference actor A another node B lies in.

Default rules: ``(u, v)`` is B's position relative to A in A's heading frame (``u`` ahead, ``v``
to A's left); the angle ``atan2(v, u)`` in degrees, taken in ``[0, 360)`` (0 = straight ahead,
counter-clockwise positive), falls in exactly one half-open sector ``[from, to)``, so each ordered
pair gets at most one edge. Coincident positions get none.

Compat: the original's CARLA angle ``degrees(atan2(displacement)) - degrees(atan2(heading))``,
shifted into ``[0, 360)``, in CARLA's left-handed frame (90 = A's right), matched against every
inclusive range (see :mod:`roadscene2vec.extract.compat`).
"""

from __future__ import annotations

import math

import numpy as np

from roadscene2vec.extract.tables import RuleTables


def sector_relation(u: np.ndarray, v: np.ndarray, allowed: np.ndarray, tables: RuleTables) -> np.ndarray:
    """Relation index of B's sector for each pair (-1 for none), default rules.

    Args:
        u: B ahead of A, A's frame [m].
        v: B to A's left, A's frame [m].
        allowed: Pairs that get directional relations (closer than the gate, not coincident).
        tables: Compiled config.

    Returns:
        int64 relation indices, shape of ``u``.
    """
    if tables.octants:
        index = _octant(u, v)
    else:
        angle = np.remainder(np.degrees(np.arctan2(v, u, dtype=np.float64)), 360.0)
        angle = np.where(angle >= 360.0, 0.0, angle)  # a tiny negative angle rounds to 360
        index = np.searchsorted(tables.sector_bounds_deg, angle, side="right") - 1
    rel = tables.sector_rel[index]
    return np.where(allowed, rel, -1)


def _octant(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Index ``k`` of the half-open sector ``[45 k, 45 (k + 1))`` deg, by comparisons only.

    The upper half-plane (angles in ``[0, 180)``) is ``v > 0``, or ``v == 0`` with ``u > 0``; the
    lower half is mapped onto it by a half turn, which moves each sector by exactly four.
    """
    upper = (v > 0) | ((v == 0) & (u > 0))
    uu = np.where(upper, u, -u)
    vv = np.where(upper, v, -v)
    # uu > 0: [0, 45) when vv < uu, else [45, 90); uu <= 0: [90, 135) when vv > -uu, else [135, 180).
    k = np.where(uu > 0, (vv >= uu).astype(np.int8), (vv <= -uu).astype(np.int8) + np.int8(2))
    return k + np.int8(4) * (~upper).astype(np.int8)


def compat_angles_deg(dx: np.ndarray, dy: np.ndarray, yaw_term_deg: np.ndarray,
                      bounds_deg: np.ndarray) -> np.ndarray:
    """The original's CARLA angle of displacement ``(dx, dy)`` seen from a heading, in ``[0, 360)``.

    Computed with numpy, then recomputed with Python's ``math`` wherever the result lies within
    1e-6 deg of a range bound: numpy's ``arctan2`` can differ from libm's by an ulp, and the
    original's integer coordinates put many angles exactly on a bound.

    Args:
        dx, dy: Displacement from A to B, CARLA frame [m] (float64, not both zero).
        yaw_term_deg: ``degrees(atan2(sin yaw_A, cos yaw_A))`` per pair.
        bounds_deg: Every range bound of the config.

    Returns:
        float64 angles, shape of ``dx``.
    """
    norm = np.sqrt(dx * dx + dy * dy)
    with np.errstate(invalid="ignore", divide="ignore"):
        deg = np.degrees(np.arctan2(dy / norm, dx / norm)) - yaw_term_deg
    deg = np.remainder(np.where(deg < 0, deg + 360.0, deg), 360.0)
    marks = np.unique(np.concatenate([bounds_deg, [0.0, 360.0]]))
    near = np.zeros(deg.shape, dtype=bool)
    for mark in marks:
        near |= np.abs(deg - mark) < 1e-6
    for index in zip(*np.nonzero(near & (norm > 0)), strict=True):
        deg[index] = _exact_angle(float(dx[index]), float(dy[index]), float(yaw_term_deg[index]))
    return deg


def _exact_angle(dx: float, dy: float, yaw_term_deg: float) -> float:
    norm = math.sqrt(dx**2 + dy**2)  # the original's expression, operation for operation
    deg = math.degrees(math.atan2(dy / norm, dx / norm)) - yaw_term_deg
    if deg < 0:
        deg += 360.0
    return deg % 360.0
