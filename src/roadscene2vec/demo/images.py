"""The demo's image step: scene graphs built from the dash-cam images, compared with ground truth.

No pretrained detector exists offline and training one takes about an hour on a CPU, so the demo
uses the oracle detector (the generator's ground-truth boxes): what it measures is the
bird's-eye projection, footprint fitting, tracking and lane finding, i.e. the image path minus
detection error. ``scripts/fidelity-highway.sh`` trains a detector and measures both.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, cast

from roadscene2vec.util.atomic import atomic_path, write_json


def _with_images(folders: Sequence[Path]) -> list[Path]:
    return [f for f in folders if (f / "rs2v" / "camera.json").is_file() and any((f / "raw_images").glob("*"))]


def image_fidelity(data_dir: Path, clip_ids: Sequence[str], out_dir: Path, *, every: int = 5,
                   max_clips: int = 20, picture_at: tuple[str, int] | None = None) -> dict[str, Any]:
    """Oracle image extraction on ``clip_ids`` vs their ground-truth graphs; one visualizer picture.

    Args:
        data_dir: Dataset folder of the clips.
        clip_ids: Clips to compare (the demo passes its test clips).
        out_dir: Writes ``fidelity_oracle.json`` and ``visualizer_<clip>_<frame>.png`` here.
        every: Compare every N-th frame.
        max_clips: At most this many clips.
        picture_at: ``(clip_id, frame)`` to draw (default: the frame with the most road users
            within 40 m in view, so that the picture shows relations).

    Returns:
        Headline figures: ``frames``, ``edge_f1``, ``node_recall``, ``node_precision``,
        ``median_position_error_m`` by distance band, ``picture`` (path or ``None``); empty when no
        clip has camera images.
    """
    from roadscene2vec.detect.detectors import build_detector
    from roadscene2vec.extract import GraphExtractor, load_extraction_config
    from roadscene2vec.fidelity.run import FidelityOptions, fidelity_of_clips

    folders = _with_images([Path(data_dir) / c for c in clip_ids])[:max_clips]
    if not folders:
        return {}
    extractor = GraphExtractor(load_extraction_config())
    detector = build_detector("oracle")
    run = fidelity_of_clips(folders, detector, extractor, options=FidelityOptions(every=every))
    report = run.report.to_json()
    out_dir.mkdir(parents=True, exist_ok=True)
    write_json(out_dir / "fidelity_oracle.json", {"clips": [f.name for f in folders], "every": every, **report})
    edges, nodes = report["edges"].get("all", {}), report["nodes"].get("all", {})
    frame: int | None
    if picture_at and (Path(data_dir) / picture_at[0]) in folders:
        clip, frame = picture_at
    else:
        clip, frame = _busiest_frame(folders, extractor.config.frames_limit)
    return {
        "clips": len(folders),
        "frames": report["frames"],
        "edge_f1": edges.get("f1"),
        "node_precision": nodes.get("precision"),
        "node_recall": nodes.get("recall"),
        "median_position_error_m": {band: row["median"] for band, row in report["position_error_m"].items()},
        "picture": _picture(Path(data_dir) / clip, frame, detector, extractor, out_dir),
    }


def _busiest_frame(folders: Sequence[Path], frames_limit: int | None) -> tuple[str, int | None]:
    """The ``(clip_id, frame)`` with the most clearly visible road users within 40 m."""
    from roadscene2vec.detect.boxes_sidecar import read_boxes
    from roadscene2vec.images.pipeline import list_image_frames

    best, where = -1, (folders[0].name, cast(int | None, None))
    for folder in folders:
        boxes = read_boxes(folder) or {}
        for frame in list_image_frames(folder, frames_limit):
            near = sum(1 for b in boxes.get(frame.frame_index, ()) if b.kind not in ("traffic_light", "sign")
                       and b.occlusion < 0.5 and b.distance_m < 40.0)
            if near > best:
                best, where = near, (folder.name, frame.frame_index)
    return where


def _picture(folder: Path, frame: int | None, detector, extractor, out_dir: Path) -> Path | None:
    """The visualizer picture (image, boxes, bird's-eye, graph) of one frame of ``folder``."""
    import cv2

    from roadscene2vec.images.bev_loader import load_bev
    from roadscene2vec.images.pipeline import list_image_frames, run_image_clip
    from roadscene2vec.images.visualize import frame_picture

    frames = [f.frame_index for f in list_image_frames(folder, extractor.config.frames_limit)]
    if not frames:
        return None
    chosen = frame if frame in frames else frames[len(frames) // 2]
    bev = load_bev(folder)
    result = run_image_clip(folder, detector, bev, extractor, only_frames={chosen})
    if result.graphs is None or not result.scene_frames:
        return None
    graph = result.graphs.to_frame_graphs()[0]
    picture = frame_picture(result.frames[0].pixels(), result.detections[0], result.scene_frames[0], graph, bev,
                            extractor.config, result.lane_lines[0])
    path = out_dir / f"visualizer_{folder.name}_{chosen}.png"
    with atomic_path(path) as tmp:
        cv2.imwrite(str(tmp), picture)
    return path
