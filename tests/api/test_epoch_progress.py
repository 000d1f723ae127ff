"""Per-epoch progress: train loss and the monitored validation metric, only when asked for."""

from __future__ import annotations

import io
from pathlib import Path

from rich.console import Console

from fixtures.tiny_model import TINY_MODEL
from roadscene2vec.train import fit, load_train_config
from roadscene2vec.train.progress import EpochProgress, epoch_progress, progress_callbacks


def test_progress_shows_loss_and_monitored_metric(tiny_store, tmp_path):
    config = load_train_config(Path(__file__).parents[2] / "configs" / "train-risk.yaml", TINY_MODEL).config
    buffer = io.StringIO()
    console = Console(file=buffer, width=200, force_terminal=False)
    assert progress_callbacks() == []
    with epoch_progress(console):
        (callback,) = progress_callbacks()
        assert isinstance(callback, EpochProgress)
        fit(config, tiny_store, output_dir=tmp_path / "run", write_report_files=False)
    assert progress_callbacks() == []
    text = buffer.getvalue()
    assert "2/2" in text and "train_loss" in text and "val_loss" in text and "best" in text
