"""``fit``: train one model with model selection on the validation split; ``cross_validate``.

Output folder of :func:`fit`::

    config.yaml     resolved config          split.json   clip ids per part
    best/           best checkpoint (selected on validation; test metrics added at the end)
    last/           last checkpoint + optimizer + loop state (``resume=True`` continues from it)
    logs/           csv/, tensorboard/ (and wandb/ when configured)
    report/         metrics.json, roc.png, pr.png, confusion.png, predictions.csv, report.md

The test split is scored once, at the end, with the best model (the original selected and saved
the model on the test split).

Placement: ``training.accelerator/devices/precision`` (``train.devices``). With ``training.strategy:
ddp`` the fit runs in one process per device (``train.distributed``): started here on one machine,
or already started by ``torchrun``/``srun`` (docs/cluster.md); only rank 0 writes files and
returns a result, the other ranks return ``None``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch

from roadscene2vec.errors import ConfigError
from roadscene2vec.train import checkpoint as ckpt
from roadscene2vec.train.config import TrainConfig, config_to_yaml
from roadscene2vec.train.data import ClipData, load_clip_data
from roadscene2vec.train.devices import Placement, resolve_placement
from roadscene2vec.train.logging import build_loggers, finish_loggers
from roadscene2vec.train.module import ClipTaskModule, SelectionCallback
from roadscene2vec.train.predictions import Predictions, collect_predictions, score_predictions
from roadscene2vec.train.report import write_report
from roadscene2vec.train.result import FitResult, pool_predictions
from roadscene2vec.train.runtime import build_configured_model, model_kwargs, run_settings
from roadscene2vec.train.split import (
    Split,
    class_weights,
    downsample_majority,
    kfold_splits,
    stratified_split,
)
from roadscene2vec.util.atomic import write_json, write_text


def make_split(config: TrainConfig, data: ClipData) -> Split:
    """The configured stratified train/validation/test split of ``data``."""
    try:
        return stratified_split(data.clip_labels, val_fraction=config.data.val_fraction,
                                test_fraction=config.data.test_fraction, seed=config.seed)
    except ValueError as exc:
        raise ConfigError(f"data: {exc} ({len(data)} clips)") from None


def _weights(config: TrainConfig, data: ClipData, train_idx: np.ndarray) -> torch.Tensor | None:
    choice = config.data.class_weights
    if choice == "none":
        return None
    if choice == "balanced":
        return torch.from_numpy(class_weights(data.labels_for_weights(train_idx, config.per_frame)))
    return torch.tensor(list(choice), dtype=torch.float32)


def _resume_state(config: TrainConfig, last: Path, notes: list[str]) -> dict[str, Any]:
    """Loop state of ``last/`` if its config matches (epochs and logging may change)."""
    if not (last / ckpt.STATE_FILE).is_file():
        return {}
    saved = ckpt.read_meta(last).training
    mine = config.to_dict()
    for tree in (saved, mine):
        tree.get("training", {}).pop("epochs", None)
        tree.pop("logging", None)
    if saved != mine:
        raise ConfigError(f"{last}: cannot resume, the config differs from the saved run's; use another --out or the same config")
    state = ckpt.load_training_state(last)
    notes.append(f"resumed after epoch {state.get('epoch', 0)} from {last}")
    return state


def _trainer(config: TrainConfig, placement: Placement, loggers: list, callback: SelectionCallback,
             max_epochs: int, out: Path):
    import lightning as L

    from roadscene2vec.train.progress import progress_callbacks

    strategy: Any = "auto"
    if placement.ddp:
        from lightning.pytorch.strategies import DDPStrategy

        # find_unused_parameters: some heads leave parameters without gradient (e.g. pooling scores).
        strategy = DDPStrategy(process_group_backend=placement.process_group_backend, find_unused_parameters=True)
    return L.Trainer(
        accelerator=placement.accelerator, devices=placement.devices, num_nodes=placement.num_nodes,
        strategy=strategy, precision=placement.precision, use_distributed_sampler=False,
        max_epochs=max_epochs, logger=loggers or False, callbacks=[callback, *progress_callbacks()],
        enable_checkpointing=False, enable_progress_bar=config.logging.progress_bar, enable_model_summary=False,
        num_sanity_val_steps=0, check_val_every_n_epoch=config.training.eval_every, log_every_n_steps=1,
        gradient_clip_val=config.training.grad_clip_norm, default_root_dir=str(out),
    )


def _fit_interruptible(trainer, module, train_loader, val_loader) -> None:
    """``trainer.fit``, with Ctrl+C surfacing as ``KeyboardInterrupt`` (the last epoch is saved).

    Lightning answers Ctrl+C with a graceful shutdown, then ``sys.exit(1)`` with SIGINT left
    ignored; a library must neither exit its caller's process nor disable its Ctrl+C.
    """
    import signal
    import threading

    handler = signal.getsignal(signal.SIGINT)
    try:
        trainer.fit(module, train_loader, val_loader)
    except SystemExit as exc:
        if not trainer.interrupted:
            raise
        raise KeyboardInterrupt("training interrupted") from exc
    finally:
        # Only the main thread may set handlers (fit also runs in worker threads, e.g. on Dask).
        if handler is not None and threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGINT, handler)


def fit(config: TrainConfig, store: Any = None, *, output_dir: str | Path, data: ClipData | None = None,
        split: Split | None = None, resume: bool = False, run_name: str = "train",
        write_report_files: bool = True) -> FitResult | None:
    """Train, select on validation, test the best model once, write checkpoints and a report.

    Args:
        config: Resolved training config.
        store: ``SceneGraphStore`` or folder (ignored when ``data`` is given).
        output_dir: Run folder (see the module docstring).
        data: Pre-loaded clips (cross-validation loads once).
        split: Use this split instead of the configured stratified one.
        resume: Continue from ``output_dir/last`` when it exists.
        run_name: Logger run name.
        write_report_files: Write ``report/``.

    Returns:
        A :class:`FitResult`; ``None`` on DDP ranks other than 0.

    Raises:
        ConfigError: Bad config, unusable data, a device this machine lacks, or a resume with
            another config.
        TrainingProcessError: A DDP worker process failed.
    """
    from roadscene2vec.train import distributed as dist

    out = Path(output_dir)
    placement = resolve_placement(config.training)
    if placement.ddp and not dist.launched_externally():
        return dist.launch_fit(config, store, placement, output_dir=out, data=data, split=split, resume=resume,
                               run_name=run_name, write_report_files=write_report_files)
    if config.training.restarts > 1:  # the config refuses restarts with DDP
        return _fit_restarts(config, store, out=out, data=data, split=split, resume=resume, run_name=run_name,
                             write_report_files=write_report_files)
    rank, world = dist.env_rank_and_world() if placement.ddp else (0, 1)
    lead = rank == 0  # the one process that writes files
    notes: list[str] = []
    with run_settings(config):
        data = data if data is not None else load_clip_data(store, config)
        notes += data.notes
        split = split or make_split(config, data)
        train_idx = downsample_majority(split.train, data.clip_labels, seed=config.seed) if config.data.downsample else split.train
        weights = _weights(config, data, train_idx)
        kwargs = model_kwargs(config, num_node_features=data.num_node_features, num_relations=len(data.relations))
        model = build_configured_model(config, kwargs)
        monitor = config.training.monitor
        if monitor == "val_auc" and len(np.unique(data.labels_for_weights(split.val, config.per_frame))) < 2:
            monitor = "val_loss"
            notes.append("validation split has one class: AUC undefined, selecting on val_loss")
        if placement.ddp:
            dist.check_split(split, world)
        config_yaml = config_to_yaml(config)
        out.mkdir(parents=True, exist_ok=True)
        if lead:
            write_text(out / "config.yaml", config_yaml)
            write_json(out / "split.json", split.to_json(data.clip_ids))
        base_meta = ckpt.CheckpointMeta(
            model_name=config.model.name, model_kwargs=kwargs, task=config.task,
            feature_spec=data.feature_spec.to_json(), relations=list(data.relations),
            extraction=dict(data.store.get("extraction", {})), training=config.to_dict(),
            split={**split.to_json(data.clip_ids), "store": data.store.get("root"),
                   "extraction_sha256": data.store.get("extraction_sha256")},
            extra={"class_weights": None if weights is None else weights.tolist(), "monitor": monitor},
        )
        state = _resume_state(config, out / "last", notes) if resume else {}
        if state:
            ckpt.load_weights_into(model, out / "last")
        module_kwargs: dict[str, Any] = dict(
            task=config.task, learning_rate=config.training.learning_rate,
            weight_decay=config.training.weight_decay, class_weights=weights, threshold=config.training.threshold,
            frame_period_s=data.frame_period_s, lead_time_rule=config.training.lead_time_rule,
            resume_from=out / "last" if state else None,
        )
        module = (dist.DistributedClipTaskModule(model, clip_ids=data.clip_ids, **module_kwargs) if placement.ddp
                  else ClipTaskModule(model, **module_kwargs))

        def save_best(epoch: int, metrics: dict) -> None:
            if not lead:
                return
            meta = replace(base_meta, epoch=epoch, metrics={"validation": metrics})
            ckpt.save_checkpoint(out / "best", model, meta, config_yaml=config_yaml)

        def save_last(epoch: int, metrics: dict, loop: dict) -> None:
            if not lead:
                return
            meta = replace(base_meta, epoch=epoch, metrics={"validation": metrics})
            optimizer = trainer.optimizers[0] if trainer.optimizers else None
            ckpt.save_checkpoint(out / "last", model, meta, optimizer=optimizer, state=loop, config_yaml=config_yaml)

        callback = SelectionCallback(monitor=monitor, patience=config.training.patience,
                                     min_delta=config.training.min_delta, save_best=save_best,
                                     save_last=save_last, state=state)
        start = int(state.get("epoch", 0))
        remaining = 0 if state.get("stopped_early") else config.training.epochs - start
        loggers, log_notes = (build_loggers(config.logging, out / "logs", run_name=run_name,
                                            version=f"resume-{start}" if start else "", hyperparams=config.to_dict())
                              if lead else ([], []))
        notes += log_notes
        trainer = _trainer(config, placement, loggers, callback, remaining, out)
        if remaining > 0:
            import lightning as L

            L.seed_everything(config.seed + start, workers=True, verbose=False)
            train_loader, val_loader = _loaders(config, data, train_idx, split.val, start, rank, world, placement)
            _fit_interruptible(trainer, module, train_loader, val_loader)
        finish_loggers(loggers)
        if not lead:
            return None
        model.cpu()  # scoring and saving below run on the CPU whatever trained (Lightning may leave it on the GPU)
        if not (out / "best" / ckpt.META_FILE).is_file():
            notes.append("the monitored metric was never defined: the last model is kept as best")
            save_best(start + trainer.current_epoch, module.last_val_metrics or {})
        return _finish(config, data, split, model, weights, out, callback, base_meta, config_yaml,
                       notes, write_report_files)


#: Seed offset between restarts, far from the protocol's per-split seeds (seed + split index), so
#: that no restart of one split repeats another split's first initialisation.
RESTART_SEED_STEP = 100_003


def restart_configs(config: TrainConfig) -> list[TrainConfig]:
    """One single-start config per restart: seeds ``seed + r * RESTART_SEED_STEP``, r = 0 .. restarts-1.

    Restart 0 is the run without restarts (same seed), so ``restarts: 1`` and the first restart agree.
    """
    one = config.training.model_copy(update={"restarts": 1})
    return [config.model_copy(update={"seed": config.seed + r * RESTART_SEED_STEP, "training": one})
            for r in range(config.training.restarts)]


def pick_restart(runs: list[FitResult]) -> int:
    """Index of the run with the best monitored validation score (lowest loss / highest AUC).

    Undefined (NaN) scores rank last; ties keep the earliest restart. Only validation figures are
    read: the restarts are trained without their test part.
    """
    def key(r: int) -> float:
        score = runs[r].best_score
        if not np.isfinite(score):
            return math.inf
        return score if runs[r].monitor == "val_loss" else -score

    return min(range(len(runs)), key=lambda r: (key(r), r))


def _fit_restarts(config: TrainConfig, store: Any, *, out: Path, data: ClipData | None, split: Split | None,
                  resume: bool, run_name: str, write_report_files: bool) -> FitResult:
    """``training.restarts`` fits on one split, the best on validation kept and tested once.

    Every restart trains in ``out/restarts/restart-<r>/`` on the training part, selecting its epoch
    on the validation part, with the test part withheld; the chosen restart's best weights are
    then scored on the test part and saved to ``out/best`` with the full config and split.
    """
    with run_settings(config):
        data = data if data is not None else load_clip_data(store, config)
        split = split or make_split(config, data)
    withheld = Split(train=split.train, val=split.val, test=split.test[:0])
    configs = restart_configs(config)
    runs: list[FitResult] = []
    for r, single in enumerate(configs):
        run = fit(single, output_dir=out / "restarts" / f"restart-{r}", data=data, split=withheld, resume=resume,
                  run_name=f"{run_name}-restart-{r}", write_report_files=False)
        assert run is not None  # no DDP with restarts (config check)
        runs.append(run)
    k = pick_restart(runs)
    chosen = runs[k]
    seeds = [c.seed for c in configs]
    scores = [None if not np.isfinite(r.best_score) else float(r.best_score) for r in runs]
    notes = [*chosen.notes, f"restart {k} of {len(runs)} selected on {chosen.monitor} (seed {seeds[k]}; "
             f"{chosen.monitor} per restart: {', '.join('nan' if v is None else f'{v:.4f}' for v in scores)})"]
    meta = ckpt.read_meta(chosen.best_checkpoint)
    weights = torch.tensor(chosen.class_weights, dtype=torch.float32) if chosen.class_weights else None
    with run_settings(config):
        model = build_configured_model(config, meta.model_kwargs)
        ckpt.load_weights_into(model, chosen.best_checkpoint)
        test_metrics, test_pred = (_score(config, data, model, split.test, weights) if len(split.test)
                                   else (None, None))
    sections: dict[str, Any] = {"validation": chosen.val_metrics}
    if test_metrics is not None:
        sections["test"] = test_metrics
    config_yaml = config_to_yaml(config)
    write_text(out / "config.yaml", config_yaml)
    write_json(out / "split.json", split.to_json(data.clip_ids))
    restart_info = {"index": k, "restarts": len(runs), "seeds": seeds, "monitor": chosen.monitor, "scores": scores}
    full_split = {**(meta.split or {}), **split.to_json(data.clip_ids)}
    ckpt.save_checkpoint(out / "best", model, replace(meta, training=config.to_dict(), metrics=sections, split=full_split,
                                                      extra={**meta.extra, "restart": restart_info}),
                         config_yaml=config_yaml)
    if write_report_files:
        write_report(out / "report", sections=sections, predictions=test_pred or chosen.val_predictions,
                     config_yaml=config_yaml, title=f"{config.task} - {config.model.name}", notes=notes,
                     extra={"best_epoch": chosen.best_epoch, "monitor": chosen.monitor, "history": chosen.history,
                            "split": split.sizes(), "restarts": restart_info})
    return replace(chosen, output_dir=out, best_checkpoint=out / "best", test_metrics=test_metrics,
                   test_predictions=test_pred, split=split, notes=notes,
                   round_seconds=[t for r in runs for t in r.round_seconds])


def _loaders(config: TrainConfig, data: ClipData, train_idx: np.ndarray, val_idx: np.ndarray, start: int,
             rank: int, world: int, placement: Placement):
    """Training and validation loaders: the whole batches, or this rank's part of them (DDP)."""
    from roadscene2vec.train import distributed as dist

    batch_size, seed = config.data.batch_size, config.seed + start
    if placement.ddp:
        return (dist.train_loader(data, train_idx, batch_size=batch_size, seed=seed, rank=rank, world=world),
                dist.val_loader(data, val_idx, batch_size=batch_size, rank=rank, world=world))
    return (data.loader(train_idx, batch_size=batch_size, shuffle=True, seed=seed),
            data.loader(val_idx, batch_size=batch_size, shuffle=False))


def _score(config: TrainConfig, data: ClipData, model, idx: np.ndarray, weights) -> tuple[dict, Predictions]:
    loader = data.loader(idx, batch_size=config.data.batch_size, shuffle=False)
    pred = collect_predictions(model, loader, task=config.task, class_weights=weights)
    metrics = score_predictions(pred, threshold=config.training.threshold, frame_period_s=data.frame_period_s,
                                lead_time_rule=config.training.lead_time_rule)
    return metrics, pred


def _finish(config, data, split, model, weights, out, callback, base_meta, config_yaml, notes, write_report_files) -> FitResult:
    """Reload the best weights, score validation and test, update ``best/`` and write the report."""
    best_meta = ckpt.read_meta(out / "best")
    ckpt.load_weights_into(model, out / "best")
    val_metrics, val_pred = _score(config, data, model, split.val, weights)
    test_metrics, test_pred = (None, None)
    sections = {"validation": val_metrics}
    if len(split.test):
        test_metrics, test_pred = _score(config, data, model, split.test, weights)
        sections["test"] = test_metrics
    meta = replace(base_meta, epoch=best_meta.epoch, metrics=sections)
    ckpt.save_checkpoint(out / "best", model, meta, config_yaml=config_yaml)
    if write_report_files:
        write_report(out / "report", sections=sections, predictions=test_pred or val_pred, config_yaml=config_yaml,
                     title=f"{config.task} - {config.model.name}", notes=notes,
                     extra={"best_epoch": best_meta.epoch, "monitor": callback.monitor,
                            "history": callback.history, "split": split.sizes()})
    return FitResult(
        output_dir=out, best_checkpoint=out / "best", last_checkpoint=out / "last", monitor=callback.monitor,
        best_epoch=int(best_meta.epoch or 0), best_score=callback.best_score,
        epochs_run=len(callback.history) and callback.history[-1]["epoch"], stopped_early=callback.stopped_early,
        history=callback.history, val_metrics=val_metrics, test_metrics=test_metrics, val_predictions=val_pred,
        test_predictions=test_pred, split=split, class_weights=[] if weights is None else weights.tolist(), notes=notes,
        round_seconds=list(callback.round_seconds),
    )


@dataclass
class CVResult:
    """Cross-validation: per-fold results, pooled test metrics over all folds, mean and std."""

    output_dir: Path
    folds: list[FitResult]
    pooled: dict[str, Any]
    mean: dict[str, float]
    std: dict[str, float]
    pooled_predictions: Predictions


def cross_validate(config: TrainConfig, store: Any = None, *, output_dir: str | Path, data: ClipData | None = None,
                   write_report_files: bool = True) -> CVResult | None:
    """Stratified k-fold (``training.n_folds``): per fold, train/validate on the rest, test on the fold.

    Writes ``fold-<k>/`` run folders and a pooled ``report/``. Every fold recomputes its class
    weights and selects its model on its own validation part.
    """
    out = Path(output_dir)
    data = data if data is not None else load_clip_data(store, config)
    try:
        splits = kfold_splits(data.clip_labels, n_folds=config.training.n_folds,
                              val_fraction=config.data.val_fraction, seed=config.seed)
    except ValueError as exc:
        raise ConfigError(f"training.n_folds: {exc}") from None
    runs = [fit(config, output_dir=out / f"fold-{k + 1}", data=data, split=s, run_name=f"fold-{k + 1}",
                write_report_files=write_report_files) for k, s in enumerate(splits)]
    folds = [f for f in runs if f is not None]
    if len(folds) < len(runs):  # a DDP rank other than 0 (under torchrun/srun): rank 0 reports
        return None
    tested: list[Predictions] = []
    per_fold: list[dict[str, Any]] = []
    for k, f in enumerate(folds):
        if f.test_predictions is None or f.test_metrics is None:  # a fold is its own test part
            raise RuntimeError(f"cross-validation fold {k + 1}: no test predictions")
        tested.append(f.test_predictions)
        per_fold.append(f.test_metrics)
    pooled_pred = pool_predictions(tested)
    pooled = score_predictions(pooled_pred, threshold=config.training.threshold, frame_period_s=data.frame_period_s,
                               lead_time_rule=config.training.lead_time_rule)
    names = [k for k, v in per_fold[0].items() if isinstance(v, int | float) or v is None]
    names = [k for k in names if k not in ("n", "n_pos", "n_neg", "threshold", "num_clips")]
    stats = {k: np.array([math.nan if m.get(k) is None else m[k] for m in per_fold], dtype=np.float64) for k in names}
    mean = {k: float(np.nanmean(v)) if np.isfinite(v).any() else math.nan for k, v in stats.items()}
    std = {k: float(np.nanstd(v)) if np.isfinite(v).any() else math.nan for k, v in stats.items()}
    if write_report_files:
        write_report(out / "report", sections={"fold mean": mean, "pooled": pooled}, predictions=pooled_pred,
                     config_yaml=config_to_yaml(config), folds=per_fold,
                     title=f"{config.task} - {config.model.name} - {len(folds)}-fold cross-validation",
                     extra={"fold_std": std, "best_epochs": [f.best_epoch for f in folds]})
        write_text(out / "config.yaml", config_to_yaml(config))
        write_json(out / "folds.json", json.loads(json.dumps({"folds": [f.split.to_json(data.clip_ids) for f in folds]})))
    return CVResult(out, folds, pooled, mean, std, pooled_pred)
