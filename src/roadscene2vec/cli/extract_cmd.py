"""``rs2v extract``: clip folders -> scene-graph store (resumable; local processes or Dask).

Two sources of frames, one kind of store:

* ``--source scenes`` (default): the clips' ground-truth scene files (``scene_raw/``);
* ``--source images``: the clips' camera images (``raw_images/``) through ``--detector``
  (``oracle``, ``precomputed:FILE``, ``yolo:FILE``, ``torchvision:ARCH`` or a folder made by
  ``rs2v train-detector``) and a bird's-eye projection (``--bev``: the original's ``bev.json`` or a
  camera model; default each clip's ``rs2v/camera.json``); graphs by the same rules.

The store's manifest records the source kind (and detector, BEV, threshold, lanes, ego speed); appending to a
store made another way is refused.
"""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Any

import typer

from roadscene2vec.cli.vocabulary import (
    DEVICE_HELP,
    EGO_SPEED_HELP,
    LANES_HELP,
    ON_ERROR_DEFAULT,
    ON_ERROR_HELP,
    SCORE_THRESHOLD_DEFAULT,
    SCORE_THRESHOLD_HELP,
    EgoSpeed,
    FrameSource,
    Lanes,
    OnError,
    Preset,
    Rules,
    add_command,
)

EXAMPLES = (
    "rs2v extract -i data/ -o store/ --preset risk --workers 2",
    "rs2v extract -i data/ -o store-img/ --source images --detector oracle",
    "rs2v extract --from-store store/ -c other.yaml -o store2/",
)


def register(app: typer.Typer) -> None:
    """Add the ``extract`` command to ``app`` (``--output`` is the old spelling of ``--out``)."""
    add_command(app, "extract", extract, examples=EXAMPLES, aliases={"--output": "--out"})


def extract(
    output: Annotated[Path, typer.Option("--out", "-o", help="Store folder (created, or appended to / resumed).")],
    input_root: Annotated[Path | None, typer.Option("--input", "-i", help="Dataset root: a folder of <integer>_<suffix> clip folders.")] = None,
    from_store: Annotated[Path | None, typer.Option("--from-store", help="Instead of --input: re-extract a store's raw-frames tables (no clip JSON read) with --config/--rules.")] = None,
    config: Annotated[Path | None, typer.Option("--config", "-c", help="Extraction config YAML (ours or the original's).")] = None,
    rules: Annotated[Rules | None, typer.Option("--rules", help="Rule set: default (corrected) or compat (original).", show_default="the config's, else default")] = None,
    preset: Annotated[Preset | None, typer.Option("--preset", help="Extraction preset: default (corrected rules), compat (the original's), metres (the default rules, in metres) , risk (metres plus time-to-collision and headway relations) or risk-path (risk with TTC and headway measured as the risk labeller does; for risk and collision work). With --config: the preset the file's keys override.", show_default="default")] = None,
    workers: Annotated[int, typer.Option("--workers", min=1, help="Local worker processes (1: in this process).")] = 1,
    scheduler: Annotated[str | None, typer.Option("--scheduler", help="Dask scheduler address, tcp://host:port.")] = None,
    on_error: Annotated[OnError, typer.Option("--on-error", help=ON_ERROR_HELP)] = ON_ERROR_DEFAULT,
    limit: Annotated[int | None, typer.Option("--limit", min=1, help="Only the first N clip folders.")] = None,
    include_ignored: Annotated[bool, typer.Option("--include-ignored", help="Keep clips whose ignore.txt is non-zero.")] = False,
    overwrite: Annotated[bool, typer.Option("--overwrite", help="Delete an existing store at --out first.")] = False,
    chunk_clips: Annotated[int | None, typer.Option("--chunk-clips", min=1, help="Clips per written part file.", show_default="128 from scenes or --from-store, 32 from images")] = None,
    kinematic_features: Annotated[
        bool, typer.Option("--kinematic-features", help="Save a feature spec with ego-relative kinematics (without it: one-hot kinds only).")
    ] = False,
    source: Annotated[FrameSource, typer.Option("--source", help="scenes: ground-truth scene files; images: camera images through --detector.")] = "scenes",
    detector: Annotated[str | None, typer.Option("--detector", help="With --source images: oracle, precomputed:FILE, yolo:FILE, torchvision:ARCH, or a detector.json/folder from rs2v train-detector.")] = None,
    bev: Annotated[Path | None, typer.Option("--bev", help="With --source images: bev.json (original parameters or a camera model).", show_default="each clip's rs2v/camera.json")] = None,
    score_threshold: Annotated[float | None, typer.Option("--score-threshold", min=0.0, max=1.0, help="With --source images: " + SCORE_THRESHOLD_HELP.lower(), show_default=SCORE_THRESHOLD_DEFAULT)] = None,
    device: Annotated[str, typer.Option("--device", help="With --source images: " + DEVICE_HELP)] = "cpu",
    batch_size: Annotated[int | None, typer.Option("--batch-size", min=1, help="With --source images: images per forward pass (1 is fastest on a CPU; more on a GPU).", show_default="1")] = None,
    lanes: Annotated[Lanes | None, typer.Option("--lanes", help="With --source images: " + LANES_HELP[0].lower() + LANES_HELP[1:], show_default="auto")] = None,
    ego_speed: Annotated[EgoSpeed | None, typer.Option("--ego-speed", help="With --source images: " + EGO_SPEED_HELP[0].lower() + EGO_SPEED_HELP[1:], show_default="auto")] = None,
    debug: Annotated[bool, typer.Option("--debug", help="On a failed clip, also print the traceback of its cause.")] = False,
    max_actors_per_frame: Annotated[int, typer.Option("--max-actors-per-frame", min=1, help="Refuse clips with more road users in a frame.")] = 10_000,
    max_frames: Annotated[int, typer.Option("--max-frames", min=1, help="Refuse clips with more frames.")] = 200_000,
) -> None:
    """Extract scene graphs from every clip of a dataset into a store, from ground-truth scenes or (--source images) from camera images.

    Rerunning the same command after an interruption or a failure resumes: clips already in the store are not extracted again. A store records its source (scenes, or images with the detector and BEV); appending to a store made another way is refused.
    """  # noqa: E501 (one line: Typer keeps docstring line breaks)
    from rich.console import Console
    from rich.markup import escape

    from roadscene2vec.errors import RoadScene2VecError
    from roadscene2vec.extract import load_extraction_config
    from roadscene2vec.ingest import (
        ExtractionFailedError,
        ExtractOptions,
        extract_dataset,
        list_clip_folders,
    )
    from roadscene2vec.sources.limits import ReadLimits

    err = Console(stderr=True, soft_wrap=True)
    if (input_root is None) == (from_store is None):
        err.print("[red]error:[/red] give exactly one of --input/-i (clip folders) and --from-store (a store)", highlight=False)
        raise typer.Exit(code=2)
    if from_store is not None and source != "scenes":
        err.print("[red]error:[/red] --from-store re-extracts ground-truth raw frames; it cannot be used with --source images",
                  highlight=False)  # fmt: skip
        raise typer.Exit(code=2)
    try:
        cfg = load_extraction_config(config, rules=rules, preset=preset)
        options = ExtractOptions(
            workers=workers, scheduler=scheduler, on_error=on_error, include_ignored=include_ignored,
            limit=limit, chunk_clips=chunk_clips, overwrite=overwrite, kinematic_features=kinematic_features,
            limits=ReadLimits(max_actors_per_frame=max_actors_per_frame, max_frames=max_frames),
        )  # fmt: skip
        image_options = {"detector": detector, "bev": bev, "score_threshold": score_threshold,
                         "device": None if device == "cpu" else device,  # the default is no image option
                         "batch_size": batch_size, "lanes": lanes, "ego_speed": ego_speed}
        work_kwargs, source_info = _source_setup(source, image_options, cfg, 1 if scheduler else workers)
        folders = [] if input_root is None else list_clip_folders(input_root, limit)
    except (RoadScene2VecError, OSError) as exc:
        err.print(f"[red]error:[/red] {exc}", highlight=False)
        raise typer.Exit(code=2) from None
    report = None
    with _progress(err) as (bar, task):

        def advance(done: int, total: int, clip_id: str) -> None:
            bar.update(task, completed=done, total=total, description=f"extracting {clip_id}")

        try:
            if input_root is None:  # then from_store is set (checked above)
                assert from_store is not None
                from roadscene2vec.ingest.reextract import reextract_store

                report = reextract_store(from_store, output, cfg, options, progress=advance)
            else:
                report = extract_dataset(input_root, output, cfg, options, folders=folders, progress=advance,
                                         work_kwargs=work_kwargs, source_info=source_info)
        except KeyboardInterrupt:
            bar.stop()
            _interrupted(err, output)
            raise typer.Exit(code=130) from None
        except ExtractionFailedError as exc:
            bar.stop()
            if debug:
                import traceback

                err.print("".join(traceback.format_exception(exc.__cause__ or exc)), highlight=False, markup=False)
            err.print(f"[red]error:[/red] {escape(str(exc))}", highlight=False)
            err.print("clips before it are stored; fix the clip, or rerun with --on-error skip to record it and go on")
            raise typer.Exit(code=1) from None
        except (RoadScene2VecError, OSError) as exc:
            bar.stop()
            err.print(f"[red]error:[/red] {exc}", highlight=False)
            raise typer.Exit(code=2) from None
    _summary(Console(), report)


def _threads_per_worker(workers: int) -> int | None:
    """Torch threads of each detector process: the cores shared out (``None`` in this process alone)."""
    import os

    if workers <= 1:
        return None
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return max(1, cores // workers)


def _source_setup(source: str, image_options: dict[str, Any], cfg, workers: int = 1) -> tuple[dict[str, Any] | None, dict[str, Any]]:
    """``(work_kwargs, source_info)`` of ``extract_dataset`` for ``--source``, the image options checked.

    The BEV file is read and the detector built here, so a bad one stops the run before any clip.

    Raises:
        ConfigError: A bad --source, image options with scenes, no --detector with images, or a
            detector/BEV that cannot be used (the message names the option and the file).
    """
    from roadscene2vec.errors import ConfigError, RoadScene2VecError

    if source not in ("scenes", "images"):
        raise ConfigError(f"--source: expected 'scenes' or 'images', found {source!r}")
    given = [f"--{name.replace('_', '-')}" for name, value in image_options.items() if value is not None]
    if source == "scenes":
        if given:
            raise ConfigError(f"{', '.join(given)}: only used with --source images (this run reads ground-truth scenes)")
        return None, {"kind": "scenes"}
    if image_options["detector"] is None:
        raise ConfigError("--source images needs --detector: oracle (generated clips), precomputed:FILE.json, "
                          "yolo:FILE.onnx, torchvision:ARCH, or a detector folder from `rs2v train-detector`")
    from functools import partial

    from roadscene2vec.images.bev_camera import CameraBev
    from roadscene2vec.images.bev_loader import load_bev
    from roadscene2vec.images.pipeline import ImageSource, detector_for, read_image_clip

    bev, lanes = image_options["bev"], image_options["lanes"] or "auto"
    if lanes not in ("auto", "offsets", "markings"):
        raise ConfigError(f"--lanes: expected auto, offsets or markings, found {lanes!r}")
    image_source = ImageSource(
        image_options["detector"], bev=None if bev is None else str(bev), score_threshold=image_options["score_threshold"],
        device=image_options["device"] or "cpu", batch_size=image_options["batch_size"] or 1,
        frames_limit=cfg.frames_limit, lanes=lanes, threads=_threads_per_worker(workers),
        ego_speed=image_options.get("ego_speed") or "auto",
    ).resolved()  # fmt: skip
    if bev is not None:
        try:
            projection = load_bev(bev)
        except (RoadScene2VecError, OSError) as exc:
            raise ConfigError(f"--bev {bev}: {exc}") from exc
        if image_source.lanes == "markings" and not isinstance(projection, CameraBev):
            raise ConfigError(f"--lanes markings needs a camera-model BEV; --bev {bev} holds the original's parameters")
    try:
        detector_for(image_source)  # built once here (reused in this process; workers build their own)
    except (RoadScene2VecError, OSError) as exc:
        raise ConfigError(f"--detector {image_options['detector']}: {exc}") from exc
    return {"read_clip": partial(read_image_clip, source=image_source)}, image_source.provenance()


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

    table = Table(title=f"extracted into {report.store}", show_header=False, title_justify="left")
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
    if report.unchanged_tables:  # re-extraction: tables the new config left as they were
        taken = ", ".join(f"{name} ({n} part{'s' * (n > 1)})" for name, n in report.unchanged_tables.items())
        table.add_row("unchanged, from the source", taken)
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
