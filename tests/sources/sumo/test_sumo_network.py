"""Network specs, the content-addressed cache and where it lives."""

from __future__ import annotations

import tempfile
from pathlib import Path

import pytest

from roadscene2vec.errors import SimulationError
from roadscene2vec.sources.sumo.network import CACHE_ENV, NetworkSpec, build_network, resolve_cache_dir
from roadscene2vec.sources.sumo.scenarios.highway import highway_network
from roadscene2vec.sources.sumo.scenarios.urban import straight_on, urban_edges, urban_network


def test_cache_dir_resolution_order(tmp_path: Path, monkeypatch):
    monkeypatch.delenv(CACHE_ENV, raising=False)
    default = resolve_cache_dir()
    assert default.is_relative_to(Path(tempfile.gettempdir())) and not default.is_relative_to(Path.home())
    monkeypatch.setenv(CACHE_ENV, str(tmp_path / "env"))
    assert resolve_cache_dir() == tmp_path / "env" / "sumo-networks"
    assert resolve_cache_dir(tmp_path / "cli") == tmp_path / "cli" / "sumo-networks"


def test_keys_are_content_addresses():
    three, four = highway_network(3, 120.0), highway_network(4, 120.0)
    assert three.key() == highway_network(3, 120.0).key()
    assert len({three.key(), four.key(), highway_network(3, 100.0).key(), urban_network().key()}) == 4


@pytest.mark.sumo
def test_build_once_and_reuse(tmp_path: Path):
    spec = highway_network(2, 100.0)
    first = build_network(spec, tmp_path)
    stamp = first.stat().st_mtime_ns
    again = build_network(spec, tmp_path)
    assert again == first and again.stat().st_mtime_ns == stamp
    assert first.parent.name == f"{spec.name}-{spec.key()}"
    assert not [p for p in first.parent.parent.iterdir() if ".tmp-" in p.name]


@pytest.mark.sumo
def test_netconvert_failure_is_a_simulation_error(tmp_path: Path):
    broken = NetworkSpec("broken", "<nodes><node id='a' x='0' y='0'/>", "<edges/>")
    with pytest.raises(SimulationError, match="netconvert failed"):
        build_network(broken, tmp_path)
    assert not list((tmp_path / "sumo-networks").iterdir())


def test_urban_grid_topology():
    edges = urban_edges()
    assert len(edges) == 2 * (3 * 4 + 3 * 4)
    for edge_id, (_, end, _street) in edges.items():
        nxt = straight_on(edge_id)
        if nxt is not None:
            assert edges[nxt][0] == end  # straight on starts where this edge ends
    assert straight_on("r0_3e") is None and straight_on("r0_0w") is None
