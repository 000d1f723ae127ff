"""Lane belonging (``isIn``).

Default rules, per frame:

* **with a lane layout** (the source knows the lanes): an actor is in the lane its source gives
  (``Actor.lane_index``; the ego's from the layout); otherwise in the layout lane whose centre is
  laterally nearest, if it lies within that lane's half width. Lane centres are the layout's
  waypoints level with the ego, extrapolated straight along the ego heading.
* **without a layout**: lanes of width ``lanes.width`` are laid out around the ego's lane (centred
  on the ego); an actor is in lane ``k = floor(-y / width + 1/2)`` to the ego's right (``y`` to the
  left), or ``lane_index - ego lane_index`` when the source gives both; at most
  ``max_lanes_each_side`` lanes out. The frame's lanes are numbered 0 (leftmost used) up.
* **straddling** (``lanes.straddle``): an actor closer than ``straddle_max_distance`` whose
  lateral offset from its lane centre exceeds ``lane width / 2 - body width / 2`` (the body
  crosses the border) is also in the neighbouring lane on that side; the ego is also in its
  invading lane while a lane change is recorded.

Compat: the original's three relative lanes by the exclusive threshold (:func:`compat_lane_rows`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from roadscene2vec.extract.arrays import FrameBatch
from roadscene2vec.extract.config import ExtractionConfig
from roadscene2vec.extract.tables import RuleTables
from roadscene2vec.util.fast_numpy import hypot_below, nonzero_2d

_NONE = np.iinfo(np.int64).max // 4  # a lane offset that no real lane has


@dataclass(frozen=True, slots=True, eq=False)
class LaneAssignment:
    """Lanes of each entity slot.

    Attributes:
        primary: int64 ``[F, M]`` lane index within the frame (0 = leftmost), -1 none.
        second: int64 ``[F, M]`` neighbouring lane of a straddling entity, -1 none.
        count: int64 ``[F]`` lane nodes of each frame.
    """

    primary: np.ndarray
    second: np.ndarray
    count: np.ndarray


def assign_lanes(batch: FrameBatch, config: ExtractionConfig, tables: RuleTables) -> LaneAssignment:
    """Default-rule lane assignment for every slot of ``batch`` (see the module docstring)."""
    lanes = config.lanes
    # Padding slots hold NaN; zeros keep the integer casts below quiet (they are masked anyway).
    x = np.where(batch.valid, batch.xy_ego_m[..., 0], 0.0).astype(np.float64)
    y = np.where(batch.valid, batch.xy_ego_m[..., 1], 0.0).astype(np.float64)
    body = np.where(batch.valid, batch.width_m, 0.0).astype(np.float64)
    eligible = batch.valid & tables.lane_kinds[np.maximum(batch.kind, 0)]
    if lanes.straddle:
        near = hypot_below(x, y, config.metres(lanes.straddle_max_distance or 0.0))
    else:
        near = np.zeros(x.shape, dtype=bool)
    has = batch.lane_count > 0
    if batch.lane_center_y_m.shape[1] == 0 or not has.any():
        return _without_layout(batch, config, y, body, eligible, near)
    laid = _with_layout(batch, lanes.straddle, y, body, eligible, near)
    if has.all():  # every frame has its layout (ground truth): the inferred lanes would be discarded
        return laid
    free = _without_layout(batch, config, y, body, eligible, near)
    return LaneAssignment(
        primary=np.where(has[:, None], laid.primary, free.primary),
        second=np.where(has[:, None], laid.second, free.second),
        count=np.where(has, laid.count, free.count),
    )


def _with_layout(batch: FrameBatch, straddle: bool, y: np.ndarray, body: np.ndarray,
                 eligible: np.ndarray, near: np.ndarray) -> LaneAssignment:
    centre = batch.lane_center_y_m.astype(np.float64)
    width = batch.lane_width_m.astype(np.float64)
    count = batch.lane_count[:, None]
    source = batch.lane_index.copy()
    source[:, 0] = batch.ego_lane
    from_source = (source >= 0) & (source < count)
    primary = np.where(from_source & eligible, source, -1)
    # The lane containing the entity, for the eligible slots whose source gives none: only those
    # slots are measured against every lane (ground truth gives most slots their lane).
    f, m = nonzero_2d(eligible & ~from_source)
    if f.size:
        offset = np.abs(y[f, m][:, None] - centre[f])
        with np.errstate(invalid="ignore"):
            inside = offset <= width[f] / 2  # NaN (no such lane) compares False
        nearest = np.argmin(np.where(inside, offset, np.inf), axis=1)
        primary[f, m] = np.where(inside.any(axis=1), nearest, -1)
    # Each slot's lane by its flat position and np.take (there is at least one lane column here):
    # take_along_axis, a 2-D fancy index, took twice as long (2026-12-25).
    L = centre.shape[1]
    at = np.clip(primary, 0, L - 1) + (np.arange(centre.shape[0]) * L)[:, None]
    lean = y - np.take(centre, at)
    half = np.take(width, at) / 2 - body / 2
    second = np.where(lean > half, primary - 1, np.where(lean < -half, primary + 1, -1))
    second = np.where((primary >= 0) & near & (second >= 0) & (second < count), second, -1)
    if straddle:
        invading = batch.ego_invading_lane
        changing = (invading >= 0) & (invading < batch.lane_count) & (invading != primary[:, 0]) & eligible[:, 0]
        second[:, 0] = np.where(changing, invading, second[:, 0])
    return LaneAssignment(primary=primary, second=second, count=batch.lane_count.copy())


def _without_layout(batch: FrameBatch, config: ExtractionConfig, y: np.ndarray, body: np.ndarray,
                    eligible: np.ndarray, near: np.ndarray) -> LaneAssignment:
    width = config.metres(config.lanes.width or 1.0)
    most = config.lanes.max_lanes_each_side
    ego_lane = batch.ego_lane[:, None]
    from_source = (batch.lane_index >= 0) & (ego_lane >= 0)
    k = np.where(from_source, batch.lane_index - ego_lane, np.floor(-y / width + 0.5).astype(np.int64))
    k[:, 0] = 0
    ok = eligible & (np.abs(k) <= most)
    lean = y + k * width  # lateral offset from the centre of lane k (centred at -k * width)
    half = width / 2 - body / 2
    k2 = np.where(lean > half, k - 1, np.where(lean < -half, k + 1, _NONE))
    ok2 = ok & near & ~from_source & (k2 != _NONE) & (np.abs(k2) <= most)
    if config.lanes.straddle:
        invading = batch.ego_invading_lane - batch.ego_lane
        changing = (batch.ego_invading_lane >= 0) & (batch.ego_lane >= 0) & (invading != 0)
        changing &= (np.abs(invading) <= most) & ok[:, 0]
        k2[:, 0] = np.where(changing, invading, k2[:, 0])
        ok2[:, 0] = changing | ok2[:, 0]
    low = np.minimum(np.where(ok, k, _NONE), np.where(ok2, k2, _NONE)).min(axis=1)
    high = np.maximum(np.where(ok, k, -_NONE), np.where(ok2, k2, -_NONE)).max(axis=1)
    used = low != _NONE
    low = np.where(used, low, 0)
    return LaneAssignment(
        primary=np.where(ok, k - low[:, None], -1),
        second=np.where(ok2, k2 - low[:, None], -1),
        count=np.where(used, high - low + 1, 0),
    )


def compat_lane_rows(batch: FrameBatch, threshold: float) -> np.ndarray:
    """The original's lane of each actor slot: 0 left, 1 right, 2 middle (its insertion order).

    The lateral offset from the ego, ``-x sin(yaw_ego) + y cos(yaw_ego)`` in CARLA coordinates
    (positive = the ego's right), is compared with the exclusive ``threshold`` (its
    ``LANE_THRESHOLD``, in metres).

    Returns:
        int64 ``[F, M]`` (slot 0, the ego, is always in the middle lane).
    """
    carla = batch.carla
    assert carla is not None, "compat arrays are built by FrameBatch.from_frames for rules 'compat'"
    x, y = carla.xyz_m[..., 0], carla.xyz_m[..., 1]
    cos, sin = carla.yaw_cos[:, :1], carla.yaw_sin[:, :1]
    lateral = ((-x) * sin) + (y * cos)
    offset = lateral - lateral[:, :1]
    rows = np.where(offset < -threshold, 0, np.where(offset > threshold, 1, 2))
    rows[:, 0] = 2
    return rows
