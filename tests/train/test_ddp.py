"""Multi-process training (``training.strategy: ddp``) on CPU processes with gloo.

The DDP run must equal the single-process run on a fixed seed (model dropout 0): the same split,
the same selected epoch, and losses and probabilities within ``TOL`` (they differ only by the
order of floating-point sums: measured about 1e-7).
"""

from __future__ import annotations

import threading

import numpy as np
import pytest
import torch
from torch.utils.data import DataLoader

from fixtures.train_synthetic import write_store
from roadscene2vec.errors import ConfigError
from roadscene2vec.train.config import load_train_config
from roadscene2vec.train.devices import resolve_placement
from roadscene2vec.train.distributed import GlobalBatchSampler, _check_can_launch, check_split
from roadscene2vec.train.split import Split

#: Absolute tolerance on losses and probabilities between the DDP and the single-process run.
TOL = 1e-5
FAST = ["training.epochs=4", "model.hidden_dims=[16]", "model.lstm_input_dim=8", "model.lstm_hidden_dim=8",
        "model.dropout=0", "data.batch_size=8", "training.patience=null", "training.accelerator=cpu",
        "logging.tensorboard=false"]
DDP = ["training.strategy=ddp", "training.devices=2"]


@pytest.mark.parametrize(("n", "batch_size", "world"), [(37, 8, 2), (40, 8, 2), (33, 8, 2), (10, 3, 3)])
def test_ranks_split_the_single_process_batches(n, batch_size, world):
    """Over 3 epochs, the ranks' parts of each step join into the single-process loader's batch."""
    single = DataLoader(range(n), batch_size=batch_size, shuffle=True, generator=torch.Generator().manual_seed(5),
                        collate_fn=list)
    samplers = [GlobalBatchSampler(n, batch_size=batch_size, seed=5, rank=r, world=world) for r in range(world)]
    for _ in range(3):
        expected = [[int(i) for i in b] for b in single]
        if len(expected[-1]) < world:  # the short tail joins the batch before it
            tail = expected.pop()
            expected[-1] = expected[-1] + tail
        parts = [list(s) for s in samplers]
        assert all(len(p) == len(expected) == len(s) for p, s in zip(parts, samplers, strict=True))
        for step, batch in enumerate(expected):
            joined = [i for r in range(world) for i in parts[r][step]]
            assert sorted(joined) == sorted(batch)
            assert all(parts[r][step] == batch[r::world] for r in range(world))


def test_every_rank_needs_training_and_validation_clips():
    split = Split(np.arange(10), np.array([10]), np.array([], dtype=np.int64))
    with pytest.raises(ConfigError, match="training.devices: 2 DDP processes need at least 2 val clips, found 1"):
        check_split(split, 2)


def test_ddp_is_refused_inside_pool_workers():
    """rs2v experiment parallelises across runs: a DDP fit does not start processes from a worker."""
    placement = resolve_placement(load_train_config(None, DDP).config.training)
    errors = []

    def run():
        try:
            _check_can_launch(placement)
        except ConfigError as exc:
            errors.append(str(exc))

    thread = threading.Thread(target=run)
    thread.start()
    thread.join()
    assert errors and "training.strategy: expected 'auto' inside a worker" in errors[0]
    _check_can_launch(placement)  # the main thread of a plain process may launch


@pytest.mark.slow
def test_ddp_on_two_cpu_processes_matches_one_process(tmp_path):
    from roadscene2vec.train.fit import fit

    store = write_store(tmp_path / "store", 48, seed=0)
    one = fit(load_train_config(None, FAST).config, store, output_dir=tmp_path / "one")
    two = fit(load_train_config(None, [*FAST, *DDP]).config, store, output_dir=tmp_path / "ddp")
    assert any("2 DDP processes" in note for note in two.notes)
    for part in ("train", "val", "test"):
        np.testing.assert_array_equal(getattr(one.split, part), getattr(two.split, part))
    assert two.best_epoch == one.best_epoch and two.epochs_run == one.epochs_run == 4
    for a, b in zip(one.history, two.history, strict=True):
        assert a["epoch"] == b["epoch"]
        assert abs(a["train_loss"] - b["train_loss"]) < TOL and abs(a["val_loss"] - b["val_loss"]) < TOL
    assert abs(one.val_metrics["loss"] - two.val_metrics["loss"]) < TOL
    np.testing.assert_allclose(two.test_predictions.prob, one.test_predictions.prob, atol=TOL)
    # Rank 0 alone wrote the run: one best/ and last/, no leftovers of a second writer.
    out = tmp_path / "ddp"
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == \
        sorted(p.name for p in (tmp_path / "one").iterdir())
    assert (out / "best" / "checkpoint.json").is_file() and (out / "last" / "state.json").is_file()
    assert not [p for p in out.rglob("*") if ".tmp" in p.name]
