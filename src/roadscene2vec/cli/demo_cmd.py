"""``rs2v demo``: the whole pipeline on an embedded default dataset (what ``make demo`` runs)."""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path
from typing import Annotated

import typer

from roadscene2vec.cli.vocabulary import add_command


def register(app: typer.Typer) -> None:
    """Add the ``demo`` command to ``app``."""
    add_command(app, "demo", demo, examples=(
        "rs2v demo -o demo-output",
        "rs2v demo -o /tmp/demo --clips 40 --epochs 5 --no-images",
    ))


def demo(
    out: Annotated[Path, typer.Option("--out", "-o", help="Output folder (a rerun resumes).")] = Path("demo-output"),
    clips: Annotated[int, typer.Option("--clips", min=8, help="Clips to generate with SUMO.")] = 200,
    seed: Annotated[int, typer.Option("--seed", min=0, help="Seed of generation, split and training.")] = 0,
    workers: Annotated[int, typer.Option("--workers", min=1, help="Worker processes.")] = 2,
    epochs: Annotated[int, typer.Option("--epochs", min=1, help="Maximum training epochs.")] = 40,
    no_images: Annotated[bool, typer.Option("--no-images", help="Skip camera rendering (faster).")] = False,
    retrain: Annotated[bool, typer.Option("--retrain", help="Train again even if a finished run exists.")] = False,
) -> None:
    """Generate SUMO clips, extract scene graphs, train and evaluate an MRGCN risk model, write a report."""
    from rich.console import Console

    from roadscene2vec.demo import DemoSettings, run_demo
    from roadscene2vec.errors import RoadScene2VecError

    console = Console(stderr=True)
    settings = DemoSettings(out_dir=out, clips=clips, seed=seed, workers=workers, epochs=epochs,
                            images=not no_images, retrain=retrain)
    try:
        with _bars(console) as factory:
            summary = run_demo(settings, log=console.print, progress_factory=factory)
    except RoadScene2VecError as exc:
        console.print(f"[red]error:[/red] {exc}")
        raise typer.Exit(code=1) from exc
    except KeyboardInterrupt:
        console.print("[yellow]interrupted[/yellow]: rerun `make demo` to resume where it stopped")
        raise typer.Exit(code=130) from None
    _print_summary(Console(), summary)


@contextmanager
def _bars(console):
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    progress = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                        console=console)

    def factory(description: str, total: int):
        task = progress.add_task(description, total=total)

        def callback(*args) -> None:
            if len(args) == 3:  # extraction: (done, total, clip_id), totals exclude finished clips
                done, todo, _ = args
                progress.update(task, completed=done, total=todo)
            else:  # generation: one outcome per clip
                progress.advance(task)

        return callback

    with progress:
        yield factory


def _print_summary(console, summary) -> None:
    from rich.table import Table

    table = Table(title="demo: MRGCN risk assessment on generated SUMO clips")
    table.add_column("metric")
    table.add_column("validation", justify="right")
    table.add_column("test", justify="right")
    for name in ("roc_auc", "average_precision", "accuracy", "balanced_accuracy", "f1", "mcc"):
        row = []
        for section in (summary.val_metrics, summary.test_metrics):
            value = section.get(name)
            row.append("n/a" if value is None else f"{value:.3f}")
        table.add_row(name, *row)
    console.print(table)
    console.print(f"report: {summary.report}  (timings: {summary.timings_s})")
