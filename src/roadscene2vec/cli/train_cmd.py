"""``rs2v train``, ``rs2v evaluate`` and ``rs2v predict``: thin wrappers over ``roadscene2vec.train``.

    rs2v train -i STORE -c configs/train-risk.yaml -o runs/risk training.epochs=5
    rs2v evaluate --checkpoint runs/risk -i OTHER_STORE -o runs/risk/transfer
    rs2v predict --checkpoint runs/risk -i DATASET_OR_STORE -o predictions.jsonl

``--input`` of ``train`` and ``evaluate`` (``--store`` in earlier releases) may also be a preprocessed image dataset (``rs2v preprocess``) for the image
baselines (``model.name: resnet50 | cnn_lstm``): the clips are loaded with
``train.image_dataset.load_image_clip_data`` and go through the same trainer, checkpoints and reports.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated, Any

import typer

from roadscene2vec.cli.vocabulary import (
    CHECKPOINT_HELP,
    DEVICE_HELP,
    JSON_HELP,
    ON_ERROR_DEFAULT,
    ON_ERROR_HELP,
    OnError,
    Part,
    add_command,
)
from roadscene2vec.errors import RoadScene2VecError

_SHOWN = ("roc_auc", "accuracy", "balanced_accuracy", "mcc", "f1", "precision", "recall", "fpr", "fnr", "loss")


def register(app: typer.Typer) -> None:
    """Add the ``train``, ``evaluate`` and ``predict`` commands to ``app``."""
    add_command(app, "train", train, aliases={"--store": "--input"}, examples=(
        "rs2v train -i store/ -c configs/train-risk.yaml -o runs/risk",
        "rs2v train -i store/ -c configs/train-risk.yaml -o runs/risk training.epochs=5 --json",
        "rs2v train -o runs/risk --resume",
    ))
    add_command(app, "evaluate", evaluate, aliases={"--store": "--input"}, examples=(
        "rs2v evaluate --checkpoint runs/risk -i other-store/ -o runs/risk/transfer",
        "rs2v evaluate --checkpoint runs/risk/best -i store/ --part test --json",
    ))
    add_command(app, "predict", predict, examples=(
        "rs2v predict --checkpoint runs/risk -i data/ -o predictions.jsonl",
        "rs2v predict --checkpoint pretrained:risk-mrgcn -i data/3_urban --json",
    ))


def _fail(exc: Exception, code: int = 1) -> typer.Exit:
    typer.echo(f"error: {exc}", err=True)
    return typer.Exit(code=code)


def _fmt(value: Any) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "n/a"
    return f"{value:.4f}" if isinstance(value, float) else str(value)


def _table(title: str, columns: dict[str, dict[str, Any]]):
    from rich.table import Table

    table = Table(title=title)
    table.add_column("metric")
    for name in columns:
        table.add_column(name, justify="right")
    for metric in _SHOWN:
        if any(metric in c for c in columns.values()):
            table.add_row(metric, *(_fmt(c.get(metric)) for c in columns.values()))
    leads = [c.get("lead_time") or {} for c in columns.values()]
    if any(leads):
        for key in ("mean_lead_time_s", "alarm_rate", "false_alarm_rate"):
            table.add_row(key, *(_fmt(lead.get(key)) for lead in leads))
    return table


def _is_image_dataset(path: Path) -> bool:
    from roadscene2vec.train.image_dataset import is_image_dataset

    return is_image_dataset(path)


def _check_model_reads(cfg, image_data: bool, store: Path) -> None:
    """Refuse an image model on scene graphs and a graph model on image tensors."""
    from roadscene2vec.errors import ConfigError
    from roadscene2vec.models import get_model

    reads = getattr(get_model(cfg.model.name), "input_kind", "scene-graphs")
    found = "image-tensors" if image_data else "scene-graphs"
    if reads != found:
        hint = ("a preprocessed image dataset (`rs2v preprocess`)" if reads == "image-tensors"
                else "a scene-graph store (`rs2v extract`)")
        raise ConfigError(f"model.name: {cfg.model.name!r} reads {reads}, but {store} holds {found}; "
                          f"train it on {hint}, or pick a model for {found}")


def _evaluate_any(checkpoint: Path, store: Path, **kwargs):
    """``evaluate_checkpoint`` on a scene-graph store or a preprocessed image dataset."""
    from roadscene2vec.train.evaluate import evaluate_checkpoint

    if _is_image_dataset(store):
        from roadscene2vec.train.image_data import image_data_for_checkpoint

        data = image_data_for_checkpoint(checkpoint, store)
        return evaluate_checkpoint(checkpoint, data=data, data_name=str(store), **kwargs)
    return evaluate_checkpoint(checkpoint, store, **kwargs)


def _checkpoint_dir(path: Path) -> Path:
    """A run folder means its ``best/`` checkpoint."""
    return path / "best" if (path / "best" / "checkpoint.json").is_file() else path


def train(
    store: Annotated[Path | None, typer.Option("--input", "-i", help="Scene-graph store, or a preprocessed image dataset for resnet50/cnn_lstm.", show_default="data.store of the config")] = None,
    config: Annotated[Path | None, typer.Option("--config", "-c", help="Training YAML (ours, or the original's graph_learning_config.yaml).")] = None,
    overrides: Annotated[list[str] | None, typer.Argument(help="Dotted overrides: training.epochs=5 model.hidden_dims=[32,32]")] = None,
    out: Annotated[Path | None, typer.Option("--out", "-o", help="Run folder.", show_default="output_dir of the config, else runs/<task>")] = None,
    resume: Annotated[bool, typer.Option("--resume", help="Continue the run in --out from its last/ checkpoint.")] = False,
    overwrite: Annotated[bool, typer.Option("--overwrite", help="Start over even if --out already holds a run.")] = False,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """Train a model on a store; select it on validation, test it once, write checkpoints and a report."""
    from rich.console import Console

    from roadscene2vec.train.config import load_train_config

    console = Console(stderr=True)
    try:
        loaded = load_train_config(config, list(overrides or []))
    except RoadScene2VecError as exc:
        raise _fail(exc, 2) from exc
    cfg = loaded.config
    for note in loaded.warnings:
        console.print(f"[yellow]note:[/] {note}")
    store = store or (Path(cfg.data.store) if cfg.data.store else None)
    if store is None:
        raise _fail(ValueError("no store: pass --input/-i STORE (--store in earlier releases) or set data.store "
                               "in the config"), 2)
    run = out or Path(cfg.output_dir or f"runs/{cfg.task}")
    if (run / "best").exists() and not (resume or overwrite):
        raise _fail(ValueError(f"{run} already holds a run; pass --resume to continue it, --overwrite or another --out"), 2)
    try:
        summary = _train(cfg, store, run, resume, console)
    except (RoadScene2VecError, OSError) as exc:
        raise _fail(exc) from exc
    except KeyboardInterrupt as exc:
        console.print(f"interrupted: the last finished epoch is saved in {run / 'last'}; "
                      "rerun the same command with --resume to continue")
        raise typer.Exit(130) from exc
    if summary is None:  # a DDP rank other than 0 (torchrun/srun): rank 0 reports
        return
    if as_json:
        from roadscene2vec.train.report import json_safe

        typer.echo(json.dumps(json_safe(summary), indent=2, allow_nan=False, default=str))
    else:
        Console().print(_table(f"{cfg.task}: {run}", summary["metrics"]))
        console.print(f"report: {summary['report']}")
    for warning in summary["warnings"]:  # again after the tables, where they are read
        console.print(f"[yellow]warning:[/yellow] {warning}", highlight=False)


def _train(cfg, store: Path, run: Path, resume: bool, console) -> dict[str, Any] | None:
    """Train (or cross-validate); ``None`` on a DDP rank other than 0, which writes and reports nothing."""
    import shutil

    from roadscene2vec.cli.train_checks import one_class_warnings, split_warnings, store_class_counts
    from roadscene2vec.train.distributed import env_rank_and_world
    from roadscene2vec.train.fit import cross_validate, fit
    from roadscene2vec.train.progress import epoch_progress

    image = _is_image_dataset(store)
    _check_model_reads(cfg, image, store)
    data = None
    if image:
        with console.status(f"loading image clips from {store}"):
            from roadscene2vec.train.image_data import image_clip_data

            data = image_clip_data(store, cfg)
    rank, _ = env_rank_and_world()  # under torchrun/srun every rank runs this command
    warnings = one_class_warnings(f"the training store {store}", store_class_counts(cfg.task, store, data))
    for warning in warnings if rank == 0 else []:  # before training, so a pointless run can be stopped
        console.print(f"[yellow]warning:[/yellow] {warning}", highlight=False)
    if not resume and rank == 0 and (run / "best" / "checkpoint.json").is_file():  # --overwrite of a previous run
        shutil.rmtree(run)
    if cfg.training.n_folds > 1:
        console.print(f"{cfg.training.n_folds}-fold cross-validation")
        with epoch_progress(console):
            cv = cross_validate(cfg, store, output_dir=run, data=data)
        if cv is None:
            return None
        return {"output_dir": str(run), "report": str(run / "report" / "report.md"),
                "metrics": {"fold mean": cv.mean, "pooled": cv.pooled},
                "best_epochs": [f.best_epoch for f in cv.folds], "warnings": warnings}
    console.print(f"training {cfg.model.name} for up to {cfg.training.epochs} epochs")
    with epoch_progress(console):
        result = fit(cfg, store, output_dir=run, resume=resume, data=data)
    if result is None:
        return None
    for note in result.notes:
        console.print(f"[yellow]note:[/] {note}")
    if not warnings:  # a one-class store makes one-class parts too: one warning says it
        warnings += split_warnings(result)  # printed with the results
    metrics = {"validation": result.val_metrics}
    if result.test_metrics is not None:
        metrics["test"] = result.test_metrics
    summary = {"output_dir": str(run), "checkpoint": str(result.best_checkpoint),
               "report": str(run / "report" / "report.md"), "best_epoch": result.best_epoch,
               "epochs_run": result.epochs_run, "stopped_early": result.stopped_early, "metrics": metrics,
               "warnings": warnings}
    if cfg.data.transfer_store:
        report = _evaluate_any(result.best_checkpoint, Path(cfg.data.transfer_store), output_dir=run / "transfer")
        metrics["transfer"] = report.metrics
        summary["transfer_report"] = str(run / "transfer" / "report.md")
    return summary


def evaluate(
    checkpoint: Annotated[Path, typer.Option("--checkpoint", help=CHECKPOINT_HELP)],
    store: Annotated[Path, typer.Option("--input", "-i", help="Store to evaluate on (any store with the same features), or a preprocessed image dataset.")],
    part: Annotated[Part, typer.Option("--part", help="Clips to evaluate on: auto (the test clips of the training store, else all), all, or one part of the training split.")] = "auto",
    out: Annotated[Path | None, typer.Option("--out", "-o", help="Write metrics.json, roc/pr/confusion PNGs and report.md here.")] = None,
    threshold: Annotated[float | None, typer.Option("--threshold", help="Alarm / risky threshold.", show_default="the training config's")] = None,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """Evaluate a checkpoint on a store: original vs transfer metrics side by side (no adaptation)."""
    from rich.console import Console

    try:
        report = _evaluate_any(_checkpoint_dir(checkpoint), store, part=part, threshold=threshold, output_dir=out)
    except (RoadScene2VecError, OSError) as exc:
        raise _fail(exc) from exc
    if as_json:
        payload = {"checkpoint": str(report.checkpoint), "store": report.store, "part": report.part,
                   "same_store": report.same_store, "metrics": report.metrics, "original": report.original,
                   "transfer": report.transfer, "notes": report.notes}
        typer.echo(json.dumps(payload, indent=2, default=str))
        return
    columns = {"original (training test)": report.original or {}, f"this store ({report.part})": report.metrics}
    Console().print(_table(f"{report.checkpoint} on {report.store}", columns))
    for note in report.notes:
        Console(stderr=True).print(f"[yellow]note:[/] {note}")


def predict(
    checkpoint: Annotated[Path, typer.Option("--checkpoint", help=CHECKPOINT_HELP)],
    source: Annotated[Path, typer.Option("--input", "-i", help="A scene-graph store, a raw dataset or one clip folder (graphs extracted on the fly), or a preprocessed image dataset.")],
    out: Annotated[Path | None, typer.Option("--out", "-o", help="Write one JSON line per clip here.")] = None,
    threshold: Annotated[float | None, typer.Option("--threshold", help="Alarm / risky threshold.", show_default="the training config's")] = None,
    batch_size: Annotated[int, typer.Option("--batch-size", min=1, help="Clips per forward pass.")] = 32,
    on_error: Annotated[OnError, typer.Option("--on-error", help="Raw datasets: " + ON_ERROR_HELP)] = ON_ERROR_DEFAULT,
    device: Annotated[str, typer.Option("--device", help="Inference device: " + DEVICE_HELP)] = "cpu",
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON lines (one per clip) to stdout instead of a table.")] = False,
) -> None:
    """Risk per clip, or collision probability per frame, for every clip of a store or dataset."""
    from rich.console import Console
    from rich.table import Table

    from roadscene2vec.train.predict import predict as run_predict
    from roadscene2vec.util.atomic import write_text

    try:
        folder = _checkpoint_dir(checkpoint)
        if _is_image_dataset(source):
            from roadscene2vec.train.image_data import image_data_for_checkpoint
            from roadscene2vec.train.predict import predict_clip_data

            data = image_data_for_checkpoint(folder, source, for_prediction=True)
            predictions, notes = predict_clip_data(folder, data, name=str(source), batch_size=batch_size,
                                                   threshold=threshold, device=device)
        else:
            predictions, notes = run_predict(folder, source, batch_size=batch_size, threshold=threshold,
                                             on_error=on_error, device=device)
    except (RoadScene2VecError, OSError) as exc:
        raise _fail(exc) from exc
    if not predictions:
        for note in notes:
            Console(stderr=True).print(f"[yellow]note:[/] {note}")
        raise _fail(ValueError(f"--input: {source}: no clips to predict (expected a store, a dataset of clip "
                               "folders, or one clip folder with scene_raw/)"))
    lines = "".join(json.dumps(p.to_json()) + "\n" for p in predictions)
    if out is not None:
        write_text(out, lines)
    for note in notes:
        Console(stderr=True).print(f"[yellow]note:[/] {note}")
    if as_json:
        typer.echo(lines, nl=False)
        return
    per_frame = any(p.frame_prob is not None for p in predictions)
    table = Table(title=f"{len(predictions)} clip(s)")
    table.add_column("clip")
    table.add_column("max P(collision)" if per_frame else "P(risky)", justify="right")
    table.add_column("first alarm frame" if per_frame else "risky", justify="right")
    for p in predictions:
        last = ("-" if p.first_alarm_frame is None else str(p.first_alarm_frame)) if per_frame else ("yes" if p.label else "no")
        table.add_row(p.clip_id, f"{p.risk_prob:.3f}", last)
    Console().print(table)
