"""Small validators shared by the data-model classes (internal)."""

from __future__ import annotations

import math
from collections.abc import Sequence

from roadscene2vec.errors import ValidationError


def vector(owner: str, field: str, value: Sequence[float], length: int) -> tuple[float, ...]:
    """Return ``value`` as a tuple of ``length`` finite floats or raise naming the field."""
    try:
        raw = tuple(value)
    except TypeError as exc:
        raise ValidationError(f"{owner}.{field}: expected {length} numbers, found {value!r}") from exc
    if isinstance(value, str | bytes) or any(isinstance(v, bool) for v in raw):
        raise ValidationError(f"{owner}.{field}: expected {length} numbers, found {value!r}")
    try:
        items = tuple(float(v) for v in raw)
    except (TypeError, ValueError) as exc:
        raise ValidationError(
            f"{owner}.{field}: expected {length} numbers, found {value!r}"
        ) from exc
    if len(items) != length:
        raise ValidationError(
            f"{owner}.{field}: expected {length} numbers, found {len(items)}: {value!r}"
        )
    for item in items:
        if not math.isfinite(item):
            raise ValidationError(f"{owner}.{field}: expected finite numbers, found {value!r}")
    return items


def text(owner: str, field: str, value: object) -> str:
    """Return ``value`` unchanged if it is a ``str``, else raise naming the field."""
    if not isinstance(value, str):
        raise ValidationError(f"{owner}.{field}: expected a str, found {value!r}")
    return value


def finite(owner: str, field: str, value: float) -> float:
    """Return ``value`` as a finite float or raise naming the field (``bool`` is not a number)."""
    if isinstance(value, bool | str | bytes):
        raise ValidationError(f"{owner}.{field}: expected a number, found {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError) as exc:
        raise ValidationError(f"{owner}.{field}: expected a number, found {value!r}") from exc
    if not math.isfinite(number):
        raise ValidationError(f"{owner}.{field}: expected a finite number, found {value!r}")
    return number


def optional_int(owner: str, field: str, value: int | None) -> int | None:
    """Return ``value`` unchanged if it is ``None`` or an ``int`` (not ``bool``), else raise."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValidationError(f"{owner}.{field}: expected an integer or None, found {value!r}")
    return value
