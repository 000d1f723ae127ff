"""``rs2v train-detector``: train a small torchvision detector on rendered images and their boxes."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from roadscene2vec.cli.vocabulary import DEVICE_HELP, add_command


def register(app: typer.Typer) -> None:
    """Add the ``train-detector`` command to ``app``."""
    add_command(app, "train-detector", train_detector, examples=(
        "rs2v train-detector -i data/ -o detector/ --steps 2000",
        "rs2v train-detector --simulate 20 --examples 200 -o detector/detector.json --device auto",
        "rs2v train-detector -i data/ --init detector/detector.json -o detector2/ --steps 500",
    ))


def train_detector(
    out: Annotated[Path, typer.Option("--out", "-o", help="detector.json to write (or a folder for it).")],
    input_root: Annotated[Path | None, typer.Option("--input", "-i", help="Generated dataset (clip folders with rs2v/boxes.json).")] = None,
    simulate: Annotated[int, typer.Option("--simulate", min=0, help="Also simulate and render this many SUMO clips in memory.")] = 0,
    scenario: Annotated[str, typer.Option("--scenario", metavar="<name>", help="Scenario of --simulate.")] = "highway-lanechange",
    examples: Annotated[int, typer.Option("--examples", min=0, help="Also render this many hand-built example scenes.")] = 0,
    every: Annotated[int, typer.Option("--every", min=1, help="Use every N-th frame of each clip.")] = 4,
    val_fraction: Annotated[float, typer.Option("--val-fraction", min=0.0, max=0.5, help="Clips held out for evaluation.")] = 0.1,
    steps: Annotated[int, typer.Option("--steps", min=1, help="Optimiser steps.")] = 2000,
    batch_size: Annotated[int, typer.Option("--batch-size", min=1, help="Images per step.")] = 4,
    learning_rate: Annotated[float, typer.Option("--lr", help="Peak AdamW learning rate.")] = 1e-3,
    arch: Annotated[str, typer.Option("--arch", help="Torchvision architecture.")] = "fasterrcnn_mobilenet_v3_large_fpn",
    seed: Annotated[int, typer.Option("--seed", min=0, help="Seed of initialisation, sampling and augmentation.")] = 0,
    device: Annotated[str, typer.Option("--device", help=DEVICE_HELP)] = "cpu",
    threads: Annotated[int | None, typer.Option("--threads", min=1, help="Torch CPU threads.", show_default="torch's choice")] = None,
    score_threshold: Annotated[float | None, typer.Option(
        "--score-threshold", min=0.0, max=1.0, help="Minimum detection confidence of the final evaluation.",
        show_default="the best F1 on the held-out images")] = None,
    init: Annotated[Path | None, typer.Option("--init", help="Start from this detector.json (same architecture).")] = None,
    checkpoint_every: Annotated[int, typer.Option("--checkpoint-every", min=0, help="Write OUT every N steps while training (0: only at the end).")] = 250,
) -> None:
    """Train a detector from scratch on rendered images (no pretrained weights are needed).

    Writes --out (a .json) and its .safetensors weights; the JSON records the loss of every step
    and precision/recall on the held-out clips. Give that file as --detector to rs2v fidelity,
    rs2v visualize and rs2v extract --source images.
    """
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )
    from rich.table import Table

    from roadscene2vec.errors import RoadScene2VecError

    err = Console(stderr=True, soft_wrap=True)
    try:
        import torch

        from roadscene2vec.detect.recipe import DetectorRecipe, recipe_samples, train_from_recipe
        from roadscene2vec.detect.training import smoothed

        recipe = DetectorRecipe(input_root=input_root, simulate=simulate, scenario=scenario, examples=examples,
                                every=every, val_fraction=val_fraction, steps=steps, batch_size=batch_size,
                                learning_rate=learning_rate, arch=arch, seed=seed, device=device,
                                score_threshold=score_threshold, init=init)  # fmt: skip
        if threads:
            torch.set_num_threads(threads)
        with err.status("rendering / reading training images"):
            train, val = recipe_samples(recipe)
        err.print(f"{len(train)} training images ({sum(len(s.labels) for s in train)} boxes), {len(val)} held out")
        progress = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                            TimeRemainingColumn(), console=err, transient=True)
        target = out / "detector.json" if out.suffix != ".json" else out
        with progress:
            task = progress.add_task("training", total=steps)

            def report(step: int, total: int, loss: float) -> None:
                progress.update(task, completed=step, description=f"training  loss {loss:.3f}")

            outcome = train_from_recipe(recipe, target, samples=(train, val), progress=report,
                                        checkpoint_every=checkpoint_every)  # fmt: skip
    except (RoadScene2VecError, OSError) as exc:
        err.print(f"[red]error:[/red] {exc}", highlight=False)
        raise typer.Exit(code=2) from None
    path, scores, recommended = outcome.path, outcome.held_out, outcome.recommended_score_threshold
    score_threshold = outcome.score_threshold
    curve = smoothed(outcome.losses, 50)
    console = Console()
    table = Table(title=f"detector {path}", title_justify="left")
    table.add_column("step", justify="right")
    table.add_column("loss (mean of 50)", justify="right")
    marks = sorted({min(max(int(round(i * steps / 10)), 1), steps) for i in range(1, 11)} | {1})
    for m in marks:
        table.add_row(str(m), f"{curve[m - 1]:.3f}")
    console.print(table)
    if scores:
        held = Table(title=f"held-out images (score >= {score_threshold}, IoU >= 0.5)", title_justify="left")
        for column in ("kind", "precision", "recall", "boxes"):
            held.add_column(column, justify="left" if column == "kind" else "right")
        for kind, row in scores.items():
            held.add_row(kind, _pct(row["precision"]), _pct(row["recall"]), str(int(row["boxes"])))
        console.print(held)
    console.print(f"trained {steps} steps in {outcome.seconds:.0f} s on {outcome.train_images} images"
                  + (f"; recommended score threshold {recommended} (best held-out F1)" if recommended is not None else ""))


def _pct(value: float) -> str:
    return "-" if value != value else f"{100 * value:.1f} %"
