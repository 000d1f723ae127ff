"""``rs2v explain``: per-clip explanations of a checkpoint's predictions (use case 5).

    rs2v explain --checkpoint runs/risk/best -i store/ --clip 3_urban --clip 4_highway-lanechange -o explain/

Writes, per clip, node-score and attention CSVs, the most attended frames' scene graphs with
nodes coloured by score, a timeline, and ``index.md`` / ``index.html`` (see docs/explain.md).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from roadscene2vec.cli.vocabulary import CHECKPOINT_HELP, DEVICE_HELP, add_command
from roadscene2vec.errors import RoadScene2VecError

#: Old spellings: a store and a raw dataset were two options; ``--input`` now takes either.
ALIASES = {"--store": "--input", "--clips": "--clip"}
INPUT_HELP = "Scene-graph store, raw dataset or one clip folder (graphs extracted on the fly)."
CLIP_HELP = "Clip id (repeatable, or comma-separated)."


def register(app: typer.Typer) -> None:
    """Add the ``explain`` command to ``app``."""
    add_command(app, "explain", explain, aliases=ALIASES, examples=(
        "rs2v explain --checkpoint runs/risk -i store/ --clip 3_urban -o explain/",
        "rs2v explain --checkpoint pretrained:risk-mrgcn -i data/ --top-frames 5 -o explain/",
    ))


def clip_list(clips: list[str] | None) -> list[str] | None:
    """``--clip a,b --clip c`` -> ``["a", "b", "c"]`` (``None``: every clip)."""
    found = [c.strip() for item in clips or [] for c in item.split(",") if c.strip()]
    return found or None


def explain(
    checkpoint: Annotated[Path, typer.Option("--checkpoint", help=CHECKPOINT_HELP)],
    source: Annotated[Path, typer.Option("--input", "-i", help=INPUT_HELP)],
    out: Annotated[Path, typer.Option("--out", "-o", help="Output folder (index.html, per-clip CSVs and pictures).")],
    clips: Annotated[list[str] | None, typer.Option("--clip", help=CLIP_HELP, show_default="every clip")] = None,
    top_k: Annotated[int, typer.Option("--top-frames", min=1, help="Most attended frames drawn per clip.")] = 3,
    device: Annotated[str, typer.Option("--device", help="Inference device: " + DEVICE_HELP)] = "cpu",
) -> None:
    """Explain predictions: node scores, temporal attention, scored scene graphs, timelines."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

    from roadscene2vec.explain import explain_all, open_inputs
    from roadscene2vec.train.devices import resolve_device
    from roadscene2vec.train.runtime import run_settings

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
