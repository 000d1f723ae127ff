"""Candidate pairs of the default rules: the unordered slot pairs ``i < j`` close enough for any family.

A pair is *close* when its squared ground distance ``d2`` (float32, ``dx * dx + dy * dy`` with
``dx = x[j] - x[i]`` in the ego frame) is below the squared gate of its kind pair. Two ways give
exactly the same pairs, in the same order (frame, then ``i``, then ``j``) and with the same float32
values, so the edges built from them are identical:

* **dense** (:func:`dense_close_pairs`): every pair of a block of frames as ``[P, F]`` arrays,
  ``P = M (M - 1) / 2``. Fastest for the usual few dozen actors, but its memory grows as
  ``frames x actors^2`` (8 M pairs for one frame of 4,000 actors, about 0.5 GB of temporaries).
* **sparse** (:func:`sparse_close_pairs`): one frame at a time, the valid slots sorted along the
  axis (x or y) that gives fewer candidates; only slots within the largest gate's reach along
  that axis become candidate pairs, and those are materialised at most ``pair_budget`` at a time,
  then gated by the same float32 test as the dense path. Memory is bounded by the budget (plus
  ``O(M)`` per frame and the close pairs themselves, which are the output), not by ``M^2``.

The reach window is widened by a relative ``2^-20`` (and by float64 round-off of the window
bounds), far more than float32 rounding can move a distance, so a pair exactly at the gate is
always a candidate and the exact test alone decides it, as in the dense path.
"""

from __future__ import annotations

import math

import numpy as np

#: Default pairs materialised at once by the default rules (about 80 bytes each at the peak).
DEFAULT_PAIR_BUDGET = 1 << 20

_WIDEN = 2.0**-20  # relative widening of the reach window (float32 round-off is 2^-24)
_ROUND_OFF = 2.0**-40  # float64 round-off of ``coordinate + reach`` (2^-53), relative to |coordinate|


def dense_close_pairs(x: np.ndarray, y: np.ndarray, kind: np.ndarray, valid: np.ndarray, gate2: np.ndarray,
                      num_kinds: int, triangle: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, ...]:  # fmt: skip
    """Close pairs of a block of ``F`` frames by gating all ``P`` slot pairs at once.

    Args:
        x, y: float32 ``[F, M]`` ego-frame positions [m].
        kind: int64 ``[F, M]`` node-kind index (>= 0; anything in padding).
        valid: bool ``[F, M]`` slots holding a node.
        gate2: float32 ``[K * K]`` squared gate per kind pair ``kind_i * K + kind_j`` [m²].
        num_kinds: ``K``.
        triangle: ``(ii, jj)`` int64 ``[P]``, the pairs ``i < j`` of ``M`` slots in row-major order.

    Returns:
        ``(f, i, j, dx, dy, d2, code)`` of the close pairs, each ``[E]``, sorted by ``(f, i, j)``:
        frame row in the block, slots, float32 ``x[j] - x[i]``, ``y[j] - y[i]`` [m] and ``d2``
        [m²], and the int64 kind-pair code.
    """
    ii, jj = triangle
    F, M = x.shape
    P = ii.shape[0]
    # Pair-major [P, F] arrays: each pair's row is one slot's row of x minus another's, gathered
    # whole from the [M, F] transposes. ``x[:, jj]`` gathers element by element and gives a
    # column-major [F, P] array, whose flat positions and np.take need copies in row-major
    # order: twice as long in all (a [512, 91] block, 2026-12-25).
    xt, yt = np.ascontiguousarray(x.T), np.ascontiguousarray(y.T)
    dx = xt[jj] - xt[ii]  # j relative to i, ego frame
    dy = yt[jj] - yt[ii]
    d2 = dx * dx + dy * dy
    # The widest gate first, over every pair: a pair below its own kind pair's gate is below the
    # widest one, so the kind codes, the gate lookup and the validity are then computed for the
    # few pairs left (a twentieth of them in highway traffic), not for all [F, P]. NaN (padding)
    # passes no test. Same pairs, same order, same values.
    flat = np.flatnonzero(d2 < (gate2.max() if gate2.size else np.float32(-1.0)))  # by pair, then frame
    p = flat // F
    f = flat - p * F
    order = np.argsort(f * P + p)  # by frame, then pair (the keys are unique)
    flat, f, p = flat[order], f[order], p[order]
    i, j = ii[p], jj[p]
    # Flat positions and np.take: 2-D fancy indexing (``kind[f, i]``) costs several times as much.
    at_i, at_j = f * M + i, f * M + j
    kind, valid = np.ascontiguousarray(kind), np.ascontiguousarray(valid)  # (row blocks of a batch are)
    code = np.take(kind, at_i) * num_kinds + np.take(kind, at_j)
    near = np.take(d2, flat)
    keep = np.flatnonzero(np.take(valid, at_i) & np.take(valid, at_j) & (near < gate2[code]))
    flat = flat[keep]
    return f[keep], i[keep], j[keep], np.take(dx, flat), np.take(dy, flat), near[keep], code[keep]


def sparse_close_pairs(x: np.ndarray, y: np.ndarray, kind: np.ndarray, valid: np.ndarray, gate2: np.ndarray,
                       num_kinds: int, pair_budget: int) -> tuple[np.ndarray, ...]:  # fmt: skip
    """Close pairs of one frame, with at most ``pair_budget`` candidate pairs in memory at once.

    Args:
        x, y: float32 ``[M]`` ego-frame positions [m].
        kind: int64 ``[M]`` node-kind index (>= 0 where ``valid``).
        valid: bool ``[M]`` slots holding a node.
        gate2: float32 ``[K * K]`` squared gate per kind pair [m²] (see :func:`dense_close_pairs`).
        num_kinds: ``K``.
        pair_budget: Candidate pairs materialised at once (>= 1).

    Returns:
        ``(i, j, dx, dy, d2, code)``, each ``[E]``, sorted by ``(i, j)``, exactly the pairs and
        values :func:`dense_close_pairs` gives for this frame.
    """
    if pair_budget < 1:
        raise ValueError(f"pair_budget: expected >= 1, found {pair_budget}")
    reach2 = float(gate2.max()) if gate2.size else -1.0
    # A slot with a non-finite coordinate never passes ``d2 < gate2`` (d2 is inf or NaN).
    slots = np.flatnonzero(valid & np.isfinite(x) & np.isfinite(y))
    if reach2 <= 0.0 or slots.size < 2:
        return _no_pairs()
    xs, ys = x[slots], y[slots]
    order, ends = _sweep(xs, ys, math.sqrt(reach2))
    total = int(ends[-1])
    if total == 0:
        return _no_pairs()
    starts = ends - np.diff(ends, prepend=0)
    found: list[tuple[np.ndarray, ...]] = []
    for first in range(0, total, pair_budget):
        # Candidate c is partner number c - starts[row] after sorted position ``row``.
        c = np.arange(first, min(first + pair_budget, total), dtype=np.int64)
        row = np.searchsorted(ends, c, side="right")
        partner = row + 1 + (c - starts[row])
        a, b = order[row], order[partner]
        lo, hi = np.minimum(a, b), np.maximum(a, b)  # positions into ``slots``, so i < j
        dx = xs[hi] - xs[lo]
        dy = ys[hi] - ys[lo]
        d2 = dx * dx + dy * dy
        i, j = slots[lo], slots[hi]
        code = kind[i] * num_kinds + kind[j]
        keep = np.flatnonzero(d2 < gate2[code])
        found.append((i[keep], j[keep], dx[keep], dy[keep], d2[keep], code[keep]))
    i, j, dx, dy, d2, code = (np.concatenate(parts) for parts in zip(*found, strict=True))
    at = np.argsort(i * np.int64(x.shape[0]) + j)  # the dense path's row-major order (keys are unique)
    return i[at], j[at], dx[at], dy[at], d2[at], code[at]


def _sweep(xs: np.ndarray, ys: np.ndarray, reach_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Sort along the axis with fewer candidates; return the order and the cumulative candidate counts.

    Candidates of sorted position ``k`` are the positions ``k + 1 .. hi[k] - 1`` whose coordinate
    is within the widened reach of ``k``'s; ``ends[k]`` is the cumulative count through ``k``.
    """
    best: tuple[np.ndarray, np.ndarray] | None = None
    for values in (xs, ys):
        order = np.argsort(values, kind="stable")
        s = values[order].astype(np.float64)
        window = reach_m * (1.0 + _WIDEN) + _ROUND_OFF * float(np.abs(s).max())
        hi = np.searchsorted(s, s + window, side="right")
        ends = np.cumsum(hi - np.arange(1, s.size + 1, dtype=np.int64))
        if best is None or ends[-1] < best[1][-1]:
            best = order, ends
    assert best is not None
    return best


def _no_pairs() -> tuple[np.ndarray, ...]:
    ints, floats = np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.float32)
    return ints, ints, floats, floats, floats, ints
