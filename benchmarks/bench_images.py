"""Image-extraction throughput at 640x360 on the CPU: detection, projection, graph building.

Renders ``--frames`` dash-cam frames of simulated SUMO highway traffic (or takes the images of a
generated dataset with ``--input``), then runs the image pipeline stage by stage:

* **detect**: the detector on every frame, batched (``--batch-size``) and, as the baseline, one
  image per call (batch size 1), decoding included;
* **lane lines**: the lane-marking search of :mod:`roadscene2vec.images.lane_markings`;
* **project**: detections -> frames (footprint fit, lanes from lane lines);
* **graphs**: the extractor on all frames at once.

Prints frames/s of each stage and of the whole pipeline, and the batched/unbatched ratio of the
detector (each timed ``--repeats`` times, interleaved, best run kept: the machine is shared). Without ``--detector`` a randomly initialised detector of the default architecture is
timed (the cost of a forward pass does not depend on the weights, but the number of boxes it
outputs does; pass the trained detector.json for representative projection and graph times).
Run: ``python benchmarks/bench_images.py --detector detector.json`` (``--quick`` for 16 frames).
Figures vary with the machine and its load; the ratios are the point.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np


def rendered_frames(count: int, seed: int) -> list[np.ndarray]:
    """``count`` BGR images of simulated highway traffic (JPEG-like, 640x360)."""
    from roadscene2vec.detect.data import simulated_samples

    clips = max(1, count // 10)
    images = [s.image for s in simulated_samples(clips, seed=seed, every=max(1, 100 // (count // clips + 1)))]
    return (images * (count // max(len(images), 1) + 1))[:count]


def dataset_frames(root: Path, count: int) -> list[np.ndarray]:
    """The first ``count`` images of a generated dataset."""
    from roadscene2vec.detect.recipe import clip_folders
    from roadscene2vec.images.pipeline import list_image_frames

    frames = [f for folder in clip_folders(root) for f in list_image_frames(folder)][:count]
    return [f.pixels() for f in frames]


def timed(fn):
    start = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--detector", help="detector.json from rs2v train-detector (default: untrained)")
    parser.add_argument("--input", type=Path, help="generated dataset to take images from")
    parser.add_argument("--frames", type=int, default=64)
    parser.add_argument("--batch-size", type=int, default=8)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    count = 16 if args.quick else args.frames

    import torch

    from roadscene2vec.detect.detections import DETECTION_KINDS
    from roadscene2vec.detect.detectors import (
        InferenceOptions,
        ModelSpec,
        TorchvisionDetector,
        build_model,
        load_detector,
    )
    from roadscene2vec.extract import GraphExtractor, load_extraction_config
    from roadscene2vec.images.bev_camera import CameraBev
    from roadscene2vec.images.lane_markings import find_lane_lines
    from roadscene2vec.images.to_frames import detections_to_frames
    from roadscene2vec.render import CameraModel

    torch.set_num_threads(args.threads)
    images = dataset_frames(args.input, count) if args.input else rendered_frames(count, args.seed)
    bev = CameraBev.from_camera_model(CameraModel())
    extractor = GraphExtractor(load_extraction_config())

    def detector(batch_size: int):
        options = InferenceOptions(score_threshold=0.5, batch_size=batch_size)
        if args.detector:
            return load_detector(args.detector, options=options)
        spec = ModelSpec(class_names=("__background__", *DETECTION_KINDS))
        return TorchvisionDetector(build_model(spec), spec, [None, *DETECTION_KINDS], options, "untrained")

    batched, single = detector(args.batch_size), detector(1)
    batched.detect_images(images[:args.batch_size])  # warm-up (allocator, MKL-DNN primitives)
    single.detect_images(images[:1])
    t_batched = t_single = float("inf")
    for _ in range(1 if args.quick else args.repeats):
        detections, t = timed(lambda: batched.detect_images(images))
        t_batched = min(t_batched, t)
        t_single = min(t_single, timed(lambda: single.detect_images(images))[1])
    lines, t_lines = timed(lambda: [find_lane_lines(i, bev, d.boxes_xyxy_px) for i, d in zip(images, detections, strict=True)])
    frames, t_project = timed(lambda: detections_to_frames(detections, bev, list(range(len(images))), None, None, lines))
    graphs, t_graphs = timed(lambda: extractor.extract_frames(frames))
    total = t_batched + t_lines + t_project + t_graphs

    n = len(images)
    print(f"{n} frames 640x360, {args.threads} threads, detector {batched.name}, "
          f"{sum(len(d) for d in detections) / n:.1f} detections/frame, {graphs.edge_type.size / n:.1f} edges/frame")
    print(f"{'stage':<28}{'seconds':>9}{'frames/s':>10}{'share':>8}")
    for name, seconds in (("detect (batched)", t_batched), ("lane lines", t_lines), ("project to frames", t_project),
                          ("build graphs", t_graphs), ("pipeline total", total)):
        print(f"{name:<28}{seconds:>9.2f}{n / seconds:>10.1f}{100 * seconds / total:>7.1f}%")
    print(f"{'detect (batch size 1)':<28}{t_single:>9.2f}{n / t_single:>10.1f}")
    print(f"batched / unbatched detection speed: {t_single / t_batched:.2f}x")


if __name__ == "__main__":
    main()
