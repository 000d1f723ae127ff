"""PyG's generated propagate sources are removed once imported; the models still run."""

from __future__ import annotations

import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

import pytest

pytestmark = pytest.mark.torch


def test_building_a_model_leaves_no_generated_source_behind(tmp_path):
    # A fresh interpreter with its own temporary folder: PyG writes its files on first use per process.
    code = textwrap.dedent("""
        import torch
        from roadscene2vec.models import build_model
        model = build_model("mrgcn", num_node_features=4, num_relations=3, num_classes=2)
        x = torch.randn(5, 4)
        edge_index = torch.tensor([[0, 1, 2, 3], [1, 2, 3, 4]])
        edge_type = torch.tensor([0, 1, 2, 0])
        batch = torch.zeros(5, dtype=torch.long)
        out = model(x, edge_index, edge_type, batch, torch.zeros(1, dtype=torch.long), 1)
        assert torch.isfinite(out.logits).all()
        print("ok")
    """)
    env = {"TMPDIR": str(tmp_path), "PATH": "/usr/bin:/bin"}
    result = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip().endswith("ok")
    assert not [p.name for p in tmp_path.iterdir() if p.name.endswith(".py")]


def test_only_loaded_generated_modules_are_touched(tmp_path, monkeypatch):
    from roadscene2vec.models import pyg_sources

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    mine = tmp_path / "pkg.mod_Conv_propagate_abc123.py"
    other = tmp_path / "pkg.mod_Conv_propagate_unloaded.py"
    stranger = tmp_path / "notes.py"
    for p in (mine, other, stranger):
        p.write_text("x = 1\n")

    class Loaded:
        __file__ = str(mine)

    monkeypatch.setitem(sys.modules, "pkg.mod_Conv_propagate", Loaded())
    assert pyg_sources.discard_generated_sources() == [Path(mine)]
    assert not mine.exists() and other.exists() and stranger.exists()
