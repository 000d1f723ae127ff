"""Typed access to decoded JSON records, raising errors that say where and what (internal).

Every getter takes a :class:`Where` (file, frame, dotted key prefix) and raises
:class:`~roadscene2vec.errors.SourceFormatError` naming the file, the frame, the full key, the
expected type and the value found. Booleans are never accepted as numbers, and NaN/inf are
rejected wherever a number is read (Python's ``json`` module accepts ``NaN`` and ``Infinity``).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from roadscene2vec.errors import SourceFormatError
from roadscene2vec.sources.original._json import duplicates_of

_MISSING = object()
#: A frame number key: 1-18 ASCII digits (fits int64), nothing else: no sign, space, newline
#: or non-ASCII digit (``"²"``, ``"٣"``). Leading zeros are allowed (``"07"`` is frame 7; a
#: file holding both ``"7"`` and ``"07"`` is refused as a repeated frame).
FRAME_KEY = re.compile(r"[0-9]{1,18}")
#: Integers kept: int64 without its minimum (the columns' null code).
INT64_MIN, INT64_MAX = -(2**63) + 1, 2**63 - 1


def frame_number(key: str) -> int | None:
    """The frame number written as ``key``, or ``None`` when ``key`` is not canonical (``"٣"``, ``"4\\n"``, 19+ digits)."""
    return int(key) if isinstance(key, str) and FRAME_KEY.fullmatch(key) else None


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


@dataclass(frozen=True, slots=True)
class Where:
    """Location inside a dataset file: the file, the frame number and a dotted key prefix."""

    path: Path | None = None
    frame: int | str | None = None
    key: str = ""

    def child(self, key: str | int) -> Where:
        """The location of ``key`` below this one (``ego`` -> ``ego.location``, list items as ``[i]``)."""
        if isinstance(key, int):
            return Where(self.path, self.frame, f"{self.key}[{key}]")
        return Where(self.path, self.frame, f"{self.key}.{key}" if self.key else key)

    def error(self, message: str) -> SourceFormatError:
        """A :class:`SourceFormatError` at this location."""
        return SourceFormatError(message, path=self.path, frame=self.frame, key=self.key or None)


def obj(where: Where, value: Any) -> Mapping[str, Any]:
    """``value`` as a JSON object."""
    if not isinstance(value, Mapping):
        raise where.error(f"expected a JSON object, found {type(value).__name__} {_show(value)}")
    repeated = duplicates_of(value)
    if repeated:
        raise where.child(repeated[0]).error("key repeated in the object; expected each key once")
    return value


def field(where: Where, record: Mapping[str, Any], key: str, default: Any = _MISSING) -> tuple[Where, Any]:
    """Return ``(location, value)`` of ``record[key]``; raise if missing and no default is given."""
    inner = where.child(key)
    if key in record:
        return inner, record[key]
    if default is _MISSING:
        present = ", ".join(sorted(map(str, record))) or "none"
        raise inner.error(f"missing key; expected it in the record (keys present: {present})")
    return inner, default


def number(where: Where, value: Any) -> float:
    """A finite JSON number (int or float, not bool) as ``float``."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise where.error(f"expected a number, found {type(value).__name__} {_show(value)}")
    result = float(value)
    if not math.isfinite(result):
        raise where.error(f"expected a finite number, found {_show(value)}")
    return result


def integer(where: Where, value: Any) -> int:
    """A JSON integer (not bool; an integral float such as ``3.0`` is accepted)."""
    if isinstance(value, bool):
        raise where.error(f"expected an integer, found bool {value!r}")
    if isinstance(value, float) and math.isfinite(value) and value.is_integer():
        value = int(value)
    if isinstance(value, int):
        if not INT64_MIN <= value <= INT64_MAX:
            raise where.error(f"expected an integer that fits 64 bits, found {_show(value)}")
        return value
    raise where.error(f"expected an integer, found {type(value).__name__} {_show(value)}")


def optional_integer(where: Where, value: Any) -> int | None:
    """``None`` for JSON null, else :func:`integer`."""
    return None if value is None else integer(where, value)


def optional_number(where: Where, value: Any) -> float | None:
    """``None`` for JSON null, else :func:`number`."""
    return None if value is None else number(where, value)


def string(where: Where, value: Any) -> str:
    """A JSON string that can be written as UTF-8 (no lone surrogate)."""
    if not isinstance(value, str):
        raise where.error(f"expected a string, found {type(value).__name__} {_show(value)}")
    if not value.isascii():
        try:
            value.encode("utf-8")
        except UnicodeEncodeError:
            raise where.error(f"expected encodable text, found a lone surrogate in {_show(value)}") from None
    return value


def boolean(where: Where, value: Any) -> bool:
    """A JSON boolean."""
    if not isinstance(value, bool):
        raise where.error(f"expected true or false, found {type(value).__name__} {_show(value)}")
    return value


def optional_boolean(where: Where, value: Any) -> bool | None:
    """``None`` for JSON null, else :func:`boolean`."""
    return None if value is None else boolean(where, value)


def vector(where: Where, value: Any, length: int = 3) -> tuple[float, ...]:
    """A JSON array of ``length`` finite numbers."""
    if not isinstance(value, list | tuple):
        raise where.error(f"expected a list of {length} numbers, found {type(value).__name__} {_show(value)}")
    if len(value) != length:
        raise where.error(f"expected a list of {length} numbers, found {len(value)} items: {_show(value)}")
    return tuple(number(where.child(i), item) for i, item in enumerate(value))


def optional_vector(where: Where, value: Any, length: int = 3) -> tuple[float, ...] | None:
    """``None`` for JSON null, else :func:`vector`."""
    return None if value is None else vector(where, value, length)


def array(where: Where, value: Any) -> list[Any]:
    """A JSON array."""
    if not isinstance(value, list):
        raise where.error(f"expected a JSON array, found {type(value).__name__} {_show(value)}")
    return value
