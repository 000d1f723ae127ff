"""Models by name: ``@register_model("name")`` on a class, ``build_model("name", **kwargs)`` to build one.

Built-in models (``mrgcn``, ``mrgin``) register when :mod:`roadscene2vec.models` is imported;
the image baselines (``resnet50``, ``cnn_lstm``) live in :mod:`roadscene2vec.models.cnn`, which is
imported the first time one of their names is asked for (:data:`LAZY_BUILTINS`), so importing the
models stays light. Models in other installed packages register through the ``roadscene2vec.models`` entry-point
group (``my_model = "my_pkg.models:MyModel"``), loaded the first time a name is not found.
See ``docs/custom-model.md`` for the template.
"""

from __future__ import annotations

import importlib
import inspect
import re
from collections.abc import Callable
from importlib.metadata import entry_points
from typing import Any, TypeVar

from torch import nn

from roadscene2vec.errors import ConfigError

ENTRY_POINT_GROUP = "roadscene2vec.models"
_NAME = re.compile(r"^[a-z][a-z0-9_]*$")
_REGISTRY: dict[str, type[nn.Module]] = {}
_entry_points_loaded = False
#: Built-in model name -> module that registers it when imported.
LAZY_BUILTINS: dict[str, str] = {
    "resnet50": "roadscene2vec.models.cnn",
    "cnn_lstm": "roadscene2vec.models.cnn",
}

ModelClass = TypeVar("ModelClass", bound=type[nn.Module])


def register_model(name: str, *, replace: bool = False) -> Callable[[ModelClass], ModelClass]:
    """Class decorator that makes a model buildable by ``name``.

    Args:
        name: Lower-case identifier (``[a-z][a-z0-9_]*``), as written in configs.
        replace: Allow replacing a model already registered under ``name``.

    Raises:
        ConfigError: Bad name, a name already taken (without ``replace``), or a class that is not
            a ``torch.nn.Module``.
    """
    if not isinstance(name, str) or not _NAME.match(name):
        raise ConfigError(
            f"model name: expected lower-case letters, digits and '_' (e.g. 'my_gnn'), found {name!r}"
        )

    def decorate(cls: ModelClass) -> ModelClass:
        if not (isinstance(cls, type) and issubclass(cls, nn.Module)):
            raise ConfigError(f"model {name!r}: expected a torch.nn.Module subclass, found {cls!r}")
        taken = _REGISTRY.get(name)
        if taken is not None and taken is not cls and not replace:
            raise ConfigError(
                f"model {name!r} is already registered ({taken.__module__}.{taken.__qualname__}); "
                f"pick another name or pass replace=True"
            )
        _REGISTRY[name] = cls
        return cls

    return decorate


def unregister_model(name: str) -> None:
    """Remove ``name`` from the registry (tests and notebooks that re-define a model).

    Raises:
        ConfigError: ``name`` is not registered.
    """
    if _REGISTRY.pop(name, None) is None:
        raise ConfigError(f"model {name!r} is not registered; registered: {available_models()}")


def _load_entry_points() -> None:
    global _entry_points_loaded
    if _entry_points_loaded:
        return
    _entry_points_loaded = True
    for entry in entry_points(group=ENTRY_POINT_GROUP):
        if entry.name in _REGISTRY:
            continue
        try:
            target = entry.load()
        except Exception as exc:  # a broken plugin must not hide the built-in models
            raise ConfigError(
                f"entry point {entry.name!r} ({entry.value}) of {ENTRY_POINT_GROUP!r} failed to load: {exc}"
            ) from exc
        if entry.name not in _REGISTRY and isinstance(target, type):
            register_model(entry.name)(target)


def _load_builtin(name: str) -> None:
    """Import the module of a lazily registered built-in model (no-op for other names)."""
    module = LAZY_BUILTINS.get(name) if isinstance(name, str) else None
    if module is not None and name not in _REGISTRY:
        importlib.import_module(module)


def available_models() -> list[str]:
    """Names of all registered models (built-in, lazily imported built-in, plugins), sorted."""
    _load_entry_points()
    return sorted(set(_REGISTRY) | set(LAZY_BUILTINS))


def get_model(name: str) -> type[nn.Module]:
    """The class registered under ``name``.

    Raises:
        ConfigError: Unknown name; the message lists the registered ones.
    """
    if name not in _REGISTRY:
        _load_builtin(name)
    if name not in _REGISTRY:
        _load_entry_points()
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):
        raise ConfigError(f"model: expected one of {available_models()}, found {name!r}") from None


def build_model(name: str, **kwargs: Any) -> nn.Module:
    """Build the model registered under ``name`` with constructor keyword arguments ``kwargs``.

    Raises:
        ConfigError: Unknown name, or an argument the constructor does not take / a required one
            missing (the message lists the accepted arguments). Bad argument values raise the
            model's own :class:`~roadscene2vec.errors.ValidationError`.
    """
    cls = get_model(name)
    signature = inspect.signature(cls)
    try:
        signature.bind(**kwargs)
    except TypeError as exc:
        accepted = [p for p in signature.parameters if p not in ("self", "args", "kwargs")]
        raise ConfigError(f"model {name!r}: {exc}; accepted arguments: {accepted}") from None
    model = cls(**kwargs)
    from roadscene2vec.models.pyg_sources import discard_generated_sources

    discard_generated_sources()  # PyG's generated propagate files, now imported
    return model
