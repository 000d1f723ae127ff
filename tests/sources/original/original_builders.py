"""Hand-written clip folders in the ORIGINAL recorders' schemas (never produced by our writer).

Each builder writes exactly what the corresponding recorder would write (keys, integer
truncation, yaw-first rotations, file names), with values chosen so the expected world-frame
results can be computed by hand in the tests.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

# One tiny valid JPEG / PNG, encoded once (cv2 is part of the environment).
import cv2
import numpy as np

JPEG_BYTES = cv2.imencode(".jpg", np.full((8, 8, 3), 128, np.uint8))[1].tobytes()
PNG_BYTES = cv2.imencode(".png", np.full((8, 8, 3), 64, np.uint8))[1].tobytes()


def attrs(name, location, rotation, velocity, ang=(0, 0, 0), **extra):
    """An actor attribute record as the recorder writes it (ints, yaw-first rotation)."""
    record = {
        "velocity_abs": int(3.6 * math.sqrt(sum(v * v for v in velocity))),
        "velocity": list(velocity),
        "location": list(location),
        "rotation": list(rotation),
        "ang_velocity": list(ang),
        "name": name,
    }
    record.update(extra)
    return record


def vehicle(name, location, rotation, velocity, **extra):
    """A vehicle record of the newer recorder (constant blinker booleans, as its bug makes them)."""
    return attrs(
        name, location, rotation, velocity,
        left_blinker_on=True, right_blinker_on=False, brake_light_on=True, **extra,
    )  # fmt: skip


def waypoint(x, y, z=0.0, *, lane_id=-1, road_id=10, width=3.5, left="Broken", right="Solid"):
    """A lane waypoint of the newer recorder (float location, CARLA frame, enum names)."""
    return {
        "location_x": x, "location_y": y, "location_z": z, "lane_id": lane_id, "road_id": road_id,
        "lane_type": "Driving", "lane_width": width, "right_lane_marking_type": right,
        "left_lane_marking_type": left, "lane_change": "Both", "is_junction": False,
    }  # fmt: skip


def newer_frame(step: int) -> dict:
    """Frame ``step`` (0, 1, 2) of the newer-layout fixture clip.

    Ego "Tesla Model3" at CARLA (100, 50 + 10*step, 0), yaw 90 deg (facing CARLA +y = south),
    velocity (0, 10, 0) m/s; a truck, a motorcycle and a pedestrian; one light; one sign;
    two lanes with the ego in lane 1.
    """
    y = 50 + 10 * step
    ego = vehicle("Tesla Model3", [100, y, 0], [90, 0, 0], [0, 10, 0], ang=[0, 0, 30],
                  lane_id=-2, road_id=10, lane_idx=1, orig_lane_idx=1)  # fmt: skip
    if step == 2:
        ego["invading_lane"] = 0
    actors = {
        "301": vehicle("Carlamotors Carlacola", [96, y + 20, 0], [90, 0, 0], [0, 8, 0],
                       lane_id=-1, road_id=10, lane_idx=0, relative_position="curr"),
        "302": vehicle("Harley-Davidson Low Rider", [100, y - 15, 0], [-180, 0, 0], [-3, 0, 0],
                       lane_id=-2, road_id=10, lane_idx=1, relative_position="curr"),
    }  # fmt: skip
    pedestrians = {
        "401": attrs("Pedestrian 0012", [90, y, 1], [0, 0, 0], [1, 0, 0], lane_id=-3, road_id=10,
                     lane_idx=0, relative_position="prev"),
    }  # fmt: skip
    lanes = [
        {
            "curr": [waypoint(96.5, y, lane_id=-1)],
            "next": [waypoint(96.5, y + 100.0, lane_id=-1)],
            "prev": [],
        },
        {"curr": [waypoint(100.0, y, lane_id=-2, left="Broken", right="NONE")], "next": [], "prev": []},
    ]
    return {
        "ego": ego,
        "actors": actors,
        "pedestrians": pedestrians,
        "trafficlights": {"501": attrs("Traffic Light", [120, 40, 0], [-90, 0, 0], [0, 0, 0])},
        "signs": {"601": attrs("Speed Limit 30", [105, 45, 2], [180, 0, 0], [0, 0, 0])},
        "lane": {"lanes": lanes, "ego_lane_idx": 1},
    }


def write_newer_clip(root: Path, name: str = "22_lanechange", *, label: str | None = "-0.5, 2") -> Path:
    """The newer recorder's clip folder: one scene_raw/1000-1002.json, jpgs, txt files."""
    folder = root / name
    (folder / "scene_raw").mkdir(parents=True)
    frames = {str(1000 + step): newer_frame(step) for step in range(3)}
    (folder / "scene_raw" / "1000-1002.json").write_text(json.dumps(frames))
    (folder / "raw_images").mkdir()
    for frame in (1000, 1001, 1002):
        (folder / "raw_images" / f"{frame:08d}.jpg").write_bytes(JPEG_BYTES)
    (folder / "raw_images" / ".DS_Store").write_bytes(b"junk")
    if label is not None:
        (folder / "label.txt").write_text(label)
    (folder / "ignore.txt").write_text("0")
    metadata = {
        "wetness": 0.0,
        "cloudiness": 30.0,
        "sun_altitude_angle": 45.0,
        "lane_change_direction": "left",
    }
    (folder / "metadata.txt").write_text(json.dumps(metadata))
    return folder


def oldest_frame(step: int) -> dict:
    """Frame of sg-risk-assessment's CARLA 0.9.6 extractor: no lane ids, lane = Current/LaneWidth."""
    return {
        "ego": attrs("Bmw Grandtourer", [10 + step, -20, 0], [0, 0, 0], [5, 0, 0]),
        "actors": {"77": attrs("Audi Tt", [30 + step, -23, 0], [0, 0, 0], [6, 0, 0])},
        "pedestrians": {},
        "trafficlights": {},
        "signs": {},
        "lane": {"Current": 2, "LaneWidth": 3.5, "Left": 1, "Right": 2},
    }


def write_oldest_clip(root: Path, name: str = "5") -> Path:
    """Bare-integer folder with frames 100-103 split over two *.txt files, pngs, label, no metadata."""
    folder = root / name
    (folder / "scene_raw").mkdir(parents=True)
    for first in (100, 102):
        part = {str(f): oldest_frame(f - 100) for f in (first, first + 1)}
        (folder / "scene_raw" / f"{first}-{first + 1}.txt").write_text(json.dumps(part))
    (folder / "raw_images").mkdir()
    for frame in range(100, 104):
        (folder / "raw_images" / f"{frame:08d}.png").write_bytes(PNG_BYTES)
    (folder / "label.txt").write_text("1.0, 1")
    return folder


def _lane_entry(lane_id: int, marking_left: int = 1, marking_right: int = 2, width: float = 3.5) -> dict:
    return {
        "lane_id": lane_id, "lane_type": 2, "lane_width": width, "right_lane_color": 0, "left_lane_color": 0,
        "right_lane_marking_type": marking_right, "left_lane_marking_type": marking_left,
        "lane_change": 3, "is_junction": False,
    }  # fmt: skip


def intermediate_frame(step: int) -> dict:
    """Frame of sg-risk-assessment's CARLA 0.9.8 recorder (lane = left_lanes/ego_lane/right_lanes).

    Ego heading east (yaw 0) at CARLA (0, 0, 0); two left lanes (3.0 m, 4.0 m wide), ego lane
    3.5 m, one right lane 3.0 m. Blinker fields are the enum constants 32/16/8 (recorder bug).
    """
    vehicle_extra = {"left_blinker_on": 32, "right_blinker_on": 16, "brake_light_on": 8}
    return {
        "ego": attrs(
            "Bmw Grandtourer", [step, 0, 0], [0, 0, 0], [8, 0, 0], lane_id=-2, road_id=36, **vehicle_extra
        ),
        "actors": {
            "270": attrs(
                "Seat Leon", [20, -4, 0], [0, 0, 0], [9, 0, 0], lane_id=-1, road_id=36, **vehicle_extra
            ),
            "271": attrs(
                "Gazelle Omafiets", [5, 3, 0], [0, 0, 0], [4, 0, 0], lane_id=-3, road_id=36, **vehicle_extra
            ),
        },
        "pedestrians": {},
        "trafficlights": {"163": attrs("Traffic Light", [319, -127, 0], [0, 0, 0], [0, 0, 0])},
        "signs": {},
        "lane": {
            "left_lanes": [_lane_entry(-1, width=3.0), _lane_entry(1, width=4.0)],
            "ego_lane": _lane_entry(-2),
            "right_lanes": [_lane_entry(-3, marking_right=10, width=3.0)],
            "road_id": 36,
        },
    }


def write_intermediate_clip(root: Path, name: str = "7_lanechange") -> Path:
    """Frames 43989-43992 in two-frame *.txt files, as the CARLA 0.9.8 sg-risk-assessment recorder."""
    folder = root / name
    (folder / "scene_raw").mkdir(parents=True)
    for first in (43989, 43991):
        part = {str(f): intermediate_frame(f - 43989) for f in (first, first + 1)}
        (folder / "scene_raw" / f"{first}-{first + 1}.txt").write_text(json.dumps(part))
    (folder / "label.txt").write_text("0.0, 3")
    (folder / "ignore.txt").write_text("1")
    return folder
