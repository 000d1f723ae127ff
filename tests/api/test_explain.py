"""Explanations: attention CSVs sum to one, node scores are ModelOutput's, pictures are real."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
import torch

from roadscene2vec.explain import open_inputs, run_model
from roadscene2vec.explain.report import explain_all
from roadscene2vec.train.step import forward


@pytest.fixture(scope="module")
def explained(tiny_run, tiny_store, tmp_path_factory):
    out = tmp_path_factory.mktemp("explain")
    with open_inputs(tiny_run, tiny_store, clip_ids=["3_highway-lanechange", "0_highway-lanechange"]) as inputs:
        done = explain_all(inputs, out, top_k=2)
    return out, done


def _rows(path):
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def test_attention_sums_to_one_per_clip(explained):
    out, done = explained
    assert [d.clip_id for d in done] == ["3_highway-lanechange", "0_highway-lanechange"]
    for d in done:
        rows = _rows(out / d.attention)
        assert sum(float(r["attn_weights"]) for r in rows) == pytest.approx(1.0, abs=1e-5)
        assert all(0.0 <= float(r["risk_prob"]) <= 1.0 for r in rows)
    summary = _rows(out / "explanations.csv")
    assert list(summary[0]) == ["folder_name", "safe_level", "risk_level", "prediction", "label", "risk_prob",
                                "collision", "collision_frame", "attn_weights", "node_attns_score"]
    assert math.exp(float(summary[0]["safe_level"])) + math.exp(float(summary[0]["risk_level"])) == pytest.approx(1, abs=1e-4)


def test_node_scores_match_model_output(tiny_run, tiny_store, explained):
    out, _ = explained
    with open_inputs(tiny_run, tiny_store, clip_ids=["3_highway-lanechange"]) as inputs:
        batch = next(inputs.batches())
        with torch.no_grad():
            output = forward(inputs.model.eval(), batch)
        (clip,) = list(run_model(inputs.model, [batch]))
        graphs = inputs.store.graphs("3_highway-lanechange")
    kept = output.kept_nodes.numpy()
    assert np.array_equal(clip.node_rows, kept) and np.allclose(clip.node_scores, output.node_scores.numpy())
    rows = _rows(out / "3_highway-lanechange" / "node_scores.csv")
    assert len(rows) == int(graphs.node_ptr[-1])
    by_row = {i: r for i, r in enumerate(rows)}
    for row, score in zip(kept.tolist(), output.node_scores.tolist(), strict=True):
        assert by_row[row]["kept"] == "True" and float(by_row[row]["score"]) == pytest.approx(score, abs=1e-6)
        assert by_row[row]["node_id"] == graphs.node_ids[row]
    assert sum(r["kept"] == "True" for r in rows) == kept.size


def test_pictures_exist_and_are_not_trivial(explained):
    import matplotlib.image as mpimg

    out, done = explained
    d = done[0]
    assert (out / "index.html").is_file() and d.timeline in (out / "index.md").read_text()
    assert len(d.frames) == 2
    timeline = mpimg.imread(out / d.timeline)
    assert timeline.shape[0] > 200 and timeline.shape[1] > 400
    dot_colors = _fill_colors(out / d.frames[0])
    assert len(dot_colors) >= 2  # at least two nodes coloured differently by score


def _fill_colors(png) -> set[tuple[int, int, int]]:
    """YlOrRd fills that cover a node-sized area of the picture."""
    import matplotlib.image as mpimg

    from roadscene2vec.viz.explain_plots import score_color

    pixels = (mpimg.imread(png)[..., :3] * 255).round().astype(int).reshape(-1, 3)
    colors, counts = np.unique(pixels, axis=0, return_counts=True)
    ramp = {tuple(int(score_color(v)[i:i + 2], 16) for i in (1, 3, 5)) for v in np.linspace(0, 1, 1001)}
    return {tuple(c) for c, n in zip(colors.tolist(), counts.tolist(), strict=True) if n > 200 and tuple(c) in ramp}
