"""examples/quickstart.ipynb runs top to bottom on tiny data.

nbclient is not part of the pinned stack, so the code cells are executed in one namespace in
order, as a kernel would; each cell's last expression is evaluated like a notebook's displayed
value, and the picture cells must give something Jupyter shows as a PNG.
"""

from __future__ import annotations

import ast
import json
from pathlib import Path

import pytest

NOTEBOOK = Path(__file__).resolve().parents[2] / "examples" / "quickstart.ipynb"


def _run_cell(source: str, namespace: dict):
    tree = ast.parse(source)
    last = tree.body.pop() if tree.body and isinstance(tree.body[-1], ast.Expr) else None
    exec(compile(tree, str(NOTEBOOK), "exec"), namespace)
    return None if last is None else eval(compile(ast.Expression(last.value), str(NOTEBOOK), "eval"), namespace)


# The example shows the current API: a deprecated path of this package fails the test.
@pytest.mark.filterwarnings("error:roadscene2vec:DeprecationWarning")
def test_quickstart_notebook_runs(tmp_path, monkeypatch):
    notebook = json.loads(NOTEBOOK.read_text())
    assert notebook["nbformat"] == 4
    cells = ["".join(c["source"]) for c in notebook["cells"] if c["cell_type"] == "code"]
    assert all(not c["outputs"] for c in notebook["cells"] if c["cell_type"] == "code")  # committed clean
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    shown = [_run_cell(cell, namespace) for cell in cells]
    pictures = [v for v in shown if hasattr(v, "_repr_png_")]
    assert len(pictures) == 3  # a frame graph, the prediction's timeline, the explained frame
    assert all(p._repr_png_()[:4] == b"\x89PNG" for p in pictures)
