"""Train a small torchvision detector on rendered images (``rs2v train-detector``).

No pretrained weights exist on the project's machines, so the detector starts from random
weights. The renders are simple (flat-shaded vehicles on a clean road), which a MobileNet-V3
Faster R-CNN learns from scratch in a few thousand steps on the CPU.

Optimiser: AdamW with linear warm-up then cosine decay; gradients are clipped (norm 10) because
from-scratch R-CNN losses spike early. Augmentation: horizontal flips and brightness/contrast
jitter. Every step's total loss is recorded, so a caller can check the curve goes down.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from roadscene2vec.detect.data import DetectorSample
from roadscene2vec.detect.detections import DETECTION_KINDS
from roadscene2vec.detect.detectors.model_spec import ModelSpec, build_model
from roadscene2vec.errors import ConfigError


@dataclass(frozen=True, slots=True)
class DetectorTrainConfig:
    """How to train.

    Attributes:
        arch: Torchvision architecture (MobileNet-V3 Faster R-CNN by default).
        anchor_sizes_px: Anchor size per FPN level (see :class:`ModelSpec`); ``None`` keeps
            torchvision's.
        min_size_px: Shorter side the model resizes images to [px] (360 = native 640×360).
        max_size_px: Longer side cap [px].
        steps: Optimiser steps.
        batch_size: Images per step.
        learning_rate: Peak AdamW learning rate.
        weight_decay: AdamW weight decay.
        warmup_steps: Linear warm-up steps.
        hflip: Random horizontal flips.
        seed: Seed of weights initialisation, sampling and augmentation.
        device: ``cpu``, ``cuda`` or ``auto``.
    """

    arch: str = "fasterrcnn_mobilenet_v3_large_fpn"
    anchor_sizes_px: tuple[int, ...] | None = (16, 40, 100, 250)
    min_size_px: int = 360
    max_size_px: int = 640
    steps: int = 2000
    batch_size: int = 4
    learning_rate: float = 1e-3
    weight_decay: float = 1e-4
    warmup_steps: int = 100
    hflip: bool = True
    seed: int = 0
    device: str = "cpu"
    class_names: tuple[str, ...] = field(default=("__background__", *DETECTION_KINDS))

    def __post_init__(self) -> None:
        for name in ("steps", "batch_size"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"train-detector {name}: expected a positive integer, found {value!r}")
        if not self.learning_rate > 0:
            raise ConfigError(f"train-detector learning_rate: expected > 0, found {self.learning_rate!r}")
        if self.warmup_steps < 0 or self.weight_decay < 0:
            raise ConfigError("train-detector warmup_steps/weight_decay: expected >= 0")

    def model_spec(self) -> ModelSpec:
        """The spec of the model this config trains."""
        return ModelSpec(arch=self.arch, class_names=self.class_names, min_size_px=self.min_size_px,
                         max_size_px=self.max_size_px, anchor_sizes_px=self.anchor_sizes_px)


@dataclass(frozen=True, slots=True, eq=False)
class TrainedDetector:
    """Result of :func:`train_detector`.

    Attributes:
        model: The trained model (eval mode, on the CPU).
        spec: Its spec.
        losses: Total training loss of every step.
        seconds: Wall-clock training time [s].
    """

    model: object
    spec: ModelSpec
    losses: tuple[float, ...]
    seconds: float


def _targets(sample: DetectorSample, names: Sequence[str], flip: bool, gain: float, bias: float, device):
    import torch

    from roadscene2vec.detect.detectors.torchvision_detector import images_to_tensors

    image = sample.image[:, ::-1] if flip else sample.image
    tensor = images_to_tensors([image], device)[0]
    tensor = (tensor * gain + bias).clamp_(0.0, 1.0)
    boxes = sample.boxes_xyxy_px.astype(np.float32).copy()
    if flip and len(boxes):
        w = sample.image.shape[1]
        boxes[:, [0, 2]] = (w - 1) - boxes[:, [2, 0]]
    # Degenerate boxes make torchvision raise; give every box at least one pixel.
    boxes[:, 2] = np.maximum(boxes[:, 2], boxes[:, 0] + 1.0)
    boxes[:, 3] = np.maximum(boxes[:, 3], boxes[:, 1] + 1.0)
    labels = [names.index(k) for k in sample.labels]
    return tensor, {
        "boxes": torch.from_numpy(boxes.reshape(-1, 4)).to(device),
        "labels": torch.as_tensor(labels, dtype=torch.int64, device=device),
    }


def learning_rate_at(step: int, config: DetectorTrainConfig) -> float:
    """Linear warm-up to ``learning_rate``, then cosine decay to 5 % of it."""
    if step < config.warmup_steps:
        return config.learning_rate * (step + 1) / config.warmup_steps
    span = max(config.steps - config.warmup_steps, 1)
    t = min((step - config.warmup_steps) / span, 1.0)
    return config.learning_rate * (0.05 + 0.95 * 0.5 * (1.0 + math.cos(math.pi * t)))


def train_detector(samples: Sequence[DetectorSample], config: DetectorTrainConfig, *,
                   progress: Callable[[int, int, float], None] | None = None, init_state: dict | None = None,
                   checkpoint: Callable[[object, int, list[float]], None] | None = None,
                   checkpoint_every: int = 0) -> TrainedDetector:
    """Train a detector on ``samples``.

    Args:
        samples: Training images and boxes (labels from ``config.class_names``).
        config: Training settings.
        progress: Called after every step with ``(step, steps, loss)``.
        init_state: Weights to start from (a state dict of the same spec), e.g. to fine-tune.
        checkpoint: Called every ``checkpoint_every`` steps with ``(model, step, losses)`` (the
            model is in training mode; the callback must not change it).
        checkpoint_every: Steps between checkpoints (0: none).

    Raises:
        ConfigError: No samples, or a label outside ``config.class_names``.
    """
    import torch

    from roadscene2vec.detect.detectors.torchvision_detector import resolve_device

    if not samples:
        raise ConfigError("train-detector: no training images")
    unknown = sorted({k for s in samples for k in s.labels} - set(config.class_names[1:]))
    if unknown:
        raise ConfigError(f"train-detector: labels {unknown} are not in class_names {config.class_names[1:]}")
    device = resolve_device(config.device)
    torch.manual_seed(config.seed)
    rng = np.random.default_rng(config.seed)
    spec = config.model_spec()
    model = build_model(spec)
    if init_state is not None:
        model.load_state_dict(init_state)
    model = model.to(device).train()
    params = [p for p in model.parameters() if p.requires_grad]
    optimiser = torch.optim.AdamW(params, lr=config.learning_rate, weight_decay=config.weight_decay)
    names = list(config.class_names)
    losses: list[float] = []
    order = rng.permutation(len(samples))
    cursor = 0
    start = time.perf_counter()
    for step in range(config.steps):
        batch_ids = []
        for _ in range(config.batch_size):
            if cursor == len(order):
                order, cursor = rng.permutation(len(samples)), 0
            batch_ids.append(int(order[cursor]))
            cursor += 1
        images, targets = [], []
        for i in batch_ids:
            flip = bool(config.hflip and rng.random() < 0.5)
            gain, bias = float(rng.uniform(0.8, 1.2)), float(rng.uniform(-0.08, 0.08))
            image, target = _targets(samples[i], names, flip, gain, bias, device)
            images.append(image)
            targets.append(target)
        for group in optimiser.param_groups:
            group["lr"] = learning_rate_at(step, config)
        loss_parts = model(images, targets)
        loss = torch.stack(list(loss_parts.values())).sum()
        optimiser.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(params, 10.0)
        optimiser.step()
        value = float(loss.detach())
        if not math.isfinite(value):
            raise ConfigError(f"train-detector: the loss became {value} at step {step}; lower --learning-rate")
        losses.append(value)
        if progress is not None:
            progress(step + 1, config.steps, value)
        if checkpoint is not None and checkpoint_every and (step + 1) % checkpoint_every == 0 and step + 1 < config.steps:
            checkpoint(model, step + 1, losses)
    model = model.to("cpu").eval()
    return TrainedDetector(model=model, spec=spec, losses=tuple(losses), seconds=time.perf_counter() - start)


def smoothed(values: Sequence[float], window: int = 50) -> list[float]:
    """Trailing moving average (for printing a loss curve)."""
    out, total = [], 0.0
    for i, v in enumerate(values):
        total += v
        if i >= window:
            total -= values[i - window]
        out.append(total / min(i + 1, window))
    return out
