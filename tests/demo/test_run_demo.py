"""End-to-end: ``run_demo`` on a tiny setting writes the whole ``demo-output/`` and is resumable."""

from __future__ import annotations

import json
import math

import pytest

from roadscene2vec.demo.pipeline import DemoSettings, run_demo

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo") / "demo-output"
    messages: list[str] = []
    settings = DemoSettings(out_dir=out, clips=8, seed=3, workers=1, epochs=2, images=False)
    return settings, run_demo(settings, log=messages.append), messages


def test_demo_writes_report_metrics_and_pictures(demo):
    settings, summary, messages = demo
    out = settings.out_dir
    assert summary.store_counts["clips"] == 8 and summary.store_counts["frames"] > 0
    assert set(summary.timings_s) >= {"generate", "extract", "train"}
    for name in ("summary.json", "report.md"):
        assert (out / name).is_file(), name
    assert summary.report is not None and summary.report.is_file()
    pngs = {p.name for p in out.rglob("*.png")}
    assert any("roc" in n for n in pngs) and any("confusion" in n for n in pngs)
    assert summary.graph_pictures and all(
        p.is_file() and p.stat().st_size > 0 for p in summary.graph_pictures
    )
    assert not summary.camera_pictures  # images=False
    saved = json.loads((out / "summary.json").read_text())
    assert saved["store_counts"]["clips"] == 8
    auc = summary.val_metrics.get("roc_auc")
    assert auc is None or 0.0 <= auc <= 1.0
    assert all(math.isfinite(v) for v in summary.timings_s.values())
    assert messages  # progress lines were logged
    # The prediction step uses the shipped pretrained risk model on every demo clip.
    assert summary.pretrained["checkpoint"] == "pretrained:risk-mrgcn" and summary.pretrained["clips"] == 8
    lines = (out / "pretrained" / "predictions.jsonl").read_text().splitlines()
    assert len(lines) == 8 and all(0.0 <= json.loads(line)["risk_prob"] <= 1.0 for line in lines)
    assert "pretrained:risk-mrgcn" in (out / "report.md").read_text()


def test_demo_rerun_reuses_finished_steps(demo):
    settings, first, _ = demo
    again = run_demo(settings, log=lambda _m: None)
    assert again.store_counts == first.store_counts
    assert again.val_metrics.get("roc_auc") == first.val_metrics.get("roc_auc")
