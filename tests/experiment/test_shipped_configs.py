"""Every shipped experiment config loads and resolves to a plan (what ``--dry-run`` checks)."""

from __future__ import annotations

from pathlib import Path

import pytest

from roadscene2vec.experiment.runner import load_plan

CONFIGS = sorted((Path(__file__).resolve().parents[2] / "configs" / "experiments").glob("*.yaml"))


def test_the_configs_are_found():
    assert {"paper-risk.yaml", "paper-collision.yaml", "paper-transfer.yaml"} <= {p.name for p in CONFIGS}


@pytest.mark.parametrize("path", CONFIGS, ids=[p.stem for p in CONFIGS])
def test_shipped_config_resolves(path):
    file, grid = load_plan(path, None, None)
    assert grid.cells, path.name
    assert file.config.protocol.splits >= 2
