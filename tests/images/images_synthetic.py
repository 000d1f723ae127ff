"""Tiny generated scenes for the image tests: a straight three-lane road with traffic, rendered
with the project's dash-cam, and clip folders laid out as ``rs2v generate`` writes them."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from roadscene2vec.render import CameraModel, render_camera
from roadscene2vec.sources.original import write_clip
from roadscene2vec.types import Actor, ActorKind, Clip, Frame, Labels, LaneMarking
from roadscene2vec.types.road import LaneShape, RoadMap

LANE_M = 3.66
SIZES = {"car": (4.5, 1.8, 1.5), "truck": (12.0, 2.5, 3.6), "bus": (12.0, 2.55, 3.2),
         "motorcycle": (2.2, 0.9, 1.5)}


def straight_road(length_m: float = 600.0) -> RoadMap:
    """Three eastbound lanes centred on y = +3.66, 0, -3.66 (lane 0 = leftmost)."""
    lanes = []
    for index in range(3):
        y = LANE_M * (1 - index)
        line = np.array([[-length_m / 2, y], [length_m / 2, y]])
        left = LaneMarking.SOLID if index == 0 else LaneMarking.BROKEN
        right = LaneMarking.SOLID if index == 2 else LaneMarking.BROKEN
        lanes.append(LaneShape(f"east_{index}", line, LANE_M, left, right))
    return RoadMap(tuple(lanes))


def traffic_frames(num_frames: int = 3, seed: int = 0, num_vehicles: int = 6) -> list[Frame]:
    """Ego in the middle lane at the origin, heading east; vehicles ahead in all lanes."""
    rng = np.random.default_rng(seed)
    placed: list[tuple[int, float, str, float]] = []
    while len(placed) < num_vehicles:
        lane = int(rng.integers(0, 3))
        x = float(rng.uniform(6.0, 70.0))
        kind = str(rng.choice(["car", "car", "car", "truck", "bus", "motorcycle"]))
        if lane == 1 and x - SIZES[kind][0] / 2 < 4.0:
            continue
        if any(lane == pl and abs(x - px) < SIZES[kind][0] / 2 + SIZES[k][0] / 2 + 3.0 for pl, px, k, _ in placed):
            continue
        placed.append((lane, x, kind, float(rng.uniform(-3.0, 3.0))))
    frames = []
    for f in range(num_frames):
        t = 0.1 * f
        ego = Actor("ego", ActorKind.CAR, (25.0 * t, 0.0, 0.0), 0.0, velocity_mps=(25.0, 0.0, 0.0),
                    size_m=(4.6, 1.9, 1.5), lane_index=1)
        actors = tuple(
            Actor(f"v{i}", ActorKind(kind), (x + (25.0 + dv) * t, LANE_M * (1 - lane), 0.0), 0.0,
                  velocity_mps=(25.0 + dv, 0.0, 0.0), size_m=SIZES[kind], lane_index=lane)
            for i, (lane, x, kind, dv) in enumerate(placed)
        )
        frames.append(Frame(f, t, ego, actors))
    return frames


def render(frames: list[Frame], camera: CameraModel | None = None):
    """``[(image, boxes)]`` of each frame."""
    camera = camera or CameraModel()
    road = straight_road()
    return [(out.image, out.boxes) for out in (render_camera(f, road, camera) for f in frames)]


def write_generated_clip(root: Path, number: int, frames: list[Frame], *, camera: CameraModel | None = None,
                         risk_mean: float | None = 4.0, collision: bool | None = False) -> Path:
    """A clip folder as the generator writes it: scene_raw, raw_images, rs2v/boxes.json, rs2v/camera.json."""
    camera = camera or CameraModel()
    rendered = render(frames, camera)
    labels = Labels(risk_mean=risk_mean, risk_count=1 if risk_mean is not None else 0, collision=collision)
    clip = Clip(f"{number}_highway", tuple(frames), frame_period_s=0.1, labels=labels)
    boxes = {"frames": {str(f.frame_index): [b.to_json() for b in r[1]] for f, r in zip(frames, rendered, strict=True)}}
    return write_clip(clip, root, images={f.frame_index: r[0] for f, r in zip(frames, rendered, strict=True)},
                      sidecars={"boxes": boxes, "camera": camera.to_json()})
