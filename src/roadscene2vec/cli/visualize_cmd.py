"""``rs2v visualize -i CLIP``: per-frame pictures of image extraction (and an animated clip)."""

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
    add_command,
)


def register(app: typer.Typer) -> None:
    """Add the ``visualize`` command to ``app`` (``rs2v visualize CLIP`` is the old form of ``--input``)."""
    add_command(app, "visualize", visualize, positional="--input", examples=(
        "rs2v visualize -i data/3_urban --detector oracle -o pictures/ --gif clip.gif",
        "rs2v visualize -i data/3_urban --detector detector/detector.json --frame 40 --frame 41 -o pictures/",
    ))


def visualize(
    clip: Annotated[Path, typer.Option("--input", "-i", help="Clip folder with raw_images/.")],
    detector: Annotated[str, typer.Option("--detector", help="oracle, detector.json, precomputed:FILE, yolo:FILE, ...")],
    out: Annotated[Path, typer.Option("--out", "-o", help="Folder for one PNG per frame.")] = Path("visualize"),
    bev: Annotated[Path | None, typer.Option("--bev", help="BEV file.", show_default="each clip's rs2v/camera.json")] = None,
    config: Annotated[Path | None, typer.Option("--config", "-c", help="Extraction config YAML.")] = None,
    every: Annotated[int, typer.Option("--every", min=1, help="Draw every N-th frame.")] = 1,
    max_frames: Annotated[int | None, typer.Option("--max-frames", min=1, help="Draw at most N frames.")] = None,
    frames: Annotated[list[int] | None, typer.Option("--frame", help="Draw only this frame number (repeatable).")] = None,
    gif: Annotated[Path | None, typer.Option("--gif", help="Also write the frames as an animated GIF.")] = None,
    mp4: Annotated[Path | None, typer.Option("--mp4", help="Also write them as an MP4 video.")] = None,
    fps: Annotated[float, typer.Option("--fps", help="Frame rate of the animation.")] = 5.0,
    lanes: Annotated[Lanes, typer.Option("--lanes", help=LANES_HELP)] = "auto",
    score_threshold: Annotated[float | None, typer.Option(
        "--score-threshold", min=0.0, max=1.0, help=SCORE_THRESHOLD_HELP, show_default=SCORE_THRESHOLD_DEFAULT)] = None,
    device: Annotated[str, typer.Option("--device", help=DEVICE_HELP)] = "cpu",
) -> None:
    """Draw input, detections, bird's-eye projection and scene graph of each frame (headless)."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

    from roadscene2vec.errors import RoadScene2VecError

    err = Console(stderr=True, soft_wrap=True)
    try:
        import cv2

        from roadscene2vec.detect.detectors import DetectorOptions, build_detector
        from roadscene2vec.extract import GraphExtractor, load_extraction_config
        from roadscene2vec.images.bev_loader import load_bev
        from roadscene2vec.images.pipeline import run_image_clip
        from roadscene2vec.images.to_frames import ToFramesConfig
        from roadscene2vec.images.visualize import frame_picture, write_animation
        from roadscene2vec.util.atomic import atomic_path

        extractor = GraphExtractor(load_extraction_config(config))
        projection = load_bev(bev if bev is not None else clip)
        with err.status("detecting"):
            result = run_image_clip(clip, build_detector(detector, DetectorOptions(score_threshold, device)), projection,
                                    extractor, config=ToFramesConfig(lanes=lanes), every=every, max_frames=max_frames,
                                    only_frames=set(frames) if frames else None)
        assert result.graphs is not None
        graphs = result.graphs.to_frame_graphs()
        pictures = []
        with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), console=err,
                      transient=True) as bar:
            task = bar.add_task("drawing", total=len(graphs))
            for k, graph in enumerate(graphs):
                picture = frame_picture(result.frames[k].pixels(), result.detections[k], result.scene_frames[k], graph,
                                        projection, extractor.config, result.lane_lines[k])
                with atomic_path(out / f"{graph.frame_index:08d}.png") as tmp:
                    cv2.imwrite(str(tmp), picture)
                pictures.append(picture)
                bar.update(task, completed=k + 1)
        for target in (gif, mp4):
            if target is not None:
                write_animation(pictures, target, fps=fps)
    except (RoadScene2VecError, OSError) as exc:
        err.print(f"[red]error:[/red] {exc}", highlight=False)
        raise typer.Exit(code=2) from None
    Console().print(f"{len(pictures)} pictures in {out}" + "".join(f", {t}" for t in (gif, mp4) if t is not None))
