"""The detector training recipe: settings are validated with the field named, clip folders come in clip order."""

from __future__ import annotations

from pathlib import Path

import pytest

from roadscene2vec.detect.recipe import DetectorRecipe, clip_folders, recipe_samples
from roadscene2vec.errors import ConfigError


@pytest.mark.parametrize(("fields", "named"), [
    ({}, "no training data"),
    ({"examples": -1}, "examples"),
    ({"examples": 2, "steps": 0}, "steps"),
    ({"examples": 2, "every": True}, "every"),
    ({"examples": 2, "val_fraction": 0.7}, "val_fraction"),
    ({"examples": 2, "learning_rate": float("nan")}, "learning_rate"),
    ({"examples": 2, "score_threshold": 1.5}, "score_threshold"),
])  # fmt: skip
def test_bad_settings_are_refused_by_name(fields, named):
    with pytest.raises(ConfigError, match=named):
        DetectorRecipe(**fields)


def test_the_json_form_has_every_setting_with_paths_as_text(tmp_path):
    recipe = DetectorRecipe(input_root=tmp_path, examples=3, init=tmp_path / "d.json")
    data = recipe.to_json()
    assert data["input_root"] == str(tmp_path) and data["init"] == str(tmp_path / "d.json")
    assert set(data) >= {"simulate", "examples", "every", "val_fraction", "steps", "batch_size", "learning_rate",
                         "arch", "seed", "score_threshold"}  # fmt: skip


def test_clip_folders_are_in_clip_number_order_and_other_entries_are_ignored(tmp_path):
    for name in ("10_lanechange", "2_lanechange", "2", "notes", "1_urban"):
        (tmp_path / name).mkdir()
    (tmp_path / "3_file").write_text("not a folder")
    assert [p.name for p in clip_folders(tmp_path)] == ["1_urban", "2", "2_lanechange", "10_lanechange"]
    with pytest.raises(ConfigError, match="no such dataset folder"):
        clip_folders(tmp_path / "missing")


def test_example_scenes_are_split_whole_into_training_and_held_out():
    train, held = recipe_samples(DetectorRecipe(examples=5, val_fraction=0.2))
    assert (len(train), len(held)) == (4, 1)
    assert all(s.image.ndim == 3 for s in train + held)
    assert recipe_samples(DetectorRecipe(examples=5, val_fraction=0.2))[0][0].labels == train[0].labels  # seeded


def test_an_empty_dataset_folder_gives_no_images(tmp_path: Path):
    train, held = recipe_samples(DetectorRecipe(input_root=tmp_path))
    assert train == [] and held == []
