"""``rs2v calibrate-bev -i IMAGE``: BEV parameters (the original's bev.json) from lane-line points."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from roadscene2vec.cli.vocabulary import add_command


def register(app: typer.Typer) -> None:
    """Add the ``calibrate-bev`` command to ``app`` (``rs2v calibrate-bev IMAGE`` is the old form of ``--input``)."""
    add_command(app, "calibrate-bev", calibrate_bev, positional="--input", examples=(
        "rs2v calibrate-bev -i frame.jpg --left 300,700,560,420 --right 980,700,720,420 --dash 640,520,628,470 -o bev.json",
        "rs2v calibrate-bev -i frame.jpg -o bev.json --preview warped.png",
    ))


def parse_segment(name: str, text: str | None) -> tuple[float, float, float, float] | None:
    """``"x1,y1,x2,y2"`` -> four floats (``None`` stays ``None``).

    Raises:
        typer.BadParameter: Not four numbers.
    """
    if text is None:
        return None
    parts = [p.strip() for p in text.split(",")]
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != 4:
        raise typer.BadParameter(f"expected x1,y1,x2,y2 (four numbers in pixels), found {text!r}", param_hint=name)
    return values[0], values[1], values[2], values[3]


def calibrate_bev(
    image: Annotated[Path, typer.Option("--input", "-i", help="A dash-cam image of a straight, flat road.")],
    left: Annotated[str | None, typer.Option("--left", help="Two points on the ego lane's left line: x1,y1,x2,y2 (px).")] = None,
    right: Annotated[str | None, typer.Option("--right", help="Two points on its right line: x1,y1,x2,y2 (px).")] = None,
    dash: Annotated[str | None, typer.Option("--dash", help="Top and bottom end of one dashed marking: x1,y1,x2,y2 (px).")] = None,
    lane_width_ft: Annotated[float, typer.Option("--lane-width-ft", help="Distance between the two lines (ft).")] = 12.0,
    dash_length_ft: Annotated[float, typer.Option("--dash-length-ft", help="Length of one dash (ft).")] = 10.0,
    out: Annotated[Path, typer.Option("--out", "-o", help="bev.json to write.")] = Path("bev.json"),
    preview: Annotated[Path | None, typer.Option("--preview", help="Also write original | warped side by side (PNG).")] = None,
) -> None:
    """Derive the original bev.json parameters (horizon, proj_ratio, xscale, yscale) from lane lines.

    Give all three of --left, --right and --dash; without them the points are picked by clicking
    (only where a display exists).
    """
    from rich.console import Console
    from rich.table import Table

    from roadscene2vec.errors import RoadScene2VecError

    err = Console(stderr=True, soft_wrap=True)
    segments = [parse_segment("--left", left), parse_segment("--right", right), parse_segment("--dash", dash)]
    try:
        from roadscene2vec.images.bev_loader import load_bev
        from roadscene2vec.images.calibrate import calibrate
        from roadscene2vec.images.calibrate_preview import pick_points, preview_image
        from roadscene2vec.sources.original import decode_image
        from roadscene2vec.util.atomic import atomic_path

        pixels = decode_image(image)
        given = [s for s in segments if s is not None]
        if not given:
            given = pick_points(pixels)
        elif len(given) < len(segments):
            missing = [n for n, s in zip(("--left", "--right", "--dash"), segments, strict=True) if s is None]
            raise typer.BadParameter(f"give all of --left, --right and --dash (missing {', '.join(missing)})")
        h, w = pixels.shape[:2]
        result = calibrate(w, h, given[0], given[1], given[2], lane_width_ft=lane_width_ft,
                           dash_length_ft=dash_length_ft)
        result.bev.save(out)
        checked = load_bev(out)  # what we wrote must read back as the same parameters
        assert checked == result.bev
        if preview is not None:
            import cv2

            with atomic_path(preview) as tmp:
                if not cv2.imwrite(str(tmp), preview_image(pixels, result.bev, given)):
                    raise OSError(f"{preview}: OpenCV could not write the preview")
    except (RoadScene2VecError, OSError) as exc:
        err.print(f"[red]error:[/red] {exc}", highlight=False)
        raise typer.Exit(code=2) from None
    table = Table(title=f"bev parameters written to {out}", show_header=False, title_justify="left")
    table.add_column(style="bold")
    table.add_column(justify="right")
    for key, value in result.bev.to_json().items():
        table.add_row(key, str(value))
    table.add_row("horizon row (px)", f"{result.horizon_row_px:.1f}")
    table.add_row("warped lines' angle (deg)", f"{result.parallel_error_deg:.2f}")
    Console().print(table)
    if preview is not None:
        Console().print(f"preview: {preview}")
