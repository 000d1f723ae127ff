"""Import third-party packages whose import-time deprecation notices are not the user's concern.

PyG still calls ``torch.jit.script`` while it is imported, and torch answers with a
``FutureWarning`` that a user of this library can do nothing about. The packages that use PyG
(``tensorize``, ``models``) call :func:`import_pyg` first, so importing roadscene2vec prints
nothing; the user's own warning filters are left as they were.
"""

from __future__ import annotations

import importlib
import sys
import warnings

_PYG_NOTICE = r".*torch\.jit\.script.*deprecated"


def import_pyg() -> None:
    """Import ``torch_geometric`` once, without its ``torch.jit.script`` ``FutureWarning``.

    The import goes by name so that this leaf module stays free of torch for the stages that
    never call it.
    """
    if "torch_geometric" in sys.modules:
        return
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=_PYG_NOTICE, category=FutureWarning)
        importlib.import_module("torch_geometric")
