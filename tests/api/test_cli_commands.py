"""``rs2v explain``, ``embed``, ``project``, ``predict`` on one clip folder and ``inspect STORE``."""

from __future__ import annotations

import json

import pyarrow.parquet as pq
import pytest
from typer.testing import CliRunner

from roadscene2vec.cli.main import app

runner = CliRunner()


def test_explain_command_writes_index_and_clip_files(tiny_run, tiny_store, tmp_path):
    result = runner.invoke(app, ["explain", "--checkpoint", str(tiny_run), "--store", str(tiny_store),
                                 "--clips", "1_highway-lanechange", "--out", str(tmp_path / "x"), "--top-frames", "1"])
    assert result.exit_code == 0, result.output
    clip = tmp_path / "x" / "1_highway-lanechange"
    assert (tmp_path / "x" / "index.html").is_file() and (clip / "timeline.png").stat().st_size > 10_000
    assert len(list(clip.glob("frame_*.png"))) == 1 and (clip / "node_scores.csv").is_file()
    bad = runner.invoke(app, ["explain", "--checkpoint", str(tiny_run), "--store", str(tiny_store),
                              "--clips", "nope", "--out", str(tmp_path / "y")])
    assert bad.exit_code == 1 and "nope" in bad.stderr
    both = runner.invoke(app, ["explain", "--checkpoint", str(tiny_run), "--out", str(tmp_path / "z")])
    assert both.exit_code == 2 and "--store" in both.stderr


@pytest.mark.parametrize("level", ["clip", "frame"])
def test_embed_then_project(tiny_run, tiny_store, tmp_path, level):
    emb = tmp_path / "emb.parquet"
    result = runner.invoke(app, ["embed", "--checkpoint", str(tiny_run), "--store", str(tiny_store),
                                 "--level", level, "--out", str(emb)])
    assert result.exit_code == 0, result.output
    table = pq.read_table(emb)
    assert table.column_names[:7] == ["clip_id", "frame", "label", "risk_mean", "collision", "collision_frame", "scenario"]
    # 8 clips of 15 frames; the model (configs/train-risk.yaml, data.frame_stride: 2) sees every 2nd one
    assert table.num_rows == (8 if level == "clip" else 8 * 8)
    if level == "frame":
        by_clip: dict[str, list[int]] = {}
        for clip, frame in zip(table.column("clip_id").to_pylist(), table.column("frame").to_pylist(), strict=True):
            by_clip.setdefault(clip, []).append(frame)
        assert all(sorted(f) == list(range(min(f), min(f) + 15, 2)) for f in by_clip.values())
    for method, color in (("pca", "label"), ("tsne", "scenario")):
        png = tmp_path / f"{method}.png"
        shown = runner.invoke(app, ["project", str(emb), "--method", method, "--color-by", color, "--out", str(png)])
        assert shown.exit_code == 0, shown.output
        assert png.read_bytes()[:4] == b"\x89PNG" and png.stat().st_size > 10_000


def test_project_umap_without_the_package_names_it(tiny_run, tiny_store, tmp_path):
    pytest.importorskip("sklearn")
    try:
        import umap  # noqa: F401

        pytest.skip("umap-learn is installed")
    except ImportError:
        pass
    emb = tmp_path / "emb.parquet"
    assert runner.invoke(app, ["embed", "--checkpoint", str(tiny_run), "--store", str(tiny_store), "--out", str(emb)]).exit_code == 0
    result = runner.invoke(app, ["project", str(emb), "--method", "umap", "--out", str(tmp_path / "u.png")])
    assert result.exit_code == 1 and "umap-learn" in result.stderr


def test_predict_one_clip_folder(tiny_run, tiny_dataset, tmp_path):
    result = runner.invoke(app, ["predict", "--checkpoint", str(tiny_run), "--input",
                                 str(tiny_dataset / "3_highway-lanechange"), "--json"])
    assert result.exit_code == 0, result.output
    lines = [json.loads(x) for x in result.stdout.splitlines()]
    assert [x["clip_id"] for x in lines] == ["3_highway-lanechange"]
    (tmp_path / "empty").mkdir()
    empty = runner.invoke(app, ["predict", "--checkpoint", str(tiny_run), "--input", str(tmp_path / "empty")])
    assert empty.exit_code == 1 and "no clips" in empty.stderr


def test_inspect_store_summarises_it(tiny_store):
    result = runner.invoke(app, ["inspect", str(tiny_store), "--json"])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert summary["counts"]["clips"] == 8 and summary["counts"]["frames"] == 120
    assert summary["extraction"]["rules"] == "default" and "isIn" in summary["extraction"]["relations"]
    assert summary["feature_spec"]["node_kinds"][0] == "ego" and summary["sources"][0]["kind"] == "scenes"
    table = runner.invoke(app, ["inspect", str(tiny_store)])
    assert table.exit_code == 0 and "relations" in table.stdout and "skipped" not in table.stdout.lower().split("parts")[0]
