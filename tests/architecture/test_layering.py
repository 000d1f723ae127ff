"""Imports point one way between the pipeline stages, and no modules import each other in a circle.

Both checks walk every module's import statements (static, with ``ast``), so they also cover
imports inside functions. Imports under ``if TYPE_CHECKING:`` are annotations only (never run)
and are left out of the cycle check.
"""

from __future__ import annotations

import ast
from pathlib import Path

import roadscene2vec

PACKAGE_ROOT = Path(roadscene2vec.__file__).parent

# Stage -> stages (top-level sub-packages/modules of roadscene2vec) it may import from: exactly
# what the code needs today, so a new arrow is a decision (edit this table), not an accident.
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
    "store": set(),
    "ingest": {"sources", "extract", "store"},
    "tensorize": {"store"},
    "models": set(),
    "pretrained": set(),
    "viz": set(),
    "detect": {"render", "sources"},
    "images": {"detect", "render", "extract", "sources", "viz"},
    "fidelity": {"images", "detect", "extract", "sources"},
    "train": {"models", "tensorize", "store", "extract", "ingest", "images", "pretrained"},
    "explain": {"store", "tensorize", "train", "viz"},
    "app": {"store", "sources", "explain", "images", "detect"},
    "experiment": {"generate", "extract", "ingest", "store", "train", "images", "detect", "models"},
    "api": {"*"},
    "cli": {"*"},
    "demo": {"*"},
    "__init__": set(),
}
TORCH_FREE = {"types", "util", "errors", "safety", "sources", "render", "generate", "extract", "store", "ingest",
              "pretrained"}
# Known module cycles, each a sorted tuple of modules. Only shrink this list: the check fails on a
# new cycle and on a listed one that is gone (then delete its entry).
KNOWN_CYCLES: set[tuple[str, ...]] = set()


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


def test_every_listed_stage_exists():
    stages = {_stage(p) for p in PACKAGE_ROOT.rglob("*.py")}
    assert set(ALLOWED) == stages, f"ALLOWED lists {sorted(set(ALLOWED) - stages)}, misses {sorted(stages - set(ALLOWED))}"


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


# -- module cycles ------------------------------------------------------------------------------


def _modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE_ROOT.rglob("*.py"):
        parts = list(path.relative_to(PACKAGE_ROOT.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    """ids of the import nodes under ``if TYPE_CHECKING:`` (annotations only, never executed)."""
    skipped: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skipped.update(id(n) for stmt in node.body for n in ast.walk(stmt))
    return skipped


def _module_graph() -> dict[str, set[str]]:
    """Module -> the package modules it imports (top level and inside functions).

    ``from a.b import c`` counts as an import of ``a.b.c`` when that is a module, else of ``a.b``.
    A package's ``__init__`` is not counted as imported by its submodules' imports (as in
    import-linter): only the named module is.
    """
    modules = _modules()

    def resolve(name: str) -> str | None:
        while name and name not in modules:
            name = name.rpartition(".")[0]
        return name or None

    graph: dict[str, set[str]] = {}
    for module, path in modules.items():
        package = module if path.name == "__init__.py" else module.rpartition(".")[0]
        tree = ast.parse(path.read_text(), filename=str(path))
        skipped = _type_checking_nodes(tree)
        targets: set[str] = set()
        for node in ast.walk(tree):
            if id(node) in skipped:
                continue
            if isinstance(node, ast.Import):
                targets.update(alias.name for alias in node.names)
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    parents = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join(parents + ([base] if base else []))
                for alias in node.names:
                    full = f"{base}.{alias.name}"
                    targets.add(full if full in modules else base)
        graph[module] = {r for t in targets if t.startswith("roadscene2vec") and (r := resolve(t)) and r != module}
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[tuple[str, ...]]:
    """Strongly connected components with more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[tuple[str, ...]] = []
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    found.append(tuple(sorted(component)))
    return found


def test_cycle_finder_finds_a_known_cycle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}, "e": set()}
    assert _cycles(graph) == [("a", "b", "c")]


def test_no_import_cycles_between_modules():
    cycles = set(_cycles(_module_graph()))
    new = sorted(cycles - KNOWN_CYCLES)
    gone = sorted(KNOWN_CYCLES - cycles)
    lines = [f"new import cycle: {' <-> '.join(c)}" for c in new]
    lines += [f"listed cycle is gone, delete it from KNOWN_CYCLES: {c}" for c in gone]
    assert not lines, "\n".join(lines)
