"""Image source: camera images -> scene frames. Bird's-eye-view projection and its calibration,
lane markings, box fitting and tracking, the image pipeline (detect, project, extract), pictures,
and the CNN baselines' preprocessing (their torch dataset is
:mod:`roadscene2vec.train.image_dataset`). Detection is :mod:`roadscene2vec.detect`, fidelity
:mod:`roadscene2vec.fidelity`. Torch loads only when a learned detector is used."""

from roadscene2vec.images.bev_camera import CameraBev
from roadscene2vec.images.bev_loader import GroundProjection, load_bev
from roadscene2vec.images.bev_original import OriginalBev
from roadscene2vec.images.calibrate import CalibrationResult, calibrate
from roadscene2vec.images.lane_markings import LaneLines, find_lane_lines
from roadscene2vec.images.pipeline import (
    ImageClipResult,
    ImageSource,
    extract_image_clip,
    read_image_clip,
    run_image_clip,
)
from roadscene2vec.images.preprocess import PreprocessConfig, preprocess_dataset
from roadscene2vec.images.to_frames import ToFramesConfig, detections_to_frame, detections_to_frames

__all__ = [
    "CalibrationResult",
    "CameraBev",
    "GroundProjection",
    "ImageClipResult",
    "ImageSource",
    "LaneLines",
    "OriginalBev",
    "PreprocessConfig",
    "ToFramesConfig",
    "calibrate",
    "detections_to_frame",
    "detections_to_frames",
    "extract_image_clip",
    "find_lane_lines",
    "load_bev",
    "preprocess_dataset",
    "read_image_clip",
    "run_image_clip",
]
