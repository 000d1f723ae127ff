"""Simulator registry: name -> ``ClipSimulator`` class, imported lazily by dotted path.

Adapters live in their own packages and are imported only when asked for, so a missing optional
dependency (highway-env, CARLA) only matters to whoever uses that simulator.
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Mapping
from typing import Any

from roadscene2vec.errors import ConfigError, MissingExtraError
from roadscene2vec.sources.protocol import ClipSimulator

_SIMULATORS: dict[str, str] = {
    "sumo": "roadscene2vec.sources.sumo:SumoSimulator",
    "highway-env": "roadscene2vec.sources.highway_env:HighwayEnvSimulator",
}


def register_simulator(name: str, target: str, *, replace: bool = False) -> None:
    """Register ``"package.module:ClassName"`` under ``name``.

    Raises:
        ConfigError: Bad target string, or the name is taken and ``replace`` is false.
    """
    if ":" not in target or target.startswith(":") or target.endswith(":"):
        raise ConfigError(f"simulator target: expected 'package.module:ClassName', found {target!r}")
    if name in _SIMULATORS and not replace and _SIMULATORS[name] != target:
        raise ConfigError(f"simulator {name!r}: already registered as {_SIMULATORS[name]!r}")
    _SIMULATORS[name] = target


def simulator_names() -> tuple[str, ...]:
    """Registered simulator names."""
    return tuple(sorted(_SIMULATORS))


def simulator_class(name: str) -> type:
    """Import and return the class registered as ``name``.

    Raises:
        ConfigError: Unknown name (the message lists the registered ones).
        MissingExtraError: The module (or a dependency of it) cannot be imported.
    """
    if name not in _SIMULATORS:
        raise ConfigError(f"simulator: expected one of {', '.join(simulator_names())}, found {name!r}")
    module_name, _, class_name = _SIMULATORS[name].partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise MissingExtraError(
            f"simulator {name!r} is not available: importing {module_name} failed ({exc}); "
            "install the matching extra (e.g. `pip install 'roadscene2vec[highway]'` for highway-env)"
        ) from exc
    try:
        return getattr(module, class_name)
    except AttributeError as exc:
        raise MissingExtraError(f"simulator {name!r}: {module_name} has no class {class_name!r}") from exc


def create_simulator(name: str, settings: Mapping[str, Any] | None = None) -> ClipSimulator:
    """Instantiate a simulator, passing only the ``settings`` its constructor accepts.

    Raises:
        ConfigError: Unknown name or the instance does not implement ``ClipSimulator``.
        MissingExtraError: The adapter cannot be imported.
    """
    cls = simulator_class(name)
    accepted = inspect.signature(cls).parameters
    kwargs = {k: v for k, v in dict(settings or {}).items() if k in accepted and v is not None}
    simulator = cls(**kwargs)
    if not isinstance(simulator, ClipSimulator):
        raise ConfigError(f"simulator {name!r}: {cls.__name__} does not implement ClipSimulator")
    return simulator
