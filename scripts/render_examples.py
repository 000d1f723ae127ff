"""Render the README example images: highway and urban dash-cam frames and a bird's-eye frame.

Usage: ``python scripts/render_examples.py [--out docs/images] [--boxes]``. With ``--boxes`` an
extra copy of each dash-cam frame shows the ground-truth boxes (green visible, red occluded).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np

from roadscene2vec.render import CameraModel, CameraRender, render_camera, render_topdown
from roadscene2vec.render.example_scenes import highway_scene, urban_scene
from roadscene2vec.util.atomic import atomic_path


def _write(path: Path, image: np.ndarray) -> None:
    with atomic_path(path) as tmp:
        if not cv2.imwrite(str(tmp), image):
            raise OSError(f"{path}: OpenCV could not write the image")
    print(f"wrote {path}")


def _with_boxes(render: CameraRender) -> np.ndarray:
    image = render.image.copy()
    for box in render.boxes:
        x0, y0, x1, y1 = (int(round(v)) for v in box.xyxy_px)
        colour = (0, 0, 255) if box.is_occluded else (0, 255, 0)
        cv2.rectangle(image, (x0, y0), (x1, y1), colour, 1)
        cv2.putText(image, f"{box.kind[:5]} {box.occlusion:.1f}", (x0, max(y0 - 2, 8)),
                    cv2.FONT_HERSHEY_PLAIN, 0.7, colour, 1, cv2.LINE_AA)
    return image


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs/images"))
    parser.add_argument("--boxes", action="store_true", help="also write copies with the ground-truth boxes")
    args = parser.parse_args()
    camera = CameraModel(pitch_rad=0.06)

    frame, road = highway_scene(num_vehicles=20, seed=1)
    highway = render_camera(frame, road, camera)
    _write(args.out / "dashcam_highway.png", highway.image)
    _write(args.out / "topdown_highway.png", render_topdown(frame, road, size_px=(360, 360), metres_per_px=0.3))

    frame, road = urban_scene()
    urban = render_camera(frame, road, camera)
    _write(args.out / "dashcam_urban.png", urban.image)
    _write(args.out / "topdown_urban.png", render_topdown(frame, road, size_px=(360, 360), metres_per_px=0.2))
    if args.boxes:
        _write(args.out / "dashcam_highway_boxes.png", _with_boxes(highway))
        _write(args.out / "dashcam_urban_boxes.png", _with_boxes(urban))


if __name__ == "__main__":
    main()
