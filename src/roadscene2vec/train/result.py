"""What a fit returns (:class:`FitResult`) and pooling predictions of several fits.

Its own module so that ``fit`` and the DDP launcher (``distributed``), which both build results,
import it without importing each other.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from roadscene2vec.train.predictions import Predictions
from roadscene2vec.train.split import Split


@dataclass
class FitResult:
    """What :func:`fit` produced (paths, selection, metrics, predictions)."""

    output_dir: Path
    best_checkpoint: Path
    last_checkpoint: Path
    monitor: str
    best_epoch: int
    best_score: float
    epochs_run: int
    stopped_early: bool
    history: list[dict[str, Any]]
    val_metrics: dict[str, Any]
    test_metrics: dict[str, Any] | None
    val_predictions: Predictions
    test_predictions: Predictions | None
    split: Split
    class_weights: list[float]
    notes: list[str] = field(default_factory=list)
    round_seconds: list[float] = field(default_factory=list)  # wall time per validation round (rank 0)


def pool_predictions(parts: list[Predictions]) -> Predictions:
    """Join the test predictions of several folds (each clip appears once)."""
    offsets = np.cumsum([0] + [len(p.clip_ids) for p in parts])[:-1]
    weights = [p.temporal_weights for p in parts if p.temporal_weights is not None]
    n = [len(p.target) for p in parts]
    return Predictions(
        task=parts[0].task, per_frame=parts[0].per_frame, clip_ids=[c for p in parts for c in p.clip_ids],
        prob=np.concatenate([p.prob for p in parts]), target=np.concatenate([p.target for p in parts]),
        frame_clip=np.concatenate([p.frame_clip + o for p, o in zip(parts, offsets, strict=True)]),
        frame_index=np.concatenate([p.frame_index for p in parts]),
        collision_frame=np.concatenate([p.collision_frame for p in parts]),
        loss=float(np.average([p.loss for p in parts], weights=n)),
        temporal_weights=np.concatenate(weights) if len(weights) == len(parts) else None,
    )
