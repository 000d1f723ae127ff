"""Calibration of the original BEV parameters from lane-line points (``rs2v calibrate-bev``).

The original tool asks the user to click the horizon, tune ``proj_ratio`` by eye until the lane
lines look parallel, then click a dash (10 ft long) and the neighbouring lane line (12 ft away).
Here the same quantities are computed from points:

* the horizon row is where the two lane lines meet (their vanishing point);
* ``proj_ratio`` is the odd integer that makes the two warped lines most nearly parallel;
* ``xscale`` = lane width [ft] / horizontal distance of the warped lines at the bottom row;
* ``yscale`` = dash length [ft] / vertical extent of the warped dash.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from roadscene2vec.errors import ConfigError
from roadscene2vec.images.bev_original import OriginalBev

Segment = tuple[float, float, float, float]


@dataclass(frozen=True, slots=True)
class CalibrationResult:
    """Calibrated parameters plus the residual error of the fit.

    Attributes:
        bev: The parameters, ready to be saved as ``bev.json``.
        horizon_row_px: The estimated horizon row in the original image [px].
        parallel_error_deg: Angle between the two warped lane lines [deg] (0 = parallel).
    """

    bev: OriginalBev
    horizon_row_px: float
    parallel_error_deg: float


def _intersection_row(a: Segment, b: Segment) -> float:
    (x1, y1, x2, y2), (x3, y3, x4, y4) = a, b
    den = (x1 - x2) * (y3 - y4) - (y1 - y2) * (x3 - x4)
    if abs(den) < 1e-9:
        raise ConfigError("lane lines: the two lines are parallel in the image; expected converging lines")
    t = ((x1 - x3) * (y3 - y4) - (y1 - y3) * (x3 - x4)) / den
    return y1 + t * (y2 - y1)


def _angle_deg(points: np.ndarray) -> float:
    dx, dy = points[1] - points[0]
    if dy < 0:  # orientation of a line, not of a vector: fold to [0, 180)
        dx, dy = -dx, -dy
    return math.degrees(math.atan2(dx, dy))  # 0 = vertical in the warped view


def _check_segment(name: str, seg: Segment, width: int, height: int) -> None:
    if len(seg) != 4 or not all(math.isfinite(v) for v in seg):
        raise ConfigError(f"{name}: expected x1,y1,x2,y2 (4 finite numbers), found {seg!r}")
    x1, y1, x2, y2 = seg
    if abs(y2 - y1) < 1.0:
        raise ConfigError(f"{name}: the two points must lie on different rows, found y1={y1}, y2={y2}")
    for x, y in ((x1, y1), (x2, y2)):
        if not (0 <= x <= width and 0 <= y <= height):
            raise ConfigError(f"{name}: point ({x}, {y}) is outside the {width}x{height} image")


def calibrate(
    width: int,
    height: int,
    left_line: Segment,
    right_line: Segment,
    dash: Segment,
    *,
    lane_width_ft: float = 12.0,
    dash_length_ft: float = 10.0,
    max_ratio: int = 401,
) -> CalibrationResult:
    """Derive BEV parameters from two lane lines and one dash of a straight flat road.

    Args:
        width: Image width [px].
        height: Image height [px].
        left_line: Two points ``(x1, y1, x2, y2)`` [px] on the left border of the ego lane.
        right_line: Two points on the right border of the ego lane.
        dash: Top and bottom end points of one dashed marking [px].
        lane_width_ft: Distance between the two lines [ft] (US lanes: 12 ft).
        dash_length_ft: Length of one dash [ft] (US: 10 ft).
        max_ratio: Largest ``proj_ratio`` tried.

    Returns:
        The parameters and the fit's residuals.

    Raises:
        ConfigError: Points outside the image, lines that do not converge below the top edge, or
            a degenerate dash.
    """
    for name, seg in (("left_line", left_line), ("right_line", right_line), ("dash", dash)):
        _check_segment(name, seg, width, height)
    horizon = _intersection_row(left_line, right_line)
    if not 0 < horizon < height - 1:
        raise ConfigError(
            f"lane lines: they meet at row {horizon:.1f}; expected a horizon inside the image (0..{height})"
        )
    cropped = int(round(height - horizon))
    lines = np.array([left_line, right_line], dtype=np.float64).reshape(2, 2, 2)
    best: tuple[float, int] | None = None
    for ratio in range(3, max_ratio + 1, 2):
        trial = OriginalBev(width, height, cropped, height, ratio, 1.0, 1.0)
        warped = [trial.warp_pixels(line) for line in lines]
        error = abs(_angle_deg(warped[0]) - _angle_deg(warped[1]))
        if best is None or error < best[0]:
            best = (error, ratio)
    assert best is not None
    error, ratio = best
    unit = OriginalBev(width, height, cropped, height, ratio, 1.0, 1.0)
    warped_left, warped_right = (unit.warp_pixels(line) for line in lines)
    bottom = float(height + cropped)

    def x_at(points: np.ndarray, row: float) -> float:
        (xa, ya), (xb, yb) = points
        return xa + (row - ya) * (xb - xa) / (yb - ya)

    gap_px = abs(x_at(warped_right, bottom) - x_at(warped_left, bottom))
    dash_px = abs(float(np.diff(unit.warp_pixels(np.array(dash).reshape(2, 2))[:, 1])[0]))
    if gap_px < 1e-6 or dash_px < 1e-6:
        raise ConfigError("calibration: degenerate lane gap or dash after warping; check the points")
    bev = OriginalBev(
        width=width,
        height=height,
        cropped_height=cropped,
        horizon_height=height,
        proj_ratio=ratio,
        xscale=float(round(lane_width_ft / gap_px, 3)),
        yscale=float(round(dash_length_ft / dash_px, 3)),
    )
    return CalibrationResult(bev=bev, horizon_row_px=float(horizon), parallel_error_deg=float(error))
