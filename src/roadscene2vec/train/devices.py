"""Device choice for training and inference: ``auto|cpu|gpu|mps`` and ``--device`` strings.

Checkpoints never depend on where a model ran: weights are saved from CPU copies (safetensors)
and loaded with ``map_location="cpu"``, then moved to the chosen device.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from roadscene2vec.errors import ConfigError
from roadscene2vec.train.config import Precision


def cuda_available() -> bool:
    """Whether a CUDA (or ROCm) GPU can be used by this process."""
    return torch.cuda.is_available() and torch.cuda.device_count() > 0


def mps_available() -> bool:
    """Whether Apple's Metal GPU backend can be used."""
    backend = getattr(torch.backends, "mps", None)
    return bool(backend is not None and backend.is_available())


@dataclass(frozen=True)
class Placement:
    """Resolved Lightning trainer arguments of a ``training`` section.

    Attributes:
        accelerator: ``"cpu"``, ``"gpu"`` or ``"mps"`` (never ``"auto"``).
        devices: Devices (processes with DDP) per node.
        num_nodes: Nodes.
        precision: Lightning precision string.
        ddp: One process per device.
    """

    accelerator: str
    devices: int
    num_nodes: int
    precision: Precision
    ddp: bool

    @property
    def world_size(self) -> int:
        """Processes in all."""
        return self.devices * self.num_nodes

    @property
    def process_group_backend(self) -> str:
        """``gloo`` on CPU, ``nccl`` on CUDA GPUs."""
        return "nccl" if self.accelerator == "gpu" else "gloo"


def resolve_accelerator(name: str, *, field: str = "training.accelerator") -> str:
    """``auto`` -> ``gpu`` when a CUDA GPU is present, else ``mps`` when present, else ``cpu``.

    Raises:
        ConfigError: ``gpu``/``mps`` asked for on a machine without one, or an unknown name.
    """
    if name == "auto":
        return "gpu" if cuda_available() else "mps" if mps_available() else "cpu"
    if name == "cpu":
        return "cpu"
    if name == "gpu":
        if not cuda_available():
            raise ConfigError(f"{field}: 'gpu' asked for, but torch sees no CUDA GPU "
                              f"(torch {torch.__version__}, CUDA build {torch.version.cuda}); use 'auto' or 'cpu'")
        return "gpu"
    if name == "mps":
        if not mps_available():
            raise ConfigError(f"{field}: 'mps' asked for, but this torch build has no usable MPS backend; use 'auto' or 'cpu'")
        return "mps"
    raise ConfigError(f"{field}: expected one of auto, cpu, gpu, mps, found {name!r}")


def resolve_placement(training) -> Placement:
    """The trainer placement of a validated ``TrainingSection``.

    Raises:
        ConfigError: A device that is absent, more GPUs than there are, or a precision the
            device cannot run (``16-mixed`` needs a GPU; a CPU runs ``bf16-mixed``).
    """
    accelerator = resolve_accelerator(training.accelerator)
    ddp = training.strategy == "ddp"
    if accelerator == "gpu" and training.devices > torch.cuda.device_count():
        raise ConfigError(f"training.devices: {training.devices} GPUs asked for, torch sees "
                          f"{torch.cuda.device_count()}; lower training.devices")
    if accelerator == "mps" and training.devices > 1:
        raise ConfigError(f"training.devices: 'mps' is one device, found {training.devices}")
    if accelerator in ("cpu", "mps") and training.precision in ("16-mixed",):
        raise ConfigError(f"training.precision: '16-mixed' needs a CUDA GPU (accelerator resolved to "
                          f"{accelerator!r}); use '32-true' or 'bf16-mixed'")
    return Placement(accelerator, training.devices, training.num_nodes, training.precision, ddp)


def resolve_device(name: str | None, *, option: str = "--device") -> torch.device:
    """A ``torch.device`` for inference from ``cpu``, ``cuda``, ``cuda:N``, ``gpu``, ``mps`` or ``auto``.

    ``None`` means ``cpu`` (inference on small graphs is fast there and needs no GPU).

    Raises:
        ConfigError: Unknown name, or a device this machine does not have.
    """
    text = (name or "cpu").strip().lower()
    if text == "auto":
        return torch.device("cuda" if cuda_available() else "mps" if mps_available() else "cpu")
    if text == "cpu":
        return torch.device("cpu")
    if text in ("gpu", "cuda") or text.startswith("cuda:"):
        index = 0 if text in ("gpu", "cuda") else text.partition(":")[2]
        if not str(index).isdigit():
            raise ConfigError(f"{option}: expected cuda:N with an integer N, found {name!r}")
        if not cuda_available():
            raise ConfigError(f"{option}: {name!r} asked for, but torch sees no CUDA GPU; use cpu or auto")
        if int(index) >= torch.cuda.device_count():
            raise ConfigError(f"{option}: {name!r} asked for, torch sees {torch.cuda.device_count()} GPU(s)")
        return torch.device(f"cuda:{int(index)}")
    if text == "mps":
        if not mps_available():
            raise ConfigError(f"{option}: 'mps' asked for, but this torch build has no usable MPS backend")
        return torch.device("mps")
    raise ConfigError(f"{option}: expected cpu, cuda, cuda:N, mps or auto, found {name!r}")


def pin_memory_for(device: torch.device | str) -> bool:
    """Pinned host memory only helps copies to a CUDA device (and fails without CUDA)."""
    return torch.device(device).type == "cuda" and cuda_available()
