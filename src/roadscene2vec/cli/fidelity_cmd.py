"""``rs2v fidelity``: image extraction against the ground-truth graphs of generated clips."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from roadscene2vec.cli.vocabulary import (
    DEVICE_HELP,
    LANES_HELP,
    SCORE_THRESHOLD_DEFAULT,
    SCORE_THRESHOLD_HELP,
    Lanes,
    Rules,
    add_command,
)


def register(app: typer.Typer) -> None:
    """Add the ``fidelity`` command to ``app`` (``--json PATH`` is the old spelling of ``--json-out PATH``)."""
    add_command(app, "fidelity", fidelity, value_aliases={"--json": "--json-out"}, examples=(
        "rs2v fidelity -i data/ --detector oracle --detector detector/detector.json --json-out fidelity.json",
        "rs2v fidelity -i data/ --limit 10 --every 2 --json",
    ))


def _num(value, percent: bool = True) -> str:
    if value is None or value != value:
        return "-"
    return f"{100 * value:.1f}" if percent else f"{value:.2f}"


def _label(spec: str) -> str:
    """A short column name for a detector spec (``trained/detector.json`` -> ``trained``)."""
    path = Path(spec)
    if ":" in spec or spec == "oracle":
        return spec if len(spec) <= 24 else "..." + spec[-21:]
    if path.name == "detector.json":
        return path.parent.name or path.stem
    return path.stem if path.suffix else path.name  # a detector folder: its name


def print_reports(console, reports: list[dict]) -> None:
    """Rich tables of :meth:`FidelityReport.to_json` summaries, one column group per detector."""
    from rich.table import Table

    from roadscene2vec.fidelity.report import PAIR_GROUPS

    names = [r["detector"] for r in reports]
    sections = (
        ("nodes", "kind", ("precision", "recall"), True, "count"),
        ("edges", "relation", ("precision", "recall", "f1"), True, "count"),
        ("position_error_m", "distance band", ("median", "p90"), False, "count"),
    )
    titles = {"nodes": "nodes: precision P / recall R (%)", "edges": "relation edges: precision P / recall R / F1 (%)",
              "position_error_m": "position error of matched nodes (m): median / 90th percentile"}
    short = {"precision": "P", "recall": "R", "f1": "F1", "median": "median", "p90": "p90"}
    for key, label, fields, percent, count in sections:
        table = Table(title=titles[key], title_justify="left")
        table.add_column(label, no_wrap=True)
        table.add_column("n (truth)", justify="right")
        for name in names:
            for f in fields:
                table.add_column(f"{name}\n{short[f]}", justify="right", overflow="fold")
        rows = []
        totals = ("all", *PAIR_GROUPS)
        for r in reports:
            rows += [k for k in r[key] if k not in rows and k not in totals]
        if key != "position_error_m":  # bands keep their order; kinds and relations by frequency
            rows.sort(key=lambda k: -max(r[key].get(k, {}).get(count) or 0 for r in reports))
        rows += [t for t in totals if any(t in r[key] for r in reports)]
        for row in rows:
            counts = [r[key][row][count] for r in reports if row in r[key]]
            cells = [str(max(counts) if counts else 0)]
            for r in reports:
                entry = r[key].get(row, {})
                cells += [_num(entry.get(f), percent) for f in fields]
            table.add_row(row, *cells, style="bold" if row == "all" else None)
        console.print(table)
    for r in reports:
        console.print(f"{r['detector']}: {r['frames']} frames; {r.get('seconds', {})}", highlight=False)
        lanes = r.get("lanes") or {}
        if lanes.get("ego_lane_from_left_accuracy") is not None:
            console.print(f"  lanes: the ego's lane (counted from the left) right in "
                          f"{_num(lanes['ego_lane_from_left_accuracy'])} % of the frames, the number of lanes in "
                          f"{_num(lanes['lane_count_accuracy'])} %", highlight=False)


def fidelity(
    input_root: Annotated[Path, typer.Option("--input", "-i", help="Generated dataset (scene_raw, raw_images, rs2v/boxes.json).")],
    detectors: Annotated[list[str] | None, typer.Option(
        "--detector", help="oracle, detector.json, precomputed:FILE, yolo:FILE, torchvision:ARCH; "
                           "repeat to compare several.", show_default="oracle")] = None,
    bev: Annotated[Path | None, typer.Option("--bev", help="BEV file.", show_default="each clip's rs2v/camera.json")] = None,
    config: Annotated[Path | None, typer.Option("--config", "-c", help="Extraction config YAML (both sides use it).")] = None,
    rules: Annotated[Rules | None, typer.Option("--rules", help="Rule set: default (corrected) or compat (original).", show_default="the config's, else default")] = None,
    lanes: Annotated[Lanes, typer.Option("--lanes", help=LANES_HELP)] = "auto",
    every: Annotated[int, typer.Option("--every", min=1, help="Compare every N-th frame.")] = 1,
    limit: Annotated[int | None, typer.Option("--limit", min=1, help="Only the first N clips.")] = None,
    score_threshold: Annotated[float | None, typer.Option(
        "--score-threshold", min=0.0, max=1.0, help=SCORE_THRESHOLD_HELP, show_default=SCORE_THRESHOLD_DEFAULT)] = None,
    device: Annotated[str, typer.Option("--device", help=DEVICE_HELP)] = "cpu",
    batch_size: Annotated[int, typer.Option("--batch-size", min=1, help="Images per forward pass (1 is fastest on a CPU; more on a GPU).")] = 1,
    json_out: Annotated[Path | None, typer.Option("--json-out", help="Also write the figures to this JSON file.")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the figures as JSON to stdout instead of tables.")] = False,
) -> None:
    """Compare image extraction with ground-truth extraction on the same frames.

    Prints node precision/recall by kind, position error by distance band and relation-edge
    precision/recall/F1 by relation, for every --detector. The oracle (ground-truth boxes)
    isolates the error of the projection and lane estimation from the detector's.
    """
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from roadscene2vec.errors import RoadScene2VecError

    err = Console(stderr=True, soft_wrap=True)
    reports = []
    try:
        from roadscene2vec.detect.detectors import DetectorOptions, build_detector
        from roadscene2vec.detect.recipe import clip_folders
        from roadscene2vec.extract import GraphExtractor, load_extraction_config
        from roadscene2vec.fidelity.run import FidelityOptions, fidelity_of_clips
        from roadscene2vec.images.bev_loader import load_bev
        from roadscene2vec.images.to_frames import ToFramesConfig
        from roadscene2vec.util.atomic import write_json

        extractor = GraphExtractor(load_extraction_config(config, rules=rules))
        folders = clip_folders(input_root)[:limit]
        if not folders:
            raise FileNotFoundError(f"{input_root}: no clip folders")
        projection = load_bev(bev) if bev is not None else None
        placement = ToFramesConfig(lanes=lanes)
        for spec in detectors or ["oracle"]:
            detector = build_detector(spec, DetectorOptions(score_threshold, device, batch_size))
            progress = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                                TimeElapsedColumn(), console=err, transient=True)
            with progress:
                task = progress.add_task(f"{spec}", total=len(folders))

                def advance(done: int, total: int, name: str, bar=progress, task=task, spec=spec) -> None:
                    bar.update(task, completed=done, description=f"{spec} {name}")

                run = fidelity_of_clips(folders, detector, extractor, bev=projection,
                                        options=FidelityOptions(every=every), to_frames_config=placement,
                                        progress=advance)
            summary = run.report.to_json()
            summary["detector"] = _label(spec)
            summary["seconds"] = {k: round(v, 2) for k, v in run.seconds.items()}
            reports.append(summary)
        figures = {"input": str(input_root), "clips": len(folders), "every": every, "reports": reports}
        if json_out is not None:
            write_json(json_out, figures)
    except (RoadScene2VecError, OSError) as exc:
        err.print(f"[red]error:[/red] {exc}", highlight=False)
        raise typer.Exit(code=2) from None
    if as_json:
        import json

        typer.echo(json.dumps(figures, indent=2, allow_nan=False))
    else:
        print_reports(Console(), reports)
