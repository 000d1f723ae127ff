"""``rs2v graph``: draw or export one stored frame; helpful errors for unknown clips/frames."""

from __future__ import annotations

import json
import shutil
import xml.etree.ElementTree as ET

import networkx as nx
import pytest
from typer.testing import CliRunner

from fixtures.store_synthetic import synthetic_scene_clip
from roadscene2vec.cli.main import app
from roadscene2vec.sources import write_clip
from roadscene2vec.store import SceneGraphStore

runner = CliRunner()


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    root = tmp_path_factory.mktemp("g")
    for i in range(2):
        write_clip(synthetic_scene_clip(i, num_frames=4, num_cars=3), root / "data")
    result = runner.invoke(app, ["extract", "--input", str(root / "data"), "--output", str(root / "s")])
    assert result.exit_code == 0, result.output
    return root / "s"


def _graph(*args):
    return runner.invoke(app, ["graph", *map(str, args)], catch_exceptions=False)


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz's dot is not installed")
@pytest.mark.parametrize("layout", ["dot", "neato"])
def test_svg_has_every_node_title_and_legend(store, tmp_path, layout):
    out = tmp_path / "f.svg"
    result = _graph(store, "--clip", "1_lanechange", "--frame", "2", "--out", out, "--layout", layout)
    assert result.exit_code == 0, result.output
    frame = SceneGraphStore(store).frame_graph("1_lanechange", frame_index=2)
    assert f"({frame.num_nodes} nodes, {frame.num_edges} edges)" in result.output
    texts = " ".join(t.text for t in ET.parse(out).iter() if t.tag.endswith("text") and t.text)
    for node_id in frame.node_ids:
        assert node_id in texts
    assert "clip 1_lanechange · frame 2 (3/4, t = 0.20 s) · safe" in texts
    assert "node kinds" in texts and "relations" in texts


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz's dot is not installed")
def test_png_default_clip_and_position(store, tmp_path):
    result = _graph(store, "--position", "1", "--out", tmp_path / "f.png")
    assert result.exit_code == 0, result.output
    assert (tmp_path / "f.png").read_bytes()[:4] == b"\x89PNG"


def test_graphml_and_json_exports(store, tmp_path):
    frame = SceneGraphStore(store).frame_graph("0_lanechange", frame_index=0)
    assert _graph(store, "--clip", "0_lanechange", "--frame", "0", "--out", tmp_path / "f.graphml").exit_code == 0
    g = nx.read_graphml(tmp_path / "f.graphml", force_multigraph=True)
    assert g.number_of_nodes() == frame.num_nodes and g.number_of_edges() == frame.num_edges
    assert g.graph["clip_id"] == "0_lanechange"
    assert _graph(store, "--clip", "0_lanechange", "--frame", "0", "--out", tmp_path / "f.json").exit_code == 0
    data = json.loads((tmp_path / "f.json").read_text())
    assert len(data["edges"]) == frame.num_edges
    assert {n["kind"] for n in data["nodes"]} >= {"ego", "car", "lane", "road"}


def test_errors_say_what_exists(store, tmp_path):
    result = _graph(store, "--clip", "7_nope", "--out", tmp_path / "f.png")
    assert result.exit_code == 2 and "0_lanechange, 1_lanechange" in result.output
    result = _graph(store, "--clip", "0_lanechange", "--frame", "99", "--out", tmp_path / "f.png")
    assert result.exit_code == 2 and "0, 1, 2, 3" in result.output
    result = _graph(store, "--clip", "0_lanechange", "--out", tmp_path / "f.bmp")
    assert result.exit_code == 2 and ".graphml" in result.output
    result = _graph(tmp_path, "--out", tmp_path / "f.png")
    assert result.exit_code == 2 and "not a scene-graph store" in result.output
