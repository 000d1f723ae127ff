"""One string names a detector (the CLI's ``--detector``).

==============================  ==========================================================
``oracle``                      ground-truth boxes of generated clips (``rs2v/boxes.json``)
``precomputed:FILE.json``       COCO-style detections file
``yolo:MODEL.onnx``             ultralytics YOLO exported to ONNX (extra ``yolo``)
``torchvision:ARCH``            torchvision's cached default weights of ``ARCH``
``PATH``                        ``detector.json`` from ``rs2v train-detector`` (or its
                                folder), or a torchvision ``.pth`` state dict
==============================  ==========================================================
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from roadscene2vec.detect.detections import Detector
from roadscene2vec.errors import ConfigError


@dataclass(frozen=True, slots=True)
class DetectorOptions:
    """Options shared by the learned detectors.

    Attributes:
        score_threshold: Minimum confidence kept; ``None``: the threshold ``rs2v train-detector``
            recommended for that detector (chosen on its held-out images), else 0.5 (the original's).
        device: ``cpu``, ``cuda``, ``cuda:N`` or ``auto``.
        batch_size: Images per forward pass.
        arch: Architecture of a ``.pth`` file (guessed from its name when ``None``).
    """

    score_threshold: float | None = None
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
        from roadscene2vec.detect.detectors.oracle import OracleDetector

        return OracleDetector()
    if spec.startswith("precomputed:"):
        from roadscene2vec.detect.detectors.precomputed import PrecomputedDetector

        return PrecomputedDetector(spec.split(":", 1)[1], score_threshold=options.score_threshold or 0.0)
    if spec.startswith("yolo:"):
        from roadscene2vec.detect.detectors.yolo import YoloDetector

        return YoloDetector(spec.split(":", 1)[1], score_threshold=_or_default(options.score_threshold), device=options.device,
                            batch_size=options.batch_size)
    from roadscene2vec.detect.detectors.torchvision_detector import InferenceOptions, load_detector

    if spec.startswith("torchvision:"):
        return load_detector(spec, options=InferenceOptions(_or_default(options.score_threshold), options.device,
                                                            options.batch_size))
    path = Path(spec)
    if not path.exists():
        raise ConfigError(
            f"detector: {spec!r} is neither oracle, precomputed:FILE, yolo:FILE, torchvision:ARCH nor an existing "
            "file or folder (train one with `rs2v train-detector`)"
        )
    threshold = options.score_threshold
    if threshold is None:
        threshold = recommended_threshold(path)
    return load_detector(path, arch=options.arch,
                         options=InferenceOptions(_or_default(threshold), options.device, options.batch_size))


def _or_default(threshold: float | None) -> float:
    return 0.5 if threshold is None else float(threshold)


def recommended_threshold(path: Path) -> float | None:
    """The score threshold recorded by ``rs2v train-detector`` in a detector's JSON, if any."""
    import json

    json_path = path / "detector.json" if path.is_dir() else path
    if json_path.suffix != ".json":
        return None
    try:
        value = json.loads(json_path.read_text()).get("training", {}).get("recommended_score_threshold")
    except (OSError, ValueError, AttributeError):
        return None
    return float(value) if isinstance(value, int | float) and 0.0 <= value <= 1.0 else None
