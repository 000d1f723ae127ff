"""Follow detections through a clip and smooth their ground positions over time.

Far away one pixel of box error is metres of distance error (:mod:`.box_fit`), but a road user
moves smoothly: fitting a straight line to its positions over a few neighbouring frames (a
constant relative velocity) averages the per-frame noise out. Tracks come from the boxes alone:
a detection continues the track of the previous frame's detection of the same kind it overlaps
most (IoU >= ``min_iou``, greedy by score), else it starts a new track. Track ids also give image
extraction node ids that are stable across frames (``car_t12``), which the original's per-frame
detection indices were not.

The same line fit gives each detection's velocity (:func:`track_velocities`): its slope. The
positions are in each frame's ego frame (``x`` ahead, ``y`` left, the ego at the origin), which
moves with the ego, so the slope is the velocity *relative to the ego* in the ego frame [m/s]
(while the ego does not turn; a yaw rate ``w`` adds ``w x r`` to it). A detection whose window
holds fewer than ``min_samples`` positions of its track (a track seen in fewer frames, dropped
detections) has no velocity: it is NaN, never 0, so that nothing downstream reads a stationary
relative motion (an infinite time to collision) into a track too short to measure one.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import numpy as np

from roadscene2vec.detect.box_matching import iou_matrix
from roadscene2vec.detect.detections import Detections


def track_detections(detections: Sequence[Detections], min_iou: float = 0.3) -> list[np.ndarray]:
    """Track id of every detection of every frame (int64 ``[D_f]`` per frame)."""
    out: list[np.ndarray] = []
    previous: Detections | None = None
    previous_ids = np.zeros(0, dtype=np.int64)
    next_id = 0
    for det in detections:
        ids = np.full(len(det), -1, dtype=np.int64)
        if previous is not None and len(det) and len(previous):
            iou = iou_matrix(det.boxes_xyxy_px, previous.boxes_xyxy_px)
            same = np.array(det.labels, dtype=object)[:, None] == np.array(previous.labels, dtype=object)[None, :]
            iou = np.where(same, iou, 0.0)
            taken = np.zeros(len(previous), dtype=bool)
            for d in np.argsort(-det.scores, kind="stable").tolist():
                scores = np.where(taken, -1.0, iou[d])
                p = int(np.argmax(scores))
                if scores[p] >= min_iou:
                    ids[d], taken[p] = previous_ids[p], True
        for d in np.flatnonzero(ids < 0).tolist():
            ids[d], next_id = next_id, next_id + 1
        out.append(ids)
        previous, previous_ids = det, ids
    return out


def _track_samples(xy_m: Sequence[np.ndarray], track_ids: Sequence[np.ndarray]) -> dict[int, list[tuple[int, int]]]:
    """Track id -> ``(frame, detection)`` of its finite positions, in frame order."""
    samples: dict[int, list[tuple[int, int]]] = {}
    for f, ids in enumerate(track_ids):
        for d, tid in enumerate(ids.tolist()):
            if np.isfinite(xy_m[f][d]).all():
                samples.setdefault(tid, []).append((f, d))
    return samples


def _line_fits(xy_m: Sequence[np.ndarray], track_ids: Sequence[np.ndarray], timestamps_s: Sequence[float],
               half_window: int, min_samples: int) -> Iterator[tuple[int, int, np.ndarray, np.ndarray | None]]:
    """Yield ``(frame, detection, value [2], slope [2] or None)`` of each detection whose track has at
    least ``min_samples`` positions within ``half_window`` frames of it (least-squares line
    ``xy(t) = value + slope (t - t_f)``; the slope is ``None`` when the times do not differ)."""
    for points in _track_samples(xy_m, track_ids).values():
        if len(points) < min_samples:
            continue
        frames = np.array([f for f, _ in points])
        t = np.array([timestamps_s[f] for f in frames], dtype=np.float64)
        xy = np.array([xy_m[f][d] for f, d in points], dtype=np.float64)
        for k, (f, d) in enumerate(points):
            near = np.abs(frames - f) <= half_window
            if near.sum() < min_samples:
                continue
            tt = t[near] - t[k]
            design = np.column_stack([np.ones_like(tt), tt])
            coef, *_ = np.linalg.lstsq(design, xy[near], rcond=None)
            yield f, d, coef[0], (coef[1] if np.ptp(tt) > 0.0 else None)


def smooth_tracks(xy_m: Sequence[np.ndarray], track_ids: Sequence[np.ndarray], timestamps_s: Sequence[float],
                  half_window: int = 2) -> list[np.ndarray]:
    """Positions refitted with a straight line over each track's neighbouring frames.

    Args:
        xy_m: Per frame, ``[D_f, 2]`` positions (NaN for dropped detections, which are skipped).
        track_ids: Per frame, ``[D_f]`` track ids.
        timestamps_s: Time of each frame [s].
        half_window: Frames before and after used for each fit (0 disables smoothing).

    Returns:
        Per frame, ``[D_f, 2]`` smoothed positions (a track seen once keeps its position).
    """
    out = [np.array(xy, dtype=np.float64, copy=True) for xy in xy_m]
    if half_window <= 0:
        return out
    for f, d, value, _ in _line_fits(xy_m, track_ids, timestamps_s, half_window, 3):
        out[f][d] = value  # the line's value at this frame's time
    return out


def track_velocities(xy_m: Sequence[np.ndarray], track_ids: Sequence[np.ndarray], timestamps_s: Sequence[float],
                     half_window: int = 4, min_samples: int = 3) -> list[np.ndarray]:
    """Velocity of every detection relative to the ego: the slope of its track's line fit.

    Args:
        xy_m: Per frame, ``[D_f, 2]`` ego-frame positions [m] (NaN for dropped detections, skipped).
        track_ids: Per frame, ``[D_f]`` track ids.
        timestamps_s: Time of each frame [s].
        half_window: Frames before and after used for each fit (>= 1).
        min_samples: Fewest positions of the track in the window for a velocity (>= 2).

    Returns:
        Per frame, float64 ``[D_f, 2]`` ``(vx, vy)`` [m/s] in the ego frame (``x`` ahead, ``y``
        left), relative to the ego; NaN where unknown (see the module docstring).

    Raises:
        ValueError: ``half_window < 1`` or ``min_samples < 2``.
    """
    if half_window < 1:
        raise ValueError(f"half_window: expected >= 1 frame, found {half_window!r}")
    if min_samples < 2:
        raise ValueError(f"min_samples: expected >= 2 positions (a slope needs two), found {min_samples!r}")
    out = [np.full((len(ids), 2), np.nan) for ids in track_ids]
    for f, d, _, slope in _line_fits(xy_m, track_ids, timestamps_s, half_window, min_samples):
        if slope is not None:
            out[f][d] = slope
    return out
