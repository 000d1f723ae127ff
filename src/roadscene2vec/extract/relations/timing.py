"""Timing: time to collision and time headway between two road users, as binned relations.

Both are computed per pair in the ego frame (``x`` along the ego heading, ``y`` to its left),
with each body approximated by its bounding box projected on those axes (a box of length ``l``,
width ``w`` and relative heading ``h`` covers ``l |cos h| + w |sin h|`` along ``x``).

* **TTC**: the relative motion is extrapolated at constant velocity. The two boxes touch when
  they overlap along both axes; along each axis the overlap is a time interval of a 1-D linear
  motion, so the contact time is the later of the two entries, if it comes before the earlier
  exit. Boxes overlapping now have TTC 0. Pairs that never touch get no relation.
* **Headway**: for two road users heading within ``max_heading_diff_deg`` of each other, in the
  same lane (the lane assignment's primary lane, or overlapping laterally), the follower's time
  to cover the bumper-to-bumper gap at its own speed, while it drives faster than
  ``min_follow_speed_mps`` and the gap does not open faster than ``max_opening_speed_mps``
  (the risk labeller's car-following conditions, ``generate/risk.py``).

With ``timing.ttc_model: path`` both follow the risk labeller instead (``safety/risk.py``), so
the graph carries the measures the risk labels are made of: between vehicles heading the same
way, TTC is the bumper-to-bumper gap over the closing speed and headway is measured only while
one is *in the other's path* (the boxes overlap laterally, or one of them is changing into the
other's lane: the ego's recorded lane-change target is the other's lane, or a neighbour signals;
a car level with it in that lane is a side conflict, not a following one). A car merely driving
beside in the next lane gets no TTC, however it drifts. Every other pair (crossing traffic,
pedestrians) keeps the contact time.

Both relations are symmetric (the same relation in both directions), like proximity.

Unknown velocities (NaN; image sources, see ``types.Actor.velocity_mps``): a pair whose relative
velocity is unknown gets neither relation (the rule masks it out). TTC needs only the relative
velocity, so frames without the ego's own speed (a dash-cam clip without a recorded speed) still
get TTC; headway needs the follower's ground speed, so where that is unknown (NaN) there is none.
"""

from __future__ import annotations

import numpy as np

from roadscene2vec.extract.tables import RuleTables

#: Relative speeds below this are treated as no motion along an axis [m/s].
_STILL_MPS = 1e-3


def extent_along_axes(length_m: np.ndarray, width_m: np.ndarray, heading_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Half extents ``(ex, ey)`` [m] of boxes along the ego frame's x and y axes (same shapes)."""
    c, s = np.abs(np.cos(heading_rad)), np.abs(np.sin(heading_rad))
    return 0.5 * (length_m * c + width_m * s), 0.5 * (length_m * s + width_m * c)


def _overlap_interval(offset_m: np.ndarray, speed_mps: np.ndarray, reach_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Times ``[enter, exit]`` [s] when ``|offset + speed t| <= reach`` (``-inf, inf`` or empty)."""
    moving = np.abs(speed_mps) > _STILL_MPS
    safe = np.where(moving, speed_mps, 1.0)
    t1 = (-reach_m - offset_m) / safe
    t2 = (reach_m - offset_m) / safe
    inside = np.abs(offset_m) <= reach_m
    enter = np.where(moving, np.minimum(t1, t2), np.where(inside, -np.inf, np.inf))
    leave = np.where(moving, np.maximum(t1, t2), np.where(inside, np.inf, -np.inf))
    return enter, leave


def time_to_collision(dx_m: np.ndarray, dy_m: np.ndarray, dvx_mps: np.ndarray, dvy_mps: np.ndarray,
                      reach_x_m: np.ndarray, reach_y_m: np.ndarray) -> np.ndarray:
    """Constant-velocity time to contact of two boxes [s]; ``inf`` when they never touch.

    Args:
        dx_m, dy_m: Position of the second body relative to the first, ego frame [m], shape ``[P]``.
        dvx_mps, dvy_mps: Velocity of the second relative to the first, ego frame [m/s].
        reach_x_m, reach_y_m: Sum of the two bodies' half extents along each axis [m].

    Returns:
        float64 ``[P]``: 0 for boxes overlapping now, the contact time for approaching pairs,
        ``inf`` otherwise.
    """
    ex, lx = _overlap_interval(dx_m.astype(np.float64), dvx_mps.astype(np.float64), reach_x_m)
    ey, ly = _overlap_interval(dy_m.astype(np.float64), dvy_mps.astype(np.float64), reach_y_m)
    enter = np.maximum(np.maximum(ex, ey), 0.0)
    leave = np.minimum(lx, ly)
    return np.where(enter <= leave, enter, np.inf)


def _signals_into(lane_from: np.ndarray, lane_to: np.ndarray, blink: np.ndarray) -> np.ndarray:
    """True where a road user in ``lane_from`` signals towards the neighbouring ``lane_to``.

    Lane 0 is the leftmost, so a left blinker (+1) points at ``lane_from - 1``.
    """
    known = (lane_from >= 0) & (lane_to >= 0)
    return known & (((lane_to == lane_from - 1) & (blink == 1)) | ((lane_to == lane_from + 1) & (blink == -1)))


def path_pairs(dx_m: np.ndarray, dy_m: np.ndarray, width_i_m: np.ndarray, width_j_m: np.ndarray,
               length_i_m: np.ndarray, length_j_m: np.ndarray, lane_i: np.ndarray, lane_j: np.ndarray,
               second_i: np.ndarray, second_j: np.ndarray, blink_i: np.ndarray | None, blink_j: np.ndarray | None,
               *, min_gap_m: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
    """Bumper gaps [m] and the risk labeller's in-path test of pairs (``ttc_model: path``), each ``[P]``.

    A pair is in path when the bodies overlap laterally (``|dy| < (w_i + w_j) / 2``), or when one
    is changing into the other's lane (its lane-change target, ``second``, is the other's lane, or
    it signals from the next lane towards it) while the gap exceeds ``min_gap_m`` (level with it:
    a side conflict).

    Args:
        dx_m, dy_m: Position of ``j`` relative to ``i`` (ego frame) [m].
        width_i_m, width_j_m, length_i_m, length_j_m: Body sizes [m].
        lane_i, lane_j: Primary lanes (-1 none); ``second_i``, ``second_j``: lane-change targets (-1 none).
        blink_i, blink_j: +1 signalling left, -1 right, 0 neither; ``None`` when unknown.
    """
    overlap = np.abs(dy_m) < 0.5 * (width_i_m + width_j_m)
    merging = ((second_i >= 0) & (second_i == lane_j)) | ((second_j >= 0) & (second_j == lane_i))
    if blink_i is not None and blink_j is not None:
        merging |= _signals_into(lane_j, lane_i, blink_j) | _signals_into(lane_i, lane_j, blink_i)
    gap = np.abs(dx_m) - 0.5 * (length_i_m + length_j_m)
    return gap, overlap | (merging & (gap > min_gap_m))


def path_time_to_collision(dx_m: np.ndarray, dvx_mps: np.ndarray, gap_m: np.ndarray, in_path: np.ndarray,
                           *, min_gap_m: float = 0.05) -> np.ndarray:
    """Car-following time to collision [s] of in-path pairs (the risk labeller's TTC); ``inf`` elsewhere.

    Args:
        dx_m: Longitudinal position of ``j`` relative to ``i`` (ego frame) [m], ``[P]``.
        dvx_mps: Longitudinal velocity of ``j`` relative to ``i`` [m/s].
        gap_m: Bumper-to-bumper gap ``|dx| - (l_i + l_j) / 2`` [m].
        in_path: bool ``[P]``: one of the two is in the other's path.
        min_gap_m: Gaps up to this count as touching (TTC 0).

    Returns:
        float64 ``[P]``: 0 for touching pairs, ``gap / closing speed`` while closing, ``inf`` otherwise.
    """
    closing = np.where(dx_m > 0, -dvx_mps, dvx_mps).astype(np.float64)  # rear minus front speed
    ttc = np.where(closing > 0, gap_m / np.where(closing > 0, closing, 1.0), np.inf)
    ttc = np.where(gap_m <= min_gap_m, 0.0, ttc)
    return np.where(in_path, ttc, np.inf)


def time_headway(dx_m: np.ndarray, dvx_mps: np.ndarray, speed_i_mps: np.ndarray, speed_j_mps: np.ndarray,
                 reach_x_m: np.ndarray, following: np.ndarray, *, min_speed_mps: float,
                 max_opening_mps: float) -> np.ndarray:
    """Time headway of the follower of each pair [s]; ``inf`` where the pair is not following.

    Args:
        dx_m: Longitudinal position of ``j`` relative to ``i`` (ego frame) [m], ``[P]``.
        dvx_mps: Longitudinal velocity of ``j`` relative to ``i`` [m/s].
        speed_i_mps, speed_j_mps: Ground speeds of ``i`` and ``j`` [m/s] (NaN unknown: no headway).
        reach_x_m: Sum of the half lengths along x [m] (the gap is ``|dx| - reach``).
        following: bool ``[P]``: same lane and similar heading.
        min_speed_mps: The follower must drive faster than this.
        max_opening_mps: The gap must not open faster than this.
    """
    j_ahead = dx_m > 0
    rear_speed = np.where(j_ahead, speed_i_mps, speed_j_mps).astype(np.float64)
    opening = np.where(j_ahead, dvx_mps, -dvx_mps)  # leader's speed minus follower's
    gap = np.maximum(np.abs(dx_m) - reach_x_m, 0.0)
    ok = following & np.isfinite(rear_speed) & (rear_speed > min_speed_mps) & (opening <= max_opening_mps)
    return np.where(ok, gap / np.where(ok, rear_speed, 1.0), np.inf)


def timing_bins(time_s: np.ndarray, allowed: np.ndarray, bounds_s: np.ndarray, relations: np.ndarray) -> np.ndarray:
    """Relation index of the first bin with ``time < bound`` (-1 for none or not allowed).

    Args:
        time_s: Times [s], any shape (``inf`` = no conflict).
        allowed: Pairs that get the relation.
        bounds_s: Ascending bin bounds ``[B]`` [s].
        relations: ``[B + 1]`` relation per bin, the last -1 (see :class:`RuleTables`).
    """
    bins = np.zeros(time_s.shape, dtype=np.int8)
    for bound in bounds_s:
        bins += time_s >= bound
    bins = np.where(allowed, bins, np.int8(len(bounds_s)))
    return relations[bins]


def timing_relations(tables: RuleTables, allowed: np.ndarray, dx_m: np.ndarray, dy_m: np.ndarray,
                     dvx_mps: np.ndarray, dvy_mps: np.ndarray, reach_x_m: np.ndarray, reach_y_m: np.ndarray,
                     speed_i_mps: np.ndarray, speed_j_mps: np.ndarray, following: np.ndarray, *,
                     min_speed_mps: float, max_opening_mps: float,
                     path: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """TTC and headway relation indices of the pairs (``-1`` for none), each ``[P]``.

    ``path``, for ``ttc_model: path``: ``(car_following, gap_m, in_path)`` bool/float/bool ``[P]``;
    car-following pairs (aligned vehicles) take :func:`path_time_to_collision`, the others the
    contact time. ``following`` is then expected to be ``car_following & in_path``.
    """
    ttc_rel = np.full(dx_m.shape, -1, dtype=np.int64)
    headway_rel = np.full(dx_m.shape, -1, dtype=np.int64)
    if tables.ttc_max_s.size:
        ttc = time_to_collision(dx_m, dy_m, dvx_mps, dvy_mps, reach_x_m, reach_y_m)
        if path is not None:
            car_following, gap_m, in_path = path
            ttc = np.where(car_following, path_time_to_collision(dx_m, dvx_mps, gap_m, in_path), ttc)
        ttc_rel = timing_bins(ttc, allowed, tables.ttc_max_s, tables.ttc_rel)
    if tables.headway_max_s.size:
        headway = time_headway(dx_m, dvx_mps, speed_i_mps, speed_j_mps, reach_x_m, following & allowed,
                               min_speed_mps=min_speed_mps, max_opening_mps=max_opening_mps)
        headway_rel = timing_bins(headway, allowed, tables.headway_max_s, tables.headway_rel)
    return ttc_rel, headway_rel
