"""Device placement: config validation, accelerator/device resolution, device-independent checkpoints.

Everything runs on the CPU; ``test_gpu_fit_and_predict_match_the_cpu`` uses a CUDA GPU when one is
present and is skipped otherwise.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch
from safetensors import safe_open

from roadscene2vec.errors import ConfigError
from roadscene2vec.train.config import load_train_config
from roadscene2vec.train.devices import (
    cuda_available,
    pin_memory_for,
    resolve_accelerator,
    resolve_device,
    resolve_placement,
)

FAST = ["model.hidden_dims=[16]", "model.lstm_input_dim=8", "model.lstm_hidden_dim=8", "training.epochs=2",
        "data.batch_size=16", "training.patience=null", "logging.tensorboard=false", "logging.csv=false"]


def _training(*overrides):
    return load_train_config(None, list(overrides)).config.training


def test_defaults_are_auto_one_process():
    t = _training()
    assert (t.accelerator, t.devices, t.strategy, t.num_nodes, t.precision) == ("auto", 1, "auto", 1, "32-true")
    placement = resolve_placement(t)
    assert placement.accelerator == ("gpu" if cuda_available() else placement.accelerator)
    assert not placement.ddp and placement.world_size == 1


@pytest.mark.parametrize(("overrides", "needle"), [
    (["training.devices=2"], "need strategy 'ddp'"),
    (["training.strategy=ddp"], "devices * num_nodes >= 2"),
    (["training.strategy=ddp", "training.devices=2", "training.accelerator=mps"], "'mps'"),
    (["training.accelerator=tpu"], "training.accelerator"),
    (["training.precision=8-true"], "training.precision"),
    (["training.precision=64-true"], "training.precision"),
])
def test_inconsistent_placement_is_a_config_error(overrides, needle):
    with pytest.raises(ConfigError, match="training") as info:
        load_train_config(None, overrides)
    assert needle in str(info.value)


def test_resolution_on_this_machine():
    assert resolve_accelerator("cpu") == "cpu"
    assert resolve_accelerator("auto") in ("cpu", "gpu", "mps")
    with pytest.raises(ConfigError, match="training.accelerator: expected one of auto, cpu, gpu, mps, found 'tpu'"):
        resolve_accelerator("tpu")
    if not cuda_available():
        assert resolve_accelerator("auto") in ("cpu", "mps")
        with pytest.raises(ConfigError, match="training.accelerator: 'gpu' asked for"):
            resolve_accelerator("gpu")
        with pytest.raises(ConfigError, match="--device: 'cuda:0' asked for"):
            resolve_device("cuda:0")
    cpu = resolve_placement(_training("training.accelerator=cpu"))
    assert cpu.accelerator == "cpu" and cpu.process_group_backend == "gloo"
    with pytest.raises(ConfigError, match="training.precision: '16-mixed' needs a CUDA GPU"):
        resolve_placement(_training("training.accelerator=cpu", "training.precision=16-mixed"))


@pytest.mark.parametrize("name", [None, "cpu", "CPU", " auto "])
def test_inference_devices(name):
    device = resolve_device(name)
    assert device.type in ("cpu", "cuda", "mps")
    if name in (None, "cpu", "CPU"):
        assert device == torch.device("cpu")


@pytest.mark.parametrize("name", ["tpu", "cuda:x", "cuda:-1"])
def test_bad_inference_device_names_the_option(name):
    with pytest.raises(ConfigError, match="--device"):
        resolve_device(name)


def test_pinned_memory_only_with_cuda():
    assert pin_memory_for("cpu") is False
    assert pin_memory_for(torch.device("cuda", 0)) is cuda_available()


def test_trainer_takes_the_resolved_placement(tmp_path):
    from roadscene2vec.train.fit import _trainer
    from roadscene2vec.train.module import SelectionCallback

    config = load_train_config(None, [*FAST, "training.accelerator=cpu", "training.precision=bf16-mixed"]).config
    callback = SelectionCallback(monitor="val_loss", patience=None, min_delta=0.0,
                                 save_best=lambda *a: None, save_last=lambda *a: None)
    trainer = _trainer(config, resolve_placement(config.training), [], callback, 1, tmp_path)
    assert type(trainer.accelerator).__name__ == "CPUAccelerator"
    assert trainer.num_devices == 1 and trainer.precision == "bf16-mixed"


def test_bf16_mixed_trains_on_the_cpu(tmp_path, risk_data):
    """Autocast outputs (bfloat16) reach numpy as float32; the checkpoint keeps float32 weights."""
    from roadscene2vec.train.checkpoint import load_checkpoint
    from roadscene2vec.train.fit import fit

    config = load_train_config(None, [*FAST, "training.epochs=1", "training.accelerator=cpu",
                                      "training.precision=bf16-mixed"]).config
    result = fit(config, output_dir=tmp_path / "run", data=risk_data, write_report_files=False)
    assert np.isfinite(result.val_metrics["loss"]) and result.val_predictions.prob.dtype == np.float64
    model, _ = load_checkpoint(result.best_checkpoint)
    assert {p.dtype for p in model.parameters()} == {torch.float32}


def test_checkpoint_tensors_are_cpu_and_load_on_cpu(tmp_path, risk_data):
    """Saved weights are CPU tensors; loading builds a CPU model whatever device trained."""
    from roadscene2vec.train.checkpoint import WEIGHTS_FILE, load_checkpoint
    from roadscene2vec.train.fit import fit

    config = load_train_config(None, [*FAST, "training.epochs=1", "training.accelerator=auto"]).config
    result = fit(config, output_dir=tmp_path / "run", data=risk_data, write_report_files=False)
    with safe_open(str(result.best_checkpoint / WEIGHTS_FILE), framework="pt") as handle:
        devices = {handle.get_tensor(k).device.type for k in handle.keys()}  # noqa: SIM118 (safe_open has no __iter__)
    assert devices == {"cpu"}
    model, _ = load_checkpoint(result.best_checkpoint)
    assert {p.device.type for p in model.parameters()} == {"cpu"}


def test_predict_device_option_on_cpu(tmp_path, risk_store, risk_data):
    from roadscene2vec.train.fit import fit
    from roadscene2vec.train.predict import predict

    config = load_train_config(None, [*FAST, "training.epochs=1"]).config
    result = fit(config, output_dir=tmp_path / "run", data=risk_data, write_report_files=False)
    default, _ = predict(result.best_checkpoint, risk_store)
    auto, _ = predict(result.best_checkpoint, risk_store, device="auto")
    np.testing.assert_allclose([p.risk_prob for p in auto], [p.risk_prob for p in default], atol=1e-5)
    with pytest.raises(ConfigError, match="--device"):
        predict(result.best_checkpoint, risk_store, device="tpu")


@pytest.mark.skipif(not cuda_available(), reason="needs a CUDA GPU")
def test_gpu_fit_and_predict_match_the_cpu(tmp_path, risk_store, risk_data):
    """Train on the GPU; the checkpoint loads on the CPU and both devices predict the same."""
    from roadscene2vec.train.checkpoint import load_checkpoint
    from roadscene2vec.train.fit import fit
    from roadscene2vec.train.predict import predict

    config = load_train_config(None, [*FAST, "training.accelerator=gpu"]).config
    result = fit(config, output_dir=tmp_path / "gpu", data=risk_data, write_report_files=False)
    model, _ = load_checkpoint(result.best_checkpoint)
    assert {p.device.type for p in model.parameters()} == {"cpu"}
    on_gpu, _ = predict(result.best_checkpoint, risk_store, device="cuda")
    on_cpu, _ = predict(result.best_checkpoint, risk_store, device="cpu")
    np.testing.assert_allclose([p.risk_prob for p in on_gpu], [p.risk_prob for p in on_cpu], atol=1e-4)
