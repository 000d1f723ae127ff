"""Training config: our YAML, the original's keys, dotted overrides, clear errors."""

from __future__ import annotations

import textwrap

import pytest

from roadscene2vec.errors import ConfigError
from roadscene2vec.train.config import load_train_config, save_config, validate_config
from roadscene2vec.train.overrides import parse_overrides, parse_value

ORIGINAL = """
location_data:
  input_path: 271_carla_scenegraphs.pkl
  transfer_path: null
model_configuration:
  num_relations: 12
  model: mrgcn
  num_layers: 3
  load_model: False
  num_of_classes: 9
  conv_type: FastRGCNConv
  hidden_dim: 64
  layer_spec: null
  pooling_type: sagpool
  pooling_ratio: 0.5
  readout_type: add
  temporal_type: lstm_attn
  lstm_input_dim: 50
  lstm_output_dim: 20
  nclass: 2
  dropout: 0.1
  device: cuda
  activation: relu
  model_load_path: ''
  model_save_path: 271_carla_sequence_classification_model.pt
training_configuration:
  dataset_type: scenegraph
  scenegraph_dataset_type: real
  task_type: sequence_classification
  n_fold: 1
  learning_rate: 0.00005
  epochs: 200
  split_ratio: 0.3
  downsample: False
  seed: 0
  batch_size: 32
  test_step: 10
  weight_decay: 0.0005
wandb_configuration:
  entity: aicps
  project: sg2vec
"""


def _write(tmp_path, text, name="c.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def test_defaults_are_valid():
    loaded = load_train_config()
    assert loaded.config.task == "sequence_classification"
    assert loaded.config.temporal_head == "lstm_attn"
    assert loaded.source_format == "defaults"


def test_overrides_parse_yaml_scalars_never_eval():
    assert parse_value("5") == 5 and parse_value("1e-3") == 1e-3 and parse_value("[32,32]") == [32, 32]
    assert parse_value("null") is None and parse_value("true") is True
    assert parse_value("__import__('os')") == "__import__('os')"  # a plain string, not evaluated
    loaded = load_train_config(None, ["training.epochs=5", "model.hidden_dims=[32,32]", "training.learning_rate=1e-2"])
    assert loaded.config.training.epochs == 5
    assert loaded.config.model.hidden_dims == (32, 32)
    assert loaded.config.training.learning_rate == pytest.approx(0.01)


@pytest.mark.parametrize("bad", ["training.epochs", "=3", "9a.b=1"])
def test_malformed_overrides_are_rejected(bad):
    with pytest.raises(ConfigError, match="override"):
        parse_overrides([bad])


def test_unknown_key_names_field_and_allowed(tmp_path):
    path = _write(tmp_path, "training:\n  epoch: 3\n")
    with pytest.raises(ConfigError) as info:
        load_train_config(path)
    text = str(info.value)
    assert str(path) in text and "training.epoch" in text and "epochs" in text


def test_out_of_range_value_names_expected_and_found(tmp_path):
    with pytest.raises(ConfigError, match=r"data.val_fraction.*found 1.5"):
        load_train_config(None, ["data.val_fraction=1.5"])
    with pytest.raises(ConfigError, match="does not fit task"):
        load_train_config(None, ["task=collision_prediction", "model.temporal=lstm_attn"])


def test_original_keys_are_mapped_with_notes(tmp_path):
    loaded = load_train_config(_write(tmp_path, ORIGINAL), ["training_configuration.epochs=7", "data.batch_size=8"])
    cfg = loaded.config
    assert loaded.source_format == "original"
    assert cfg.model.hidden_dims == (64, 64, 64)
    assert cfg.model.conv == "fast_rgcn" and cfg.model.temporal == "lstm_attn"
    assert cfg.model.lstm_hidden_dim == 20
    assert cfg.training.learning_rate == pytest.approx(5e-5)
    assert cfg.training.epochs == 7 and cfg.training.eval_every == 10
    assert cfg.data.test_fraction == pytest.approx(0.3) and cfg.data.batch_size == 8
    assert cfg.logging.wandb.mode == "offline" and cfg.logging.wandb.project == "sg2vec"
    notes = "\n".join(loaded.warnings)
    assert "device" in notes and "cuda" in notes
    assert "pickles are never loaded" in notes


def test_original_layer_spec_and_nonsense(tmp_path):
    spec = _write(tmp_path, "model_configuration:\n  layer_spec: '64,32,16'\ntraining_configuration:\n  task_type: collision_prediction\n  seed: null\n")
    loaded = load_train_config(spec)
    assert loaded.config.model.hidden_dims == (64, 32, 16)
    assert loaded.config.task == "collision_prediction"
    assert any("drew seed" in w for w in loaded.warnings)
    for body, pattern in [
        ("model_configuration:\n  conv_type: GATConv\n", "conv_type: expected FastRGCNConv or RGCNConv, found 'GATConv'"),
        ("model_configuration:\n  pooling_type: mincut\n", "pooling_type: expected sagpool, topk or none"),
        ("model_configuration:\n  temporal_type: gru\n", "temporal_type: expected one of"),
        ("model_configuration:\n  activation: tanh\n", "activation: expected relu or leaky_relu, found 'tanh'"),
        ("model_configuration:\n  num_layers: 0\n", "num_layers"),
        ("model_configuration:\n  nclass: 3\n", "nclass"),
        ("training_configuration:\n  dataset_type: real\n", "dataset_type"),
        ("training_configuration:\n  epochz: 3\n", "epochz"),
        ("training_configuration:\n  task_type: regression\n", "task"),
    ]:
        with pytest.raises(ConfigError, match=pattern):
            load_train_config(_write(tmp_path, body, "bad.yaml"))


def test_saved_config_round_trips(tmp_path):
    cfg = load_train_config(None, ["seed=3", "model.hidden_dims=[8]"]).config
    path = save_config(cfg, tmp_path / "config.yaml")
    assert load_train_config(path).config == cfg
    assert validate_config(cfg.to_dict()) == cfg


def test_repo_example_configs_load():
    from pathlib import Path

    root = Path(__file__).resolve().parents[2] / "configs"
    risk = load_train_config(root / "train-risk.yaml").config
    collision = load_train_config(root / "train-collision.yaml").config
    assert risk.task == "sequence_classification"
    assert collision.task == "collision_prediction" and collision.data.frame_labels == "horizon"


@pytest.mark.parametrize(("written", "stored"), [
    ("sequence_classification", "sequence_classification"),
    ("collision_prediction", "collision_prediction"),
    ("graph_classification", "graph_classification"),
    ("risk", "sequence_classification"),
    ("collision", "collision_prediction"),
])
def test_task_names_come_from_the_task_enum(written, stored):
    from roadscene2vec.types.task import Task

    config = validate_config({"task": written})
    # a plain string, so that f-strings downstream print the name, not "Task.X"
    assert type(config.task) is str and config.task == stored
    assert config.task_kind is Task(stored) and config.per_frame == Task(stored).per_frame
    assert validate_config(config.to_dict()) == config


def test_a_bad_task_lists_every_accepted_name():
    from roadscene2vec.types.task import TASK_NAMES

    with pytest.raises(ConfigError) as info:
        validate_config({"task": "regression"}, "cfg.yaml")
    message = str(info.value)
    assert message.startswith("cfg.yaml: ") and "task: expected one of" in message and "found 'regression'" in message
    assert all(repr(name) in message for name in TASK_NAMES)
