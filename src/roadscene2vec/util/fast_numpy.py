"""What numpy functions give, exactly, in less time where the extraction rules call them on every slot or pair."""

from __future__ import annotations

import numpy as np

__all__ = ["hypot_below", "nonzero_2d"]


def nonzero_2d(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.nonzero(mask)`` of a 2-D array: the rows and columns of its true entries, row-major.

    The same int64 arrays, from ``np.flatnonzero`` and one division: ``np.nonzero`` of a 2-D array
    walks it with a multi-index and took 7 times as long (142 against 19 us for a [512, 91]
    float32 gate with 1,000 hits, 2026-12-25), and the extraction rules call it on every block of
    pairs and on every slot mask.

    Args:
        mask: ``[R, C]`` array (true where non-zero).

    Returns:
        ``(rows [K], cols [K])``, int64, in row-major order.
    """
    if mask.ndim != 2:
        raise ValueError(f"nonzero_2d: expected a 2-D array, found {mask.ndim} dimensions")
    flat = np.flatnonzero(mask)
    width = mask.shape[1]
    if width == 0:
        return flat, flat
    rows = flat // width
    return rows, flat - rows * width


#: Relative margin around ``limit²`` within which :func:`hypot_below` asks ``np.hypot`` itself:
#: far wider than the round-off of ``x * x + y * y`` (3 ulp) and of ``hypot`` (1 ulp).
_MARGIN = 1e-9


def hypot_below(x: np.ndarray, y: np.ndarray, limit: float) -> np.ndarray:
    """``np.hypot(x, y) < limit``, exactly, with ``np.hypot`` evaluated only near the limit.

    Squares are compared with ``limit²`` instead where they are clearly on one side of it (by
    :data:`_MARGIN`), so only the few values near the limit, and NaN, take ``hypot``: over
    [12,800, 14] float64 (2026-12-25, two runs) ``hypot`` took 1.3-3.6 ms, ``x * x + y * y``
    0.1 ms, and this whole test 0.16 ms.
    Limits so small or large that squares could underflow or overflow, and arrays other than
    float64 (whose ``hypot`` rounds to their own precision), use ``hypot`` throughout.

    Args:
        x, y: float arrays of one shape (e.g. ego-frame positions [m]).
        limit: The bound (same unit).

    Returns:
        bool array of that shape.
    """
    x, y = np.asarray(x), np.asarray(y)
    if not limit > 0.0:  # hypot is >= 0 or NaN
        return np.zeros(np.broadcast_shapes(x.shape, y.shape), dtype=bool)
    square = float(limit) * float(limit)
    if not 1e-280 < square < 1e280 or x.dtype != np.float64 or y.dtype != np.float64:
        return np.hypot(x, y) < limit
    with np.errstate(over="ignore", invalid="ignore"):  # inf (clearly above) and NaN (asked) are meant
        d2 = x * x + y * y
    below = d2 < square * (1.0 - _MARGIN)
    unsure = np.flatnonzero(~(below | (d2 > square * (1.0 + _MARGIN))))  # near the limit, or NaN
    if unsure.size:
        xs, ys = np.broadcast_to(x, below.shape).reshape(-1), np.broadcast_to(y, below.shape).reshape(-1)
        # np.put writes at row-major positions whatever the layout (``below`` follows the inputs'
        # layout: of column-major inputs, ``reshape(-1)`` would be a copy, and the writes lost).
        np.put(below, unsure, np.hypot(xs[unsure], ys[unsure]) < limit)
    return below
