"""``rs2v embed`` (clip or frame embeddings to Parquet) and ``rs2v project`` (their 2-D picture).

    rs2v embed --checkpoint runs/risk/best -i store/ --level clip -o emb.parquet
    rs2v project -i emb.parquet --method pca --color-by label -o proj.png
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from roadscene2vec.cli.explain_cmd import ALIASES, CLIP_HELP, INPUT_HELP
from roadscene2vec.cli.vocabulary import CHECKPOINT_HELP, ColorBy, Level, Method, add_command
from roadscene2vec.errors import RoadScene2VecError


def register(app: typer.Typer) -> None:
    """Add the ``embed`` and ``project`` commands to ``app``."""
    add_command(app, "embed", embed, aliases=ALIASES, examples=(
        "rs2v embed --checkpoint runs/risk -i store/ --level clip -o emb.parquet",
        "rs2v embed --checkpoint runs/risk -i data/ --level frame --clip 3_urban -o frames.parquet",
    ))
    add_command(app, "project", project, positional="--input", examples=(
        "rs2v project -i emb.parquet --method pca --color-by label -o proj.png",
        "rs2v project -i emb.parquet --method tsne --color-by scenario --seed 1 -o tsne.png",
    ))


def embed(
    checkpoint: Annotated[Path, typer.Option("--checkpoint", help=CHECKPOINT_HELP)],
    source: Annotated[Path, typer.Option("--input", "-i", help=INPUT_HELP)],
    out: Annotated[Path, typer.Option("--out", "-o", help="Parquet file to write.")],
    level: Annotated[Level, typer.Option("--level", help="clip: one vector per clip; frame: one per frame graph.")] = "clip",
    clips: Annotated[list[str] | None, typer.Option("--clip", help=CLIP_HELP, show_default="every clip")] = None,
) -> None:
    """Write embeddings with clip id, frame, labels and scenario (columns e0..e{D-1})."""
    import pyarrow.parquet as pq
    from rich.console import Console

    from roadscene2vec.cli.explain_cmd import clip_list
    from roadscene2vec.explain import open_inputs
    from roadscene2vec.explain.embed import embedding_table
    from roadscene2vec.train.runtime import run_settings
    from roadscene2vec.util.atomic import atomic_path

    console = Console(stderr=True)
    try:
        with open_inputs(checkpoint, source, clip_ids=clip_list(clips)) as inputs, run_settings(inputs.config):
            with console.status(f"embedding {len(inputs.dataset)} clip(s)"):
                table = embedding_table(inputs, level)
    except (RoadScene2VecError, OSError) as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(1) from exc
    with atomic_path(out) as tmp:
        pq.write_table(table, tmp)
    dims = len([c for c in table.column_names if c[:1] == "e" and c[1:].isdigit()])
    typer.echo(f"{table.num_rows} {level} embedding(s) of {dims} dimensions: {out}")


def project(
    embeddings: Annotated[Path, typer.Option("--input", "-i", help="Parquet file of `rs2v embed`.")],
    out: Annotated[Path, typer.Option("--out", "-o", help="PNG to write.")],
    method: Annotated[Method, typer.Option("--method", help="Projection (umap needs the umap-learn package).")] = "pca",
    color_by: Annotated[ColorBy, typer.Option("--color-by", help="Column the points are coloured by.")] = "label",
    seed: Annotated[int, typer.Option("--seed", min=0, help="Random state of t-SNE / UMAP.")] = 0,
) -> None:
    """Draw a 2-D projection of embeddings, coloured by label, scenario or collision."""
    import pyarrow.parquet as pq

    from roadscene2vec.explain.embed import embedding_matrix
    from roadscene2vec.explain.embed import project as run_projection
    from roadscene2vec.viz.projection import plot_projection

    try:
        table = pq.read_table(embeddings)
        if color_by not in table.column_names:
            raise typer.BadParameter(f"{embeddings}: no column {color_by!r}; found {table.column_names[:8]}")
        xy = run_projection(embedding_matrix(table), method, seed=seed)
    except (RoadScene2VecError, OSError) as exc:
        typer.echo(f"error: {embeddings}: {exc}", err=True)
        raise typer.Exit(1) from exc
    names = {"label": {1: "risky", 0: "safe", -1: "unrated"}, "collision": {1: "collision", 0: "no collision", -1: "unknown"}}
    values = [names.get(color_by, {}).get(v, v) for v in table.column(color_by).to_pylist()]
    plot_projection(xy, values, out, color_by=color_by, title=f"{method.upper()} of {table.num_rows} embeddings")
    typer.echo(f"projection: {out}")
