"""Pool per-batch evaluation outputs into :class:`Predictions` and score them."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from torch import nn

from roadscene2vec.errors import ValidationError
from roadscene2vec.train.metrics import binary_metrics, lead_times
from roadscene2vec.train.step import EvalOutput, eval_step
from roadscene2vec.types.task import Task


@dataclass(frozen=True)
class Predictions:
    """Predictions over a set of clips (C clips, G frames, M = C or G scored targets).

    Attributes:
        task: Task name.
        per_frame: Targets are frames.
        clip_ids: ``[C]``.
        prob: Positive-class probability per target ``[M]``.
        target: Label per target ``[M]``.
        frame_clip: Clip position (0..C-1) of each frame ``[G]``.
        frame_index: Source frame number of each frame ``[G]``.
        collision_frame: Collision frame per clip ``[C]`` (-1 none).
        loss: Weighted mean cross-entropy over the targets.
        temporal_weights: Attention weight per frame ``[G]``, or ``None``.
    """

    task: str
    per_frame: bool
    clip_ids: list[str]
    prob: np.ndarray
    target: np.ndarray
    frame_clip: np.ndarray
    frame_index: np.ndarray
    collision_frame: np.ndarray
    loss: float
    temporal_weights: np.ndarray | None = None

    @classmethod
    def concat(cls, outputs: list[EvalOutput], task: str) -> Predictions:
        """Join batch outputs, renumbering clips to positions in the joined set."""
        if not outputs:
            raise ValueError("no evaluation batches to pool")
        offsets = np.cumsum([0] + [len(o.clip_ids) for o in outputs])[:-1]
        weights = [o.temporal_weights for o in outputs if o.temporal_weights is not None]
        weight_sum = sum(o.weight_sum for o in outputs)
        return cls(
            task=task,
            per_frame=outputs[0].per_frame,
            clip_ids=[c for o in outputs for c in o.clip_ids],
            prob=torch.cat([o.prob for o in outputs]).double().numpy(),
            target=torch.cat([o.target for o in outputs]).numpy(),
            frame_clip=np.concatenate([o.frame_clip.numpy() + off for o, off in zip(outputs, offsets, strict=True)]),
            frame_index=torch.cat([o.frame_index for o in outputs]).numpy(),
            collision_frame=torch.cat([o.collision_frame for o in outputs]).numpy(),
            loss=sum(o.loss_sum for o in outputs) / weight_sum if weight_sum > 0 else float("nan"),
            temporal_weights=torch.cat(weights).numpy() if len(weights) == len(outputs) else None,
        )

    def clip_prob(self) -> np.ndarray:
        """One score per clip ``[C]``: the clip probability, or the max over frames per frame."""
        if not self.per_frame:
            return self.prob
        out = np.zeros(len(self.clip_ids))
        np.maximum.at(out, self.frame_clip, self.prob)
        return out

    def records(self) -> list[dict[str, Any]]:
        """One JSON-compatible record per clip (frame probabilities for per-frame tasks)."""
        rows = []
        clip_prob = self.clip_prob()
        for c, clip_id in enumerate(self.clip_ids):
            row: dict[str, Any] = {"clip_id": clip_id, "prob": float(clip_prob[c])}
            if self.per_frame:
                mask = self.frame_clip == c
                row["frame_index"] = self.frame_index[mask].tolist()
                row["frame_prob"] = [round(float(p), 6) for p in self.prob[mask]]
                row["frame_label"] = self.target[mask].tolist()
            else:
                row["label"] = int(self.target[c])
            if self.collision_frame[c] >= 0:
                row["collision_frame"] = int(self.collision_frame[c])
            rows.append(row)
        return rows


def collect_predictions(model: nn.Module, batches: Iterable, *, task: str,
                        class_weights: torch.Tensor | None = None) -> Predictions:
    """Evaluate ``model`` (in eval mode, no gradients) on every batch and pool the results."""
    was_training = model.training
    model.eval()
    try:
        outputs = [eval_step(model, batch, task=task, class_weights=class_weights) for batch in batches]
    finally:
        model.train(was_training)
    pred = Predictions.concat(outputs, task)
    bad = ~np.isfinite(pred.prob)
    if bad.any():  # NaN would be labelled "safe" and written as bare NaN (not JSON)
        clip = pred.clip_ids[int(pred.frame_clip[np.argmax(bad)]) if pred.per_frame else int(np.argmax(bad))]
        raise ValidationError(
            f"clip {clip!r}: the model output {int(bad.sum())} non-finite probabilities (NaN/inf); "
            "its weights or the clip's features hold non-finite values; check the checkpoint (rs2v evaluate) "
            "and the store (verify)"
        )
    return pred


def score_predictions(pred: Predictions, *, threshold: float = 0.5,
                      frame_period_s: float | Mapping[str, float] = 0.1,
                      lead_time_rule: str = "sustained") -> dict[str, Any]:
    """All metrics of ``pred`` as a JSON-compatible dict.

    Collision prediction adds ``lead_time`` (see ``metrics.LeadTime``); ``frame_period_s`` is a
    scalar or a clip id -> period map [s].
    """
    out = binary_metrics(pred.prob, pred.target, threshold=threshold, loss=pred.loss).to_json()
    out["level"] = "frame" if pred.per_frame else "clip"
    out["num_clips"] = len(pred.clip_ids)
    if pred.task == Task.COLLISION_PREDICTION:
        period: np.ndarray | float  # [s], per clip or one for all
        if isinstance(frame_period_s, Mapping):
            period = np.array([frame_period_s[c] for c in pred.clip_ids], dtype=np.float64)
        else:
            period = float(frame_period_s)
        lead = lead_times(pred.prob, pred.frame_clip, pred.frame_index, pred.collision_frame, period,
                          threshold=threshold, rule=lead_time_rule)
        out["lead_time"] = lead.to_json()
    return out
