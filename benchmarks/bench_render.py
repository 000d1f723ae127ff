"""Render cost per frame on one core: dash-cam (with ground-truth boxes) and bird's-eye view.

Workload: a 10 s, 10 Hz highway clip (ego + 20 vehicles, six lanes, everybody moving) and the
urban crossroads scene (lights, signs, pedestrians, a cyclist), at 640x360. Baseline, measured
in the same run: JPEG-encoding the same 640x360 frames (quality 90), which the generator does for
every frame anyway. Prints each stage as a multiple of the baseline, plus milliseconds and the
render budget (``--budget-ms``, default 4.0: the render share of 100 ten-second clips per minute
on two cores). OpenCV is limited to one thread, as in a generator worker.

Run: ``python benchmarks/bench_render.py`` (``--quick`` for a short run). Figures vary with the
machine and its load: each is the CPU time of this process (so other processes on a shared
machine disturb it less), the best of several repeats of the per-frame mean.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import cv2

from roadscene2vec.render import CameraModel, render_camera, render_topdown
from roadscene2vec.render.example_scenes import highway_clip, urban_scene


def _per_frame_s(run: Callable[[int], object], count: int, repeats: int) -> float:
    run(0)  # warm caches (road geometry, meshes) as a worker does after its first frame
    means = []
    for _ in range(repeats):
        start = time.process_time()
        for index in range(count):
            run(index)
        means.append((time.process_time() - start) / count)
    return min(means)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer frames and repeats")
    parser.add_argument("--budget-ms", type=float, default=4.0)
    args = parser.parse_args()
    cv2.setNumThreads(1)
    frames_n, repeats = (30, 3) if args.quick else (100, 5)
    camera = CameraModel(pitch_rad=0.04)
    frames, road = highway_clip(num_frames=frames_n, num_vehicles=20)
    urban, urban_road = urban_scene()
    images = [render_camera(f, road, camera).image for f in frames]

    jpeg = _per_frame_s(lambda i: cv2.imencode(".jpg", images[i], [cv2.IMWRITE_JPEG_QUALITY, 90]), frames_n, repeats)
    rows = {
        "highway dash-cam + boxes": _per_frame_s(lambda i: render_camera(frames[i], road, camera), frames_n, repeats),
        "highway bird's-eye 320x320": _per_frame_s(lambda i: render_topdown(frames[i], road), frames_n, repeats),
        "urban dash-cam + boxes": _per_frame_s(lambda i: render_camera(urban, urban_road, camera), frames_n, repeats),
        "urban bird's-eye 320x320": _per_frame_s(lambda i: render_topdown(urban, urban_road), frames_n, repeats),
    }
    rows["highway total (dash-cam + bird's-eye)"] = rows["highway dash-cam + boxes"] + rows["highway bird's-eye 320x320"]
    rows["urban total (dash-cam + bird's-eye)"] = rows["urban dash-cam + boxes"] + rows["urban bird's-eye 320x320"]

    print(f"baseline: JPEG encode 640x360 q90 = {jpeg * 1e3:.3f} ms/frame (1.00x)")
    for name, seconds in rows.items():
        print(f"{name:40s} {seconds / jpeg:6.2f}x baseline  {seconds * 1e3:6.2f} ms/frame")
    for name in ("highway", "urban"):
        total = rows[f"{name} total (dash-cam + bird's-eye)"] * 1e3
        verdict = "within" if total <= args.budget_ms else "OVER"
        print(f"{name}: {total:.2f} ms/frame = {total / args.budget_ms:.2f}x the {args.budget_ms:.1f} ms budget "
              f"({verdict}); {120.0 / (total * 1e-3 * 100):.0f} clips/min of render on 2 cores")


if __name__ == "__main__":
    main()
