"""One string names a detector (the CLI's ``--detector``).

==============================  ==========================================================
``oracle``                      ground-truth boxes of generated clips (``rs2v/boxes.json``)
``precomputed:FILE.json``       COCO-style detections file
``yolo:MODEL.pt``               ultralytics YOLO model file (extra ``yolo``)
``torchvision:ARCH``            torchvision's cached default weights of ``ARCH``
``PATH``                        ``detector.json`` from ``rs2v train-detector`` (or its
                                folder), or a torchvision ``.pth`` state dict
==============================  ==========================================================
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from roadscene2vec.errors import ConfigError
from roadscene2vec.images.detections import Detector


@dataclass(frozen=True, slots=True)
class DetectorOptions:
    """Options shared by the learned detectors.

    Attributes:
        score_threshold: Minimum confidence kept.
        device: ``cpu``, ``cuda``, ``cuda:N`` or ``auto``.
        batch_size: Images per forward pass.
        arch: Architecture of a ``.pth`` file (guessed from its name when ``None``).
    """

    score_threshold: float = 0.5
    device: str = "cpu"
    batch_size: int = 1
    arch: str | None = None


def build_detector(spec: str, options: DetectorOptions | None = None) -> Detector:
    """The detector named by ``spec`` (see the module docstring).

    Raises:
        ConfigError: An unknown form.
        roadscene2vec.errors.SourceFormatError: Unreadable files.
        roadscene2vec.errors.MissingExtraError: ``yolo:`` without ultralytics.
    """
    options = options or DetectorOptions()
    if not isinstance(spec, str) or not spec:
        raise ConfigError(f"detector: expected a detector name or path, found {spec!r}")
    if spec == "oracle":
        from roadscene2vec.images.detectors.oracle import OracleDetector

        return OracleDetector()
    if spec.startswith("precomputed:"):
        from roadscene2vec.images.detectors.precomputed import PrecomputedDetector

        return PrecomputedDetector(spec.split(":", 1)[1], score_threshold=options.score_threshold)
    if spec.startswith("yolo:"):
        from roadscene2vec.images.detectors.yolo import YoloDetector

        return YoloDetector(spec.split(":", 1)[1], score_threshold=options.score_threshold, device=options.device,
                            batch_size=options.batch_size)
    from roadscene2vec.images.detectors.torchvision_detector import InferenceOptions, load_detector

    inference = InferenceOptions(options.score_threshold, options.device, options.batch_size)
    if spec.startswith("torchvision:"):
        return load_detector(spec, options=inference)
    path = Path(spec)
    if not path.exists():
        raise ConfigError(
            f"detector: {spec!r} is neither oracle, precomputed:FILE, yolo:FILE, torchvision:ARCH nor an existing "
            "file or folder (train one with `rs2v train-detector`)"
        )
    return load_detector(path, arch=options.arch, options=inference)
