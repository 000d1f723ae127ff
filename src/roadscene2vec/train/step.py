"""Training and evaluation steps as plain functions (the Lightning module wraps the same ones).

A batch is a ``ClipBatch`` of many clips (``roadscene2vec.tensorize``); the model returns a
``ModelOutput`` with raw logits, one row per clip (sequence heads) or per frame graph.

Targets per task:
    sequence_classification: ``batch.y_clip`` [C] against clip logits [C, 2].
    collision_prediction:    ``batch.y_frame`` [G] against per-frame logits [G, 2] (``lstm_seq``).
    graph_classification:    ``batch.y_frame`` [G] against per-frame logits [G, 2] (head ``none``:
                             every frame graph is classified on its own).

The loss is class-weighted cross-entropy; its batch value is the weighted mean
``sum_i w[y_i] * nll_i / sum_i w[y_i]`` (PyTorch's convention), and epoch losses pool the sums.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from roadscene2vec.errors import ValidationError
from roadscene2vec.models.output import ModelOutput
from roadscene2vec.types.task import Task

#: Long names of the tasks trained on frame labels (plain strings: ``task`` arrives as a name).
PER_FRAME_TASKS: tuple[str, ...] = tuple(task.value for task in Task if task.per_frame)


@dataclass(frozen=True)
class StepOutput:
    """Result of one optimisation step: ``loss`` (weighted mean, float) over ``n`` targets."""

    loss: float
    n: int


@dataclass(frozen=True)
class EvalOutput:
    """Detached CPU results of one evaluation batch.

    Attributes:
        loss_sum: ``sum_i w[y_i] * nll_i`` over the batch's targets.
        weight_sum: ``sum_i w[y_i]`` (the number of targets when unweighted).
        prob: Positive-class probability per target, ``[M]`` (M = C or G).
        target: Label per target, ``[M]``.
        per_frame: Whether targets are frames.
        clip_ids: The batch's clip ids, ``[C]``.
        frame_clip: Clip position of each frame within the batch, ``[G]``.
        frame_index: Source frame number of each frame, ``[G]``.
        collision_frame: Collision frame per clip, ``[C]`` (-1 none).
        temporal_weights: Attention weight per frame ``[G]`` or ``None``.
    """

    loss_sum: float
    weight_sum: float
    prob: Tensor
    target: Tensor
    per_frame: bool
    clip_ids: list[str]
    frame_clip: Tensor
    frame_index: Tensor
    collision_frame: Tensor
    temporal_weights: Tensor | None = None


def model_device(model: nn.Module) -> torch.device:
    """The device of ``model``'s first parameter (CPU for a model without parameters)."""
    param = next(model.parameters(), None)
    return torch.device("cpu") if param is None else param.device


def forward(model: nn.Module, batch) -> ModelOutput:
    """Run ``model`` on a ``ClipBatch`` (moved to the model's device first); returns its ``ModelOutput``."""
    device = model_device(model)
    if batch.x.device != device:  # Lightning has moved training batches already; inference has not
        batch = batch.to(device)
    return model(batch.x, batch.edge_index, batch.edge_type, batch.batch, batch.frame_clip, batch.num_clips)


def logits_and_targets(output: ModelOutput, batch, task: str) -> tuple[Tensor, Tensor]:
    """Pick the logits and the labels a task is trained on.

    Returns:
        ``(logits [M, K], target [M] int64)``.

    Raises:
        ValidationError: The model's head does not fit the task (per-frame vs per-clip).
    """
    per_frame = task in PER_FRAME_TASKS
    if bool(output.per_frame) != per_frame:
        kind = "per-frame" if output.per_frame else "per-clip"
        raise ValidationError(
            f"task {task!r} needs {'per-frame' if per_frame else 'per-clip'} outputs, but the model "
            f"returned {kind} logits {list(output.logits.shape)}; choose a matching model.temporal"
        )
    target = batch.y_frame if per_frame else batch.y_clip
    return output.logits, target.long().to(output.logits.device)


def batch_loss(model: nn.Module, batch, task: str, class_weights: Tensor | None = None) -> tuple[Tensor, ModelOutput]:
    """Forward pass plus weighted cross-entropy (mean); returns ``(loss, model output)``."""
    output = forward(model, batch)
    logits, target = logits_and_targets(output, batch, task)
    weight = None if class_weights is None else class_weights.to(logits.device)
    return F.cross_entropy(logits, target, weight=weight), output


def train_step(model: nn.Module, batch, optimizer: torch.optim.Optimizer, *, task: str,
               class_weights: Tensor | None = None, grad_clip_norm: float | None = None) -> StepOutput:
    """One optimiser step on one batch (plain PyTorch; Lightning runs the same ``batch_loss``)."""
    model.train()
    optimizer.zero_grad(set_to_none=True)
    loss, output = batch_loss(model, batch, task, class_weights)
    loss.backward()
    if grad_clip_norm is not None:
        nn.utils.clip_grad_norm_(model.parameters(), grad_clip_norm)
    optimizer.step()
    return StepOutput(float(loss.detach()), int(output.logits.shape[0]))


@torch.no_grad()
def eval_step(model: nn.Module, batch, *, task: str, class_weights: Tensor | None = None) -> EvalOutput:
    """Score one batch without gradients (the caller sets ``model.eval()``)."""
    output = forward(model, batch)
    logits, target = logits_and_targets(output, batch, task)
    nll = F.cross_entropy(logits, target, reduction="none")
    weight = class_weights.to(nll.device)[target] if class_weights is not None else torch.ones_like(nll)
    weights = output.temporal_weights
    return EvalOutput(
        loss_sum=float((nll * weight).sum().cpu()),
        weight_sum=float(weight.sum().cpu()),
        prob=logits.float().softmax(dim=-1)[:, 1].detach().cpu(),  # float: numpy has no bfloat16 (bf16-mixed)
        target=target.detach().cpu(),
        per_frame=bool(output.per_frame),
        clip_ids=list(batch.clip_ids),
        frame_clip=batch.frame_clip.detach().cpu(),
        frame_index=batch.frame_index.detach().cpu(),
        collision_frame=batch.collision_frame.detach().cpu(),
        temporal_weights=None if weights is None else weights.detach().float().cpu(),
    )
