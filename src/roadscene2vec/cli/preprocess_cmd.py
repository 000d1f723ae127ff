"""``rs2v preprocess``: image clips -> resized frame tensors (safetensors + JSON) for the CNN baselines."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from roadscene2vec.cli.vocabulary import Color, add_command


def register(app: typer.Typer) -> None:
    """Add the ``preprocess`` command to ``app``."""
    add_command(app, "preprocess", preprocess, examples=(
        "rs2v preprocess -i data/ -o images/ --size 128x72 --color bgr",
        "rs2v preprocess -i data/ -o images-gray/ --color gray --frames-limit 20",
        "rs2v preprocess -i data/ -o road/ --size 128x72 --crop 0.25,0.35,0.75,0.75",
    ))


def preprocess(
    input_root: Annotated[Path, typer.Option("--input", "-i", help="Dataset of clip folders with raw_images/.")],
    out: Annotated[Path, typer.Option("--out", "-o", help="Output folder (manifest.json, labels.json, clips/).")],
    size: Annotated[str, typer.Option("--size", help="Frame size WIDTHxHEIGHT (the original: 128x72).")] = "128x72",
    color: Annotated[Color, typer.Option("--color", help="Channel order: rgb, bgr (the original's) or gray.")] = "rgb",
    every: Annotated[int, typer.Option("--every", min=1, help="Keep every N-th frame first.")] = 1,
    frames_limit: Annotated[int | None, typer.Option("--frames-limit", min=1, help="Then keep at most N frames, evenly spaced (the original's frames_limit).")] = None,
    limit: Annotated[int | None, typer.Option("--limit", min=1, help="Only the first N clips.")] = None,
    crop: Annotated[str | None, typer.Option("--crop", help="Keep this region before resizing: LEFT,TOP,RIGHT,BOTTOM as fractions of the image (e.g. the road ahead: 0.25,0.35,0.75,0.75).")] = None,
) -> None:
    """Resize, recolour and subsample the frames of every clip into one safetensors file per clip."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from roadscene2vec.errors import RoadScene2VecError

    err = Console(stderr=True, soft_wrap=True)
    try:
        from roadscene2vec.detect.recipe import clip_folders
        from roadscene2vec.images.preprocess import PreprocessConfig, preprocess_dataset

        try:
            width, height = (int(v) for v in size.lower().split("x"))
        except ValueError:
            raise typer.BadParameter(f"expected WIDTHxHEIGHT, found {size!r}", param_hint="--size") from None
        from roadscene2vec.images.preprocess import check_crop

        region = None if crop is None else check_crop(crop.split(","), "--crop")
        config = PreprocessConfig(width_px=width, height_px=height, color=color, every=every, frames_limit=frames_limit,
                                  crop=region)
        folders = clip_folders(input_root)[:limit]
        if not folders:
            raise FileNotFoundError(f"{input_root}: no clip folders")
        with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                      console=err, transient=True) as bar:
            task = bar.add_task("preprocessing", total=len(folders))
            manifest = preprocess_dataset(
                folders, out, config, source=str(input_root),
                progress=lambda done, total, name: bar.update(task, completed=done, description=f"preprocessing {name}"),
            )
    except (RoadScene2VecError, OSError) as exc:
        err.print(f"[red]error:[/red] {exc}", highlight=False)
        raise typer.Exit(code=2) from None
    Console().print(f"{len(manifest['clips'])} clips -> {out} ({width}x{height}, {color}, "
                    f"{config.channels} channel(s))", highlight=False)
