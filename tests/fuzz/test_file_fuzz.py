"""Issue #16, files outside clip folders: configs, checkpoints, resume state and stores fail cleanly."""

from __future__ import annotations

import json

import file_mutations
import pytest

from roadscene2vec.errors import ConfigError, RoadScene2VecError
from roadscene2vec.store import SceneGraphStore, StoreWriter
from roadscene2vec.train.checkpoint import CheckpointError, load_checkpoint
from roadscene2vec.train.config import load_train_config
from roadscene2vec.util.safe_load import load_yaml, loads_json


def _clean(tally):
    assert tally.raw == 0, "\n".join(tally.raw_examples)
    assert tally.unnamed == 0, "\n".join(tally.raw_examples)


def test_mutated_configs(tmp_path):
    _clean(file_mutations.fuzz_configs(tmp_path, 150, seed=5))


def test_mutated_checkpoints_and_resume_state(tmp_path):
    _clean(file_mutations.fuzz_checkpoints(tmp_path, 60, seed=5))


def test_damaged_stores_are_reported_by_verify(tmp_path):
    _clean(file_mutations.fuzz_stores(tmp_path, 40, seed=5))


@pytest.mark.parametrize("text", ["units: feet\nunits: metres\n", "a: {b: 1, b: 2}\n", "x: " + "[" * 3000 + "]" * 3000])
def test_yaml_duplicates_and_depth_are_errors(tmp_path, text):
    path = tmp_path / "c.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=str(path)):
        load_yaml(path)


@pytest.mark.parametrize("data", [b"\xff\xfe\x00x", "a: 1".encode("utf-16"), bytes(range(256))])
def test_yaml_not_utf8_is_a_config_error(tmp_path, data):
    path = tmp_path / "c.yaml"
    path.write_bytes(data)
    with pytest.raises(ConfigError, match=str(path)):
        load_train_config(path)


def test_folder_given_as_config(tmp_path):
    with pytest.raises(ConfigError, match="found a folder"):
        load_train_config(tmp_path)


@pytest.mark.parametrize("text", ['{"a": 1, "a": 2}', '{"a": NaN}', "1" + "0" * 5000, "[" * 5000 + "]" * 5000])
def test_json_limits(text):
    with pytest.raises(ConfigError, match="f.json"):
        loads_json(text, "f.json")


@pytest.mark.parametrize("override", ["training.learning_rate=1e300", "data.class_weights=[1e-300,1e300]",
                                      "seed=4294967295", "model.hidden_dims=[200000,200000]"])
def test_training_values_are_bounded(override):
    with pytest.raises(ConfigError):
        load_train_config(None, [override])


def test_oversized_checkpoint_is_refused_before_building(tmp_path):
    folder = file_mutations.tiny_checkpoint(tmp_path)
    meta = json.loads((folder / "checkpoint.json").read_text())
    meta["model_kwargs"]["hidden_dims"] = [200000, 200000]
    (folder / "checkpoint.json").write_text(json.dumps(meta))

    def builder(name, kwargs):  # must never be reached
        raise AssertionError("built a model from unchecked sizes")

    with pytest.raises(CheckpointError, match="hidden_dims"):
        load_checkpoint(folder, builder=builder, verify_hash=False)


@pytest.mark.parametrize("value", [[1, 2], "x"])
def test_checkpoint_json_of_the_wrong_shape(tmp_path, value):
    folder = file_mutations.tiny_checkpoint(tmp_path)
    (folder / "checkpoint.json").write_text(json.dumps(value))
    with pytest.raises(CheckpointError, match="checkpoint.json"):
        load_checkpoint(folder)


def test_nan_weights_are_refused(tmp_path):
    import torch
    from safetensors.torch import load_file, save_file

    folder = file_mutations.tiny_checkpoint(tmp_path)
    tensors = load_file(str(folder / "model.safetensors"))
    name = next(iter(tensors))
    tensors[name] = torch.full_like(tensors[name], float("nan"))
    save_file(tensors, str(folder / "model.safetensors"))
    with pytest.raises(CheckpointError, match="NaN"):
        load_checkpoint(folder, verify_hash=False)


def test_verify_finds_swapped_and_duplicate_parts(tmp_path):
    root = file_mutations.tiny_store(tmp_path / "s")
    a, b = sorted((root / "nodes").glob("part-*.parquet"))[:2]
    data = a.read_bytes()
    a.write_bytes(b.read_bytes())
    b.write_bytes(data)
    manifest = json.loads((root / "manifest.json").read_text())
    manifest["parts"].append(manifest["parts"][-1])
    (root / "manifest.json").write_text(json.dumps(manifest))
    problems = SceneGraphStore(root).verify()
    text = "\n".join(problems)
    assert "content hash differs" in text and "listed 2 times" in text


def test_verify_reports_random_bytes_instead_of_raising(tmp_path):
    root = file_mutations.tiny_store(tmp_path / "s")
    victim = sorted((root / "edges").glob("part-*.parquet"))[0]
    victim.write_bytes(b"\x00garbage" * 100)
    problems = SceneGraphStore(root).verify()
    assert any(str(victim) in p for p in problems)
    with pytest.raises(RoadScene2VecError, match=str(victim.name)):
        for clip_id in SceneGraphStore(root).clip_ids:
            SceneGraphStore(root).clip(clip_id)


def test_lock_is_exclusive_and_released_by_a_dead_holder(tmp_path):
    import subprocess
    import sys

    from fixtures.store_synthetic import NODE_KINDS
    from roadscene2vec.store import FeatureSpec

    root = file_mutations.tiny_store(tmp_path / "s")
    code = ("import sys, time; sys.path[:0] = sys.argv[2:4]; import file_mutations as fm; "
            "from roadscene2vec.store import StoreWriter, FeatureSpec; from fixtures.store_synthetic import NODE_KINDS; "
            "w = StoreWriter.open(sys.argv[1], extraction=fm.store_info(), feature_spec=FeatureSpec.one_hot(NODE_KINDS)); "
            "print('held', flush=True); time.sleep(60)")  # fmt: skip
    holder = subprocess.Popen([sys.executable, "-c", code, str(root), str(file_mutations.REPO / "tests" / "fuzz"),
                               str(file_mutations.REPO / "tests")],
                              stdout=subprocess.PIPE, text=True)  # fmt: skip
    spec = FeatureSpec.one_hot(NODE_KINDS)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(ConfigError, match="another writer"):
            StoreWriter.open(root, extraction=file_mutations.store_info(), feature_spec=spec)
        holder.kill()  # kill -9: the kernel drops its flock, the file stays
        holder.wait()
        assert (root / ".writer.lock").exists()
        StoreWriter.open(root, extraction=file_mutations.store_info(), feature_spec=spec).close()
    finally:
        holder.kill()
        holder.wait()
