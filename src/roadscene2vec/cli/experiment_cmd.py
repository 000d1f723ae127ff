"""``rs2v experiment -c CONFIG.yaml -o DIR [--workers N | --scheduler ADDR]``: the declarative grid runner.

    rs2v experiment -c configs/experiments/paper-risk.yaml -o runs/paper-risk --workers 2
    rs2v experiment -c configs/experiments/tiny.yaml -o /tmp/tiny --dry-run
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from roadscene2vec.cli.vocabulary import add_command


def register(app: typer.Typer) -> None:
    """Add the ``experiment`` command to ``app`` (``rs2v experiment CONFIG`` is the old form of ``--config``)."""
    add_command(app, "experiment", experiment, positional="--config", examples=(
        "rs2v experiment -c configs/experiments/paper-risk.yaml -o runs/paper-risk --workers 2",
        "rs2v experiment -c configs/experiments/paper-risk.yaml -o runs/one --cells 'risk/syn-1043/*/mrgcn' --splits 1",
        "rs2v experiment -c configs/experiments/tiny.yaml -o /tmp/tiny --dry-run",
    ))


def _fmt(value: Any) -> str:
    return "n/a" if value is None else f"{value:.3f}"


def run_line(result: dict[str, Any]) -> str:
    """One line per finished run: its id and headline metrics (Rich markup)."""
    run_id = result["run_id"]
    if result.get("status") != "ok":
        return f"[red]failed[/red] {run_id}: {result.get('error', '?')}"
    metrics = result.get("metrics") or {}
    seconds = (result.get("durations_s") or {}).get("total", 0.0)
    if result["kind"] == "transfer":
        new, old = metrics.get("transfer") or {}, metrics.get("original") or {}
        return (f"[green]done[/green] {run_id}: transfer AUC {_fmt(new.get('roc_auc'))} acc {_fmt(new.get('accuracy'))}"
                f" (original AUC {_fmt(old.get('roc_auc'))} acc {_fmt(old.get('accuracy'))}), {seconds:.0f} s")
    test = metrics.get("test") or {}
    sel = result.get("selection") or {}
    extra = ""
    lead = (test.get("lead_time") or {}).get("median_lead_time_s")
    if lead is not None:
        extra = f" lead {lead:.2f} s"
    return (f"[green]done[/green] {run_id}: test AUC {_fmt(test.get('roc_auc'))} acc {_fmt(test.get('accuracy'))} "
            f"MCC {_fmt(test.get('mcc'))}{extra} (best epoch {sel.get('best_epoch')}/{sel.get('epochs_run')}, "
            f"{seconds:.0f} s)")


def experiment(
    config: Annotated[Path, typer.Option("--config", "-c", help="Experiment YAML (see configs/experiments/).")],
    out: Annotated[Path, typer.Option("--out", "-o", help="Output folder (created; rerun the same command to resume).")],
    workers: Annotated[int, typer.Option("--workers", min=1, help="Local worker processes (spawn): runs go in parallel across processes, each with max(1, cores // N) torch threads; 1 runs in this process with the training config's training.num_threads. Generation and extraction use them too.")] = 1,
    scheduler: Annotated[str | None, typer.Option("--scheduler", help="Dask scheduler address tcp://host:port: runs go to the cluster (paths must be the same on its workers; start workers with --nthreads 1).")] = None,
    cells: Annotated[list[str] | None, typer.Option("--cells", help="Only the cells whose id TASK/DATASET/VARIANT/MODEL matches this shell pattern (repeatable), e.g. 'risk/syn-1043/*/mrgcn'; the summaries then cover those cells only, so use its own --out.")] = None,
    splits: Annotated[int | None, typer.Option("--splits", min=1, help="Run only the first N splits of the paper protocol (a compute budget); a later full run reuses them.")] = None,
    dry_run: Annotated[bool, typer.Option("--dry-run", help="Validate the config and list the cells and runs; make nothing.")] = False,
) -> None:
    """Run an experiment grid (datasets x extraction variants x models x tasks x splits) with the paper's protocol or k-fold.

    The parallelism is across runs, never inside one: each run (one cell on one split) trains in one process; a grid asking for training.strategy: ddp fails with a ConfigError in the worker pools (--workers N, --scheduler), so train such a run alone with rs2v train (docs/cluster.md). Every finished run writes its result.json last and atomically; rerunning the same command, even after a kill, skips the finished runs. Writes results.csv, summary.md (mean ± std tables in the paper's layout), summary.json and plots/ after every run.
    """  # noqa: E501 (one line: Typer keeps docstring line breaks)
    from rich.console import Console

    from roadscene2vec.errors import RoadScene2VecError

    err = Console(stderr=True, soft_wrap=True)
    if scheduler and workers != 1:
        err.print("[red]error:[/red] --workers and --scheduler exclude each other (the cluster decides)")
        raise typer.Exit(code=2)
    try:
        if dry_run:
            _dry_run(config, err, cells, splits)
            return
        report = _run(config, out, workers, scheduler, err, cells, splits)
    except KeyboardInterrupt:
        err.print(f"[yellow]interrupted[/yellow]: finished runs are saved in {out}; rerun the same command to resume")
        raise typer.Exit(code=130) from None
    except (RoadScene2VecError, OSError) as exc:
        err.print(f"[red]error:[/red] {exc}", highlight=False)
        raise typer.Exit(code=2) from None
    for note in report.notes:
        err.print(f"[yellow]note:[/yellow] {note}", highlight=False)
    Console().print(f"{report.ran} run(s) done now, {report.reused} reused, {len(report.failed)} failed, "
                    f"of {report.total}; {report.seconds:.0f} s. Summary: {report.out_dir / 'summary.md'}",
                    highlight=False)
    if report.failed:
        raise typer.Exit(code=1)


def _dry_run(config: Path, console, cells: list[str] | None = None, splits: int | None = None) -> None:
    from roadscene2vec.experiment.runner import load_plan

    file, grid = load_plan(config, cells, splits)
    splits = file.config.protocol.splits
    console.print(f"{file.path}: {len(grid.cells)} cell(s) x {splits} split(s) = {len(grid.cells) * splits} run(s), "
                  f"{len(grid.transfers)} transfer(s) x {splits}", highlight=False)
    for cell in grid.cells:
        console.print(f"  {cell.cell_id}", highlight=False)
    for transfer in grid.transfers:
        console.print(f"  transfer {transfer.cell_id}", highlight=False)
    for name, spec in _detectors_needed(file, grid).items():
        data = ", ".join(text for value, text in ((spec.dataset, f"dataset {spec.dataset}"),
                                                  (spec.simulate, f"{spec.simulate} simulated clips"),
                                                  (spec.examples, f"{spec.examples} example scenes")) if value)  # fmt: skip
        console.print(f"  detector {name}: trained before the stores that use it, unless OUT/detectors/{name} "
                      f"holds it finished ({spec.steps} steps; {data})", highlight=False)  # fmt: skip
    for note in grid.notes:
        console.print(f"[yellow]note:[/yellow] {note}", highlight=False)


def _detectors_needed(file, grid) -> dict:
    """The ``detectors`` entries that the image variants of the planned cells and transfers name."""
    from roadscene2vec.experiment.detectors import trained_name

    variants = {c.variant for c in grid.cells} | {t.target_variant for t in grid.transfers}
    names = [trained_name(file.config.extraction[v].detector) for v in variants if v in file.config.extraction]
    return {n: file.config.detectors[n] for n in sorted({n for n in names if n is not None})}


def _run(config: Path, out: Path, workers: int, scheduler: str | None, console, cells: list[str] | None = None,
         splits: int | None = None):
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    from roadscene2vec.experiment.runner import run_experiment

    progress = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                        TimeRemainingColumn(), console=console, transient=False)
    runs_task: list[Any] = []

    def bar(description: str, total: int | None):
        task = progress.add_task(description, total=total)
        return lambda done, total, item: progress.update(task, completed=done, total=total)

    def on_start(total: int, reused: int) -> None:
        runs_task.append(progress.add_task("runs", total=total, completed=reused))
        if reused:
            progress.console.print(f"{reused} of {total} run(s) already finished: not repeated", highlight=False)

    def on_run(result: dict[str, Any], done: int, total: int) -> None:
        progress.console.print(run_line(result), highlight=False)
        progress.update(runs_task[0], completed=done)

    with progress:
        return run_experiment(config, out, workers=workers, scheduler=scheduler, bar=bar, on_start=on_start,
                              on_run=on_run, cells=cells, splits=splits)
