"""The ego's own speed for image extraction: from the clip's recorded ego state, when it has one.

A dash-cam measures where the other road users are relative to the ego, so their tracks give
*relative* velocities (:func:`~roadscene2vec.images.tracking.track_velocities`). Ground speeds
(what a time headway needs, ``gap / follower speed``) also need the ego's own speed, which many
datasets record beside the video (CAN bus, GPS). Our clip folders record the whole ground-truth
state in ``scene_raw/`` (and its exact-values sidecar ``rs2v/frames.safetensors``); the ego's
forward speed is read from there, like a speedometer: the projection of its recorded velocity on
its heading [m/s], per frame number. So is its yaw rate, like a gyro (the recorded angular
velocity, else the rate of change of the recorded heading) [rad/s]: the ego frame turns with
the ego, which adds ``-w x r`` to the velocity a track measures in it (at 50 m, 2.5 m/s sideways
for a lane change's 0.05 rad/s); :func:`~roadscene2vec.images.to_frames.detections_to_frames`
takes it out.

Modes (``ImageSource.ego_speed``, ``rs2v extract --ego-speed``):

* ``"auto"`` (default): the recorded speed when the clip folder has a ``scene_raw/`` folder,
  else none;
* ``"recorded"``: the recorded speed (and yaw rate); a clip without one is an error;
* ``"none"``: never (only relative velocities: TTC, but no headway).

Which one a clip got is written to its metadata (:data:`METADATA_KEY`: ``"recorded"`` or
``"none"``), so a store's ``clips`` table says it per clip.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from roadscene2vec.errors import ConfigError, SourceFormatError

#: Values of ``ego_speed``.
EgoSpeedMode = Literal["auto", "recorded", "none"]
EGO_SPEED_MODES: tuple[str, ...] = ("auto", "recorded", "none")
#: Clip-metadata key recording where the ego speed of an image clip came from.
METADATA_KEY = "image_ego_speed"


def check_mode(mode: str) -> str:
    """``mode`` if it is one of :data:`EGO_SPEED_MODES`, else a :class:`ConfigError` naming them."""
    if mode not in EGO_SPEED_MODES:
        raise ConfigError(f"ego_speed: expected one of {', '.join(EGO_SPEED_MODES)}, found {mode!r}")
    return mode


def has_recorded_state(folder: Path) -> bool:
    """Whether the clip folder has a recorded scene (``scene_raw/``) to take the ego speed from."""
    from roadscene2vec.sources.original.reader import SCENE_RAW

    return (Path(folder) / SCENE_RAW).is_dir()


@dataclass(frozen=True, slots=True)
class EgoMotion:
    """The ego's own motion in each image frame of a clip.

    Attributes:
        speeds_mps: Forward speed per frame [m/s] (NaN where unknown); ``None``: unknown.
        yaw_rates_radps: Yaw rate per frame [rad/s], counter-clockwise (NaN where unknown);
            ``None``: unknown.
        source: ``"recorded"`` (the clip's recorded ego state) or ``"none"``.
    """

    speeds_mps: list[float] | None
    yaw_rates_radps: list[float] | None
    source: str


def recorded_ego_motion(folder: Path) -> dict[int, tuple[float, float]]:
    """Forward speed [m/s] and yaw rate [rad/s] of the ego per frame number, from the recorded scene.

    The speed is the recorded ego velocity projected on the ego heading,
    ``vx cos(heading) + vy sin(heading)`` (negative when reversing); the yaw rate is the recorded
    angular velocity's ``z`` where the record has it, else the time derivative of the unwrapped
    heading (central differences; 0 for a one-frame clip).

    Raises:
        SourceFormatError: No ``scene_raw/`` folder, or the scene files cannot be read (the
            reader's message, naming the file, frame and key).
    """
    from roadscene2vec.sources.original.columnar import read_clip_columns

    folder = Path(folder)
    if not has_recorded_state(folder):
        raise SourceFormatError("ego_speed 'recorded': expected the clip's recorded ego state in scene_raw/, "
                                "found no scene_raw/ folder (use ego_speed 'auto' or 'none' for clips without one)",
                                path=folder)  # fmt: skip
    columns = read_clip_columns(folder).columns
    rows = columns.ego_rows
    velocity = np.asarray(columns.velocity_mps, dtype=np.float64)[rows]
    heading = np.asarray(columns.heading_rad, dtype=np.float64)[rows]
    forward = velocity[:, 0] * np.cos(heading) + velocity[:, 1] * np.sin(heading)
    stamps = np.asarray(columns.timestamp_s, dtype=np.float64)
    if len(rows) > 1 and (np.diff(stamps) > 0).all():
        turning = np.gradient(np.unwrap(heading), stamps)
    else:
        turning = np.zeros(len(rows))
    recorded = np.asarray(columns.angular_velocity_radps, dtype=np.float64)[rows, 2]
    yaw_rate = np.where(np.isfinite(recorded), recorded, turning)
    return {int(k): (float(v), float(w))
            for k, v, w in zip(columns.frame_index.tolist(), forward.tolist(), yaw_rate.tolist(), strict=True)}


def ego_motion_for(folder: Path, frame_indices: list[int], mode: str) -> EgoMotion:
    """The ego's speed and yaw rate in each image frame (NaN where the record has no such frame).

    Args:
        folder: The clip folder.
        frame_indices: Frame numbers of the images.
        mode: One of :data:`EGO_SPEED_MODES`.

    Returns:
        The motion, with its source (``"recorded"`` or ``"none"``).

    Raises:
        ConfigError: An unknown ``mode``.
        SourceFormatError: As :func:`recorded_ego_motion` (``"recorded"``, or ``"auto"`` with a
            ``scene_raw/`` folder that cannot be read: a broken record is not silently ignored).
    """
    check_mode(mode)
    if mode == "none" or (mode == "auto" and not has_recorded_state(folder)):
        return EgoMotion(None, None, "none")
    motion = recorded_ego_motion(folder)
    unknown = (math.nan, math.nan)
    picked = [motion.get(int(k), unknown) for k in frame_indices]
    return EgoMotion([v for v, _ in picked], [w for _, w in picked], "recorded")
