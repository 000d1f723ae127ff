"""Without an extra, every module still imports and each guarded feature names the extra to install.

Absence is simulated in a fresh interpreter by ``sys.modules[name] = None`` for the extra's
packages, which makes any later ``import name`` raise ``ImportError`` as if it were not installed.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

#: Import names each extra brings (and that core must never need).
EXTRA_MODULES = {
    "highway": ["highway_env", "gymnasium", "pygame"],
    "carla": ["carla"],
    "dask": ["dask", "distributed"],
    "wandb": ["wandb"],
    "web": ["fastapi", "uvicorn", "starlette"],
    "yolo": ["ultralytics", "onnxruntime"],
    "dev": ["duckdb"],
}
#: The test kit (``import fixtures``) for the child interpreters, which do not inherit pytest's path.
TESTS_DIR = Path(__file__).resolve().parents[1]
ALL_BLOCKED = sorted({m for mods in EXTRA_MODULES.values() for m in mods})
#: Private modules that import their extra at the top on purpose; each is imported only behind the
#: guard named here (tested below), so a plain ImportError from them never reaches a user.
GUARDED_BY = {
    "roadscene2vec.app.routes": "web: app.server.create_app calls require_module('fastapi', 'web') first",
    "roadscene2vec.sources.highway_env._vehicles": "highway: imported after require_module('highway_env', 'highway')",
}


def _run(body: str, blocked: list[str]) -> dict:
    script = "import sys, json\n"
    script += "".join(f"sys.modules[{name!r}] = None\n" for name in blocked)
    script += textwrap.dedent(body)
    path = os.pathsep.join(p for p in (str(TESTS_DIR), os.environ.get("PYTHONPATH", "")) if p)
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300,
                          env={**os.environ, "PYTHONPATH": path})
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_every_module_imports_without_any_extra():
    """Importing any module of the package needs no extra (except the private, guarded ones)."""
    result = _run("""
        import importlib, pkgutil
        import roadscene2vec
        from roadscene2vec.errors import MissingExtraError
        out = {}
        for info in pkgutil.walk_packages(roadscene2vec.__path__, "roadscene2vec."):
            try:
                importlib.import_module(info.name)
            except MissingExtraError as exc:
                out[info.name] = "extra: " + str(exc)
            except ImportError as exc:
                out[info.name] = "plain: " + str(exc)
        print(json.dumps(out))
    """, ALL_BLOCKED)
    plain = {name: msg for name, msg in result.items() if msg.startswith("plain")}
    assert set(plain) <= set(GUARDED_BY), f"modules failing to import without extras: {plain}"
    assert not {n for n, m in result.items() if m.startswith("extra")}, result


#: (extra, code that must raise MissingExtraError naming the extra) — one per guarded feature.
GUARDED_CALLS = [
    # Creating the adapter checks the extra (rs2v generate checks it before planning any clip).
    ("highway", "from roadscene2vec.generate.registry import create_simulator\n"
                "create_simulator('highway-env', {})"),
    ("highway", "from roadscene2vec.sources.highway_env.simulator import _make_env, HighwayEnvConfig\n"
                "_make_env(HighwayEnvConfig(), 10.0, 1.0)"),
    ("carla", "from roadscene2vec.sources.carla.client import connect\nconnect('127.0.0.1', 2000, timeout_s=0.1)"),
    ("dask", "from roadscene2vec.experiment.backends import open_backend\nopen_backend(scheduler='tcp://127.0.0.1:9')"),
    ("dask", "from roadscene2vec.util.dask_client import connect_scheduler\nconnect_scheduler('tcp://127.0.0.1:9')"),
    ("web", "from roadscene2vec.app.server import create_app\ncreate_app(None)"),
    ("web", "from roadscene2vec.errors import require_module\nrequire_module('uvicorn', 'web')"),
    ("yolo", "import tempfile, pathlib\nfrom roadscene2vec.detect.detectors.yolo import YoloDetector\n"
             "p = pathlib.Path(tempfile.mkdtemp()) / 'm.onnx'; p.write_bytes(b'x')\nYoloDetector(p)"),
    ("dev", "import tempfile\nfrom fixtures.train_synthetic import write_store\n"
            "from roadscene2vec.store import SceneGraphStore\n"
            "SceneGraphStore(write_store(tempfile.mkdtemp() + '/s', 4, seed=0)).to_duckdb()"),
]


@pytest.mark.parametrize(("extra", "code"), GUARDED_CALLS, ids=[f"{e}-{i}" for i, (e, _) in enumerate(GUARDED_CALLS)])
def test_missing_extra_error_names_the_extra(extra, code):
    result = _run(f"""
        from roadscene2vec.errors import MissingExtraError
        try:
{textwrap.indent(code, ' ' * 12)}
        except MissingExtraError as exc:
            print(json.dumps({{"error": str(exc), "import_error": isinstance(exc, ImportError)}}))
        else:
            print(json.dumps({{"error": None}}))
    """, EXTRA_MODULES[extra])
    assert result["error"] is not None, f"no MissingExtraError without the {extra} extra"
    assert f"roadscene2vec[{extra}]" in result["error"], result["error"]
    assert result["import_error"]


def test_wandb_logging_without_the_extra_says_which_extra():
    """W&B logging degrades to a note (training goes on) that names the extra."""
    result = _run("""
        import tempfile
        from roadscene2vec.train.config import LoggingSection, WandbSection
        from roadscene2vec.train.logging import build_loggers
        loggers, notes = build_loggers(LoggingSection(csv=False, tensorboard=False, wandb=WandbSection(mode="offline")),
                                       tempfile.mkdtemp())
        print(json.dumps({"n": len(loggers), "notes": notes}))
    """, EXTRA_MODULES["wandb"])
    assert result["n"] == 0
    assert any("roadscene2vec[wandb]" in note for note in result["notes"]), result
