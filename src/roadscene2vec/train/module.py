"""Lightning wrapper around the plain step functions, and the model-selection callback.

:class:`ClipTaskModule` runs :func:`~roadscene2vec.train.step.batch_loss` for training and
:func:`~roadscene2vec.train.step.eval_step` for validation, so training with or without
Lightning computes the same thing. :class:`SelectionCallback` keeps the best model by validation
loss or AUC, writes ``best/`` and ``last/`` checkpoints (safetensors, never Lightning's pickled
``.ckpt``) and stops early after ``patience`` validation rounds without improvement.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import lightning as L
import torch
from torch import nn

from roadscene2vec.train.predictions import Predictions, score_predictions
from roadscene2vec.train.step import EvalOutput, batch_loss, eval_step

_LOGGED = ("loss", "roc_auc", "accuracy", "balanced_accuracy", "mcc", "f1", "average_precision")


class ClipTaskModule(L.LightningModule):
    """Train ``model`` on one task with Adam and class-weighted cross-entropy.

    Args:
        model: A spatio-temporal model (``ModelOutput`` with raw logits).
        task: Task name.
        learning_rate: Adam learning rate.
        weight_decay: Adam L2 penalty.
        class_weights: Loss weight per class ``[2]``, or ``None``.
        threshold: Decision threshold for validation metrics.
        frame_period_s: Clip id -> frame period [s] (lead times), or a scalar.
        lead_time_rule: See ``metrics.LeadTime``.
        resume_from: ``last/`` checkpoint folder whose optimizer state is restored.
    """

    #: Loss weight per class ``[2]`` or ``None``: a non-persistent buffer, so it follows the device.
    class_weights: torch.Tensor | None

    def __init__(self, model: nn.Module, *, task: str, learning_rate: float, weight_decay: float,
                 class_weights: torch.Tensor | None = None, threshold: float = 0.5,
                 frame_period_s: float | dict[str, float] = 0.1, lead_time_rule: str = "sustained",
                 resume_from: Path | None = None) -> None:
        super().__init__()
        self.model = model
        self.task = task
        self.learning_rate = learning_rate
        self.weight_decay = weight_decay
        self.register_buffer("class_weights", class_weights, persistent=False)
        self.threshold = threshold
        self.frame_period_s = frame_period_s
        self.lead_time_rule = lead_time_rule
        self.resume_from = resume_from
        self._outputs: list[EvalOutput] = []
        self._train_sum, self._train_n = 0.0, 0
        self.last_val_metrics: dict[str, Any] | None = None
        self.last_val_predictions: Predictions | None = None

    def forward(self, batch):
        """The model's ``ModelOutput`` for a ``ClipBatch``."""
        return self.model(batch.x, batch.edge_index, batch.edge_type, batch.batch, batch.frame_clip, batch.num_clips)

    def on_train_epoch_start(self) -> None:
        self._train_sum, self._train_n = 0.0, 0

    def training_step(self, batch, batch_idx: int) -> torch.Tensor:
        loss, output = batch_loss(self.model, batch, self.task, self.class_weights)
        n = int(output.logits.shape[0])
        self._train_sum += float(loss.detach()) * n
        self._train_n += n
        self.log("train_loss", loss, on_step=False, on_epoch=True, batch_size=n)
        return loss

    @property
    def epoch_train_loss(self) -> float:
        """Mean training loss of the current epoch so far (batch means weighted by targets)."""
        return self._train_sum / self._train_n if self._train_n else math.nan

    def validation_step(self, batch, batch_idx: int) -> None:
        self._outputs.append(eval_step(self.model, batch, task=self.task, class_weights=self.class_weights))

    def on_validation_epoch_start(self) -> None:
        self._outputs = []

    def on_validation_epoch_end(self) -> None:
        if not self._outputs:
            return
        pred = Predictions.concat(self._outputs, self.task)
        metrics = score_predictions(pred, threshold=self.threshold, frame_period_s=self.frame_period_s,
                                    lead_time_rule=self.lead_time_rule)
        self._outputs = []
        self.last_val_metrics, self.last_val_predictions = metrics, pred
        self.log_dict(logged_metrics(metrics), on_step=False, on_epoch=True, batch_size=pred.target.shape[0])

    def configure_optimizers(self) -> torch.optim.Optimizer:
        from roadscene2vec.train.checkpoint import load_training_state

        optimizer = torch.optim.Adam(self.model.parameters(), lr=self.learning_rate, weight_decay=self.weight_decay)
        if self.resume_from is not None:
            load_training_state(self.resume_from, optimizer)
        return optimizer


def logged_metrics(metrics: dict[str, Any]) -> dict[str, float]:
    """The validation metrics sent to the loggers (``val_loss``, ``val_auc``, ...; NaN when undefined)."""
    logged = {f"val_{'auc' if k == 'roc_auc' else k}": _num(metrics.get(k)) for k in _LOGGED}
    lead = metrics.get("lead_time")
    if lead is not None:
        logged["val_mean_lead_time_s"] = _num(lead["mean_lead_time_s"])
        logged["val_alarm_rate"] = _num(lead["alarm_rate"])
    return logged


def _num(value: Any) -> float:
    return math.nan if value is None else float(value)


class SelectionCallback(L.Callback):
    """Model selection on the validation split, best/last checkpoints and early stopping.

    Args:
        monitor: ``"val_loss"`` (lower is better) or ``"val_auc"`` (higher is better).
        patience: Validation rounds without improvement before stopping; ``None`` never stops.
        min_delta: Smallest change that counts as an improvement.
        save_best: ``(epoch, metrics) -> None``, called on every improvement.
        save_last: ``(epoch, metrics, loop_state) -> None``, called after every validation round.
        state: Loop state to continue from (``best_score``, ``best_epoch``, ``bad_rounds``,
            ``epoch``, ``history``), e.g. after a resume.
    """

    def __init__(self, *, monitor: str, patience: int | None, min_delta: float,
                 save_best: Callable[[int, dict], None], save_last: Callable[[int, dict, dict], None],
                 state: dict[str, Any] | None = None) -> None:
        state = state or {}
        self.monitor, self.patience, self.min_delta = monitor, patience, min_delta
        self.save_best, self.save_last = save_best, save_last
        self.best_score: float = state.get("best_score", math.nan)
        self.best_epoch: int = state.get("best_epoch", 0)
        self.bad_rounds: int = state.get("bad_rounds", 0)
        self.epoch_offset: int = state.get("epoch", 0)
        self.history: list[dict[str, Any]] = list(state.get("history", []))
        self.stopped_early = False
        #: Wall seconds from the start of training to each validation round, then between rounds
        #: (this process only; not in ``history``, which is the same on every rerun).
        self.round_seconds: list[float] = []
        self._round_start: float | None = None

    def on_train_start(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        self._round_start = time.perf_counter()

    def score(self, metrics: dict[str, Any]) -> float:
        """The monitored value of a metrics dict (NaN when undefined)."""
        return _num(metrics.get("loss" if self.monitor == "val_loss" else "roc_auc"))

    def improved(self, score: float) -> bool:
        """Whether ``score`` beats the best so far by more than ``min_delta``."""
        if math.isnan(score):
            return False
        if math.isnan(self.best_score):
            return True
        if self.monitor == "val_loss":
            return score < self.best_score - self.min_delta
        return score > self.best_score + self.min_delta

    def loop_state(self, epoch: int) -> dict[str, Any]:
        """JSON-compatible state for ``last/state.json``."""
        return {"epoch": epoch, "best_score": None if math.isnan(self.best_score) else self.best_score,
                "best_epoch": self.best_epoch, "bad_rounds": self.bad_rounds, "monitor": self.monitor,
                "stopped_early": self.stopped_early, "history": self.history}

    def on_validation_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if not isinstance(pl_module, ClipTaskModule):
            raise TypeError(f"SelectionCallback: expected a ClipTaskModule, found {type(pl_module).__name__}")
        metrics = pl_module.last_val_metrics
        if trainer.sanity_checking or metrics is None:
            return
        epoch = self.epoch_offset + trainer.current_epoch + 1
        now = time.perf_counter()
        if self._round_start is not None:
            self.round_seconds.append(now - self._round_start)
        self._round_start = now
        score = self.score(metrics)
        train_loss = pl_module.epoch_train_loss
        row = {"epoch": epoch, "val_score": None if math.isnan(score) else score,
               "train_loss": None if math.isnan(train_loss) else train_loss,
               "val_loss": metrics.get("loss"), "val_auc": metrics.get("roc_auc")}
        self.history.append(row)
        if self.improved(score):
            self.best_score, self.best_epoch, self.bad_rounds = score, epoch, 0
            self.save_best(epoch, metrics)
        else:
            self.bad_rounds += 1
        if self.patience is not None and self.bad_rounds >= self.patience:
            trainer.should_stop = True
            self.stopped_early = True
        self.save_last(epoch, metrics, self.loop_state(epoch))
