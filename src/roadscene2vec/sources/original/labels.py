"""``label.txt``, ``ignore.txt`` and ``metadata.txt`` of a clip folder.

* ``label.txt`` = ``"<avg>, <count>"``: the original annotator turns each rating ``r`` in 1..5
  (1 safe, 5 risky) into ``r - 3`` and keeps the running mean ``avg`` of those on the centred
  -2..2 scale plus the number of ratings. So ``risk_mean = avg + 3``. The original binarises
  ``risky = avg >= 0``, i.e. ``risk_mean >= 3``: an exactly neutral mean counts as risky. That is
  the default ``risky_threshold`` here (:data:`~roadscene2vec.types.DEFAULT_RISKY_THRESHOLD`).
  A file with only ``"<avg>"`` counts as one rating. A missing file means "not rated".
* ``ignore.txt``: an integer; non-zero flags the clip to be left out (the annotator's
  "Ignore Clip" writes ``1``, its first score save writes ``0``).
* ``metadata.txt``: one dict literal (the recorder writes JSON: CARLA weather parameters and
  ``lane_change_direction``). Parsed as JSON, falling back to :func:`ast.literal_eval` (safe:
  literals only). Optional here although the original CARLA extractor requires it.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from roadscene2vec.errors import SourceFormatError, ValidationError
from roadscene2vec.sources.original import _json
from roadscene2vec.sources.original._fields import INT64_MAX, INT64_MIN
from roadscene2vec.types import DEFAULT_RISKY_THRESHOLD, Labels
from roadscene2vec.util.safe_load import check_tree, source_error

LABEL_FILE = "label.txt"
IGNORE_FILE = "ignore.txt"
METADATA_FILE = "metadata.txt"

#: Offset between the 1..5 rating scale and the centred scale of ``label.txt``.
NEUTRAL_RATING = 3.0
#: Most ratings of one clip (the store keeps the count as int32).
MAX_RISK_COUNT = 2**31 - 1
_IGNORE_TEXT = re.compile(r"-?[0-9]{1,18}")


def parse_label_text(text: str, path: Path) -> tuple[float, int]:
    """Parse ``label.txt`` content into ``(risk_mean on 1..5, count)``.

    Raises:
        SourceFormatError: Not ``"<avg>, <count>"``, a non-finite number, ``avg`` outside -2..2,
            or a count that is not an integer >= 1.
    """
    lines = text.strip().splitlines()
    if not lines or not lines[0].strip():
        raise SourceFormatError("expected '<avg>, <count>', found an empty file", path=path, key="avg")
    fields = [part.strip() for part in lines[0].split(",")]
    try:
        avg = float(fields[0])
        if not fields[0].isascii():  # float() also reads "١٫٥"; the annotator writes ASCII
            raise ValueError(fields[0])
    except ValueError as exc:
        raise SourceFormatError(
            f"expected '<avg>, <count>' with a number for avg, found {lines[0][:60]!r}", path=path, key="avg"
        ) from exc
    if not math.isfinite(avg):
        raise SourceFormatError(f"expected a finite avg, found {fields[0]!r}", path=path, key="avg")
    if not -2.0 <= avg <= 2.0:
        raise SourceFormatError(
            f"expected avg on the centred scale -2..2 (ratings 1..5 minus 3), found {avg!r}",
            path=path,
            key="avg",
        )
    count = 1
    if len(fields) > 1 and fields[1]:
        try:
            count_value = float(fields[1])
            if not fields[1].isascii():
                raise ValueError(fields[1])
        except ValueError as exc:
            raise SourceFormatError(
                f"expected an integer count of ratings, found {fields[1][:40]!r}", path=path, key="count"
            ) from exc
        if not (math.isfinite(count_value) and count_value.is_integer() and 1 <= count_value <= MAX_RISK_COUNT):
            raise SourceFormatError(
                f"expected an integer count of ratings in 1..{MAX_RISK_COUNT}, found {fields[1][:40]!r}",
                path=path, key="count",
            )  # fmt: skip
        count = int(count_value)
    return avg + NEUTRAL_RATING, count


def format_label_text(labels: Labels) -> str | None:
    """``label.txt`` content for ``labels``, or ``None`` when the clip is not rated."""
    if labels.risk_mean is None:
        return None
    return f"{labels.risk_mean - NEUTRAL_RATING!r}, {labels.risk_count}\n"


def read_labels(folder: Path, *, risky_threshold: float = DEFAULT_RISKY_THRESHOLD) -> Labels:
    """Labels from ``label.txt`` alone (collision unknown)."""
    path = folder / LABEL_FILE
    if not path.is_file():
        return Labels(risky_threshold=risky_threshold)
    mean, count = parse_label_text(_json.read_text(path), path)
    try:
        return Labels(risk_mean=mean, risk_count=count, risky_threshold=risky_threshold)
    except ValidationError as exc:
        raise SourceFormatError(str(exc), path=path) from exc


def read_ignore(folder: Path) -> bool:
    """Whether ``ignore.txt`` flags the clip (missing file: not ignored)."""
    path = folder / IGNORE_FILE
    if not path.is_file():
        return False
    text = _json.read_text(path).strip()
    if not _IGNORE_TEXT.fullmatch(text):
        raise SourceFormatError(f"expected an integer (0 or 1), found {text[:40]!r}", path=path)
    return int(text) != 0


def _check_finite(value: Any, path: Path, key: str) -> None:
    """JSON values only (``ast.literal_eval`` also makes sets, bytes, complex...), finite, int64 integers."""
    if isinstance(value, float) and not math.isfinite(value):
        raise SourceFormatError(f"expected a finite number, found {value!r}", path=path, key=key or None)
    if isinstance(value, int) and not isinstance(value, bool) and not INT64_MIN <= value <= INT64_MAX:
        raise SourceFormatError("expected an integer that fits 64 bits, found a larger one", path=path, key=key or None)
    if not isinstance(value, str | int | float | bool | Mapping | list | tuple) and value is not None:
        raise SourceFormatError(f"expected a JSON value, found {type(value).__name__}", path=path, key=key or None)
    if isinstance(value, Mapping):
        repeated = _json.duplicates_of(value)
        if repeated:
            inner = f"{key}.{repeated[0]}" if key else repeated[0]
            raise SourceFormatError("key repeated; expected each key once", path=path, key=inner)
        for k, v in value.items():
            _check_finite(v, path, f"{key}.{k}" if key else str(k))
    elif isinstance(value, list | tuple):
        for i, v in enumerate(value):
            _check_finite(v, path, f"{key}[{i}]")


def read_metadata(folder: Path) -> dict[str, Any]:
    """``metadata.txt`` as a dict (``{}`` when the file is absent)."""
    path = folder / METADATA_FILE
    if not path.is_file():
        return {}
    value = _json.load_dict_literal(path)
    if not isinstance(value, Mapping):
        raise SourceFormatError(f"expected a dict, found {type(value).__name__}", path=path)
    check_tree(value, path, error=source_error)  # depth, string keys, encodable text (before recursing)
    _check_finite(value, path, "")
    return _json.plain(dict(value))
