"""Loading extraction configs: presets, our YAML schema, and the original tool's YAML.

Every problem raises :class:`~roadscene2vec.errors.ConfigError` naming the file, the field (dotted
path, ``proximity[1].max_distance``), what was expected and what was found.
"""

from __future__ import annotations

import copy
import functools
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import pydantic
import yaml

from roadscene2vec.errors import ConfigError
from roadscene2vec.extract import original_config
from roadscene2vec.extract.config import ExtractionConfig, FieldProblem
from roadscene2vec.util.safe_load import load_yaml

RuleSet = Literal["default", "compat"]
RULE_SETS: tuple[str, ...] = ("default", "compat")
#: Named presets: the two rule sets, and variants of the default rules (each preset file names
#: its ``base`` and overrides only what differs).
PRESETS: tuple[str, ...] = (*RULE_SETS, "metres", "risk", "risk-path")


@functools.cache
def _preset_text(name: str) -> str:
    return resources.files("roadscene2vec.extract.presets").joinpath(f"{name}.yaml").read_text("utf-8")


@functools.cache
def _preset_tree(name: str) -> dict[str, Any]:
    """The parsed preset file, once per process (callers deep-copy it).

    Parsing the default preset with PyYAML's pure-Python loader took 12 ms, and a run loads a
    config (and so its preset) more than once; libyaml's safe loader, when PyYAML has it, reads
    the same trusted file into the same tree in a fraction of that.
    """
    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
    return yaml.load(_preset_text(name), Loader=loader)  # noqa: S506 (a safe loader)


def preset_data(name: str) -> dict[str, Any]:
    """The raw mapping of preset ``name`` with its base preset merged in (a fresh copy)."""
    if name not in PRESETS:
        raise ConfigError(f"preset: expected one of {list(PRESETS)}, found {name!r}")
    data = copy.deepcopy(_preset_tree(name))
    base = data.pop("base", None)
    return merge(preset_data(base), data) if base else data


def load_extraction_config(path: str | Path | None = None, *, rules: str | None = None,
                           preset: str | None = None) -> ExtractionConfig:
    """Load an extraction config.

    Args:
        path: ``None`` for a preset; a YAML in our schema (keys left out come from the preset it
            names with ``preset:``, else from the preset of its ``rules``; mappings merge key by
            key, lists replace); or the original tool's ``scenegraph_extraction_config.yaml``
            (recognised by its keys).
        rules: Rule set (``default`` or ``compat``); overrides the file's ``rules``. Without a
            path, a preset name is accepted here too. For an original config it defaults to
            ``"compat"``; ``"default"`` translates the original's vocabulary into corrected rules.
        preset: Preset to start from (see :data:`PRESETS`): ``default`` (the corrected rules,
            thresholds in feet), ``compat`` (the original's rules), ``metres`` (the default rules
            with the thresholds read as metres, the original's effective CARLA reach), ``risk``
            (``metres`` plus time-to-collision and headway relations; the preset for risk and
            collision work, see docs/extraction-rules.md).

    Returns:
        The validated config.

    Raises:
        ConfigError: The file cannot be read or a value is invalid (the message names the field).
    """
    if path is None:
        name = preset or rules or "default"
        if name not in PRESETS:
            field = "preset" if preset is not None else "rules"
            raise ConfigError(f"{field}: expected a rule set or preset of {list(PRESETS)}, found {name!r}")
        if rules is not None and preset is not None and rules not in RULE_SETS:
            raise ConfigError(f"rules: expected one of {list(RULE_SETS)}, found {rules!r}")
        data = preset_data(name)
        if preset is not None and rules is not None:
            data["rules"] = rules
        return validate_config(data, source=f"preset {name!r}")
    if rules is not None and rules not in RULE_SETS:
        raise ConfigError(f"rules: expected one of {list(RULE_SETS)}, found {rules!r}")
    source = Path(path)
    data = _read_yaml(source)
    if original_config.is_original(data):
        translated = original_config.translate(data, rules=rules or "compat", source=source)
        return validate_config(translated, source=f"{source} (original config, read as rules {rules or 'compat'!r})",
                               key_hints=original_config.KEY_HINTS)
    base = preset or data.pop("preset", None)
    if base is not None and base not in PRESETS:
        raise ConfigError(f"{source}: field 'preset': expected one of {list(PRESETS)}; found {base!r}")
    chosen = rules or data.get("rules") or (preset_data(base)["rules"] if base else "default")
    if chosen not in RULE_SETS:
        raise ConfigError(f"{source}: field 'rules': expected one of {list(RULE_SETS)}; found {chosen!r}")
    merged = merge(preset_data(base or chosen), data)
    merged["rules"] = chosen
    return validate_config(merged, source=str(source))


def _read_yaml(path: Path) -> dict[str, Any]:
    data = load_yaml(path)  # size/depth limits, duplicate keys refused (util.safe_load)
    if not isinstance(data, Mapping):
        raise ConfigError(f"{path}: expected a mapping of config keys at the top level, found {type(data).__name__}")
    return dict(data)


def merge(base: Mapping[str, Any], override: Mapping[str, Any]) -> dict[str, Any]:
    """``override`` on top of ``base``: nested mappings merge key by key, anything else replaces."""
    out = dict(base)
    for key, value in override.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = merge(out[key], value)
        else:
            out[key] = value
    return out


def validate_config(data: Mapping[str, Any], *, source: str, key_hints: Mapping[str, str] | None = None) -> ExtractionConfig:
    """Validate ``data`` as an :class:`ExtractionConfig`, turning failures into :class:`ConfigError`.

    Args:
        data: Mapping in our schema.
        source: What to name in the message (file path or preset).
        key_hints: Top-level field -> the original key it came from (added to messages).
    """
    try:
        return ExtractionConfig.model_validate(dict(data))
    except pydantic.ValidationError as exc:
        lines = [_describe(err, key_hints or {}) for err in exc.errors()]
        raise ConfigError(f"{source}: invalid extraction config:\n  " + "\n  ".join(lines)) from None


def _dotted(loc: tuple[Any, ...]) -> str:
    text = ""
    for part in loc:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text or "<config>"


def _describe(err: Mapping[str, Any], hints: Mapping[str, str]) -> str:
    problem = (err.get("ctx") or {}).get("error")
    if isinstance(problem, FieldProblem):
        path, message = problem.path, problem.message
    else:
        path = _dotted(tuple(err.get("loc", ())))
        found = err.get("input")
        message = f"expected {err.get('msg', 'a valid value')}; found {found!r}"
        if err.get("type") == "extra_forbidden":
            message = f"unknown field (a typo?); found {found!r}"
        elif err.get("type") == "missing":
            message = "required field is missing"
    hint = hints.get(path.split(".")[0].split("[")[0])
    suffix = f" (from the original's {hint})" if hint else ""
    return f"field '{path}'{suffix}: {message}"
