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
_FEW = 4


def first_seen_codes(values: np.ndarray | Sequence[Any]) -> tuple[np.ndarray, list[Any]]:
    """Code of each value and the distinct values, numbered in order of first appearance.

    Args:
        values: ``[n]`` hashable values (an object array or a sequence).

    Returns:
        ``(codes, distinct)``: int64 ``[n]`` with ``distinct[codes[i]] == values[i]``, and the
        distinct values in the order they first appear (equal values, equal codes).
    """
    items = values.tolist() if isinstance(values, np.ndarray) else list(values)
    distinct = list(dict.fromkeys(items))  # C-level loops only: a Python loop per value cost 3x more
    n = len(items)
    few = len(distinct) <= _FEW and all(type(v) is str for v in distinct)  # str: == agrees with dict keys
    if few and isinstance(values, np.ndarray) and values.dtype == object and values.ndim == 1:
        codes = np.zeros(n, dtype=np.int64)
        for code, value in enumerate(distinct[1:], start=1):
            codes[values == value] = code
        return codes, distinct
    index = {value: code for code, value in enumerate(distinct)}
    return np.fromiter(map(index.__getitem__, items), dtype=np.int64, count=n), distinct
