"""Detectors an experiment trains itself: ``detectors:`` entries named by ``detector: trained:NAME``."""

from __future__ import annotations

import json

import pytest
from experiment_helpers import store_config, write_yaml

from fixtures.images_synthetic import traffic_frames, write_generated_clip
from roadscene2vec.errors import ConfigError
from roadscene2vec.experiment import load_plan
from roadscene2vec.experiment.detectors import RECIPE_FILE, detector_path, prepare_detector
from roadscene2vec.experiment.loader import load_experiment_config
from roadscene2vec.experiment.prepare import DatasetData, prepare_store
from roadscene2vec.store import read_manifest

#: A detector that trains in about a second: three example scenes, two steps.
TINY = {"examples": 3, "steps": 2, "batch_size": 1, "val_fraction": 0.0}


def _error(tmp_path, tree) -> str:
    path = write_yaml(tmp_path / "exp.yaml", tree)
    with pytest.raises(ConfigError) as info:
        load_plan(path)
    assert str(path) in str(info.value)
    return str(info.value)


def _images_variant(name: str = "tiny") -> dict:
    return {"v": {"source": "images", "detector": f"trained:{name}"}}


def test_references_to_detectors_are_checked(tmp_path, stores):
    path_ds = {"d": {"path": str(tmp_path)}}
    message = _error(tmp_path, store_config(stores, datasets=path_ds, extraction=_images_variant("nope")))
    assert "extraction.v.detector" in message and "nope" in message
    message = _error(tmp_path, store_config(stores, datasets=path_ds, extraction=_images_variant(),
                                            detectors={"tiny": {"steps": 2}}))  # fmt: skip
    assert "detectors.tiny" in message and "no training data" in message
    message = _error(tmp_path, store_config(stores, datasets=path_ds, extraction=_images_variant(),
                                            detectors={"tiny": {**TINY, "dataset": "missing"}}))  # fmt: skip
    assert "detectors.tiny.dataset" in message and "missing" in message
    message = _error(tmp_path, store_config(stores, extraction=_images_variant(),
                                            detectors={"tiny": {**TINY, "dataset": "a"}}))  # fmt: skip
    assert "detectors.tiny.dataset" in message and "store" in message
    message = _error(tmp_path, store_config(stores, datasets=path_ds, extraction=_images_variant(),
                                            detectors={"tiny": {**TINY, "stepz": 3}}))  # fmt: skip
    assert "detectors.tiny.stepz" in message


def test_dry_run_lists_the_detectors_to_train(tmp_path, stores):
    from typer.testing import CliRunner

    from roadscene2vec.cli.main import app

    tree = store_config(stores, datasets={**store_config(stores)["datasets"], "d": {"path": str(tmp_path)}},
                        extraction={**_images_variant(), "gt": {}}, detectors={"tiny": TINY, "unused": TINY},
                        transfer=[{"train": "a/store", "test": "d/v"}])  # fmt: skip
    path = write_yaml(tmp_path / "exp.yaml", tree)
    result = CliRunner().invoke(app, ["experiment", str(path), "--out", str(tmp_path / "out"), "--dry-run"])
    assert result.exit_code == 0, result.output
    assert "detector tiny: trained before the stores that use it" in result.output
    assert "(2 steps; 3 example scenes)" in result.output and "unused" not in result.output


def _file(tmp_path, stores, **detector):
    tree = store_config(stores, datasets={"d": {"path": str(tmp_path / "data")}}, extraction=_images_variant(),
                        detectors={"tiny": {**TINY, **detector}})  # fmt: skip
    return load_experiment_config(write_yaml(tmp_path / "exp.yaml", tree))


@pytest.mark.slow
@pytest.mark.torch
def test_a_trained_detector_is_reused_refused_when_changed_and_retrained_after_a_kill(tmp_path, stores):
    out = tmp_path / "out"
    path = prepare_detector(_file(tmp_path, stores), "tiny", out)
    assert path == detector_path(out, "tiny")
    meta = json.loads(path.read_text())
    assert meta["format"] == "roadscene2vec.detector" and len(meta["training"]["losses"]) == 2
    recipe = json.loads((path.parent / RECIPE_FILE).read_text())
    assert recipe["steps"] == 2 and recipe["examples"] == 3 and recipe["input_root"] is None

    stamp = path.stat().st_mtime_ns
    assert prepare_detector(_file(tmp_path, stores), "tiny", out) == path  # same recipe: reused
    assert path.stat().st_mtime_ns == stamp

    with pytest.raises(ConfigError) as info:  # other settings: refused, the finished detector kept
        prepare_detector(_file(tmp_path, stores, steps=3), "tiny", out)
    assert str(path.parent) in str(info.value) and "'steps': 3" in str(info.value)
    assert path.stat().st_mtime_ns == stamp

    # A snapshot left by a killed training is not a detector: it is trained again, with the new settings.
    meta["training"] = {"partial": True, "step": 1, "losses": [1.0]}
    path.write_text(json.dumps(meta))
    prepare_detector(_file(tmp_path, stores, steps=3), "tiny", out)
    assert len(json.loads(path.read_text())["training"]["losses"]) == 3
    assert json.loads((path.parent / RECIPE_FILE).read_text())["steps"] == 3


@pytest.mark.slow
@pytest.mark.torch
def test_an_image_variant_extracts_with_the_detector_the_runner_trained(tmp_path, stores):
    data = tmp_path / "data"
    write_generated_clip(data, 1, traffic_frames(num_frames=3, seed=5, num_vehicles=5))
    write_generated_clip(data, 2, traffic_frames(num_frames=2, seed=6, num_vehicles=4))
    file = _file(tmp_path, stores)
    out = tmp_path / "out"
    store = prepare_store(file, DatasetData("d", data, None, "sha"), "v", out)
    trained = detector_path(out, "tiny")
    assert trained.is_file()
    source = read_manifest(store.path).sources[0]
    # The store records the trained detector and its hash, not the oracle.
    assert source["kind"] == "images" and source["detector"] == str(trained) and len(source["detector_sha256"]) == 64
    assert read_manifest(store.path).counts()["clips"] == 2


@pytest.mark.slow
@pytest.mark.torch
def test_a_detector_trains_on_an_experiment_dataset_prepared_once(tmp_path, stores, monkeypatch):
    import roadscene2vec.experiment.prepare as prepare

    data = tmp_path / "data"
    write_generated_clip(data, 1, traffic_frames(num_frames=3, seed=5, num_vehicles=5))
    write_generated_clip(data, 2, traffic_frames(num_frames=2, seed=6, num_vehicles=4))
    file = _file(tmp_path, stores, dataset="d", examples=0)
    prepared = {"d": DatasetData("d", data, None, "sha-d")}

    def again(*args, **kwargs):
        raise AssertionError("the detector's dataset was prepared a second time")

    monkeypatch.setattr(prepare, "prepare_dataset", again)
    out = tmp_path / "out"
    prepare_store(file, prepared["d"], "v", out, datasets=prepared)
    recipe = json.loads((detector_path(out, "tiny").parent / RECIPE_FILE).read_text())
    assert recipe["dataset"] == "d" and recipe["dataset_sha256"] == "sha-d" and recipe["examples"] == 0
    meta = json.loads(detector_path(out, "tiny").read_text())
    assert meta["training"]["data"]["input"] == str(data) and meta["training"]["images"] > 0
