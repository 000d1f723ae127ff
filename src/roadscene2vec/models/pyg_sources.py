"""Remove the source files PyG writes for every message-passing class a process instantiates.

PyG (2.5 and later) renders each ``MessagePassing`` subclass's ``propagate`` (and
``edge_updater``) from a template into ``<tmp>/<module>_<Class>_propagate_<random>.py`` the first
time the class is instantiated in a process, imports it, and never deletes it: every training
run, experiment worker and test process left a few files behind (thousands over a test suite).
Once imported, the module lives in ``sys.modules`` and its file is not read again, so it can go.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

#: Module-name endings of PyG's generated modules (``message_passing.py``'s template names).
_GENERATED = ("_propagate", "_edge_updater")


def discard_generated_sources() -> list[Path]:
    """Delete the generated files of the modules this process has already imported; return them.

    Only files directly in the temporary folder whose names are ``<module name>_<random>.py``
    of a loaded generated module are touched.
    """
    folder = Path(tempfile.gettempdir()).resolve()
    removed: list[Path] = []
    for name, module in list(sys.modules.items()):
        if not name.endswith(_GENERATED):
            continue
        file = getattr(module, "__file__", None)
        if not file:
            continue
        path = Path(file)
        if path.parent.resolve() != folder or not (path.name.startswith(name + "_") and path.suffix == ".py"):
            continue
        try:
            path.unlink()
        except FileNotFoundError:
            continue
        removed.append(path)
    return removed
