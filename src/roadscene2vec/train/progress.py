"""Per-epoch training progress: a Rich bar with the train loss and the monitored validation metric.

``fit`` adds :class:`EpochProgress` to its trainer while an :func:`epoch_progress` block is
active (the CLI's ``rs2v train`` and experiment runs open one), so library callers get no
output unless they ask for it::

    with epoch_progress():
        fit(config, store, output_dir="runs/risk")
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from typing import Any

import lightning as L

_CONSOLE: ContextVar[Any] = ContextVar("rs2v_epoch_progress", default=None)


@contextmanager
def epoch_progress(console: Any = None) -> Iterator[None]:
    """Show per-epoch progress for every ``fit`` inside the block (on ``console``, default stderr)."""
    from rich.console import Console

    token = _CONSOLE.set(console or Console(stderr=True))
    try:
        yield
    finally:
        _CONSOLE.reset(token)


def progress_callbacks() -> list[L.Callback]:
    """``[EpochProgress]`` inside an :func:`epoch_progress` block, else ``[]``."""
    console = _CONSOLE.get()
    return [] if console is None else [EpochProgress(console)]


def _fmt(value: float | None) -> str:
    return "n/a" if value is None or math.isnan(value) else f"{value:.4f}"


class EpochProgress(L.Callback):
    """A Rich progress bar advanced once per epoch.

    Shows ``train_loss`` (mean over the epoch's targets) and the model-selection metric of the
    run's ``SelectionCallback`` (``val_loss`` or ``val_auc``) with the best value so far.

    Args:
        console: Rich console to draw on.
    """

    def __init__(self, console: Any) -> None:
        self.console = console
        self.progress: Any = None
        self.task: Any = None
        self.rows: list[str] = []

    @staticmethod
    def _selection(trainer: L.Trainer) -> Any:
        # Lightning's callback connector assigns Trainer.callbacks, so the class declares no such attribute.
        callbacks = trainer.callbacks  # type: ignore[attr-defined]
        return next((c for c in callbacks if hasattr(c, "monitor") and hasattr(c, "best_score")), None)

    def on_train_start(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        selection = self._selection(trainer)
        offset = getattr(selection, "epoch_offset", 0)
        self.progress = Progress(TextColumn("epoch"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                                 TextColumn("{task.fields[metrics]}"), console=self.console, transient=False)
        self.progress.start()
        total = None if trainer.max_epochs is None else offset + trainer.max_epochs  # None: no epoch limit
        self.task = self.progress.add_task("fit", total=total, completed=offset, metrics="")

    def on_train_epoch_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if self.progress is None:
            return
        text = f"train_loss {_fmt(getattr(pl_module, 'epoch_train_loss', math.nan))}"
        selection = self._selection(trainer)
        if selection is not None and selection.history:
            last = selection.history[-1]
            score = last.get("val_score")
            best = selection.best_score
            text += (f"  {selection.monitor} {_fmt(score)}  best {_fmt(best)} "
                     f"(epoch {selection.best_epoch})")
        self.rows.append(text)
        self.progress.update(self.task, advance=1, metrics=text)

    def on_train_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        self._stop()

    def on_exception(self, trainer: L.Trainer, pl_module: L.LightningModule, exception: BaseException) -> None:
        self._stop()

    def _stop(self) -> None:
        if self.progress is not None:
            self.progress.stop()
            self.progress = None
