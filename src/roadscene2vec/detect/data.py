"""Training samples for the detector: rendered images with their ground-truth boxes.

Three sources, all giving :class:`DetectorSample`:

* :func:`samples_from_clips` - generated clip folders (``raw_images/`` + ``rs2v/boxes.json``),
  i.e. the output of ``rs2v generate``;
* :func:`simulated_samples` - SUMO clips simulated and rendered in memory (what the generator
  does, without writing files);
* :func:`example_samples` - the renderer's hand-built highway and urban scenes with random
  traffic (no simulator; fast, for tests).

Boxes of objects hidden by at least ``max_occlusion`` or smaller than ``min_box_px`` are left out
of the targets: a detector cannot be asked to find what it cannot see.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roadscene2vec.detect.detections import DETECTION_KINDS
from roadscene2vec.errors import SourceFormatError


@dataclass(frozen=True, slots=True, eq=False)
class DetectorSample:
    """One training image.

    Attributes:
        image: ``[H, W, 3]`` uint8 BGR.
        boxes_xyxy_px: float32 ``[K, 4]``.
        labels: ``K`` detection kinds.
    """

    image: np.ndarray
    boxes_xyxy_px: np.ndarray
    labels: tuple[str, ...]


def keep_box(kind: str, xyxy: Sequence[float], occlusion: float, *, kinds: Sequence[str],
             min_box_px: float, max_occlusion: float, truncation: float = 0.0, max_truncation: float = 1.0) -> bool:
    """Whether a ground-truth box counts (known kind, visible and inside the image enough, large enough)."""
    x0, y0, x1, y1 = xyxy
    return (kind in kinds and occlusion < max_occlusion and truncation <= max_truncation
            and min(x1 - x0, y1 - y0) >= min_box_px)


def _sample(image: np.ndarray, boxes: Iterable, kinds: Sequence[str], min_box_px: float,
            max_occlusion: float) -> DetectorSample:
    kept = [b for b in boxes if keep_box(b.kind, b.xyxy_px, b.occlusion, kinds=kinds, min_box_px=min_box_px,
                                         max_occlusion=max_occlusion)]
    xyxy = np.array([b.xyxy_px for b in kept], dtype=np.float32).reshape(-1, 4)
    return DetectorSample(image, xyxy, tuple(b.kind for b in kept))


def jpeg_roundtrip(image: np.ndarray, quality: int = 90) -> np.ndarray:
    """Encode and decode as JPEG, so in-memory renders look like the generator's files."""
    import cv2

    ok, buffer = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    decoded = cv2.imdecode(buffer, cv2.IMREAD_COLOR) if ok else None
    return image if decoded is None else np.asarray(decoded)


def samples_from_clips(folders: Sequence[Path], *, kinds: Sequence[str] = DETECTION_KINDS, min_box_px: float = 4.0,
                       max_occlusion: float = 0.5, every: int = 1) -> Iterator[DetectorSample]:
    """Samples of generated clip folders (every ``every``-th frame that has an image and boxes).

    Raises:
        SourceFormatError: A folder has images but no ``rs2v/boxes.json``.
    """
    from roadscene2vec.detect.boxes_sidecar import read_boxes
    from roadscene2vec.sources.original import decode_image, list_images
    from roadscene2vec.sources.original.images import RAW_IMAGES

    for folder in folders:
        images = list_images(Path(folder) / RAW_IMAGES, check=False)
        if not images:
            continue
        boxes = read_boxes(folder)
        if boxes is None:
            raise SourceFormatError("no rs2v/boxes.json: the clip has no ground-truth boxes to train on "
                                    "(generate it with images)", path=folder)
        for position, (frame, path) in enumerate(images.items()):
            if position % every or frame not in boxes:
                continue
            yield _sample(decode_image(path), boxes[frame], kinds, min_box_px, max_occlusion)


def _render(frame, road, camera, kinds, min_box_px, max_occlusion, jpeg_quality) -> DetectorSample:
    from roadscene2vec.render import render_camera

    out = render_camera(frame, road, camera)
    image = jpeg_roundtrip(out.image, jpeg_quality) if jpeg_quality else out.image
    return _sample(image, out.boxes, kinds, min_box_px, max_occlusion)


def example_samples(num_images: int, *, seed: int = 0, camera=None, kinds: Sequence[str] = DETECTION_KINDS,
                    min_box_px: float = 4.0, max_occlusion: float = 0.5, jpeg_quality: int | None = 90
                    ) -> list[DetectorSample]:
    """Renders of the hand-built example scenes: random highway traffic, and the urban crossroads
    every fourth image (ego moved along its approach)."""
    from dataclasses import replace

    from roadscene2vec.render import CameraModel
    from roadscene2vec.render.example_scenes import highway_scene, urban_scene
    from roadscene2vec.types import LightState

    camera = camera or CameraModel()
    rng = np.random.default_rng(seed)
    out = []
    for index in range(num_images):
        if index % 4 == 3:
            frame, road = urban_scene(LightState.RED if rng.random() < 0.5 else LightState.GREEN)
            x, y, z = frame.ego.position_m
            ego = replace(frame.ego, position_m=(x + float(rng.uniform(-6.0, 6.0)), y, z))
            frame = replace(frame, ego=ego)
        else:
            frame, road = highway_scene(int(rng.integers(4, 22)), int(rng.integers(0, 2**31)),
                                        float(rng.uniform(-300.0, 300.0)))
        out.append(_render(frame, road, camera, kinds, min_box_px, max_occlusion, jpeg_quality))
    return out


def simulated_samples(num_clips: int, *, scenario: str = "highway-lanechange", seed: int = 0, every: int = 5,
                      duration_s: float = 10.0, fps_hz: float = 10.0, camera=None,
                      kinds: Sequence[str] = DETECTION_KINDS, min_box_px: float = 4.0, max_occlusion: float = 0.5,
                      jpeg_quality: int | None = 90, cache_dir: Path | None = None) -> Iterator[DetectorSample]:
    """Renders of SUMO clips simulated in memory (every ``every``-th frame)."""
    from roadscene2vec.render import CameraModel
    from roadscene2vec.sources.protocol import ClipRequest
    from roadscene2vec.sources.sumo import SumoSimulator

    camera = camera or CameraModel()
    simulator = SumoSimulator(cache_dir=cache_dir)
    seeds = np.random.SeedSequence(seed).generate_state(num_clips)
    for number, clip_seed in enumerate(seeds.tolist(), start=1):
        sim = simulator.simulate(ClipRequest(number, scenario, int(clip_seed), fps_hz=fps_hz, duration_s=duration_s))
        for frame in sim.clip.frames[::every]:
            yield _render(frame, sim.road_map, camera, kinds, min_box_px, max_occlusion, jpeg_quality)
