"""Package metadata: version ranges, extras, the lock against the ranges, LICENSE and CITATION.cff.

The lock (``requirements.lock``) is the exact environment ``make`` and CI install; pyproject's
ranges are what a user's own environment must satisfy. These checks keep the two consistent.
"""

from __future__ import annotations

import ast
import re
import sys
import tomllib
from pathlib import Path

import pytest
import yaml
from packaging.requirements import Requirement
from packaging.specifiers import SpecifierSet
from packaging.utils import canonicalize_name
from packaging.version import Version

ROOT = Path(__file__).resolve().parents[2]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
PROJECT = PYPROJECT["project"]
EXTRAS = PROJECT["optional-dependencies"]
#: Requirements allowed an upper bound, and why (the comment in pyproject.toml says the same).
UPPER_BOUND_OK = {"carla": "the client must be the CARLA server's release"}
#: Extras that requirements.lock does not install (untested here; pyproject says why).
NOT_LOCKED_EXTRAS = {"yolo"}
#: Distribution name -> top-level import name, where they differ.
IMPORT_NAME = {
    "pyyaml": "yaml", "opencv-python-headless": "cv2", "eclipse-sumo": "sumo", "scikit-learn": "sklearn",
    "torch-geometric": "torch_geometric", "highway-env": "highway_env",
}
#: Declared core requirements that src/ never imports by name, and who uses them.
USED_WITHOUT_IMPORT = {"tensorboard": "Lightning's TensorBoardLogger (logging.tensorboard, on by default)"}


def _requirements(items: list[str]) -> list[Requirement]:
    return [Requirement(item) for item in items]


def _all_requirements() -> list[tuple[str, Requirement]]:
    out = [("core", r) for r in _requirements(PROJECT["dependencies"])]
    for extra, items in EXTRAS.items():
        out += [(extra, r) for r in _requirements(items) if canonicalize_name(r.name) != "roadscene2vec"]
    return out


def _lock() -> dict[str, Version]:
    pins: dict[str, Version] = {}
    for number, line in enumerate((ROOT / "requirements.lock").read_text(encoding="utf-8").splitlines(), 1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        match = re.fullmatch(r"([A-Za-z0-9][A-Za-z0-9._-]*)==([^\s;]+)", line)
        assert match, f"requirements.lock:{number}: expected an exact pin NAME==VERSION, found {line!r}"
        pins[canonicalize_name(match.group(1))] = Version(match.group(2))
    return pins


def test_requires_python_is_a_range_from_311():
    spec = SpecifierSet(PROJECT["requires-python"])
    assert "3.11" in spec and "3.13" in spec and "3.10" not in spec
    assert not any(s.operator in ("==", "===", "~=") for s in spec)


@pytest.mark.parametrize(("group", "req"), _all_requirements(), ids=lambda v: str(v))
def test_every_requirement_is_a_range_with_a_lower_bound(group, req):
    ops = {s.operator for s in req.specifier}
    assert ops, f"{group}: {req} has no version bound; expected a tested lower bound (>=)"
    assert ops.isdisjoint({"==", "===", "~="}), f"{group}: {req} is a pin; expected a range (>= lower bound)"
    assert ">=" in ops, f"{group}: {req} has no >= lower bound"
    if "<" in ops or "<=" in ops:
        assert canonicalize_name(req.name) in UPPER_BOUND_OK, (
            f"{group}: {req} has an upper bound; only {sorted(UPPER_BOUND_OK)} are known to break with newer releases")


def test_expected_extras_exist():
    assert {"highway", "carla", "dask", "wandb", "web", "yolo", "dev"} <= set(EXTRAS)


def test_core_pulls_no_extra_only_package():
    core = {canonicalize_name(r.name) for r in _requirements(PROJECT["dependencies"])}
    for banned in ("carla", "wandb", "pygame-ce", "pygame", "highway-env", "gymnasium", "dask", "distributed",
                   "fastapi", "uvicorn", "pytest", "ruff", "ultralytics"):
        assert banned not in core


def test_unused_dependencies_are_dropped():
    declared = {canonicalize_name(r.name) for _, r in _all_requirements()}
    assert {"torchmetrics", "pydot"}.isdisjoint(declared)


def _imported_top_levels() -> set[str]:
    names: set[str] = set()
    for path in (ROOT / "src" / "roadscene2vec").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names.update(a.name.split(".")[0] for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
            elif isinstance(node, ast.Call) and getattr(node.func, "id", None) == "require_module" and node.args:
                arg = node.args[0]
                if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                    names.add(arg.value.split(".")[0])
    return names


def test_every_declared_core_dependency_is_used_by_src():
    imported = _imported_top_levels()
    for req in _requirements(PROJECT["dependencies"]):
        name = canonicalize_name(req.name)
        module = IMPORT_NAME.get(name, name.replace("-", "_"))
        assert module in imported or name in USED_WITHOUT_IMPORT, (
            f"{req.name} is declared but src/ never imports {module!r}: drop it or say who uses it")


def test_every_extra_named_in_src_exists():
    """Every ``require_module(module, extra)`` names an extra that pyproject declares."""
    for path in (ROOT / "src" / "roadscene2vec").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "require_module" and len(node.args) == 2:
                extra = node.args[1]
                if isinstance(extra, ast.Constant):
                    assert extra.value in EXTRAS, f"{path}: require_module names unknown extra {extra.value!r}"


def test_lock_satisfies_every_range():
    """Every locked requirement is pinned to a version inside its pyproject range."""
    pins = _lock()
    for group, req in _all_requirements():
        if group in NOT_LOCKED_EXTRAS:
            continue
        name = canonicalize_name(req.name)
        assert name in pins, f"{group}: {req.name} is declared but not in requirements.lock"
        assert req.specifier.contains(pins[name], prereleases=True), (
            f"{group}: requirements.lock pins {req.name}=={pins[name]}, outside {req.specifier}")
    assert "distributed" in pins  # dask[distributed]


def test_lower_bounds_are_the_locked_versions():
    """A lower bound is the tested version: the one the lock installs (raise both together)."""
    pins = _lock()
    for group, req in _all_requirements():
        if group in NOT_LOCKED_EXTRAS:
            continue
        lower = [Version(s.version) for s in req.specifier if s.operator == ">="]
        assert lower and lower[0] <= pins[canonicalize_name(req.name)]


def test_lock_pins_nothing_unused_from_old_declarations():
    assert "pydot" not in _lock()


def test_installed_environment_matches_the_lock():
    """The venv running the tests is the lock's environment (``make`` installs it)."""
    from importlib.metadata import PackageNotFoundError, version

    for name, pinned in _lock().items():
        if name in {"cuda-bindings", "cuda-pathfinder", "cuda-toolkit"} or name.startswith("nvidia-"):
            continue  # CUDA runtime wheels: a CPU-only torch build does not bring them
        try:
            found = Version(version(name))
        except PackageNotFoundError:
            pytest.fail(f"requirements.lock pins {name}=={pinned} but it is not installed; run `make setup`")
        assert found == pinned, f"{name}: installed {found}, locked {pinned}; run `make setup`"


def test_license_is_mit():
    text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert text.startswith("MIT License") and "WITHOUT WARRANTY" in text
    assert PROJECT["license"] == "MIT"


def test_citation_names_the_paper_and_this_project():
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text(encoding="utf-8"))
    assert cff["cff-version"] == "1.2.0"
    assert cff["type"] == "software" and cff["version"] == PROJECT["version"]
    paper = cff["preferred-citation"]
    assert paper["journal"] == "Knowledge-Based Systems" and paper["volume"] == 242 and paper["year"] == 2022
    assert str(paper["start"]) == "108245"
    assert paper["authors"][0]["family-names"] == "Malawade"
    assert any("2109.01183" in i["value"] for i in paper["identifiers"])


def test_python_version_of_this_run_is_allowed():
    assert f"{sys.version_info.major}.{sys.version_info.minor}" in SpecifierSet(PROJECT["requires-python"])


def test_every_third_party_import_of_src_is_declared():
    """What src/ imports is a core requirement, an extra's, or brought by one (named here)."""
    declared = {IMPORT_NAME.get(canonicalize_name(r.name), canonicalize_name(r.name).replace("-", "_"))
                for _, r in _all_requirements()}
    brought_by = {
        "PIL": "matplotlib, torchvision", "starlette": "fastapi", "sumolib": "libsumo", "distributed": "dask[distributed]",
        "umap": "optional, not an extra: `rs2v project --method umap` names umap-learn when it is missing",
    }
    stdlib = set(sys.stdlib_module_names) | {"roadscene2vec", "__future__"}
    for module in sorted(_imported_top_levels() - stdlib):
        assert module in declared or module in brought_by, f"src/ imports {module!r}, which no requirement declares"
