"""Package exports: lazy names stay the functions after their submodules load; imports are quiet."""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import subprocess
import sys
from types import ModuleType

import roadscene2vec


def _packages() -> list[str]:
    return ["roadscene2vec"] + [m.name for m in pkgutil.walk_packages(roadscene2vec.__path__, "roadscene2vec.")
                                if m.ispkg and ".app" not in m.name]


def test_train_exports_functions_even_after_submodule_import():
    import roadscene2vec.train.fit  # noqa: F401  (the submodules of the same names, loaded first)
    import roadscene2vec.train.predict  # noqa: F401
    from roadscene2vec.train import cross_validate, fit, predict

    assert inspect.isfunction(fit) and fit.__module__ == "roadscene2vec.train.fit"
    assert inspect.isfunction(predict) and predict.__module__ == "roadscene2vec.train.predict"
    assert inspect.isfunction(cross_validate)
    assert isinstance(importlib.import_module("roadscene2vec.train.fit"), ModuleType)
    assert "fit" in dir(importlib.import_module("roadscene2vec.train"))


def test_no_exported_name_is_shadowed_by_a_submodule():
    shadowed = []
    for name in _packages():
        package = importlib.import_module(name)
        submodules = {m.name for m in pkgutil.iter_modules(package.__path__)}
        for export in getattr(package, "__all__", []):
            if export in submodules:
                importlib.import_module(f"{name}.{export}")
                if isinstance(getattr(package, export), ModuleType):
                    shadowed.append(f"{name}.{export}")
    assert not shadowed


def test_library_imports_without_warnings():
    code = ("import roadscene2vec as rs2v, roadscene2vec.train.fit, roadscene2vec.train.predict, "
            "roadscene2vec.models, roadscene2vec.tensorize, roadscene2vec.store; rs2v.load_model")
    done = subprocess.run([sys.executable, "-W", "error", "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""
