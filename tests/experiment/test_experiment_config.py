"""Experiment files: validation errors name the YAML file and the field, with expected and found."""

from __future__ import annotations

import pytest
from experiment_helpers import TRAIN_RISK, store_config, write_yaml
from typer.testing import CliRunner

from roadscene2vec.cli.main import app
from roadscene2vec.errors import ConfigError
from roadscene2vec.experiment import load_plan


def _error(tmp_path, tree) -> str:
    path = write_yaml(tmp_path / "exp.yaml", tree)
    with pytest.raises(ConfigError) as info:
        load_plan(path)
    message = str(info.value)
    assert str(path) in message
    return message


def test_unknown_keys_and_bad_values_name_the_field(tmp_path, stores):
    assert "field 'modelz'" in _error(tmp_path, {**store_config(stores), "modelz": {}})
    bad = store_config(stores, protocol={"kind": "paper", "splits": 0})
    assert "field 'protocol.splits'" in _error(tmp_path, bad)
    kfold = store_config(stores, protocol={"kind": "kfold", "folds": 1})
    assert "field 'protocol.folds'" in _error(tmp_path, kfold)
    both = store_config(stores, datasets={"x": {"store": str(stores["a"]), "path": str(stores["b"])}})
    message = _error(tmp_path, both)
    assert "field 'datasets.x'" in message and "exactly one of generate, path, store" in message


def test_references_between_sections_are_checked(tmp_path, stores):
    message = _error(tmp_path, store_config(stores, grid={"exclude": [{"model": "gcn"}]}))
    assert "grid.exclude[0].model" in message and "gcn" in message and "mrgcn" in message
    message = _error(tmp_path, store_config(stores, tasks={"risk": {"models": ["nope"]}}))
    assert "tasks.risk.models" in message
    message = _error(tmp_path, store_config(stores, tasks={"mine": {}}))
    assert "tasks.mine.kind" in message


def test_generator_fields_pass_through_and_unknown_ones_are_refused(tmp_path, stores):
    tree = store_config(stores, datasets={"gen": {"generate": {"clips": 4, "images": False, "colision_share": 0.3}}})
    message = _error(tmp_path, tree)
    assert "datasets.gen.generate" in message and "colision_share" in message
    tree = store_config(stores, datasets={"gen": {"generate": {"clips": "many"}}})
    assert "datasets.gen.generate" in _error(tmp_path, tree)


def test_extraction_presets_and_overrides_are_validated(tmp_path, stores):
    path_ds = {"d": {"path": str(tmp_path)}}
    message = _error(tmp_path, store_config(stores, datasets=path_ds, extraction={"v": {"rules": "nope"}}))
    assert "field 'extraction.v'" in message and "nope" in message
    tree = store_config(stores, datasets=path_ds, extraction={"v": {"overrides": {"frames_limit": 0}}})
    assert "extraction.v.overrides" in _error(tmp_path, tree)
    tree = store_config(stores, datasets=path_ds, extraction={"v": {"detector": "oracle"}})
    assert "extraction.v" in _error(tmp_path, tree)  # a detector without source: images
    tree = store_config(stores, datasets=path_ds, extraction={"v": {"ego_speed": "none"}})
    assert "ego_speed" in _error(tmp_path, tree)  # an image option on a ground-truth variant
    tree = store_config(stores, datasets=path_ds, extraction={"v": {"source": "images", "detector": "oracle",
                                                                   "ego_speed": "sometimes"}})
    assert "extraction.v.ego_speed" in _error(tmp_path, tree)


def test_training_configs_and_tasks_must_agree(tmp_path, stores):
    tree = store_config(stores, tasks={"collision": {}})
    message = _error(tmp_path, tree)
    assert "field 'tasks.collision'" in message and "collision_prediction" in message
    tree = store_config(stores, models={"m": {"train_config": "missing.yaml"}})
    assert "field 'models.m.train_config'" in _error(tmp_path, tree)
    tree = store_config(stores, models={"m": {"train_config": str(TRAIN_RISK), "overrides": ["model.hiden_dims=[8]"]}})
    assert "models.m" in _error(tmp_path, tree)
    tree = store_config(stores, models={"m": {"train_config": str(TRAIN_RISK), "frames": {"size": "32x32"}}})
    assert "models.m.frames" in _error(tmp_path, tree)


def test_a_seed_override_is_refused_not_ignored(tmp_path, stores):
    # Every run's seed is the protocol's seed plus its split index; an override would be dropped.
    tree = store_config(stores, models={"m": {"train_config": str(TRAIN_RISK), "overrides": ["seed=40"]}})
    message = _error(tmp_path, tree)
    assert "models.m" in message and "seed=40" in message and "protocol.seed" in message
    tree = store_config(stores, overrides=["seed = 3"])
    assert "protocol.seed" in _error(tmp_path, tree)


def test_cli_exits_2_with_the_message(tmp_path, stores):
    path = write_yaml(tmp_path / "exp.yaml", store_config(stores, protocol={"kind": "paper", "splits": 0}))
    result = CliRunner().invoke(app, ["experiment", str(path), "--out", str(tmp_path / "out")])
    assert result.exit_code == 2
    assert "protocol.splits" in result.output and not (tmp_path / "out").exists()


def test_dry_run_lists_cells_and_transfer_sources(tmp_path, stores):
    tree = store_config(stores, grid={"cells": []}, transfer=[{"train": "a/store", "test": "b/store"}])
    path = write_yaml(tmp_path / "exp.yaml", tree)
    result = CliRunner().invoke(app, ["experiment", str(path), "--out", str(tmp_path / "out"), "--dry-run"])
    assert result.exit_code == 0, result.output
    assert "risk/a/store/mrgcn" in result.output and "transfer risk/mrgin/a@store/b@store" in result.output
    assert "2 cell(s) x 2 split(s)" in result.output


def test_cells_option_keeps_only_the_matching_cells(tmp_path, stores):
    path = write_yaml(tmp_path / "exp.yaml", store_config(stores))
    out = ["--out", str(tmp_path / "out"), "--dry-run"]
    full = CliRunner().invoke(app, ["experiment", str(path), *out])
    assert full.exit_code == 0, full.output
    cells = [line.strip() for line in full.output.splitlines() if line.startswith("  risk/")]
    assert len(cells) >= 2
    only = CliRunner().invoke(app, ["experiment", str(path), *out, "--cells", cells[0]])
    assert only.exit_code == 0, only.output
    assert cells[0] in only.output and cells[1] not in only.output and "1 cell(s)" in only.output
    none = CliRunner().invoke(app, ["experiment", str(path), *out, "--cells", "collision/*"])
    assert none.exit_code == 2 and "matches none" in none.output


def test_splits_option_runs_a_prefix_of_the_protocol(tmp_path, stores):
    path = write_yaml(tmp_path / "exp.yaml", store_config(stores))
    out = ["--out", str(tmp_path / "out"), "--dry-run"]
    one = CliRunner().invoke(app, ["experiment", str(path), *out, "--splits", "1"])
    assert one.exit_code == 0, one.output
    assert "x 1 split(s)" in one.output
    too_many = CliRunner().invoke(app, ["experiment", str(path), *out, "--splits", "9"])
    assert too_many.exit_code == 2 and "--splits 9" in too_many.output


def test_grid_overrides_apply_to_the_matching_cells_only(tmp_path, stores):
    from roadscene2vec.experiment.plan import cell_info

    tree = store_config(stores, grid={"overrides": [{"dataset": "a", "model": "mrgcn",
                                                     "overrides": ["training.restarts=3"]}]})
    file, grid = load_plan(write_yaml(tmp_path / "exp.yaml", tree))
    restarts = {c.cell_id: cell_info(file, c).config.training.restarts for c in grid.cells}
    assert restarts == {"risk/a/store/mrgcn": 3, "risk/a/store/mrgin": 1, "risk/b/store/mrgcn": 1,
                        "risk/b/store/mrgin": 1}
    bad = store_config(stores, grid={"overrides": [{"dataset": "a", "overrides": ["training.restarts=0"]}]})
    message = _error(tmp_path, bad)
    assert "training.restarts" in message and "dataset a" in message
    unknown = store_config(stores, grid={"overrides": [{"dataset": "zz", "overrides": []}]})
    assert "grid.overrides[0].dataset" in _error(tmp_path, unknown)
