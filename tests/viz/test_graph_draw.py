"""Frame drawings and exports: every node and (parallel) edge drawn, colours, legend, formats."""

from __future__ import annotations

import json
import re
import shutil
import xml.etree.ElementTree as ET

import networkx as nx
import numpy as np
import pytest

from roadscene2vec.errors import ValidationError
from roadscene2vec.types.graph import FrameGraph
from roadscene2vec.viz import draw_frame, frame_to_networkx, to_dot

KINDS = ("ego", "car", "lane", "road", "pedestrian")
RELATIONS = ("isIn", "near", "inSFrontOf", "toLeftOf")
COLORS = {"isIn": "black", "near": "yellow", "inSFrontOf": "#123456"}


@pytest.fixture
def frame() -> FrameGraph:
    # car_1 is near the ego and in front of it: two parallel car_1 -> ego edges.
    return FrameGraph(
        frame_index=42,
        node_ids=("ego", "car_1", "lane_0", "road"),
        node_kind=[0, 1, 2, 3],
        node_values={"x_ego_m": [0, 8, np.nan, np.nan], "y_ego_m": [0, 3.5, np.nan, np.nan],
                     "distance_m": [0, 8.7, np.nan, np.nan]},  # fmt: skip
        edge_index=[[0, 1, 1, 1, 0, 2], [2, 2, 0, 0, 1, 3]],
        edge_type=[0, 0, 1, 2, 1, 0],
    )


STYLE = {"node_kinds": KINDS, "relations": RELATIONS, "relation_colors": COLORS}


def test_dot_source_has_every_node_and_parallel_edge(frame):
    source = to_dot(frame, **STYLE, title="clip 3, frame 42")
    assert len(re.findall(r"^\s+n\d+ -> n\d+", source, flags=re.M)) == 6
    assert len(re.findall(r"^\s+n1 -> n0 ", source, flags=re.M)) == 2  # parallel edges kept
    ego_line = next(line for line in source.splitlines() if line.strip().startswith("n0 ["))
    assert "doubleoctagon" in ego_line and "penwidth=3" in ego_line
    assert 'color="#123456"' in source and 'color="yellow"' in source
    assert 'fontcolor="#8c8c00"' in source  # yellow text is darkened to stay readable
    legend = next(line for line in source.splitlines() if line.strip().startswith("legend"))
    assert "pedestrian" not in legend and "toLeftOf" not in legend  # only what the frame has
    assert all(k in legend for k in ("ego", "car", "lane", "road", "isIn", "near", "inSFrontOf"))
    assert "clip 3, frame 42" in source


def test_neato_pins_actors_at_ego_frame_positions(frame):
    source = to_dot(frame, **STYLE, layout="neato")
    pins = dict(re.findall(r'^\s+(n\d+) \[.*pos="([^"]+)!"', source, flags=re.M))
    assert pins["n0"] == "-0.000,0.000"
    x, y = map(float, pins["n1"].split(","))
    assert x < 0 < y  # 3.5 m to the left is left, 8 m ahead is up
    assert float(pins["n2"].split(",")[1]) < 0 and float(pins["n3"].split(",")[1]) < float(pins["n2"].split(",")[1])


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz's dot is not installed")
@pytest.mark.parametrize("layout", ["dot", "neato"])
def test_svg_drawing_contains_labels(frame, tmp_path, layout):
    out = draw_frame(frame, tmp_path / "f.svg", **STYLE, layout=layout)
    texts = [t.text for t in ET.parse(out).iter() if t.tag.endswith("text") and t.text]
    for label in ("ego", "car_1", "lane_0", "road", "near", "inSFrontOf", "node kinds", "relations"):
        assert label in texts, label
    assert texts.count("near") >= 3  # two edges + legend


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz's dot is not installed")
def test_png_drawing(frame, tmp_path):
    out = draw_frame(frame, tmp_path / "f.png", **STYLE)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 5000


def test_matplotlib_fallback_without_dot(frame, tmp_path, monkeypatch):
    import graphviz

    def missing(*args, **kwargs):
        raise graphviz.ExecutableNotFound(["dot"])

    monkeypatch.setattr(graphviz.Source, "pipe", missing)
    out = draw_frame(frame, tmp_path / "f.png", **STYLE)
    assert out.read_bytes()[:4] == b"\x89PNG" and out.stat().st_size > 5000


def test_graphml_export_round_trips_the_multigraph(frame, tmp_path):
    out = draw_frame(frame, tmp_path / "f.graphml", **STYLE, metadata={"clip_id": "3_x"})
    g = nx.read_graphml(out, force_multigraph=True)
    assert sorted(g.nodes) == ["car_1", "ego", "lane_0", "road"]
    assert g.number_of_edges() == 6 and g.number_of_edges("car_1", "ego") == 2
    assert g.nodes["car_1"]["kind"] == "car" and g.nodes["car_1"]["x_ego_m"] == 8.0
    assert "x_ego_m" not in g.nodes["lane_0"]  # NaN is left out, not written as "nan"
    assert g.graph["clip_id"] == "3_x"


def test_json_export(frame, tmp_path):
    data = json.loads(draw_frame(frame, tmp_path / "f.json", **STYLE).read_text())
    assert len(data["nodes"]) == 4 and len(data["edges"]) == 6
    relations = sorted(e["relation"] for e in data["edges"] if (e["source"], e["target"]) == ("car_1", "ego"))
    assert relations == ["inSFrontOf", "near"]
    assert data["graph"]["relations"] == list(RELATIONS)


def test_networkx_view_and_errors(frame, tmp_path):
    g = frame_to_networkx(frame, KINDS, RELATIONS)
    assert g.number_of_edges() == 6 and g.graph["frame_index"] == 42
    with pytest.raises(ValidationError, match="ending in one of .png"):
        draw_frame(frame, tmp_path / "f.bmp", **STYLE)
    with pytest.raises(ValidationError, match="layout"):
        to_dot(frame, **STYLE, layout="circo")
