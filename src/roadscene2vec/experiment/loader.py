"""Reading an experiment file: YAML (safe loader) -> :class:`ExperimentConfig`, with clear errors.

Every error is a :class:`~roadscene2vec.errors.ConfigError` naming the YAML file and the dotted
field (``datasets.highway.generate``, ``protocol.splits``), with what was expected and found.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import ValidationError as PydanticValidationError

from roadscene2vec.errors import ConfigError
from roadscene2vec.experiment.config import ExperimentConfig
from roadscene2vec.util.safe_load import load_yaml


@dataclass(frozen=True)
class ExperimentFile:
    """A validated experiment config and the file it came from.

    Attributes:
        config: The validated config.
        path: The YAML file (relative paths inside it are resolved against its folder first).
    """

    config: ExperimentConfig
    path: Path

    @property
    def name(self) -> str:
        """``name`` of the config, else the file's stem."""
        return self.config.name or self.path.stem

    def resolve_path(self, value: str, field: str) -> Path:
        """A path of the config: absolute, else relative to the file's folder, else to the working folder.

        Raises:
            ConfigError: Neither exists (the message names the field and both places tried).
        """
        raw = Path(value).expanduser()
        if raw.is_absolute():
            candidates = [raw]
        else:
            candidates = [(self.path.parent / raw).resolve(), raw.resolve()]
        for candidate in candidates:
            if candidate.exists():
                return candidate
        tried = " or ".join(str(c) for c in dict.fromkeys(candidates))
        raise ConfigError(f"{self.path}: field '{field}': expected an existing path, found {value!r} (tried {tried})")


def _dotted(loc: tuple[Any, ...]) -> str:
    text = ""
    for part in loc:
        if isinstance(part, int):
            text += f"[{part}]"
        elif part not in ("paper", "kfold"):  # the discriminated union's tag adds the kind to the path
            text += f".{part}" if text else str(part)
    return text or "<root>"


def format_errors(exc: PydanticValidationError, source: str) -> ConfigError:
    """A :class:`ConfigError` naming ``source`` and, per problem, the field, expected and found."""
    lines = []
    for err in exc.errors():
        field = _dotted(tuple(err["loc"]))
        found = err.get("input")
        if err["type"] == "extra_forbidden":
            lines.append(f"field '{field}': unknown key (a typo?); found {found!r}")
        elif err["type"] == "missing":
            lines.append(f"field '{field}': required, found nothing")
        else:
            msg = err["msg"].removeprefix("Value error, ")
            named = re.match(r"^([\w.\[\]-]+(?: \([\w ]+\))?): (.*)$", msg, re.S)
            if field == "<root>" and named:  # cross-section checks name their field themselves
                field, msg = named.group(1), named.group(2)
            shown = found if not isinstance(found, dict) else {k: "..." for k in found}
            lines.append(f"field '{field}': {msg}; found {shown!r}")
    return ConfigError(f"{source}: invalid experiment config:\n  " + "\n  ".join(lines))


def load_experiment_config(path: str | Path) -> ExperimentFile:
    """Read and validate an experiment YAML (safe loader).

    Raises:
        ConfigError: Missing file, invalid YAML, or a field that fails validation.
    """
    path = Path(path).resolve()
    tree = load_yaml(path)  # size/depth limits, duplicate keys refused (util.safe_load)
    if not isinstance(tree, dict):
        raise ConfigError(f"{path}: expected a mapping of sections at the top, found {type(tree).__name__}")
    try:
        return ExperimentFile(ExperimentConfig.model_validate(tree), path)
    except PydanticValidationError as exc:
        raise format_errors(exc, str(path)) from None
