"""Decode untrusted JSON and YAML files with limits: size, nesting depth, value count, no duplicate keys.

Python's ``json`` and PyYAML keep the last of two equal keys without a word, recurse until
``RecursionError``, refuse integers over 4,300 digits with a bare ``ValueError`` and read a 20 MB
file for a minute. Every file a user hands to roadscene2vec (configs, clip metadata, checkpoint
and resume JSON) goes through here, so each of those becomes one typed error naming the file.

The error type is the caller's choice (``error=``): :class:`~roadscene2vec.errors.ConfigError`
for configs (the default), :class:`~roadscene2vec.errors.SourceFormatError` for dataset files.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

from roadscene2vec.errors import ConfigError, RoadScene2VecError, SourceFormatError

#: Deepest nesting of objects/arrays accepted (configs and metadata are a few levels deep).
MAX_DEPTH = 32
#: Largest file accepted by default [bytes] (configs and checkpoint JSON are kilobytes).
MAX_BYTES = 4 * 1024 * 1024
#: Most values (scalars and containers, aliases expanded) in one document.
MAX_VALUES = 1_000_000

ErrorFactory = Callable[[str, Path], Exception]


def config_error(message: str, path: Path) -> Exception:
    """A :class:`ConfigError` naming ``path``."""
    return ConfigError(f"{path}: {message}")


def source_error(message: str, path: Path) -> Exception:
    """A :class:`SourceFormatError` naming ``path``."""
    return SourceFormatError(message, path=path)


def read_text(path: str | Path, *, max_bytes: int = MAX_BYTES, error: ErrorFactory = config_error) -> str:
    """Read a UTF-8 text file of at most ``max_bytes`` bytes.

    Raises:
        The ``error`` type: not a readable regular file, too large, or not UTF-8.
    """
    path = Path(path)
    try:
        if not path.is_file():
            raise error("cannot read: expected a file, found a folder" if path.is_dir() else "cannot read: file not found", path)
        size = path.stat().st_size
        if size > max_bytes:
            raise error(f"expected at most {max_bytes:,} bytes, found {size:,}", path)
        data = path.read_bytes()
    except OSError as exc:
        raise error(f"cannot read the file ({exc.strerror or exc})", path) from exc
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"expected UTF-8 text, found undecodable bytes at byte {exc.start} ({exc.reason})", path) from exc


def check_tree(value: Any, path: Path, *, max_depth: int = MAX_DEPTH, max_values: int = MAX_VALUES,
               error: ErrorFactory = config_error) -> Any:
    """Check a decoded document: nesting depth, value count, string keys, encodable strings.

    Iterative (no recursion), and it stops at the first problem, so a hostile document costs at
    most ``max_values`` steps.

    Returns:
        ``value`` unchanged.
    """
    stack: list[tuple[Any, int, str]] = [(value, 0, "")]
    seen = 0
    while stack:
        item, depth, where = stack.pop()
        seen += 1
        if seen > max_values:
            raise error(f"expected at most {max_values:,} values, found more (anchors/aliases expand)", path)
        if isinstance(item, str):
            _check_string(item, path, where, error)
            continue
        if not isinstance(item, dict | list | tuple):
            continue
        if depth >= max_depth:
            raise error(f"expected at most {max_depth} nested levels, found more at {where or 'the top'}", path)
        if isinstance(item, dict):
            for key, child in item.items():
                if not isinstance(key, str):
                    raise error(f"expected string keys, found {type(key).__name__} {key!r:.40} at {where or 'the top'}", path)
                _check_string(key, path, where, error)
                stack.append((child, depth + 1, f"{where}.{key}" if where else key))
        else:
            stack.extend((child, depth + 1, f"{where}[{i}]") for i, child in enumerate(item))
    return value


def _check_string(text: str, path: Path, where: str, error: ErrorFactory) -> None:
    try:
        text.encode("utf-8")
    except UnicodeEncodeError as exc:
        raise error(f"expected encodable text, found a lone surrogate {text[exc.start]!r} at {where or 'the top'}", path) from None


def _no_duplicates(path: Path, error: ErrorFactory) -> Callable[[list[tuple[str, Any]]], dict]:
    def hook(pairs: list[tuple[str, Any]]) -> dict:
        out: dict[str, Any] = {}
        for key, value in pairs:
            if key in out:
                raise error(f"key {key!r:.60} repeated in one object; expected each key once", path)
            out[key] = value
        return out

    return hook


def loads_json(text: str, path: str | Path, *, max_depth: int = MAX_DEPTH, error: ErrorFactory = config_error,
               object_pairs_hook: Callable[[list[tuple[str, Any]]], Any] | None = None) -> Any:
    """Decode JSON ``text`` of ``path``: duplicate keys, NaN/Infinity, deep nesting and huge integers are errors.

    Args:
        text: The document.
        path: The file it came from (named in errors).
        max_depth: Deepest nesting accepted.
        error: Error factory ``(message, path) -> exception``.
        object_pairs_hook: Instead of refusing duplicate keys, build objects with this hook
            (the clip reader's, which names the repeated frame or actor).
    """
    path = Path(path)
    hook = object_pairs_hook or _no_duplicates(path, error)
    try:
        value = json.loads(text, object_pairs_hook=hook, parse_constant=_refuse_constant(path, error))
    except RoadScene2VecError:
        raise
    except json.JSONDecodeError as exc:
        snippet = text[max(0, exc.pos - 20) : exc.pos + 20].replace("\n", " ")
        raise error(f"malformed JSON at line {exc.lineno}, column {exc.colno}: {exc.msg} (near {snippet!r})", path) from None
    except RecursionError:
        raise error(f"malformed JSON: nested too deeply (expected at most {max_depth} levels)", path) from None
    except ValueError as exc:  # the only other one: an integer literal beyond Python's digit limit
        raise error(f"expected numbers of ordinary size, found {str(exc)[:120]}", path) from None
    return check_tree(value, path, max_depth=max_depth, error=error)


def _refuse_constant(path: Path, error: ErrorFactory) -> Callable[[str], Any]:
    def refuse(name: str) -> Any:
        raise error(f"expected a finite number, found {name} (not JSON)", path)

    return refuse


def load_json(path: str | Path, *, max_bytes: int = MAX_BYTES, max_depth: int = MAX_DEPTH,
              error: ErrorFactory = config_error) -> Any:
    """Read and decode a JSON file with the limits of :func:`read_text` and :func:`loads_json`."""
    return loads_json(read_text(path, max_bytes=max_bytes, error=error), path, max_depth=max_depth, error=error)


def loads_yaml(text: str, path: str | Path, *, max_depth: int = MAX_DEPTH, error: ErrorFactory = config_error) -> Any:
    """Decode YAML ``text`` (safe constructors only) with duplicate keys as errors and the limits above."""
    import yaml

    path = Path(path)
    if _flow_depth(text) > max_depth:  # PyYAML takes seconds to reach RecursionError on 3,000 levels
        raise error(f"not valid YAML: nested too deeply (expected at most {max_depth} levels of [ and {{)", path)
    try:
        value = yaml.load(text, Loader=_strict_loader(path, error))  # noqa: S506 (a SafeLoader subclass)
    except RoadScene2VecError:
        raise
    except RecursionError:
        raise error(f"not valid YAML: nested too deeply (expected at most {max_depth} levels)", path) from None
    except yaml.YAMLError as exc:
        raise error(f"not valid YAML ({str(exc)[:300]})", path) from None
    except ValueError as exc:  # an integer beyond Python's digit limit, a bad timestamp...
        raise error(f"malformed YAML value: {str(exc)[:200]}", path) from None
    return check_tree(value, path, max_depth=max_depth, error=error)


def load_yaml(path: str | Path, *, max_bytes: int = MAX_BYTES, max_depth: int = MAX_DEPTH,
              error: ErrorFactory = config_error) -> Any:
    """Read and decode a YAML file with the limits of :func:`read_text` and :func:`loads_yaml`."""
    return loads_yaml(read_text(path, max_bytes=max_bytes, error=error), path, max_depth=max_depth, error=error)


def _flow_depth(text: str) -> int:
    """Deepest nesting of ``[``/``{`` in ``text`` (brackets inside quoted strings count too: a bound)."""
    import numpy as np

    data = np.frombuffer(text.encode("utf-8", "surrogatepass"), dtype=np.uint8)
    step = np.zeros(data.shape, dtype=np.int32)
    step[(data == ord("[")) | (data == ord("{"))] = 1
    step[(data == ord("]")) | (data == ord("}"))] = -1
    return int(np.cumsum(step).max(initial=0))


def _strict_loader(path: Path, error: ErrorFactory) -> type:
    import yaml

    base = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml's parser when built with it (faster)

    class StrictLoader(base):  # type: ignore[misc, valid-type]
        """PyYAML's safe loader refusing repeated mapping keys."""

        def construct_mapping(self, node, deep=False):
            seen = set()
            for key_node, _ in node.value:
                key = self.construct_object(key_node, deep=True)
                try:
                    repeated = key in seen
                except TypeError:  # an unhashable key: SafeLoader's own error says so
                    break
                if repeated:
                    line = key_node.start_mark.line + 1
                    raise error(f"key {key!r:.60} repeated at line {line}; expected each key once", path)
                seen.add(key)
            return super().construct_mapping(node, deep=deep)

    return StrictLoader
