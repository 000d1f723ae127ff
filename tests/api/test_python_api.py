"""The top-level API: the README's five lines run as written on tiny generated data."""

from __future__ import annotations

import math

import numpy as np
import pytest

import roadscene2vec as rs2v

EXAMPLE = '''
import roadscene2vec as rs2v
clip = rs2v.read_clip("data/3_highway-lanechange")
graphs = rs2v.extract(clip)                       # default preset
model = rs2v.load_model("runs/risk/best")         # a checkpoint folder
result = model.predict(clip)                      # risk probability, per-frame probabilities, attention, embeddings
rs2v.draw(graphs.frame(10))                       # a picture, inline in Jupyter
'''


@pytest.fixture()
def workdir(tmp_path, monkeypatch, tiny_dataset, tiny_run):
    (tmp_path / "runs").mkdir()
    (tmp_path / "data").symlink_to(tiny_dataset)
    (tmp_path / "runs" / "risk").symlink_to(tiny_run)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_example_runs_as_written(workdir):
    namespace: dict = {}
    exec(compile(EXAMPLE, "README example", "exec"), namespace)
    result, graphs = namespace["result"], namespace["graphs"]
    assert result.clip_id == "3_highway-lanechange" and 0.0 <= result.risk_prob <= 1.0
    # configs/train-risk.yaml keeps every 2nd frame (data.frame_stride: 2); the model sees those only
    seen = len(range(0, graphs.num_frames, 2))
    assert list(result.frame_index) == graphs.frame_index[::2]
    assert result.frame_prob.shape == (seen,) and result.frame_prob[-1] == pytest.approx(result.risk_prob)
    assert result.attention.sum() == pytest.approx(1.0, abs=1e-5)
    assert result.frame_embeddings.shape[0] == seen and result.clip_embedding.ndim == 1
    picture = rs2v.draw(graphs.frame(10))
    png = picture._repr_png_()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5_000
    assert graphs.frame(10)._repr_png_()[:4] == b"\x89PNG"


def test_predict_accepts_folders_stores_and_clips(workdir, tiny_store):
    model = rs2v.load_model("runs/risk")  # a run folder means its best/
    clip = rs2v.read_clip("data/3_highway-lanechange")
    one = model.predict("data/3_highway-lanechange")
    assert not isinstance(one, list) and one.clip_id == clip.clip_id
    assert model.predict(clip).risk_prob == pytest.approx(one.risk_prob, abs=1e-6)
    many = model.predict(tiny_store)
    assert len(many) == 8 and {p.clip_id for p in many} >= {clip.clip_id}
    stored = next(p for p in many if p.clip_id == clip.clip_id)
    assert stored.risk_prob == pytest.approx(one.risk_prob, abs=1e-6)
    listed = model.predict(rs2v.load_dataset("data")[:2])
    assert [p.clip_id for p in listed] == ["0_highway-lanechange", "1_highway-lanechange"]
    kept = [r for r in one.node_scores if r["kept"]]
    assert kept and all(not math.isnan(r["score"]) for r in kept)


def test_scene_objects(workdir):
    graphs = rs2v.extract("data/3_highway-lanechange")
    frame = graphs.frame(frame_index=graphs.frame_index[2])
    assert frame.frame_index == graphs.frame_index[2] and graphs.frame(-1).frame_index == graphs.frame_index[-1]
    assert all(rel in graphs.relations for _, rel, _ in frame.edges())
    assert frame.to_networkx().number_of_nodes() == frame.graph.num_nodes
    with pytest.raises(IndexError, match="outside"):
        graphs.frame(graphs.num_frames)
    saved = rs2v.draw(frame, workdir / "frame.svg")
    assert saved.format == "svg" and (workdir / "frame.svg").read_bytes().lstrip().startswith(b"<")
    assert isinstance(np.asarray(graphs.frame_index), np.ndarray) and "ClipScene" in repr(graphs)
