"""Fidelity of image extraction over generated clip folders (``rs2v fidelity``).

Each clip folder must hold the ground truth (``scene_raw/``), the images (``raw_images/``) and
the ground-truth boxes (``rs2v/boxes.json``), as ``rs2v generate`` writes them. The projection is
the clip's own camera (``rs2v/camera.json``) unless a BEV file is given.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from roadscene2vec.detect.detections import Detector
from roadscene2vec.errors import SourceFormatError
from roadscene2vec.fidelity.report import FidelityFrame, FidelityReport, evaluate_frames
from roadscene2vec.images.pipeline import detect_frames, lanes_bev_for, list_image_frames


@dataclass(frozen=True, slots=True)
class FidelityOptions:
    """What to compare.

    Attributes:
        every: Compare every ``every``-th frame of each clip.
        max_occlusion: Ground-truth boxes at least this hidden are not asked for.
        max_truncation: Ground-truth boxes with more of their projection outside the image
            are not asked for.
        min_box_px: Nor boxes smaller than this [px].
        iou_threshold: Detection-to-box matching threshold.
    """

    every: int = 1
    max_occlusion: float = 0.5
    max_truncation: float = 0.8
    min_box_px: float = 4.0
    iou_threshold: float = 0.5


@dataclass
class FidelityRun:
    """A report plus the time spent per stage [s]."""

    report: FidelityReport
    seconds: dict[str, float] = field(default_factory=lambda: {"detect": 0.0, "compare": 0.0})


def clip_items(folder: Path, detector: Detector, every: int = 1, *, lanes_bev=None) -> list[FidelityFrame]:
    """Ground truth, boxes, detections (and, with ``lanes_bev``, lane lines) of every
    ``every``-th frame of one generated clip.

    Raises:
        SourceFormatError: The folder lacks ground truth, images or boxes.
    """
    from roadscene2vec.detect.boxes_sidecar import read_boxes
    from roadscene2vec.sources.original import read_clip

    folder = Path(folder)
    clip = read_clip(folder)
    boxes = read_boxes(folder)
    if boxes is None:
        raise SourceFormatError("no rs2v/boxes.json: fidelity needs generated clips with images", path=folder)
    truth = {f.frame_index: f for f in clip.frames}
    frames = [f for f in list_image_frames(folder)[::every] if f.frame_index in truth and f.frame_index in boxes]
    if not frames:
        raise SourceFormatError("no frame has ground truth, an image and boxes", path=folder)
    detections, lines = detect_frames(detector, frames, lanes_bev=lanes_bev)
    return [FidelityFrame(truth[f.frame_index], boxes[f.frame_index], d, ll)
            for f, d, ll in zip(frames, detections, lines, strict=True)]


def fidelity_of_clips(folders: Sequence[Path], detector: Detector, extractor, *, bev=None,
                      options: FidelityOptions | None = None, to_frames_config=None,
                      progress: Callable[[int, int, str], None] | None = None) -> FidelityRun:
    """Compare image extraction with ground truth over ``folders``.

    Args:
        folders: Generated clip folders.
        detector: The detector under test (``OracleDetector`` to measure projection alone).
        extractor: ``GraphExtractor`` used for both sides.
        bev: Ground projection; ``None`` uses each clip's ``rs2v/camera.json``.
        options: Comparison options.
        to_frames_config: Placement options of image extraction.
        progress: Called after each clip with ``(done, total, clip name)``.
    """
    from roadscene2vec.images.bev_loader import load_bev

    options = options or FidelityOptions()
    run = FidelityRun(FidelityReport(getattr(detector, "name", type(detector).__name__)))
    for done, folder in enumerate(folders, start=1):
        t0 = time.perf_counter()
        clip_bev = bev if bev is not None else load_bev(folder)
        items = clip_items(Path(folder), detector, options.every, lanes_bev=lanes_bev_for(clip_bev, to_frames_config))
        t1 = time.perf_counter()
        evaluate_frames(items, clip_bev, extractor, run.report,
                        to_frames_config=to_frames_config, max_occlusion=options.max_occlusion,
                        max_truncation=options.max_truncation, min_box_px=options.min_box_px,
                        iou_threshold=options.iou_threshold)
        run.seconds["detect"] += t1 - t0
        run.seconds["compare"] += time.perf_counter() - t1
        if progress is not None:
            progress(done, len(folders), Path(folder).name)
    return run
