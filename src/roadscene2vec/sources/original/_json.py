"""Reading JSON files of a clip folder with precise errors (internal).

Python's ``json`` keeps the *last* value of a repeated key without a word; a clip file with the
same frame number twice would silently lose a frame. Objects are therefore decoded into
:class:`JsonObject`, a ``dict`` that remembers which keys were repeated, so callers can raise an
error naming the duplicated frame or actor id.
"""

from __future__ import annotations

import ast
import json
from pathlib import Path
from typing import Any

from roadscene2vec.errors import SourceFormatError

#: Largest ``metadata.txt`` read [characters] (the recorder's is a few hundred).
MAX_DICT_LITERAL_CHARS = 1_000_000


class JsonObject(dict):
    """A decoded JSON object; ``duplicates`` lists keys that occurred more than once."""

    __slots__ = ("duplicates",)

    def __init__(self, pairs: list[tuple[str, Any]]) -> None:
        super().__init__(pairs)
        self.duplicates: tuple[str, ...] = ()
        if len(self) != len(pairs):
            seen: set[str] = set()
            repeated = []
            for key, _ in pairs:
                if key in seen and key not in repeated:
                    repeated.append(key)
                seen.add(key)
            self.duplicates = tuple(repeated)


def duplicates_of(value: Any) -> tuple[str, ...]:
    """Keys repeated in a decoded object (empty for anything else)."""
    return getattr(value, "duplicates", ())


def plain(value: Any) -> Any:
    """``value`` with every :class:`JsonObject` replaced by a plain ``dict`` (recursively)."""
    if isinstance(value, dict):
        return {key: plain(item) for key, item in value.items()}
    if isinstance(value, list):
        return [plain(item) for item in value]
    return value


def read_text(path: Path) -> str:
    """Read a UTF-8 text file, turning decoding and OS errors into :class:`SourceFormatError`."""
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise SourceFormatError(
            f"expected UTF-8 text, found undecodable bytes ({exc.reason})", path=path
        ) from exc
    except OSError as exc:
        raise SourceFormatError(f"cannot read the file ({exc.strerror or exc})", path=path) from exc


def loads(text: str, path: Path) -> Any:
    """Decode JSON ``text`` of ``path``; a syntax error names the line and column."""
    try:
        return json.loads(text, object_pairs_hook=JsonObject)
    except json.JSONDecodeError as exc:
        snippet = text[max(0, exc.pos - 20) : exc.pos + 20].replace("\n", " ")
        raise SourceFormatError(
            f"malformed JSON at line {exc.lineno}, column {exc.colno}: {exc.msg} (near {snippet!r})",
            path=path,
        ) from exc
    except RecursionError as exc:
        raise SourceFormatError("malformed JSON: nested too deeply", path=path) from exc
    except ValueError as exc:  # the only other one: an integer literal beyond Python's digit limit
        raise SourceFormatError(f"expected numbers of ordinary size, found {str(exc)[:120]}", path=path) from None


def load_file(path: Path) -> Any:
    """Read and decode the JSON file ``path``."""
    return loads(read_text(path), path)


def load_dict_literal(path: Path) -> Any:
    """Decode a file holding one dict literal (``metadata.txt``): JSON first, then a Python literal.

    The original recorder writes JSON; hand-edited files sometimes use Python syntax (single
    quotes, ``True``). :func:`ast.literal_eval` evaluates literals only, never code.
    """
    text = read_text(path)
    if len(text) > MAX_DICT_LITERAL_CHARS:
        raise SourceFormatError(f"expected at most {MAX_DICT_LITERAL_CHARS:,} characters, found {len(text):,}", path=path)
    try:
        return json.loads(text, object_pairs_hook=JsonObject)
    except (RecursionError, ValueError) as exc:
        if not isinstance(exc, json.JSONDecodeError):  # too deep, or a huge integer
            raise SourceFormatError(f"expected a JSON object of ordinary size and depth ({str(exc)[:120]})", path=path) from None
        json_exc = exc
        try:
            return ast.literal_eval(text.strip())
        except (ValueError, SyntaxError, TypeError, MemoryError, RecursionError) as exc:
            raise SourceFormatError(
                f"expected a JSON object or a Python dict literal, found text that is neither "
                f"(JSON: {json_exc.msg} at line {json_exc.lineno}, column {json_exc.colno})",
                path=path,
            ) from exc
