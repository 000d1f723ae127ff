"""Object detection: the detections interface, the detectors behind it (torchvision R-CNNs, YOLO,
precomputed JSON, the ground-truth oracle), COCO class mapping, ground-truth boxes, box matching
and detector training and evaluation. Below :mod:`roadscene2vec.images` (it never imports it).
Torch loads only when a learned detector is used."""

from roadscene2vec.detect.coco import COCO_TO_KIND, kind_from_name
from roadscene2vec.detect.detections import DETECTION_KINDS, Detections, Detector, ImageFrame
from roadscene2vec.detect.detectors import DetectorOptions, build_detector

__all__ = [
    "COCO_TO_KIND",
    "DETECTION_KINDS",
    "Detections",
    "Detector",
    "DetectorOptions",
    "ImageFrame",
    "build_detector",
    "kind_from_name",
]
