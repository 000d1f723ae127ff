"""Integer codes of repeated values (strings of actor ids, kinds, lane markings ...), in first-seen order.

Coding 100,000 strings is a Python-level loop whatever the method, so the method matters: a
list of codes converted by ``np.array`` cost twice :func:`numpy.fromiter` over the same ``map``,
and a column of a handful of distinct values (kinds, lane types) is coded fastest by one
vectorised comparison per value (measured on 23,000-39,000 strings, 2026-12-24).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

#: Up to this many distinct values, codes come from one ``values == value`` pass per value.
_FEW = 8
#: Rows looked at first to tell a column of few values from one of many.
_PROBE = 2048


def first_seen_codes(values: np.ndarray | Sequence[Any]) -> tuple[np.ndarray, list[Any]]:
    """Code of each value and the distinct values, numbered in order of first appearance.

    Args:
        values: ``[n]`` hashable values (an object array or a sequence).

    Returns:
        ``(codes, distinct)``: int64 ``[n]`` with ``distinct[codes[i]] == values[i]``, and the
        distinct values in the order they first appear (equal values, equal codes).
    """
    if isinstance(values, np.ndarray) and values.dtype == object and values.ndim == 1:
        few = _few_codes(values)
        if few is not None:
            return few
    items = values.tolist() if isinstance(values, np.ndarray) else list(values)
    distinct = list(dict.fromkeys(items))  # C-level loops only: a Python loop per value cost 3x more
    index = {value: code for code, value in enumerate(distinct)}
    return np.fromiter(map(index.__getitem__, items), dtype=np.int64, count=len(items)), distinct


def _few_codes(values: np.ndarray) -> tuple[np.ndarray, list[Any]] | None:
    """The codes of an object array of at most :data:`_FEW` distinct strings (else ``None``).

    One comparison pass per distinct value, each value taken at the first row not coded yet, so
    the values come in first-seen order without hashing every row. Strings only: for them ``==``
    is the equality the dict path uses (not so for NaN).
    """
    if len(dict.fromkeys(values[:_PROBE].tolist())) > _FEW:
        return None  # many values already among the first rows: the passes would be wasted
    codes = np.full(values.shape[0], -1, dtype=np.int64)
    distinct: list[Any] = []
    start = 0
    while len(distinct) < _FEW:
        left = np.flatnonzero(codes[start:] < 0)
        if left.size == 0:
            return codes, distinct
        start += int(left[0])
        value = values[start]
        if type(value) is not str:
            return None
        codes[(values == value) & (codes < 0)] = len(distinct)
        distinct.append(value)
    return (codes, distinct) if not (codes < 0).any() else None


def compact_codes(codes: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray]:
    """``np.unique(codes, return_inverse=True)`` for integer codes in ``[0, size)``, without sorting.

    Args:
        codes: int ``[n]`` codes, each ``0 <= code < size`` (``size``: a small code space, such as
            kinds x names; the work is ``O(n + size)``).
        size: The code space.

    Returns:
        ``(present, inverse)``: the distinct codes ascending (int64), and each code's position
        among them (int64 ``[n]``).
    """
    seen = np.zeros(size, dtype=bool)
    seen[codes] = True
    rank = np.cumsum(seen) - 1
    return np.flatnonzero(seen).astype(np.int64), rank[codes].astype(np.int64)
