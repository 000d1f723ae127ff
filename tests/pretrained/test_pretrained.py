"""The shipped ``pretrained:NAME`` models: files, model cards, loading, and prediction on a fresh clip."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from roadscene2vec import pretrained
from roadscene2vec.cli.main import app
from roadscene2vec.train.checkpoint import load_checkpoint, read_meta
from roadscene2vec.train.predict import predict

SHIPPED = ("collision-mrgcn", "risk-mrgcn")
MAX_BYTES = 5 * 1024 * 1024


@pytest.fixture(scope="module")
def fresh_clip(tmp_path_factory):
    """One newly generated SUMO clip (4 s, no images) that no shipped model has seen."""
    from roadscene2vec.generate import GenerateConfig, generate_dataset

    out = tmp_path_factory.mktemp("fresh") / "data"
    generate_dataset(GenerateConfig(out_dir=out, clips=1, seed=987, duration_s=4.0, images=False, topdown=False,
                                    risky_share=1.0))
    (clip,) = [p for p in out.iterdir() if p.is_dir()]
    return clip


def test_the_models_ship_with_weights_under_5_mb_and_a_model_card():
    assert set(SHIPPED) <= set(pretrained.available())
    for name in SHIPPED:
        folder = pretrained.resolve(f"pretrained:{name}")
        size = (folder / "model.safetensors").stat().st_size
        assert 0 < size <= MAX_BYTES
        card = (folder / "MODEL_CARD.md").read_text(encoding="utf-8")
        assert f"pretrained:{name}" in card and "±" in card and "Intended use" in card
        stats = json.loads((folder / "card.json").read_text(encoding="utf-8"))
        assert stats["splits"] >= 3 and 0.5 < stats["test"]["roc_auc"]["mean"] <= 1.0
        meta = read_meta(f"pretrained:{name}")
        assert meta.extraction and meta.split.get("extraction_sha256")
        assert "/tmp" not in json.dumps(meta.split)  # no path of the machine that trained it


def test_an_unknown_name_lists_the_shipped_ones():
    with pytest.raises(pretrained.PretrainedNotFoundError, match="pretrained:risk-mrgcn"):
        load_checkpoint("pretrained:no-such-model")


@pytest.mark.parametrize("name", SHIPPED)
def test_loads_and_predicts_a_freshly_generated_clip(name, fresh_clip):
    model, meta = load_checkpoint(f"pretrained:{name}")
    assert not model.training
    predictions, _ = predict(f"pretrained:{name}", fresh_clip)
    assert len(predictions) == 1 and 0.0 <= predictions[0].risk_prob <= 1.0
    if meta.task == "collision_prediction":
        assert predictions[0].frame_prob and len(predictions[0].frame_prob) == 40


def test_cli_predict_takes_a_pretrained_reference(fresh_clip):
    result = CliRunner().invoke(app, ["predict", "--checkpoint", "pretrained:risk-mrgcn", "--input", str(fresh_clip),
                                      "--json"])
    assert result.exit_code == 0, result.output
    rows = [json.loads(line) for line in result.stdout.splitlines() if line.startswith("{")]
    assert len(rows) == 1 and rows[0]["clip_id"] == fresh_clip.name
