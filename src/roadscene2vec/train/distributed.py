"""Multi-process training (``training.strategy: ddp``): launcher, per-rank samplers, gathered metrics.

How a DDP fit runs:

* :func:`launch_fit` (called by ``fit``) starts ``devices`` worker processes of this machine
  (``python -m roadscene2vec.train.ddp_worker SPEC``) with the usual ``MASTER_ADDR`` /
  ``MASTER_PORT`` / ``RANK`` / ``LOCAL_RANK`` / ``WORLD_SIZE`` variables; Lightning's DDP strategy
  (gloo on CPU, NCCL on GPUs) joins them. Under ``torchrun`` or ``srun`` (multi-node,
  docs/cluster.md) the processes already exist and ``fit`` runs in each of them directly.
* Every rank loads the same store and computes the same split (or gets it from the spec).
* Training batches are the single-process batches split over the ranks: the same seeded
  permutation, cut into ``data.batch_size`` global batches, rank ``r`` taking items ``r::world``
  (:class:`GlobalBatchSampler`). The loss of a rank is scaled by the global class-weight sum, so
  the averaged DDP gradient is the gradient of the single-process batch loss. With dropout 0 the
  DDP run therefore matches the single-process run up to floating-point summation order.
* Validation clips are sharded over the ranks and the predictions gathered to every rank
  (:meth:`DistributedClipTaskModule.on_validation_epoch_end`), so each rank scores the whole
  validation set, and model selection and early stopping decide the same on every rank.
* Only rank 0 writes files (config, split, checkpoints, report); it writes the result for the
  launcher as JSON (NaN metrics become ``null`` there).

A DDP fit starts processes of its own, so it is refused inside a worker of a pool (``rs2v
experiment --workers N`` or a Dask worker): those parallelise across runs, one process per run.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from typing import Any, cast

import numpy as np
import torch
import torch.nn.functional as F
from torch.utils.data import DataLoader, Dataset, Sampler

from roadscene2vec.errors import ConfigError, RoadScene2VecError
from roadscene2vec.train.module import ClipTaskModule, logged_metrics
from roadscene2vec.train.predictions import Predictions, score_predictions
from roadscene2vec.train.result import FitResult, pool_predictions
from roadscene2vec.train.step import EvalOutput, logits_and_targets
from roadscene2vec.train.step import forward as model_forward
from roadscene2vec.types.task import Task

SPEC_FORMAT = "roadscene2vec-ddp-spec"
_LAUNCH_VARS = ("LOCAL_RANK", "TORCHELASTIC_RUN_ID")


class TrainingProcessError(RoadScene2VecError, RuntimeError):
    """A DDP worker process failed; the message holds the tail of its log."""


def launched_externally() -> bool:
    """Whether this process is one rank of an already started job (ours, torchrun, srun)."""
    if any(name in os.environ for name in _LAUNCH_VARS):
        return True
    ntasks = os.environ.get("SLURM_NTASKS")
    return bool(ntasks and ntasks.isdigit() and int(ntasks) > 1 and "SLURM_PROCID" in os.environ)


def env_rank_and_world() -> tuple[int, int]:
    """``(global rank, world size)`` from the launcher's variables (before the group exists)."""
    rank = os.environ.get("RANK", os.environ.get("SLURM_PROCID", "0"))
    world = os.environ.get("WORLD_SIZE", os.environ.get("SLURM_NTASKS", "1"))
    return (int(rank) if rank.isdigit() else 0), (int(world) if world.isdigit() else 1)


def rank_and_world() -> tuple[int, int]:
    """``(global rank, world size)`` of this process (``(0, 1)`` outside a process group)."""
    if torch.distributed.is_available() and torch.distributed.is_initialized():
        return torch.distributed.get_rank(), torch.distributed.get_world_size()
    return 0, 1


# --------------------------------------------------------------------------- samplers


class GlobalBatchSampler(Sampler[list[int]]):
    """This rank's part of the single-process training batches.

    The global batches come from the very loader the single-process fit uses
    (``DataLoader(shuffle=True, generator=torch.Generator().manual_seed(seed))`` over positions),
    so every epoch draws the same order as one process does, whatever torch's sampler internals
    (the loader also draws its worker base seed from the generator). Rank ``r`` takes positions
    ``r::world`` of each batch. A last batch with fewer than ``world`` items is merged into the
    one before it (every rank must take the same number of steps).

    Args:
        n: Items in the training set.
        batch_size: Global batch size (``data.batch_size``).
        seed: Shuffle seed.
        rank: This process's rank.
        world: Number of processes.
    """

    def __init__(self, n: int, *, batch_size: int, seed: int, rank: int, world: int) -> None:
        if n < world:
            raise ConfigError(f"training.devices: {world} processes need at least {world} training clips, found {n}")
        self.n, self.batch_size, self.rank, self.world = n, batch_size, rank, world
        # A range is a map-style dataset of positions (``__len__`` and ``__getitem__``).
        positions = cast("Dataset[int]", range(n))
        self._positions: DataLoader[int] = DataLoader(positions, batch_size=batch_size, shuffle=True,
                                                      generator=torch.Generator().manual_seed(int(seed)),
                                                      collate_fn=list)

    def _merge_short_tail(self, batches: list[list[int]]) -> list[list[int]]:
        if len(batches) > 1 and len(batches[-1]) < self.world:
            tail = batches.pop()  # popped first: ``batches[-2] = batches[-2] + batches.pop()`` hits the wrong batch
            batches[-1] = batches[-1] + tail
        return batches

    def __iter__(self) -> Iterator[list[int]]:
        for batch in self._merge_short_tail([[int(i) for i in b] for b in self._positions]):
            yield batch[self.rank::self.world]

    def __len__(self) -> int:
        sizes = [min(self.batch_size, self.n - i) for i in range(0, self.n, self.batch_size)]
        return len(sizes) - (len(sizes) > 1 and sizes[-1] < self.world)


def shard(indices: np.ndarray, rank: int, world: int) -> np.ndarray:
    """This rank's share ``indices[rank::world]`` (uneven shares; nothing is repeated)."""
    return np.asarray(indices)[rank::world]


def train_loader(data, indices: np.ndarray, *, batch_size: int, seed: int, rank: int, world: int) -> DataLoader:
    """The rank's training loader over ``data``'s clips at ``indices``."""
    sampler = GlobalBatchSampler(len(indices), batch_size=batch_size, seed=seed, rank=rank, world=world)
    return DataLoader(data.subset(indices), batch_sampler=sampler, collate_fn=data.collate, num_workers=0)


def val_loader(data, indices: np.ndarray, *, batch_size: int, rank: int, world: int) -> DataLoader:
    """The rank's validation loader: its shard of ``indices`` in order (may be empty)."""
    return DataLoader(data.subset(shard(indices, rank, world)), batch_size=max(1, batch_size // world),
                      shuffle=False, collate_fn=data.collate, num_workers=0)


# --------------------------------------------------------------------------- gathering


def _gather_1d(tensor: torch.Tensor) -> list[torch.Tensor]:
    """All ranks' 1-D tensors (of any lengths), in rank order, on this rank."""
    dist = torch.distributed
    _, world = rank_and_world()
    device = tensor.device
    size = torch.tensor([tensor.numel()], dtype=torch.int64, device=device)
    sizes = [torch.zeros_like(size) for _ in range(world)]
    dist.all_gather(sizes, size)
    longest = max(int(s.item()) for s in sizes)
    padded = torch.zeros(longest, dtype=tensor.dtype, device=device)
    padded[: tensor.numel()] = tensor
    parts = [torch.zeros_like(padded) for _ in range(world)]
    dist.all_gather(parts, padded)
    return [p[: int(s.item())].cpu() for p, s in zip(parts, sizes, strict=True)]


def gather_predictions(outputs: list[EvalOutput], clip_ids: list[str], task: str, device: torch.device) -> Predictions:
    """Join every rank's evaluation outputs into one :class:`Predictions` on every rank.

    Clip ids travel as positions in ``clip_ids`` (the whole dataset's ids, the same on every
    rank); the loss is the exact weighted mean over all ranks' targets.
    """
    index = {c: i for i, c in enumerate(clip_ids)}

    def cat(name: str, dtype: torch.dtype) -> torch.Tensor:
        values = [getattr(o, name) for o in outputs]
        return torch.cat(values).to(dtype) if values else torch.zeros(0, dtype=dtype)

    local = Predictions.concat(outputs, task) if outputs else None
    fields = {
        "prob": cat("prob", torch.float64),
        "target": cat("target", torch.int64),
        "frame_clip": torch.from_numpy(local.frame_clip).to(torch.int64) if local else torch.zeros(0, dtype=torch.int64),
        "frame_index": cat("frame_index", torch.int64),
        "collision_frame": cat("collision_frame", torch.int64),
        "clips": torch.tensor([index[c] for o in outputs for c in o.clip_ids], dtype=torch.int64),
    }
    has_weights = torch.tensor([1 if outputs and all(o.temporal_weights is not None for o in outputs) else 0],
                               device=device)
    torch.distributed.all_reduce(has_weights, op=torch.distributed.ReduceOp.MIN)
    if int(has_weights.item()):
        fields["temporal_weights"] = cat("temporal_weights", torch.float64)
    sums = torch.tensor([sum(o.loss_sum for o in outputs), sum(o.weight_sum for o in outputs)],
                        dtype=torch.float64, device=device)
    torch.distributed.all_reduce(sums)
    gathered = {name: _gather_1d(value.to(device)) for name, value in fields.items()}
    parts = []
    for r in range(len(gathered["prob"])):
        clips = gathered["clips"][r].tolist()
        if not clips:
            continue
        tw = gathered.get("temporal_weights")
        parts.append(Predictions(
            task=task, per_frame=outputs[0].per_frame if outputs else task != Task.SEQUENCE_CLASSIFICATION,
            clip_ids=[clip_ids[i] for i in clips], prob=gathered["prob"][r].numpy(),
            target=gathered["target"][r].numpy(), frame_clip=gathered["frame_clip"][r].numpy(),
            frame_index=gathered["frame_index"][r].numpy(), collision_frame=gathered["collision_frame"][r].numpy(),
            loss=float("nan"), temporal_weights=None if tw is None else tw[r].numpy(),
        ))
    pooled = pool_predictions(parts)
    loss = float(sums[0] / sums[1]) if float(sums[1]) > 0 else float("nan")
    return replace(pooled, loss=loss)


class DistributedClipTaskModule(ClipTaskModule):
    """:class:`ClipTaskModule` for DDP: global-batch loss scaling and validation over all ranks.

    Args:
        clip_ids: Every clip id of the loaded data (positions identify clips across ranks).
        **kwargs: As :class:`ClipTaskModule`.
    """

    def __init__(self, model, *, clip_ids: list[str], **kwargs: Any) -> None:
        super().__init__(model, **kwargs)
        self.all_clip_ids = list(clip_ids)

    def training_step(self, batch, batch_idx: int) -> torch.Tensor:
        output = model_forward(self.model, batch)
        logits, target = logits_and_targets(output, batch, self.task)
        nll = F.cross_entropy(logits, target, reduction="none")
        weight = self.class_weights[target] if self.class_weights is not None else torch.ones_like(nll)
        local = (nll * weight).sum()
        totals = torch.stack([local.detach(), weight.sum().detach(),
                              torch.tensor(float(target.numel()), device=nll.device)]).double()
        torch.distributed.all_reduce(totals)
        _, world = rank_and_world()
        # The averaged gradient of these losses is the gradient of the global weighted mean.
        loss = local * (world / totals[1].to(local.dtype))
        batch_mean, n = float(totals[0] / totals[1]), int(totals[2].item())
        self._train_sum += batch_mean * n
        self._train_n += n
        self.log("train_loss", batch_mean, on_step=False, on_epoch=True, batch_size=n, rank_zero_only=True)
        return loss

    def on_validation_epoch_end(self) -> None:
        pred = gather_predictions(self._outputs, self.all_clip_ids, self.task, self.device)
        self._outputs = []
        metrics = score_predictions(pred, threshold=self.threshold, frame_period_s=self.frame_period_s,
                                    lead_time_rule=self.lead_time_rule)
        self.last_val_metrics, self.last_val_predictions = metrics, pred
        # Every rank holds the same gathered metrics: no further reduction is needed.
        self.log_dict(logged_metrics(metrics), on_step=False, on_epoch=True, rank_zero_only=True,
                      batch_size=len(pred.target))


# --------------------------------------------------------------------------- launcher


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def predictions_to_json(pred: Predictions | None) -> dict | None:
    """A JSON-compatible form of :class:`Predictions` (for the launcher's result file)."""
    if pred is None:
        return None
    out = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in pred.__dict__.items()}
    return out


def predictions_from_json(tree: dict | None) -> Predictions | None:
    """Inverse of :func:`predictions_to_json`."""
    if tree is None:
        return None
    arrays = {"prob": np.float64, "target": np.int64, "frame_clip": np.int64, "frame_index": np.int64,
              "collision_frame": np.int64, "temporal_weights": np.float64}
    values: dict[str, Any] = {k: (np.asarray(v, dtype=arrays[k]) if k in arrays and v is not None else v) for k, v in tree.items()}
    return Predictions(**values)


def check_split(split, world: int) -> None:
    """Every rank needs a training clip and a validation clip (validation gathers over all ranks).

    Raises:
        ConfigError: Fewer training or validation clips than processes.
    """
    for part in ("train", "val"):
        n = len(getattr(split, part))
        if n < world:
            raise ConfigError(f"training.devices: {world} DDP processes need at least {world} {part} clips, "
                              f"found {n}; use fewer devices or more data")


def _check_can_launch(placement) -> None:
    """Refuse to start DDP processes where they cannot or should not be started."""
    if placement.num_nodes > 1:
        raise ConfigError(f"training.num_nodes: {placement.num_nodes} nodes need a launcher that starts one process "
                          "per device on every node (torchrun or srun, docs/cluster.md), found a plain call")
    # A multiprocessing child (ProcessPoolExecutor workers are not daemons since Python 3.9) or a
    # worker thread (Dask). Our own ranks are started with subprocess, so they have no parent here.
    in_pool = multiprocessing.parent_process() is not None or threading.current_thread() is not threading.main_thread()
    if in_pool:
        raise ConfigError("training.strategy: expected 'auto' inside a worker of a pool (rs2v experiment --workers, "
                          "Dask), found 'ddp'; experiments parallelise across runs, one process per run: drop "
                          "strategy/devices from the grid, or train the run alone with `rs2v train`")


def _store_root(store: Any, data) -> Path:
    """The scene-graph store folder every rank reloads (ranks share no memory with the caller)."""
    from roadscene2vec.train import checkpoint as ckpt

    if data is not None:
        root = data.store.get("root")
        if ckpt.data_kind(data.feature_spec) != ckpt.GRAPH_KIND or not root:
            raise ConfigError(f"training.strategy: 'ddp' trains on scene-graph stores, found "
                              f"{ckpt.data_kind(data.feature_spec)} data; use strategy 'auto' for it")
        return Path(root)
    if store is None:
        raise ConfigError("data.store: a DDP fit needs a store folder, found none")
    return Path(store) if isinstance(store, str | os.PathLike) else Path(store.root)  # a SceneGraphStore


def launch_fit(config, store: Any, placement, *, output_dir: Path, data, split, resume: bool, run_name: str,
               write_report_files: bool):
    """Run one DDP fit on ``placement.devices`` local processes and return rank 0's ``FitResult``.

    Raises:
        ConfigError: Multi-node without a launcher, inside a pool worker, or not a store.
        TrainingProcessError: A worker failed (its log's tail is in the message).
        KeyboardInterrupt: Interrupted; the workers are stopped.
    """
    from roadscene2vec.train.split import Split
    from roadscene2vec.util.atomic import write_json

    _check_can_launch(placement)
    root = _store_root(store, data)
    split_ids = None
    if split is not None:
        if data is None:
            from roadscene2vec.train.data import load_clip_data

            data = load_clip_data(root, config)
        split_ids = split.to_json(data.clip_ids)
    work = output_dir / ".ddp"
    work.mkdir(parents=True, exist_ok=True)
    result_path = work / "result.json"
    result_path.unlink(missing_ok=True)
    spec_path = work / "spec.json"
    write_json(spec_path, {"format": SPEC_FORMAT, "config": config.to_dict(), "store": str(root),
                           "output_dir": str(output_dir), "resume": resume, "run_name": run_name,
                           "write_report_files": write_report_files, "split": split_ids, "result": str(result_path)})
    failed = _run_workers(spec_path, work, placement.world_size)
    if failed is not None:
        rank, code = failed
        log = work / f"rank-{rank}.log"
        tail = log.read_text(encoding="utf-8", errors="replace")[-3000:]
        raise TrainingProcessError(f"DDP worker rank {rank} exited with code {code}; its log ({log}) ends with:\n{tail}")
    tree = json.loads(result_path.read_text(encoding="utf-8"))
    split = Split(*(np.asarray(tree["split"][k], dtype=np.int64) for k in ("train", "val", "test")))
    val_predictions = predictions_from_json(tree["val_predictions"])
    if val_predictions is None:  # rank 0 always writes them (every rank has a validation clip)
        raise TrainingProcessError(f"{result_path}: the DDP result holds no validation predictions")
    return FitResult(
        output_dir=output_dir, best_checkpoint=output_dir / "best", last_checkpoint=output_dir / "last",
        monitor=tree["monitor"], best_epoch=tree["best_epoch"],
        best_score=float("nan") if tree["best_score"] is None else tree["best_score"],
        epochs_run=tree["epochs_run"], stopped_early=tree["stopped_early"], history=tree["history"],
        val_metrics=tree["val_metrics"], test_metrics=tree["test_metrics"],
        val_predictions=val_predictions,
        test_predictions=predictions_from_json(tree["test_predictions"]), split=split,
        class_weights=tree["class_weights"], notes=[*tree["notes"], f"trained by {placement.world_size} DDP processes "
                                                    f"({placement.accelerator}, {placement.process_group_backend})"],
        round_seconds=tree.get("round_seconds", []),
    )


def _run_workers(spec_path: Path, work: Path, world: int) -> tuple[int, int] | None:
    """Start ``world`` ranks on this machine and wait; ``(rank, exit code)`` of the first failure."""
    port = _free_port()
    procs, logs = [], []
    try:
        for rank in range(world):
            env = {**os.environ, "MASTER_ADDR": "127.0.0.1", "MASTER_PORT": str(port), "WORLD_SIZE": str(world),
                   "RANK": str(rank), "LOCAL_RANK": str(rank), "NODE_RANK": "0", "PYTHONUNBUFFERED": "1"}
            log = open(work / f"rank-{rank}.log", "w", encoding="utf-8")  # noqa: SIM115 (closed below)
            logs.append(log)
            procs.append(subprocess.Popen([sys.executable, "-m", "roadscene2vec.train.ddp_worker", str(spec_path)],
                                          env=env, stdout=log, stderr=subprocess.STDOUT))
        return _wait_all(procs)
    except BaseException:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        raise
    finally:
        for log in logs:
            log.close()


def _wait_all(procs: list[subprocess.Popen]) -> tuple[int, int] | None:
    """Wait for every worker; on the first failure stop the others (they would wait forever)."""
    while True:
        codes = [p.poll() for p in procs]
        for rank, code in enumerate(codes):
            if code not in (None, 0):
                for other in procs:
                    if other.poll() is None:
                        other.kill()
                        other.wait()
                return rank, code
        if all(code == 0 for code in codes):
            return None
        time.sleep(0.2)


def result_to_json(result) -> dict[str, Any]:
    """Rank 0's ``FitResult`` as JSON for the launcher (NaN -> ``null``)."""
    from roadscene2vec.train.report import json_safe

    return json_safe({
        "monitor": result.monitor, "best_epoch": result.best_epoch, "best_score": result.best_score,
        "epochs_run": result.epochs_run, "stopped_early": result.stopped_early, "history": result.history,
        "val_metrics": result.val_metrics, "test_metrics": result.test_metrics,
        "val_predictions": predictions_to_json(result.val_predictions),
        "test_predictions": predictions_to_json(result.test_predictions),
        "split": {k: [int(i) for i in getattr(result.split, k)] for k in ("train", "val", "test")},
        "class_weights": result.class_weights, "notes": result.notes, "round_seconds": result.round_seconds,
    })
