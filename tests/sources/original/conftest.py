"""Fixtures of the original-layout tests: clip folders in each original schema, built by hand."""

from __future__ import annotations

from pathlib import Path

import pytest

from fixtures import original_builders as builders


@pytest.fixture
def newer_clip(tmp_path: Path) -> Path:
    """The newer recorder's layout: one scene_raw/<first>-<last>.json (see original_builders)."""
    return builders.write_newer_clip(tmp_path)


@pytest.fixture
def oldest_clip(tmp_path: Path) -> Path:
    """sg-risk-assessment's oldest layout: *.txt parts, lane = Current/LaneWidth/Left/Right."""
    return builders.write_oldest_clip(tmp_path)


@pytest.fixture
def intermediate_clip(tmp_path: Path) -> Path:
    """sg-risk-assessment's CARLA 0.9.8 layout: *.txt parts, lane = left_lanes/ego_lane/right_lanes."""
    return builders.write_intermediate_clip(tmp_path)
