"""Integer codes of repeated values (strings of actor ids, kinds, lane markings ...), in first-seen order.

Coding 100,000 strings is a Python-level loop whatever the method, so the method matters: a
list of codes converted by ``np.array`` cost twice :func:`numpy.fromiter` over the same ``map``,
and a column of a handful of distinct values (kinds, lane types) is coded fastest by one
vectorised comparison per value (measured on 23,000-39,000 strings, 2026-12-24).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from itertools import chain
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


@dataclass(frozen=True, slots=True, eq=False)
class StringCodes:
    """An object array of strings together with its codes: ``vocabulary[codes[i]] == strings[i]``.

    Readers that hold strings as codes already (the exact sidecar's int32 codes, dictionary-coded
    Parquet columns) keep them here, so that the checks, the extraction and the raw tables do not
    hash every string again: :func:`first_seen_codes` over a 100-clip part's actor ids, kinds,
    names and lane markings took about a tenth of a first ingest (2026-12-25). Build it with
    :meth:`build`, which makes the vocabulary's entries distinct (equal strings, equal codes).

    Attributes:
        strings: object ``[n]`` the strings.
        codes: int64 ``[n]`` each string's index into ``vocabulary``.
        vocabulary: Distinct strings (not necessarily all used, not necessarily in first-seen order).
    """

    strings: np.ndarray
    codes: np.ndarray
    vocabulary: tuple[str, ...]

    @staticmethod
    def build(codes: np.ndarray, vocabulary: Sequence[str]) -> StringCodes:
        """The strings of ``codes`` into ``vocabulary`` (whose entries may repeat).

        Raises:
            ValueError: A code outside ``vocabulary``.
        """
        codes = np.asarray(codes).astype(np.int64, copy=False)
        if codes.size and (int(codes.min()) < 0 or int(codes.max()) >= len(vocabulary)):
            raise ValueError("string code outside its vocabulary")
        codes, distinct = _on_distinct(codes, vocabulary)
        table = np.empty(len(distinct), dtype=object)
        table[:] = distinct
        return StringCodes(table[codes], codes, tuple(distinct))

    def take(self, rows: np.ndarray | slice) -> StringCodes:
        """The rows ``rows`` (an index array or a slice), with the same vocabulary."""
        return StringCodes(self.strings[rows], self.codes[rows], self.vocabulary)

    def first_seen(self) -> tuple[np.ndarray, list[str]]:
        """``first_seen_codes(self.strings)``, from the codes: no string is hashed.

        Codes already numbered in order of first appearance (what our writers produce) are
        returned as they are; others are renumbered.
        """
        return _first_seen(self.codes, self.vocabulary)


def concat_string_codes(parts: Sequence[StringCodes], strings: np.ndarray | None = None) -> StringCodes:
    """The parts one after the other, on one vocabulary (each part's entries in order, first kept).

    Args:
        parts: The coded arrays.
        strings: ``np.concatenate`` of the parts' strings, when the caller has it (else made here).
    """
    codes, vocabulary = merge_codes(parts)
    if strings is None:
        strings = np.concatenate([p.strings for p in parts]) if parts else np.zeros(0, dtype=object)
    return StringCodes(strings, codes, vocabulary)


def concat_first_seen(parts: Sequence[StringCodes]) -> tuple[np.ndarray, list[str]]:
    """``first_seen_codes`` of the parts' strings one after the other, from their codes alone."""
    return _first_seen(*merge_codes(parts))


def renumber_first_seen(codes: np.ndarray, vocabulary: Sequence[str]) -> tuple[np.ndarray, list[str]]:
    """``first_seen_codes`` of the strings ``vocabulary[codes]``, from the codes alone (no string of
    the array is hashed; the vocabulary's entries may repeat)."""
    return _first_seen(*_on_distinct(np.asarray(codes, dtype=np.int64), vocabulary))


def _on_distinct(codes: np.ndarray, vocabulary: Sequence[str]) -> tuple[np.ndarray, list[str]]:
    """int64 ``codes`` into ``vocabulary`` recoded into its distinct entries (first kept), and those entries."""
    distinct = list(dict.fromkeys(vocabulary))
    if len(distinct) == len(vocabulary):
        return codes, distinct
    index = {value: code for code, value in enumerate(distinct)}  # repeated entries: one code per string
    return np.asarray([index[v] for v in vocabulary], dtype=np.int64)[codes], distinct


def merge_codes(parts: Sequence[Any]) -> tuple[np.ndarray, tuple[str, ...]]:
    """Codes of several coded arrays one after the other, on the union of their vocabularies.

    One lookup table over every part's entries and one gather over all codes, not a remapping
    per part (13 string columns of 100 clips: 5.1-5.8 against 5.8-7.3 ms, 2026-12-25).

    Args:
        parts: Objects with ``codes`` (int ``[n_k]``) and ``vocabulary`` (strings), such as
            :class:`StringCodes`; a vocabulary's entries may repeat.

    Returns:
        ``(codes, vocabulary)``: int64 codes into the union (distinct entries, each part's in
        order, first kept).
    """
    if not parts:
        return np.zeros(0, dtype=np.int64), ()
    entries = list(chain.from_iterable(p.vocabulary for p in parts))
    vocabulary = list(dict.fromkeys(entries))
    index = {value: code for code, value in enumerate(vocabulary)}
    lookup = np.fromiter(map(index.__getitem__, entries), dtype=np.int64, count=len(entries))
    # Each part's codes shifted to where its entries start in ``entries``.
    starts = np.cumsum([0, *(len(p.vocabulary) for p in parts[:-1])])
    codes = np.concatenate([np.asarray(p.codes, dtype=np.int64) for p in parts])
    codes += np.repeat(starts, [len(p.codes) for p in parts])
    return (lookup[codes] if codes.size else codes), tuple(vocabulary)


def _first_seen(codes: np.ndarray, vocabulary: Sequence[str]) -> tuple[np.ndarray, list[str]]:
    """int64 ``codes`` into ``vocabulary`` (distinct entries) renumbered in order of first appearance,
    and the strings in that order (see :meth:`StringCodes.first_seen`)."""
    n = codes.shape[0]
    if n == 0:
        return codes, []
    running = np.maximum.accumulate(codes)
    # Each code at most one above every code before it: the codes are 0, 1, 2 ... in order of
    # first appearance, and every code up to the largest is used.
    if codes[0] == 0 and bool((codes[1:] <= running[:-1] + 1).all()):
        return codes, list(vocabulary[: int(running[-1]) + 1])
    size = len(vocabulary)
    first = np.full(size, n, dtype=np.int64)
    np.minimum.at(first, codes, np.arange(n, dtype=np.int64))
    used = np.flatnonzero(first < n)
    order = used[np.argsort(first[used], kind="stable")]
    rank = np.full(size, -1, dtype=np.int64)
    rank[order] = np.arange(order.shape[0], dtype=np.int64)
    return rank[codes], [vocabulary[i] for i in order.tolist()]
