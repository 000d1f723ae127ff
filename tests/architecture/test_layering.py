"""Imports point one way between the pipeline stages (style guide: dependency order).

The check walks every module's import statements (static, with ``ast``), so it also covers
imports inside functions.
"""

from __future__ import annotations

import ast
from pathlib import Path

import roadscene2vec

PACKAGE_ROOT = Path(roadscene2vec.__file__).parent

# Stage -> stages (top-level sub-packages/modules of roadscene2vec) it may import from.
# Shared leaf modules (errors, util, types) are allowed everywhere.
ALWAYS = {"errors", "util", "types", "__init__"}
ALLOWED: dict[str, set[str]] = {
    "types": set(),
    "util": set(),
    "errors": set(),
    "safety": set(),
    "sources": {"safety"},
    "render": set(),
    "generate": {"sources", "render", "safety"},
    "extract": set(),
    "store": {"extract", "sources"},
    "tensorize": {"store", "extract"},
    "models": set(),
    "train": {"models", "tensorize", "store", "extract", "sources", "viz", "pretrained"},
    "pretrained": set(),
    "viz": {"store", "extract", "render", "tensorize", "types"},
    "images": {"render", "extract", "store", "sources", "tensorize", "models", "train", "viz", "generate", "safety"},
    "app": {"store", "sources", "viz", "extract", "render", "explain", "images"},
    "explain": {"models", "tensorize", "store", "extract", "sources", "train", "viz"},
    "api": {"*"},
    "cli": {"*"},
    "demo": {"*"},
    "experiment": {"generate", "extract", "store", "train", "images", "models", "tensorize", "sources"},
    "__init__": set(),
}
TORCH_FREE = {"types", "util", "errors", "safety", "sources", "render", "generate", "extract", "store", "pretrained"}


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def _stage(path: Path) -> str:
    rel = path.relative_to(PACKAGE_ROOT)
    return rel.parts[0].removesuffix(".py")


def test_stages_import_only_downstream_stages():
    problems = []
    for path in sorted(PACKAGE_ROOT.rglob("*.py")):
        stage = _stage(path)
        allowed = ALLOWED.get(stage)
        if allowed is None:
            problems.append(f"{path.relative_to(PACKAGE_ROOT)}: stage {stage!r} missing from ALLOWED")
            continue
        for name in _imports(path):
            parts = name.split(".")
            if parts[0] != "roadscene2vec" or len(parts) < 2:
                continue
            target = parts[1]
            if target == stage or target in ALWAYS or "*" in allowed or target in allowed:
                continue
            problems.append(f"{path.relative_to(PACKAGE_ROOT)} imports {name} ({stage} -> {target})")
    assert not problems, "\n".join(problems)


def test_torch_only_from_tensorize_down():
    offenders = []
    for path in sorted(PACKAGE_ROOT.rglob("*.py")):
        if _stage(path) in TORCH_FREE:
            heavy = {n for n in _imports(path) if n.split(".")[0] in {"torch", "torch_geometric", "lightning"}}
            if heavy:
                offenders.append(f"{path.relative_to(PACKAGE_ROOT)}: {sorted(heavy)}")
    assert not offenders, "\n".join(offenders)
