"""``rs2v extract``: clip folders -> scene-graph store (resumable; local processes or Dask)."""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path
from typing import Annotated

import typer


def register(app: typer.Typer) -> None:
    """Add the ``extract`` command to ``app``."""
    app.command("extract")(extract)


def extract(
    input_root: Annotated[Path, typer.Option("--input", help="Dataset root: a folder of <integer>_<suffix> clip folders.")],
    output: Annotated[Path, typer.Option("--output", help="Store folder (created, or appended to / resumed).")],
    config: Annotated[Path | None, typer.Option("--config", help="Extraction config YAML (ours or the original's).")] = None,
    rules: Annotated[str | None, typer.Option("--rules", help="Rule set: default (corrected) or compat (original).")] = None,
    workers: Annotated[int, typer.Option("--workers", min=1, help="Local worker processes (1: in this process).")] = 1,
    scheduler: Annotated[str | None, typer.Option("--scheduler", help="Dask scheduler address, tcp://host:port.")] = None,
    on_error: Annotated[str, typer.Option("--on-error", help="raise: stop at a bad clip; skip: record it and go on.")] = "raise",
    limit: Annotated[int | None, typer.Option("--limit", min=0, help="Only the first N clip folders.")] = None,
    include_ignored: Annotated[bool, typer.Option("--include-ignored", help="Keep clips whose ignore.txt is non-zero.")] = False,
    overwrite: Annotated[bool, typer.Option("--overwrite", help="Delete an existing store at --output first.")] = False,
    chunk_clips: Annotated[int, typer.Option("--chunk-clips", min=1, help="Clips per written part file.")] = 32,
    kinematic_features: Annotated[
        bool, typer.Option("--kinematic-features", help="Save a feature spec with ego-relative kinematics (default: one-hot kinds).")
    ] = False,
) -> None:
    """Extract scene graphs from every clip of a dataset into a store.

    Rerunning the same command after an interruption or a failure resumes: clips already in the store are not extracted again.
    """  # noqa: E501 (one line: Typer keeps docstring line breaks)
    from rich.console import Console

    from roadscene2vec.errors import RoadScene2VecError
    from roadscene2vec.extract import load_extraction_config
    from roadscene2vec.store.pipeline import (
        ExtractionFailedError,
        ExtractOptions,
        extract_dataset,
        list_clip_folders,
    )

    err = Console(stderr=True, soft_wrap=True)
    try:
        cfg = load_extraction_config(config, rules=rules)  # type: ignore[arg-type]
        options = ExtractOptions(
            workers=workers, scheduler=scheduler, on_error=on_error, include_ignored=include_ignored,  # type: ignore[arg-type]
            limit=limit, chunk_clips=chunk_clips, overwrite=overwrite, kinematic_features=kinematic_features,
        )  # fmt: skip
        folders = list_clip_folders(input_root, limit)
    except (RoadScene2VecError, OSError) as exc:
        err.print(f"[red]error:[/red] {exc}", highlight=False)
        raise typer.Exit(code=2) from None
    report = None
    with _progress(err) as (bar, task):

        def advance(done: int, total: int, clip_id: str) -> None:
            bar.update(task, completed=done, total=total, description=f"extracting {clip_id}")

        try:
            report = extract_dataset(input_root, output, cfg, options, folders=folders, progress=advance)
        except KeyboardInterrupt:
            bar.stop()
            _interrupted(err, output)
            raise typer.Exit(code=130) from None
        except ExtractionFailedError as exc:
            bar.stop()
            err.print(f"[red]error:[/red] {exc}", highlight=False)
            err.print("clips before it are stored; fix the clip, or rerun with --on-error skip to record it and go on")
            raise typer.Exit(code=1) from None
        except (RoadScene2VecError, OSError) as exc:
            bar.stop()
            err.print(f"[red]error:[/red] {exc}", highlight=False)
            raise typer.Exit(code=2) from None
    _summary(Console(), report)


@contextmanager
def _progress(console):
    """A Rich progress bar on ``console``; yields ``(progress, task)``."""
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    progress = Progress(
        TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
        TimeRemainingColumn(), console=console, transient=True,
    )  # fmt: skip
    with progress:
        yield progress, progress.add_task("listing clips", total=None)


def _interrupted(console, output: Path) -> None:
    from roadscene2vec.store import read_manifest

    try:
        clips = read_manifest(output).counts()["clips"]
    except (OSError, ValueError):
        clips = 0
    console.print(
        f"[yellow]interrupted[/yellow]: {clips} clips are committed in {output}; rerun the same command to resume",
        highlight=False,
    )


def _summary(console, report) -> None:
    from rich.table import Table

    table = Table(title=f"store {report.store}", show_header=False, title_justify="left")
    table.add_column(style="bold")
    table.add_column(justify="right")
    rows = [
        ("clip folders", report.folders),
        ("already stored (resumed)", report.already_stored),
        ("clips written", report.written),
        ("frames", report.frames),
        ("nodes", report.nodes),
        ("edges", report.edges),
        ("skipped", len(report.skipped)),
        ("seconds", f"{report.seconds:.1f}"),
    ]
    for name, value in rows:
        table.add_row(name, str(value))
    counts = report.store_counts
    table.add_row("store total", f"{counts.get('clips', 0)} clips, {counts.get('frames', 0)} frames, {counts.get('parts', 0)} parts")
    console.print(table)
    if report.skipped:
        reasons: dict[str, list[str]] = {}
        for skip in report.skipped:
            reasons.setdefault(skip.reason.split(":", 1)[0], []).append(skip.clip_id)
        for reason, ids in reasons.items():
            shown = ", ".join(ids[:5]) + (f" (+{len(ids) - 5} more)" if len(ids) > 5 else "")
            console.print(f"skipped [bold]{reason}[/bold]: {len(ids)} ({shown})", highlight=False)
        console.print(f"reasons are in {report.store / 'manifest.json'} under \"skipped\"", highlight=False)
    for note in report.recovered:
        console.print(f"recovered: {note}", highlight=False)
