"""Detectors behind one interface: torchvision R-CNNs, YOLO (extra), precomputed JSON, the oracle."""

from roadscene2vec.detect.detectors.factory import DetectorOptions, build_detector
from roadscene2vec.detect.detectors.model_spec import TORCHVISION_ARCHS, ModelSpec, build_model
from roadscene2vec.detect.detectors.oracle import OracleDetector
from roadscene2vec.detect.detectors.precomputed import PrecomputedDetector
from roadscene2vec.detect.detectors.torchvision_detector import (
    InferenceOptions,
    TorchvisionDetector,
    load_detector,
    save_detector,
)
from roadscene2vec.detect.detectors.yolo import YoloDetector

__all__ = [
    "TORCHVISION_ARCHS",
    "DetectorOptions",
    "InferenceOptions",
    "ModelSpec",
    "OracleDetector",
    "PrecomputedDetector",
    "TorchvisionDetector",
    "YoloDetector",
    "build_detector",
    "build_model",
    "load_detector",
    "save_detector",
]
