"""Pictures and point picking for ``rs2v calibrate-bev``.

:func:`warp_road` shows what the original projection makes of an image (the road band from the
horizon down, seen from above and squeezed towards the bottom centre); :func:`preview_image`
puts it next to the original with the calibration lines drawn on both, so a user can check that
the lane lines came out parallel. :func:`pick_points` lets a user click the points where a
display exists.
"""

from __future__ import annotations

import os

import numpy as np

from roadscene2vec.errors import ConfigError
from roadscene2vec.images.bev_original import OriginalBev

#: BGR colours of the left line, the right line and the dash.
COLOURS = ((60, 60, 230), (60, 200, 60), (230, 140, 40))


def warp_road(image: np.ndarray, bev: OriginalBev) -> np.ndarray:
    """The original's bird's-eye view of ``image``: ``[cropped_height, width, 3]`` (row 0 = horizon)."""
    import cv2

    h, w = image.shape[:2]
    c = bev.cropped_height
    padded = np.zeros((h + c, w, 3), dtype=image.dtype)
    padded[c:] = image
    warped = cv2.warpPerspective(padded, bev.matrix(), (w, h + c), flags=cv2.INTER_LINEAR)
    return warped[h:h + c]


def preview_image(image: np.ndarray, bev: OriginalBev, segments: list[tuple[float, float, float, float]]) -> np.ndarray:
    """Original | warped, side by side, with ``segments`` (left, right, dash) drawn on both.

    The warped half shows the part of the bird's-eye view around the given lines (a wide-angle
    camera squeezes the road into a narrow wedge), stretched to the image size.
    """
    import cv2

    h, w = image.shape[:2]
    left = image.copy()
    ends = [bev.warp_pixels(np.array([[x1, y1], [x2, y2]])) for x1, y1, x2, y2 in segments]
    points = np.concatenate(ends + [bev.warp_pixels(np.array([[w / 2.0, float(h)]]))])
    x0, x1 = points[:, 0].min(), points[:, 0].max()
    pad = max(x1 - x0, 1.0) * 0.5
    x0, x1 = x0 - pad, x1 + pad
    y0, y1 = max(points[:, 1].min() - 0.2 * (points[:, 1].max() - points[:, 1].min()), float(bev.height)), points[:, 1].max()
    window = np.array([[w / (x1 - x0), 0.0, -x0 * w / (x1 - x0)], [0.0, h / (y1 - y0), -y0 * h / (y1 - y0)], [0, 0, 1.0]])
    c = bev.cropped_height
    padded = np.zeros((h + c, w, 3), dtype=image.dtype)
    padded[c:] = image
    right = cv2.warpPerspective(padded, window @ bev.matrix(), (w, h), flags=cv2.INTER_LINEAR)
    horizon = h - bev.cropped_height
    cv2.line(left, (0, horizon), (w - 1, horizon), (0, 0, 255), 1, cv2.LINE_AA)
    for seg, (a, b), colour in zip(segments, ends, COLOURS, strict=False):
        x_1, y_1, x_2, y_2 = seg
        cv2.line(left, (int(x_1), int(y_1)), (int(x_2), int(y_2)), colour, 2, cv2.LINE_AA)
        pa, pb = (window @ np.array([*a, 1.0]))[:2], (window @ np.array([*b, 1.0]))[:2]
        cv2.line(right, (int(pa[0]), int(pa[1])), (int(pb[0]), int(pb[1])), colour, 2, cv2.LINE_AA)
    for canvas, text in ((left, "original"), (right, "bird's-eye (original projection), around the lines")):
        cv2.putText(canvas, text, (10, 24), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (255, 255, 255), 2, cv2.LINE_AA)
    return np.concatenate([left, np.full((h, 6, 3), 255, dtype=image.dtype), right], axis=1)


def has_display() -> bool:
    """Whether an interactive matplotlib window can open (an X11 or Wayland display is set)."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def pick_points(image: np.ndarray) -> list[tuple[float, float, float, float]]:  # pragma: no cover - needs a display
    """Ask the user to click 2 points on the left line, 2 on the right line, the 2 ends of a dash.

    Raises:
        ConfigError: No display, or fewer than six clicks.
    """
    if not has_display():
        raise ConfigError("no display to pick points on: pass --left, --right and --dash as x1,y1,x2,y2")
    import matplotlib

    matplotlib.use("TkAgg", force=True)
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(12, 7))
    ax.imshow(image[:, :, ::-1])
    ax.set_title("click 2 points on the LEFT lane line, 2 on the RIGHT one, then the top and bottom of one DASH")
    clicks = plt.ginput(6, timeout=0)
    plt.close(fig)
    if len(clicks) != 6:
        raise ConfigError(f"expected 6 clicks, found {len(clicks)}")
    flat = [float(v) for point in clicks for v in point]
    return [tuple(flat[0:4]), tuple(flat[4:8]), tuple(flat[8:12])]  # type: ignore[list-item]
