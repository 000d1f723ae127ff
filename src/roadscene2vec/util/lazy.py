"""Lazy re-exports for package ``__init__`` modules that never lose to a same-named submodule.

A package that re-exports a function ``fit`` from its submodule ``fit`` through a PEP 562
``__getattr__`` breaks as soon as the submodule is imported: the import system then binds the
*module* as the package attribute ``fit``, and ``from package import fit`` returns the module.
:func:`lazy_exports` turns the package into a :class:`LazyPackage`, which declines exactly that
binding, so the exported name keeps meaning the function. The submodule itself stays importable
by its dotted path (``from package.fit import ...``, ``importlib.import_module``).
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Mapping
from types import ModuleType
from typing import Any


class LazyPackage(ModuleType):
    """Module type of a package with lazy exports (see the module docstring)."""

    def __getattr__(self, name: str) -> Any:
        exports = self.__dict__.get("_lazy_exports", {})
        if name not in exports:
            raise AttributeError(f"module {self.__name__!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(exports[name]), name)
        self.__dict__[name] = value  # cached: later look-ups skip the import machinery
        return value

    def __setattr__(self, name: str, value: Any) -> None:
        exports = self.__dict__.get("_lazy_exports", {})
        if name in exports and isinstance(value, ModuleType) and value.__name__ == f"{self.__name__}.{name}":
            return  # the import system binding submodule `name`: the export of that name wins
        super().__setattr__(name, value)

    def __dir__(self) -> list[str]:
        return sorted(set(super().__dir__()) | set(self.__dict__.get("_lazy_exports", {})))


def lazy_exports(package: str, exports: Mapping[str, str]) -> None:
    """Make ``package`` export ``name`` from module ``exports[name]`` on first access.

    Args:
        package: The package's ``__name__`` (call this from its ``__init__``).
        exports: Exported name -> dotted module that defines it.
    """
    module = sys.modules[package]
    module.__dict__["_lazy_exports"] = dict(exports)
    module.__class__ = LazyPackage
