"""``rs2v generate``: simulate labelled driving clips into a clip-folder dataset (resumable)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from roadscene2vec.cli.vocabulary import add_command
from roadscene2vec.util.dask_client import SCHEDULER_HELP

EXAMPLES = (
    "rs2v generate -o data/ --clips 200 --scenario highway-lanechange,urban --workers 2",
    "rs2v generate -o data/ -c generate.yaml --seed 1 --json",
)


def register(app: typer.Typer) -> None:
    """Add the ``generate`` command to ``app``."""
    add_command(app, "generate", generate, examples=EXAMPLES)


# The options default to None so that a --config file's settings apply unless a flag is given;
# the defaults shown are GenerateConfig's (tests/cli/test_vocabulary.py checks they agree).
def generate(
    out: Annotated[Path, typer.Option("--out", "-o", help="Dataset folder (created; an interrupted run there resumes).")],
    simulator: Annotated[str | None, typer.Option("--simulator", metavar="<name>", help="Simulator: sumo or highway-env (or a plugin's name).", show_default="sumo")] = None,
    scenario: Annotated[list[str] | None, typer.Option(
        "--scenario", metavar="<name>",
        help="Scenario, repeat or comma-separate for a mix: highway-lanechange, urban; highway-env has its own.",
        show_default="highway-lanechange",
    )] = None,
    clips: Annotated[int | None, typer.Option("--clips", min=0, help="Number of clips.", show_default="10")] = None,
    seed: Annotated[int | None, typer.Option("--seed", min=0, help="Run seed; same seed, same dataset.", show_default="0")] = None,
    workers: Annotated[int | None, typer.Option("--workers", min=1, help="Worker processes.", show_default="1")] = None,
    scheduler: Annotated[str | None, typer.Option("--scheduler", help=SCHEDULER_HELP + " SUMO: workers with --nthreads 1.")] = None,
    fps: Annotated[float | None, typer.Option("--fps", help="Frames per second (Hz).", show_default="10.0")] = None,
    seconds: Annotated[float | None, typer.Option("--seconds", help="Clip length (s).", show_default="10.0")] = None,
    image_size: Annotated[str | None, typer.Option("--image-size", help="Camera image size WIDTHxHEIGHT (px).", show_default="640x360")] = None,
    no_images: Annotated[bool, typer.Option("--no-images", help="Frames and labels only (no images, no boxes).")] = False,
    no_topdown: Annotated[bool, typer.Option("--no-topdown", help="Skip the bird's-eye views.")] = False,
    risky_share: Annotated[float | None, typer.Option(
        "--risky-share", min=0.0, max=1.0, help="Share of clips with injected unsafe behaviour.", show_default="0.5",
    )] = None,
    collision_share: Annotated[float | None, typer.Option(
        "--collision-share", min=0.0, max=1.0,
        help="Share of clips asked to collide (severity 3); with --near-miss-share, severities by exact shares.",
    )] = None,
    near_miss_share: Annotated[float | None, typer.Option(
        "--near-miss-share", min=0.0, max=1.0, help="Share of clips given a near-miss injection (severity 2).",
    )] = None,
    collision_retries: Annotated[int | None, typer.Option(
        "--collision-retries", min=0, max=10,
        help="Re-simulate a clip asked to collide that did not, with derived seeds, up to N times.", show_default="0",
    )] = None,
    injection: Annotated[list[str] | None, typer.Option(
        "--injection", metavar="<kind>", help="Restrict injections to these kinds (repeatable)."
    )] = None,
    cache_dir: Annotated[Path | None, typer.Option("--cache-dir", help="Cache of built road networks.")] = None,
    config_file: Annotated[Path | None, typer.Option(
        "--config", "-c", help="YAML file with generate settings (flags given on the command line win)."
    )] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the run report as JSON to stdout instead of tables.")] = False,
) -> None:
    """Generate a dataset of clips with risk and collision labels (original folder layout)."""
    from rich.console import Console
    from rich.markup import escape

    from roadscene2vec.errors import ConfigError, RoadScene2VecError
    from roadscene2vec.generate import GenerateConfig, generate_dataset
    from roadscene2vec.generate.config import parse_image_size
    from roadscene2vec.generate.runner import check_resumable, check_run

    console = Console(stderr=True)
    try:
        settings = _file_settings(config_file) if config_file is not None else {}
        given = {
            "simulator": simulator, "clips": clips, "seed": seed, "workers": workers, "fps_hz": fps,
            "duration_s": seconds, "risky_share": risky_share, "cache_dir": cache_dir,
            "image_size": parse_image_size(image_size) if image_size is not None else None,
            "scenarios": tuple(n.strip() for item in scenario for n in item.split(",") if n.strip()) if scenario else None,
            "injections": tuple(injection) if injection else None,
            "collision_share": collision_share, "near_miss_share": near_miss_share,
            "collision_retries": collision_retries,
        }
        settings.update({k: v for k, v in given.items() if v is not None}, out_dir=out)
        if no_images:
            settings.update(images=False, topdown=False)
        elif no_topdown:
            settings["topdown"] = False
        config = GenerateConfig.from_mapping(settings)
        check_run(config)  # bad settings fail before the progress bar appears
        check_resumable(config)  # before the bar: a rerun with another seed or other settings
        if scheduler and workers not in (None, 1):
            raise ConfigError("--workers: the cluster decides with --scheduler, found --workers "
                              f"{workers}; drop one of them")
        report = _run(config, console, generate_dataset, scheduler)
    except RoadScene2VecError as exc:
        console.print(f"[red]error:[/red] {escape(str(exc))}")
        raise typer.Exit(code=2) from exc
    except OSError as exc:
        console.print(f"[red]error:[/red] {escape(str(exc))}")
        raise typer.Exit(code=1) from exc
    except KeyboardInterrupt:
        console.print("[yellow]interrupted[/yellow]: finished clips are kept; rerun the same command to resume")
        raise typer.Exit(code=130) from None
    warnings = injection_warnings(report, config.duration_s)
    if as_json:
        typer.echo(json.dumps({**report.to_json(), "warnings": warnings}, indent=2))
    else:
        _print_summary(console, report)
    for warning in warnings:  # after the label-balance table it explains
        console.print(f"[yellow]warning:[/yellow] {escape(warning)}")
    if report.failed:
        raise typer.Exit(code=1)


def injection_warnings(report, duration_s: float) -> list[str]:
    """Warnings about this run's injected clips: all of them came out safe.

    Args:
        report: The ``GenerateReport`` of the run.
        duration_s: Clip length [s] (named in the hint: too short a clip leaves an injection no
            time to act).
    """
    injected = [o for o in report.outcomes if o.status == "written" and o.severity > 0]
    if not injected or any(o.outcome != "safe" for o in injected):
        return []
    return [f"all {len(injected)} clip(s) with an injected unsafe behaviour came out safe (risk score below 3); "
            f"the clips may be too short for the injection to act (--seconds {duration_s:g}); try longer clips"]


def _file_settings(path: Path) -> dict:
    from roadscene2vec.errors import ConfigError
    from roadscene2vec.util.safe_load import load_yaml

    data = load_yaml(path) or {}  # size/depth limits, duplicate keys refused
    if not isinstance(data, dict):
        raise ConfigError(f"--config {path}: expected a mapping of settings, found {type(data).__name__}")
    return dict(data.get("generate", data))


def _run(config, console, generate_dataset, scheduler: str | None = None):
    from rich.markup import escape
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    counts = {"safe": 0, "risky": 0, "near_miss": 0, "collision": 0, "existing": 0, "failed": 0}
    columns = (TextColumn("[bold]generate"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
               TextColumn("{task.description}"))
    with Progress(*columns, console=console, transient=False) as bar:
        task = bar.add_task("", total=config.clips)

        def on_clip(outcome) -> None:
            key = outcome.outcome if outcome.status == "written" else outcome.status
            counts[key] = counts.get(key, 0) + 1
            text = " ".join(f"{k}={v}" for k, v in counts.items() if v)
            bar.update(task, advance=1, description=text)
            if outcome.status == "failed":
                console.print(f"[red]clip {outcome.clip_id} failed[/red]: {escape(outcome.error)}")

        return generate_dataset(config, progress=on_clip, scheduler=scheduler)


def _print_summary(console, report) -> None:
    from rich.table import Table

    table = Table(title=f"label balance of the clips written to {report.out_dir}")
    table.add_column("scenario")
    for name in ("safe", "risky", "near_miss", "collision"):
        table.add_column(name, justify="right")
    for scenario, counts in sorted(report.label_balance().items()):
        table.add_row(scenario, *(str(counts[k]) for k in ("safe", "risky", "near_miss", "collision")))
    console.print(table)
    console.print(
        f"written {report.count('written')}, already there {report.count('existing')}, "
        f"failed {report.count('failed')} in {report.elapsed_s:.1f} s ({report.clips_per_minute:.1f} clips/min)"
    )
