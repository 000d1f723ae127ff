"""Painted lane lines from the dash-cam image, for lanes that follow the road rather than the ego.

Lanes inferred from lateral offsets are centred on the ego, which is wrong while it changes lanes
(it is off-centre and yawed, so everything ahead shifts sideways). With a camera model the road
can be looked at from above instead:

1. The image is warped to a metric bird's-eye grid (``x`` 5-45 m ahead, ``y`` ±12 m, 0.1 m per
   cell) through the ground homography; detection boxes are blanked first (white cars).
2. Bright, unsaturated cells are marking candidates.
3. The road direction ``θ`` (relative to the ego heading) is the angle whose lateral offsets
   ``o = y - x·tan θ`` pile up most sharply (a 1-D Hough transform over ±10°).
4. Peaks of the offset histogram are the lines, at the ego's position; consecutive lines 2.5-5 m
   apart with asphalt between them (not a grass median) bound a lane. The lane containing the
   ego is its lane; lanes are collected outwards from it while that holds.

The result is only trusted when the ego's lane is bounded on both sides; otherwise ``None`` and
the caller falls back to lateral offsets. Straight-road model: fine within ~40 m on motorway
curves, meaningless inside junctions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from roadscene2vec.images.bev_camera import CameraBev

_RES_M = 0.1
_X_RANGE_M = (5.0, 45.0)
_Y_HALF_M = 12.0
_ANGLES_RAD = np.radians(np.arange(-10.0, 10.01, 0.25))


@dataclass(frozen=True, slots=True)
class LaneLines:
    """Lane lines found in one image (ego frame).

    Attributes:
        road_heading_rad: Direction of the lines relative to the ego heading [rad] (CCW).
        offsets_m: Lateral offsets of the lines at the ego (``x = 0``), left to right [m].
        ego_lane: Index (0 = leftmost) of the lane, between ``offsets_m[k]`` and
            ``offsets_m[k + 1]``, that contains the ego.
        open_left: More road may lie beyond the leftmost line (out of view), as opposed to a
            road edge or a median.
        open_right: The same on the right.
    """

    road_heading_rad: float
    offsets_m: tuple[float, ...]
    ego_lane: int
    open_left: bool = True
    open_right: bool = True

    @property
    def centres_m(self) -> np.ndarray:
        """Lateral offsets of the lane centres at the ego [m], left to right, ``[L]``."""
        o = np.asarray(self.offsets_m)
        return (o[:-1] + o[1:]) / 2.0

    @property
    def widths_m(self) -> np.ndarray:
        """Lane widths [m], ``[L]``."""
        return -np.diff(np.asarray(self.offsets_m))

    def lateral_of(self, xy_m: np.ndarray) -> np.ndarray:
        """Offsets ``o = y - x·tan θ`` of points ``[P, 2]``, comparable with :attr:`offsets_m`."""
        xy = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
        return xy[:, 1] - xy[:, 0] * math.tan(self.road_heading_rad)

    def lane_of(self, xy_m: np.ndarray, extra_lanes: int = 2) -> np.ndarray:
        """Lane index of each point ``[P]``: detected lanes, extended on open sides by
        ``extra_lanes`` of the outer widths (so it may be negative); ``-999`` beyond."""
        o = self.lateral_of(xy_m)
        bounds = np.asarray(self.offsets_m)
        w_left, w_right = self.widths_m[0], self.widths_m[-1]
        n_left = extra_lanes if self.open_left else 0
        n_right = extra_lanes if self.open_right else 0
        left = bounds[0] + w_left * np.arange(n_left, 0, -1)
        right = bounds[-1] - w_right * np.arange(1, n_right + 1)
        edges = np.concatenate([left, bounds, right])  # decreasing
        k = np.searchsorted(-edges, -o) - 1 - n_left
        inside = (o <= edges[0]) & (o >= edges[-1])
        return np.where(inside, k, -999)


def top_view(image: np.ndarray, boxes_xyxy_px: np.ndarray, bev: CameraBev) -> tuple[np.ndarray, np.ndarray]:
    """Bird's-eye masks ``[rows, cols]`` (row 0 = far, col 0 = left): marking candidates, asphalt."""
    import cv2

    clean = image.copy()
    for x0, y0, x1, y1 in np.asarray(boxes_xyxy_px, dtype=np.int64).reshape(-1, 4).tolist():
        clean[max(y0, 0):y1 + 1, max(x0, 0):x1 + 1] = 0
    far, near = _X_RANGE_M[1], _X_RANGE_M[0]
    cols, rows = int(2 * _Y_HALF_M / _RES_M), int((far - near) / _RES_M)
    grid_to_ground = np.array([[0.0, -_RES_M, far], [-_RES_M, 0.0, _Y_HALF_M], [0.0, 0.0, 1.0]])
    warp = bev.ground_to_image() @ grid_to_ground
    top = cv2.warpPerspective(clean, warp, (cols, rows), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP)
    hsv = cv2.cvtColor(top, cv2.COLOR_BGR2HSV)
    sat, val = hsv[..., 1], hsv[..., 2]
    return (val > 170) & (sat < 60), (val > 40) & (val <= 170) & (sat < 60)


def find_lane_lines(image: np.ndarray, bev: CameraBev, boxes_xyxy_px: np.ndarray | None = None, *,
                    min_cells: int = 12, min_lane_m: float = 2.5, max_lane_m: float = 5.0) -> LaneLines | None:
    """The lane lines of one BGR image, or ``None`` when the ego's lane is not bounded on both sides.

    Args:
        image: ``[H, W, 3]`` uint8 BGR.
        bev: The camera's ground projection.
        boxes_xyxy_px: Detection boxes to blank (vehicles can be white).
        min_cells: Marking cells a line needs (0.01 m² each).
        min_lane_m: Narrowest lane accepted [m].
        max_lane_m: Widest lane accepted [m].
    """
    mask, asphalt = top_view(image, np.zeros((0, 4)) if boxes_xyxy_px is None else boxes_xyxy_px, bev)
    rows, cols = np.nonzero(mask)
    if len(rows) < 2 * min_cells:
        return None
    x = _X_RANGE_M[1] - rows * _RES_M
    y = _Y_HALF_M - cols * _RES_M
    edges = np.arange(-15.0, 15.0 + _RES_M, _RES_M)
    best = None
    for angle in _ANGLES_RAD:
        hist, _ = np.histogram(y - x * math.tan(angle), bins=edges)
        score = float(np.dot(hist, hist))
        if best is None or score > best[0]:
            best = (score, float(angle), hist)
    _, angle, hist = best
    smooth = np.convolve(hist, np.ones(3), mode="same")
    peaks = [i for i in range(1, len(smooth) - 1)
             if smooth[i] >= min_cells and smooth[i] >= smooth[i - 1] and smooth[i] > smooth[i + 1]]
    centres = (edges[:-1] + edges[1:]) / 2.0
    lines: list[float] = []
    for i in sorted(peaks, key=lambda i: -smooth[i]):  # strongest first, at least 1.5 m apart
        if all(abs(centres[i] - other) >= 1.5 for other in lines):
            lines.append(float(centres[i]))
    lines.sort(reverse=True)  # left (positive y) to right
    grid_rows, grid_cols = np.indices(asphalt.shape)
    cell_o = (_Y_HALF_M - grid_cols * _RES_M) - (_X_RANGE_M[1] - grid_rows * _RES_M) * math.tan(angle)

    def paved(left: float, right: float) -> bool | None:
        between = (cell_o < left - 0.3) & (cell_o > right + 0.3)
        return float(asphalt[between].mean()) >= 0.5 if between.sum() > 50 else None  # None: not seen

    def is_lane(left: float, right: float) -> bool:
        return min_lane_m <= left - right <= max_lane_m and bool(paved(left, right))

    # Collect lanes outwards from the one that contains the ego.
    ego = next((k for k in range(len(lines) - 1) if lines[k] >= 0.0 > lines[k + 1]), None)
    if ego is None or not is_lane(lines[ego], lines[ego + 1]):
        return None
    lo, hi = ego, ego + 1
    while lo > 0 and is_lane(lines[lo - 1], lines[lo]):
        lo -= 1
    while hi < len(lines) - 1 and is_lane(lines[hi], lines[hi + 1]):
        hi += 1
    # Beyond the outer lines: asphalt, or nothing seen, may hold more lanes; grass does not.
    open_left = paved(lines[lo] + max_lane_m, lines[lo]) is not False
    open_right = paved(lines[hi], lines[hi] - max_lane_m) is not False
    return LaneLines(angle, tuple(lines[lo:hi + 1]), ego - lo, open_left, open_right)


@dataclass(frozen=True, slots=True, eq=False)
class LaneLineAssignment:
    """Lanes of a frame's road users derived from its lane lines.

    Attributes:
        layout: Lane layout of the frame (lanes left to right; detected ones plus the
            extrapolated lanes some road user needed).
        actor_lanes: Lane index per road user (``None`` outside every lane).
        ego_offset_m: The ego's lateral offset from its lane centre [m] (positive = left).
        invading_lane: Lane the ego is moving into: the neighbour on the side it is drifting to,
            while it is more than ``invading_offset_m`` off its lane centre and moving away from it
            (the simulators record the target lane of a lane change the same way).
    """

    layout: object
    actor_lanes: tuple[int | None, ...]
    ego_offset_m: float
    invading_lane: int | None


def assign_from_lines(lines: LaneLines, actor_xy_m: np.ndarray, *, invading_offset_m: float = 0.25,
                      previous_offset_m: float | None = None, lookahead_m: float = 50.0) -> LaneLineAssignment:
    """Lane layout and lane indices of a frame's actors from its lane lines (ego frame, ego at 0).

    Args:
        lines: The frame's lane lines.
        actor_xy_m: ``[A, 2]`` positions of the road users (ego frame).
        invading_offset_m: Offset from the lane centre [m] beyond which a drifting ego changes lanes.
        previous_offset_m: The ego's lane offset one frame earlier, if known; the ego only invades
            a lane while its offset grows (moving away from its lane centre).
        lookahead_m: Distance of the ``ahead`` waypoint of each lane [m].
    """
    from roadscene2vec.types import Lane, LaneLayout, Waypoint

    raw = lines.lane_of(actor_xy_m) if len(actor_xy_m) else np.zeros(0, dtype=np.int64)
    known = raw[raw != -999]
    lo = min(int(known.min()) if known.size else 0, 0)
    hi = max(int(known.max()) if known.size else 0, len(lines.widths_m) - 1)
    centres, widths = lines.centres_m, lines.widths_m
    slope = math.tan(lines.road_heading_rad)
    lanes = []
    for k in range(lo, hi + 1):
        if k < 0:
            centre, width = centres[0] + widths[0] * -k, widths[0]
        elif k >= len(centres):
            centre, width = centres[-1] - widths[-1] * (k - len(centres) + 1), widths[-1]
        else:
            centre, width = centres[k], widths[k]
        here = Waypoint((0.0, float(centre), 0.0), width_m=float(width))
        ahead = Waypoint((lookahead_m, float(centre + lookahead_m * slope), 0.0), width_m=float(width))
        lanes.append(Lane(k - lo, here, (ahead,)))
    ego = lines.ego_lane - lo
    offset = float(-centres[lines.ego_lane])  # ego at o = 0
    invading = None
    growing = previous_offset_m is None or abs(offset) > abs(previous_offset_m)
    if abs(offset) > invading_offset_m and growing:
        side = ego - 1 if offset > 0 else ego + 1
        invading = side if 0 <= side < len(lanes) else None
    actor_lanes = tuple(None if r == -999 else int(r) - lo for r in raw.tolist())
    return LaneLineAssignment(LaneLayout(tuple(lanes), ego), actor_lanes, offset, invading)
