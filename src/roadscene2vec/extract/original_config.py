"""Reading the original tool's ``scenegraph_extraction_config.yaml`` (its ``relation_extraction_settings``).

Keys read: ``ACTOR_NAMES``, ``RELATION_NAMES``, ``PROXIMITY_THRESHOLDS``, ``DIRECTIONAL_THRESHOLDS``,
``LANE_THRESHOLD``, ``RELATION_COLORS``, ``proximity_relation_list``, ``directional_relation_list``,
every ``<TYPE>_NAMES`` synonym list and ``frames_limit`` (or the older ``framenum``). The other
sections of the file (``dataset_type``, ``location_data``, ``image_settings``) belong to other
stages and are not read. Legacy keys the original itself ignores are skipped with a warning;
anything else is an error, so a typo does not pass silently.

``translate(..., rules="compat")`` keeps the original's semantics; ``rules="default"`` maps its
vocabulary onto the corrected rules (docs/extraction-rules.md, "Original configs").
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from roadscene2vec.errors import ConfigError
from roadscene2vec.types import ActorKind

SECTION = "relation_extraction_settings"
REQUIRED = ("ACTOR_NAMES", "RELATION_NAMES", "PROXIMITY_THRESHOLDS", "DIRECTIONAL_THRESHOLDS",
            "LANE_THRESHOLD", "RELATION_COLORS", "proximity_relation_list", "directional_relation_list")
#: Keys of older versions that the original's current code ignores too.
LEGACY = re.compile(r"^(framenum|extract_\w+_relations|extract_all_car_car_relations|CENTER_LANE_THRESHOLD"
                    r"|\w+_PROXIMITY_THRESH(_\w+)?)$")
SYNONYMS = re.compile(r"^([A-Z0-9_]+)_NAMES$")

#: Our top-level field -> the original key it is translated from (for error messages).
KEY_HINTS: dict[str, str] = {
    "node_kinds": "ACTOR_NAMES", "ego_kind": "ACTOR_NAMES", "lane_kind": "ACTOR_NAMES",
    "road_kind": "ACTOR_NAMES", "relations": "RELATION_NAMES", "relation_colors": "RELATION_COLORS",
    "proximity": "PROXIMITY_THRESHOLDS", "directional": "DIRECTIONAL_THRESHOLDS",
    "lanes": "LANE_THRESHOLD", "lateral": "RELATION_NAMES (toLeftOf/toRightOf)",
    "pairs": "proximity_relation_list / directional_relation_list", "name_synonyms": "<TYPE>_NAMES",
    "frames_limit": "frames_limit",
}


def is_original(data: Mapping[str, Any]) -> bool:
    """True when ``data`` looks like an original extraction config (rather than our schema)."""
    return SECTION in data or "ACTOR_NAMES" in data or "RELATION_NAMES" in data


class _Reader:
    """Typed access to the settings section; errors name the original key."""

    def __init__(self, settings: Mapping[str, Any], where: str) -> None:
        self.settings = settings
        self.where = where

    def fail(self, key: str, expected: str, found: Any) -> ConfigError:
        return ConfigError(f"{self.where}: field '{SECTION}.{key}': expected {expected}; found {found!r}")

    def names(self, key: str) -> list[str]:
        value = self.settings.get(key)
        if value is None and key.endswith("_NAMES") and key not in ("ACTOR_NAMES", "RELATION_NAMES"):
            return []
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise self.fail(key, "a list of strings", value)
        return list(value)

    def number(self, key: str, value: Any) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(key, "a number", value)
        return float(value)

    def pairs(self, key: str, shape: str) -> list[list[Any]]:
        value = self.settings.get(key)
        if isinstance(value, Mapping) and key == "RELATION_COLORS":
            value = [[k, v] for k, v in value.items()]
        if not isinstance(value, list) or not all(isinstance(v, list) and len(v) == len(shape) for v in value):
            raise self.fail(key, f"a list of [{', '.join(shape)}] entries", value)
        return value


def translate(data: Mapping[str, Any], *, rules: str, source: str | Path) -> dict[str, Any]:
    """Translate an original config into a mapping of our schema.

    Args:
        data: The parsed YAML (the whole file, or only its settings section).
        rules: ``"compat"`` or ``"default"``.
        source: File name for messages.

    Raises:
        ConfigError: A key is missing, unknown or of the wrong shape.
    """
    settings = data.get(SECTION, data) if isinstance(data.get(SECTION, data), Mapping) else None
    if settings is None:
        raise ConfigError(f"{source}: field '{SECTION}': expected a mapping; found {data.get(SECTION)!r}")
    read = _Reader(settings, str(source))
    for key in REQUIRED:
        if key not in settings:
            raise ConfigError(f"{source}: field '{SECTION}.{key}': required by the original config; missing")
    _check_keys(settings, source)
    kinds = read.names("ACTOR_NAMES")
    for needed in ("ego_car", "lane", "road"):
        if needed not in kinds:
            raise read.fail("ACTOR_NAMES", f"a list containing {needed!r} (the original assumes it)", kinds)
    synonyms = {k: read.names(f"{k.upper()}_NAMES") for k in kinds if f"{k.upper()}_NAMES" in settings}
    proximity = [{"relation": str(r), "max_distance": read.number("PROXIMITY_THRESHOLDS", d)}
                 for r, d in read.pairs("PROXIMITY_THRESHOLDS", "rd")]
    sectors = []
    for rel, ranges in read.pairs("DIRECTIONAL_THRESHOLDS", "rr"):
        if not isinstance(ranges, list) or not all(isinstance(r, list) and len(r) == 2 for r in ranges):
            raise read.fail("DIRECTIONAL_THRESHOLDS", "[relation, [[from, to], ...]] entries", [rel, ranges])
        sectors.append({"relation": str(rel), "ranges_deg": [[read.number("DIRECTIONAL_THRESHOLDS", v) for v in r]
                                                              for r in ranges]})
    colors = {str(r): str(c) for r, c in read.pairs("RELATION_COLORS", "rc")}
    lists = {family: [[str(a), str(b), read.number(key, d)] for a, b, d in read.pairs(key, "abd")]
             for family, key in (("proximity", "proximity_relation_list"), ("directional", "directional_relation_list"))}
    limit = settings.get("frames_limit", settings.get("framenum"))
    if limit is not None and (isinstance(limit, bool) or not isinstance(limit, int) or limit < 1):
        raise read.fail("frames_limit", "null or an integer >= 1", limit)
    common = {
        "schema_version": 1, "rules": rules, "units": "feet", "node_kinds": kinds,
        "ego_kind": "ego_car", "lane_kind": "lane", "road_kind": "road",
        "light_kind": "light" if "light" in kinds else None, "sign_kind": "sign" if "sign" in kinds else None,
        "relations": read.names("RELATION_NAMES"), "relation_colors": colors, "proximity": proximity,
        "lateral": {"left": "toLeftOf", "right": "toRightOf"}, "frames_limit": limit,
    }
    threshold = read.number("LANE_THRESHOLD", settings["LANE_THRESHOLD"])
    if rules == "compat":
        pairs = [{"kinds": [a, b], "relations": [family], "max_distance": d}
                 for family, entries in lists.items() for a, b, d in entries]
        return {**common, "actor_kinds": {}, "name_synonyms": synonyms, "kind_groups": {},
                "directional": {"gate_relation": None, "sectors": sectors},
                "lanes": {"relation": "isIn", "threshold": threshold, "straddle": False}, "pairs": pairs}
    return {**common, **_as_default(kinds, synonyms, sectors, lists, source)}


def _check_keys(settings: Mapping[str, Any], source: str | Path) -> None:
    legacy = []
    for key in settings:
        if key in REQUIRED or key == "frames_limit" or SYNONYMS.match(str(key)):
            continue
        if LEGACY.match(str(key)):
            legacy.append(key)
            continue
        raise ConfigError(f"{source}: field '{SECTION}.{key}': unknown key of the original config (a typo?)")
    legacy = [k for k in legacy if k != "framenum"]
    if legacy:
        warnings.warn(f"{source}: legacy keys ignored (the original ignores them too): {legacy}", stacklevel=3)


def _original_type(value: str, kinds: list[str], synonyms: Mapping[str, list[str]]) -> str | None:
    """The kind an ActorKind value maps to, by the original's rule read case-insensitively."""
    for kind in kinds:
        words = [s.lower() for s in synonyms.get(kind, [])]
        if value == kind or any(w and w in value for w in words) or value.startswith(kind):
            return kind
    return None


def _as_default(kinds: list[str], synonyms: Mapping[str, list[str]], sectors: list[dict[str, Any]],
                lists: Mapping[str, list[list[Any]]], source: str | Path) -> dict[str, Any]:
    """The parts of an original config that differ when read as corrected (default) rules."""
    structural = {"ego_car", "lane", "road", "light", "sign"}
    actor_kinds = {}
    for kind in ActorKind:
        target = _original_type(kind.value, [k for k in kinds if k not in structural], synonyms)
        actor_kinds[kind.value] = target
        if target is None:
            warnings.warn(f"{source}: no ACTOR_NAMES type matches actor kind {kind.value!r}; those actors are dropped",
                          stacklevel=3)
    # The original's ranges are meant in its image convention (90 = ahead, counter-clockwise);
    # ours puts 0 ahead, so subtract 90 and split a range that wraps past 0. The [0, 0] isIn
    # "sector" is an artefact of inclusive bounds and is dropped.
    shifted = []
    for sector in sectors:
        ranges = []
        for lo, hi in sector["ranges_deg"]:
            if hi <= lo:
                continue
            a, b = lo - 90.0, hi - 90.0
            if b <= 0.0:
                ranges.append([a + 360.0, b + 360.0])
            elif a < 0.0:
                ranges += [[a + 360.0, 360.0], [0.0, b]]
            else:
                ranges.append([a, b])
        ranges = [r for r in ranges if r[1] > r[0]]
        if ranges:
            shifted.append({"relation": sector["relation"], "ranges_deg": ranges})
    pairs: dict[tuple[str, str, float], list[str]] = {}
    for family, entries in lists.items():
        for a, b, dist in entries:
            if {a, b} & {"lane", "road"}:
                continue  # dead (road) or crashing (lane) in the original
            for fam in (("directional", "lateral") if family == "directional" else (family,)):
                key = (*sorted((a, b)), dist)
                if any(fam in fams and k[:2] == key[:2] for k, fams in pairs.items()):
                    continue
                pairs.setdefault(key, []).append(fam)
    located = [k for k in kinds if k not in ("lane", "road", "light", "sign")]
    return {
        "actor_kinds": actor_kinds,
        "name_synonyms": {k: v for k, v in synonyms.items() if v},
        "kind_groups": {},
        "directional": {"gate_relation": None, "sectors": shifted},
        "lanes": {"relation": "isIn", "width": 12.0, "straddle": True, "straddle_max_distance": 50.0,
                  "max_lanes_each_side": 3, "kinds": located},
        "pairs": [{"kinds": [a, b], "relations": fams, "max_distance": d} for (a, b, d), fams in pairs.items()],
    }
