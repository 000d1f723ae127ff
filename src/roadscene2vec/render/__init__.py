"""Synthetic sensors: a dash-cam render with ground-truth boxes, and a bird's-eye render."""

from roadscene2vec.render.boxes import OCCLUDED_FRACTION, GroundTruthBox
from roadscene2vec.render.camera import CameraModel
from roadscene2vec.render.dashcam import CameraRender, render_camera
from roadscene2vec.render.topdown import render_topdown

__all__ = [
    "OCCLUDED_FRACTION",
    "CameraModel",
    "CameraRender",
    "GroundTruthBox",
    "render_camera",
    "render_topdown",
]
