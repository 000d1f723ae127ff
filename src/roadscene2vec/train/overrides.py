"""Dotted command-line overrides: ``training.epochs=5 model.hidden_dims=[32,32]``.

Values are parsed as YAML scalars or flow collections with ``yaml.safe_load`` (never ``eval``), so
``5`` is an int, ``1e-3`` a float, ``[32,32]`` a list, ``null`` is ``None`` and ``true`` a bool.
Quote a value to keep it a string: ``logging.wandb.project='123'``.
"""

from __future__ import annotations

import copy
import re
from collections.abc import Iterable, Mapping
from typing import Any

import yaml

from roadscene2vec.errors import ConfigError

_KEY = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$")


def _yaml_float(text: str) -> float | None:
    # PyYAML (YAML 1.1) reads "1e-3" as a string; a float is what a user means.
    try:
        return float(text) if re.fullmatch(r"[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+", text) else None
    except ValueError:  # pragma: no cover - the pattern only admits floats
        return None


def parse_value(text: str) -> Any:
    """Parse one override value as YAML (safe loader).

    Args:
        text: The text after ``=``.

    Returns:
        The parsed value (scalar, list or mapping).

    Raises:
        ConfigError: The text is not valid YAML.
    """
    as_float = _yaml_float(text.strip())
    if as_float is not None:
        return as_float
    try:
        return yaml.safe_load(text) if text.strip() else None
    except yaml.YAMLError as exc:
        raise ConfigError(f"override value {text!r}: expected a YAML scalar or [list], found invalid YAML ({exc})") from exc


def parse_overrides(items: Iterable[str]) -> list[tuple[str, Any]]:
    """Split ``key.path=value`` strings into ``(dotted key, value)`` pairs, in order.

    Raises:
        ConfigError: An item has no ``=`` or an invalid key.
    """
    pairs: list[tuple[str, Any]] = []
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep:
            raise ConfigError(f"override {item!r}: expected 'dotted.key=value', found no '='")
        if not _KEY.match(key):
            raise ConfigError(f"override {item!r}: expected a dotted key of identifiers, found {key!r}")
        pairs.append((key, parse_value(value)))
    return pairs


def set_dotted(tree: Mapping[str, Any], key: str, value: Any) -> dict[str, Any]:
    """Return a deep copy of ``tree`` with ``key`` (dotted) set to ``value``.

    Intermediate mappings are created; a non-mapping on the way is an error.

    Raises:
        ConfigError: A prefix of ``key`` names a value that is not a mapping.
    """
    out = copy.deepcopy(dict(tree))
    node = out
    parts = key.split(".")
    for depth, part in enumerate(parts[:-1]):
        child = node.get(part)
        if child is None:
            child = node[part] = {}
        elif not isinstance(child, dict):
            prefix = ".".join(parts[: depth + 1])
            raise ConfigError(
                f"override {key}: expected {prefix!r} to be a section, found the value {child!r}"
            )
        node = child
    node[parts[-1]] = value
    return out


def apply_overrides(tree: Mapping[str, Any], items: Iterable[str] | Iterable[tuple[str, Any]]) -> dict[str, Any]:
    """Apply overrides (``"a.b=1"`` strings or parsed pairs) to a nested dict, returning a copy."""
    out = copy.deepcopy(dict(tree))
    for item in items:
        key, value = parse_overrides([item])[0] if isinstance(item, str) else item
        out = set_dotted(out, key, value)
    return out
