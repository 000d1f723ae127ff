"""``rs2v explain``: per-clip explanations of a checkpoint's predictions (use case 5).

    rs2v explain --checkpoint runs/risk/best --store store/ --clips 3_urban,4_highway-lanechange --out explain/

Writes, per clip, node-score and attention CSVs, the most attended frames' scene graphs with
nodes coloured by score, a timeline, and ``index.md`` / ``index.html`` (see docs/explain.md).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from roadscene2vec.errors import RoadScene2VecError


def register(app: typer.Typer) -> None:
    """Add the ``explain`` command to ``app``."""
    app.command("explain")(explain)


def source_of(store: Path | None, dataset: Path | None) -> Path:
    """The one of ``--store`` / ``--input`` given (exit 2 otherwise)."""
    if (store is None) == (dataset is None):
        typer.echo("error: give exactly one of --store STORE and --input DATASET", err=True)
        raise typer.Exit(2)
    return store if store is not None else dataset  # type: ignore[return-value]


def clip_list(clips: str | None) -> list[str] | None:
    """``--clips a,b`` -> ``["a", "b"]``."""
    return None if not clips else [c.strip() for c in clips.split(",") if c.strip()]


def explain(
    checkpoint: Annotated[Path, typer.Option("--checkpoint", help="Checkpoint folder, or a run folder (uses its best/).")],
    out: Annotated[Path, typer.Option("--out", "-o", help="Output folder (index.html, per-clip CSVs and pictures).")],
    store: Annotated[Path | None, typer.Option("--store", help="Scene-graph store.")] = None,
    dataset: Annotated[Path | None, typer.Option("--input", "-i", help="Raw dataset or one clip folder (extracted on the fly).")] = None,
    clips: Annotated[str | None, typer.Option("--clips", help="Comma-separated clip ids (default: all).")] = None,
    top_k: Annotated[int, typer.Option("--top-frames", min=1, help="Most attended frames drawn per clip.")] = 3,
    device: Annotated[str | None, typer.Option("--device", help="Inference device: cpu (default), cuda, cuda:N, mps or auto (a GPU when there is one).")] = None,
) -> None:
    """Explain predictions: node scores, temporal attention, scored scene graphs, timelines."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

    from roadscene2vec.explain import explain_all, open_inputs
    from roadscene2vec.train.devices import resolve_device
    from roadscene2vec.train.runtime import run_settings

    source = source_of(store, dataset)
    console = Console(stderr=True)
    try:
        target = resolve_device(device)
        with open_inputs(checkpoint, source, clip_ids=clip_list(clips)) as inputs, run_settings(inputs.config):
            inputs.model.to(target)  # loaded on the CPU; batches follow the model (train.step.forward)
            for note in inputs.notes:
                console.print(f"[yellow]note:[/] {note}")
            if len(inputs.dataset) == 0:
                raise typer.Exit(_no_clips(source))
            columns = (TextColumn("explaining"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.description}"))
            with Progress(*columns, console=console, transient=True) as bar:
                task = bar.add_task("", total=len(inputs.dataset))
                done = explain_all(inputs, out, top_k=top_k,
                                   progress=lambda clip_id: bar.update(task, advance=1, description=clip_id))
    except (RoadScene2VecError, OSError) as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(1) from exc
    typer.echo(f"explained {len(done)} clip(s): {out / 'index.html'}")


def _no_clips(source: Path) -> int:
    typer.echo(f"error: {source}: no clips to explain", err=True)
    return 1
