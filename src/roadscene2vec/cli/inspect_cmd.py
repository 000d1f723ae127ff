"""``rs2v inspect DATASET|STORE``: summarise a clip-folder dataset (clips, frames, actors, labels) or a
scene-graph store (manifest, counts, extraction config, feature spec, source; ``inspect_store``)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer

from roadscene2vec.cli.vocabulary import JSON_HELP, ON_ERROR_DEFAULT, ON_ERROR_HELP, OnError, add_command

EXAMPLES = (
    "rs2v inspect -i data/",
    "rs2v inspect -i store/ --json",
    "rs2v inspect -i data/ --on-error raise --no-extract-check",
)


def register(app: typer.Typer) -> None:
    """Add the ``inspect`` command to ``app`` (``rs2v inspect PATH`` is the old form of ``--input``)."""
    add_command(app, "inspect", inspect, examples=EXAMPLES, positional="--input")


def _fmt(value: float | None, digits: int = 2) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def _render(summary: dict[str, Any]) -> None:
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    console = Console()
    overview = Table(title=escape(f"Dataset {summary['root']}"), show_header=False)
    overview.add_column("item", style="bold")
    overview.add_column("value")
    fpc, dur = summary["frames_per_clip"], summary["duration_s"]
    labels, coll = summary["labels"], summary["collisions"]
    rows = [
        ("clips", str(summary["clips"])),
        ("frames", str(summary["frames"])),
        (
            "frames per clip (min/mean/max)",
            f"{_fmt(fpc['min'], 0)} / {_fmt(fpc['mean'], 1)} / {_fmt(fpc['max'], 0)}",
        ),
        ("duration [s] (min/mean/max)", f"{_fmt(dur['min'])} / {_fmt(dur['mean'])} / {_fmt(dur['max'])}"),
        (
            "frame rate [Hz]",
            ", ".join(f"{r} ({n} clips)" for r, n in summary["frame_rate_hz"].items()) or "-",
        ),
        ("layouts", ", ".join(f"{k}: {v}" for k, v in summary["layouts"].items()) or "-"),
        ("labels", f"risky {labels['risky']}, safe {labels['safe']}, unrated {labels['unrated']}"),
        ("risky threshold (mean rating >=)", ", ".join(f"{t:g}" for t in labels["risky_thresholds"]) or "-"),
        ("collisions", f"yes {coll['yes']}, no {coll['no']}, unknown {coll['unknown']}"),
        ("ignored clips", str(summary["ignored"]["count"])),
        ("skipped", str(len(summary["skipped"]))),
    ]
    for name, value in rows:
        overview.add_row(escape(name), escape(value))
    console.print(overview)
    actors = Table(title="Per frame (ego excluded)")
    for column in ("kind", "mean", "max"):
        actors.add_column(column, justify="left" if column == "kind" else "right")
    for kind, stats in summary["actors_per_frame"].items():
        actors.add_row(kind, _fmt(stats["mean"]), "-" if stats["max"] is None else str(stats["max"]))
    for name in ("lights", "signs"):
        stats = summary[f"{name}_per_frame"]
        actors.add_row(
            escape(f"({name})"), _fmt(stats["mean"]), "-" if stats["max"] is None else str(stats["max"])
        )
    console.print(actors)
    _render_outcomes(console, summary["outcomes"])
    if summary["ignored"]["clips"]:
        console.print(escape("ignored: " + ", ".join(summary["ignored"]["clips"])))
    if summary["skipped"]:
        skipped = Table(title="Skipped clips")
        skipped.add_column("clip")
        skipped.add_column("reason", overflow="fold")
        for item in summary["skipped"]:
            skipped.add_row(escape(item["clip_id"]), escape(item["reason"]))
        console.print(skipped)
    for clip_id, notes in summary["notes"].items():
        for note in notes:
            console.print(escape(f"note: {clip_id}: {note}"))


def _render_outcomes(console, outcomes: dict[str, dict[str, int]]) -> None:
    from rich.markup import escape
    from rich.table import Table

    if not outcomes["all"] or not any(outcomes["all"].values()):
        return
    names = list(outcomes["all"])
    table = Table(title="Label balance by action (score <3 safe, 3 risky, >=4 near miss)")
    table.add_column("action")
    for name in names:
        table.add_column(name.replace("_", " "), justify="right")
    for action, counts in outcomes.items():
        table.add_row(escape(action), *(str(counts[name]) for name in names))
    console.print(table)


def inspect(
    dataset: Annotated[Path, typer.Option(
        "--input", "-i", help="Dataset root (a folder of <integer>_<suffix> clip folders) or a scene-graph store.")],
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
    on_error: Annotated[OnError, typer.Option("--on-error", help=ON_ERROR_HELP)] = ON_ERROR_DEFAULT,
    risky_threshold: Annotated[
        float | None,
        typer.Option(
            "--risky-threshold",
            help="Mean rating (1-5) from which a clip is risky.",
            show_default="the threshold stored with the clip, else 3.0",
        ),
    ] = None,
    extract_check: Annotated[
        bool,
        typer.Option("--extract-check/--no-extract-check",
                     help="Also run each clip through extraction (nothing written) and report those it would refuse."),
    ] = True,
) -> None:
    """Summarise a dataset in the original clip-folder layout (either recorder version) or ours, or a store."""
    from roadscene2vec.errors import RoadScene2VecError
    from roadscene2vec.sources import dataset_summary, load_dataset

    if on_error not in ("skip", "raise"):
        typer.echo(f"error: --on-error: expected 'skip' or 'raise', found {on_error!r}", err=True)
        raise typer.Exit(code=2)
    if not dataset.exists() or not dataset.is_dir():
        what = "does not exist" if not dataset.exists() else "is not a folder"
        typer.echo(f"error: dataset folder {dataset} {what}", err=True)
        raise typer.Exit(code=2)
    from roadscene2vec.cli.inspect_store import is_store, render_store, store_summary

    if is_store(dataset):
        try:
            summary = store_summary(dataset)
        except (RoadScene2VecError, OSError) as exc:
            typer.echo(f"error: {exc}", err=True)
            raise typer.Exit(code=1) from exc
        typer.echo(json.dumps(summary, indent=2)) if as_json else render_store(summary)
        return
    try:
        load = load_dataset(dataset, on_error=on_error, risky_threshold=risky_threshold, progress=not as_json)
    except (RoadScene2VecError, OSError) as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(code=1) from exc
    if extract_check and load.clips:
        from roadscene2vec.cli.inspect_checks import apply_extraction_checks

        load = apply_extraction_checks(load)
        if on_error == "raise" and load.skipped:
            typer.echo(f"error: {load.skipped[0].path}: {load.skipped[0].reason}", err=True)
            raise typer.Exit(code=1)
    if not load.clips and not load.skipped:
        typer.echo(
            f"error: {dataset}: no clip folders found (expected sub-folders named <integer> or "
            "<integer>_<suffix>, each with scene_raw/ and label.txt)",
            err=True,
        )
        raise typer.Exit(code=1)
    summary = dataset_summary(load)
    if as_json:
        typer.echo(json.dumps(summary, indent=2))
    else:
        _render(summary)
