"""Rewrite the golden files of ``tests/golden/data/`` from the current code.

Run from the repository root after an *intended* change to extraction or to a model, then review
``git diff tests/golden/data`` (every changed node, edge or logit should be explained by the
change) and commit the files with it::

    .venv/bin/python -m tests.golden.refresh            # everything
    .venv/bin/python -m tests.golden.refresh risk mrgcn  # only these presets / models
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

TESTS = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parent / "data"


def golden_path(kind: str, name: str) -> Path:
    """``data/extract-<preset>.json`` or ``data/model-<name>.json``."""
    return DATA / f"{kind}-{name}.json"


def main(argv: list[str]) -> int:
    if str(TESTS) not in sys.path:
        sys.path.insert(0, str(TESTS))  # the test kit (fixtures), as pytest's conftest.py does
    from fixtures.golden import GOLDEN_MODELS, GOLDEN_PRESETS, extraction_golden, model_golden

    wanted = set(argv) or set(GOLDEN_PRESETS) | set(GOLDEN_MODELS)
    unknown = sorted(wanted - set(GOLDEN_PRESETS) - set(GOLDEN_MODELS))
    if unknown:
        print(f"unknown names {unknown}; expected presets {list(GOLDEN_PRESETS)} or models {list(GOLDEN_MODELS)}",
              file=sys.stderr)
        return 2
    DATA.mkdir(parents=True, exist_ok=True)
    jobs = [("extract", p, extraction_golden) for p in GOLDEN_PRESETS if p in wanted]
    jobs += [("model", m, model_golden) for m in GOLDEN_MODELS if m in wanted]
    for kind, name, compute in jobs:
        path = golden_path(kind, name)
        path.write_text(json.dumps(compute(name), indent=1) + "\n")
        print(f"wrote {path.relative_to(TESTS.parent)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
