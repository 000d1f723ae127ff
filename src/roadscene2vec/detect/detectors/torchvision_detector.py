"""Torchvision Faster/Mask R-CNN behind the :class:`~roadscene2vec.detect.detections.Detector` interface.

Weights come from one of three places (nothing is ever downloaded):

* a roadscene2vec detector: ``detector.json`` + ``detector.safetensors`` written by
  ``rs2v train-detector`` (:func:`save_detector`); the JSON holds the :class:`ModelSpec`;
* a torchvision state dict (``.pth``/``.pt``), e.g. COCO weights copied from another machine,
  read with ``torch.load(weights_only=True)``; the architecture is given or guessed from
  torchvision's file name (``maskrcnn_resnet50_fpn_coco-bf2d0c1e.pth``);
* ``torchvision:<arch>``: the file torchvision's own cache would hold for that architecture's
  default weights (``$TORCH_HOME/hub/checkpoints``), if someone put it there.

COCO-trained models are mapped to our kinds with :mod:`roadscene2vec.detect.coco`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from roadscene2vec.detect.coco import TORCHVISION_COCO_NAMES, kinds_for_names
from roadscene2vec.detect.detections import Detections, ImageFrame, sort_and_filter
from roadscene2vec.detect.detectors.model_spec import TORCHVISION_ARCHS, ModelSpec, build_model
from roadscene2vec.errors import ConfigError, SourceFormatError, ValidationError
from roadscene2vec.util.atomic import atomic_path, write_json
from roadscene2vec.util.safe_load import load_json, source_error

#: Kinds one vehicle can be confused between (a person on a bicycle is two objects, so not those).
VEHICLE_KINDS = frozenset({"car", "truck", "bus", "motorcycle", "bicycle"})

DETECTOR_FORMAT = "roadscene2vec.detector"
DETECTOR_VERSION = 1


@dataclass(frozen=True, slots=True)
class InferenceOptions:
    """How a learned detector runs.

    Attributes:
        score_threshold: Detections below this confidence are dropped (the original: 0.5).
        device: ``"cpu"``, ``"cuda"``, ``"cuda:1"`` or ``"auto"`` (CUDA when available).
        batch_size: Images per forward pass. On a CPU one image at a time is as fast or faster
            (benchmarks/bench_images.py: batches of 8 ran at 0.8-0.9x); batch on a GPU.
        cross_kind_iou: Torchvision's non-maximum suppression works within a class, so one
            vehicle can come out as both a car and a truck; of vehicle boxes (car, truck, bus, motorcycle, bicycle) of different
            kinds overlapping by more than this IoU only the most confident is kept (``None``:
            keep all).
    """

    score_threshold: float = 0.5
    device: str = "cpu"
    batch_size: int = 1
    cross_kind_iou: float | None = 0.6

    def __post_init__(self) -> None:
        if not 0.0 <= float(self.score_threshold) <= 1.0:
            raise ConfigError(f"score_threshold: expected a value in [0, 1], found {self.score_threshold!r}")
        if isinstance(self.batch_size, bool) or not isinstance(self.batch_size, int) or self.batch_size < 1:
            raise ConfigError(f"batch_size: expected a positive integer, found {self.batch_size!r}")
        if not (self.device in ("cpu", "cuda", "auto") or self.device.startswith("cuda:")):
            raise ConfigError(f"device: expected cpu, cuda, cuda:N or auto, found {self.device!r}")
        if self.cross_kind_iou is not None and not 0.0 < float(self.cross_kind_iou) <= 1.0:
            raise ConfigError(f"cross_kind_iou: expected a value in (0, 1] or None, found {self.cross_kind_iou!r}")


def resolve_device(name: str):
    """The ``torch.device`` for ``name``; asking for CUDA on a machine without it is an error."""
    import torch

    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if name.startswith("cuda") and not torch.cuda.is_available():
        raise ConfigError(f"device: {name!r} requested but CUDA is not available here; use --device cpu")
    return torch.device(name)


def images_to_tensors(images: Sequence[np.ndarray], device) -> list:
    """BGR uint8 ``[H, W, 3]`` arrays -> RGB float tensors ``[3, H, W]`` in [0, 1] (torchvision's input)."""
    import torch

    out = []
    for image in images:
        rgb = np.ascontiguousarray(image[:, :, ::-1].transpose(2, 0, 1))
        out.append(torch.from_numpy(rgb).to(device=device, dtype=torch.float32).div_(255.0))
    return out


class TorchvisionDetector:
    """A torchvision detection model with its label -> kind mapping.

    Args:
        model: The model (weights loaded).
        spec: How it was built.
        kinds: Detection kind of each model label (``None`` = dropped), ``len == spec.num_classes``.
        options: Threshold, device and batch size.
        name: Shown in reports.
    """

    def __init__(self, model, spec: ModelSpec, kinds: Sequence[str | None], options: InferenceOptions,
                 name: str) -> None:
        if len(kinds) != spec.num_classes:
            raise ValidationError(f"kinds: expected {spec.num_classes} entries, found {len(kinds)}")
        self.spec = spec
        self.kinds = tuple(kinds)
        self.options = options
        self.name = name
        self.device = resolve_device(options.device)
        self.model = model.to(self.device).eval()

    def detect_images(self, images: Sequence[np.ndarray]) -> list[Detections]:
        """Detections of BGR images ``[H, W, 3]`` uint8, batched by ``options.batch_size``."""
        import torch

        results: list[Detections] = []
        step = self.options.batch_size
        for start in range(0, len(images), step):
            chunk = images[start:start + step]
            with torch.inference_mode():
                outputs = self.model(images_to_tensors(chunk, self.device))
            for image, out in zip(chunk, outputs, strict=True):
                h, w = image.shape[:2]
                labels = out["labels"].cpu().numpy()
                kinds = [self.kinds[i] if 0 <= i < len(self.kinds) else None for i in labels.tolist()]
                masks = None
                if "masks" in out:
                    masks = (out["masks"][:, 0] > 0.5).cpu().numpy()
                kinds = self._suppress_cross_kind(out, kinds)
                results.append(sort_and_filter(out["boxes"].cpu().numpy(), kinds, out["scores"].cpu().numpy(),
                                               (w, h), self.options.score_threshold, masks))
        return results

    def _suppress_cross_kind(self, out: dict, kinds: list[str | None]) -> list[str | None]:
        """``kinds`` with ``None`` for vehicle boxes that NMS across vehicle kinds removes."""
        import torch
        from torchvision.ops import nms

        vehicles = [i for i, k in enumerate(kinds) if k in VEHICLE_KINDS]
        if self.options.cross_kind_iou is None or len(vehicles) < 2:
            return kinds
        index = torch.as_tensor(vehicles, dtype=torch.long)
        kept = nms(out["boxes"].cpu()[index].float(), out["scores"].cpu()[index].float(), float(self.options.cross_kind_iou))
        survivors = {vehicles[j] for j in kept.tolist()}
        return [k if (i in survivors or k not in VEHICLE_KINDS) else None for i, k in enumerate(kinds)]

    def detect(self, frames: Sequence[ImageFrame]) -> list[Detections]:
        """Detections of every frame (images decoded as needed)."""
        return self.detect_images([frame.pixels() for frame in frames])


# ------------------------------------------------------------------------------------ files

def _state_dict_tensors(model) -> dict:
    return {k: v.detach().to("cpu", copy=True).contiguous() for k, v in model.state_dict().items()}


def save_detector(model, spec: ModelSpec, path: str | Path, *, training: dict[str, Any] | None = None) -> Path:
    """Write ``<path>.json`` (spec + training record) and ``<path>.safetensors`` atomically.

    Args:
        model: The trained model.
        spec: Its spec.
        path: ``detector.json`` (or a stem; the suffix is replaced).
        training: JSON-compatible record of how it was trained (loss curve, data, seed).

    Returns:
        The JSON path.
    """
    from safetensors.torch import save_file

    json_path = Path(path).with_suffix(".json")
    weights = json_path.with_suffix(".safetensors")
    with atomic_path(weights) as tmp:
        save_file(_state_dict_tensors(model), str(tmp), metadata={"format": DETECTOR_FORMAT})
    write_json(json_path, {
        "format": DETECTOR_FORMAT,
        "version": DETECTOR_VERSION,
        "weights": weights.name,
        "model": spec.to_json(),
        "training": training or {},
    })
    return json_path


def read_detector_json(path: Path) -> tuple[ModelSpec, Path, dict]:
    """Spec, weights path and training record of a roadscene2vec detector file."""
    data = load_json(path, error=source_error)  # size/depth limits, duplicate keys refused
    if not isinstance(data, dict) or data.get("format") != DETECTOR_FORMAT:
        raise SourceFormatError(f"expected a JSON object with format {DETECTOR_FORMAT!r}", path=path, key="format")
    if data.get("version") != DETECTOR_VERSION:
        raise SourceFormatError(f"expected version {DETECTOR_VERSION}, found {data.get('version')!r}", path=path,
                                key="version")
    try:
        model = data.get("model")
        if not isinstance(model, dict):
            raise ConfigError(f"model: expected an object, found {type(model).__name__}")
        spec = ModelSpec.from_json(model)
    except ConfigError as exc:
        raise SourceFormatError(str(exc), path=path, key="model") from exc
    name = data.get("weights", path.with_suffix(".safetensors").name)
    folder = path.parent.resolve()
    weights = (folder / str(name)).resolve()
    if not isinstance(name, str) or weights.parent != folder:  # a plain file name next to the JSON only
        raise SourceFormatError(f"expected the name of a weights file in the detector's folder {folder}, found {name!r}",
                                path=path, key="weights")  # fmt: skip
    training = data.get("training") or {}
    if not isinstance(training, dict):
        raise SourceFormatError(f"expected an object, found {type(training).__name__}", path=path, key="training")
    return spec, weights, training


def _load_safetensors(model, weights: Path) -> None:
    from safetensors import SafetensorError
    from safetensors.torch import load_file

    if not weights.is_file():
        raise SourceFormatError("weights file not found (it belongs next to the detector JSON)", path=weights)
    try:
        tensors = load_file(str(weights))
    except (SafetensorError, OSError) as exc:
        raise SourceFormatError(f"not a safetensors file: {exc}", path=weights) from exc
    _load_state(model, tensors, weights)


def _load_state(model, state: dict, path: Path) -> None:
    expected = model.state_dict()
    missing = sorted(set(expected) - set(state))
    unexpected = sorted(set(state) - set(expected))
    wrong = [k for k in state if k in expected and tuple(state[k].shape) != tuple(expected[k].shape)]
    if missing or unexpected or wrong:
        raise SourceFormatError(
            f"weights do not fit the architecture: missing {missing[:5]}, unexpected {unexpected[:5]}, "
            f"wrong shapes {wrong[:5]} (is --arch right?)", path=path,
        )
    model.load_state_dict(state)


def guess_arch(path: Path) -> str | None:
    """The torchvision architecture whose weight-file name ``path`` carries, if any."""
    stem = path.name
    matches = [a for a in TORCHVISION_ARCHS if stem.startswith(a + "_") or stem.startswith(a + "-")]
    return max(matches, key=len) if matches else None


def torchvision_cache_file(arch: str) -> Path:
    """Where torchvision's cache keeps the default weights of ``arch`` (the file may not exist)."""
    import torch
    from torchvision.models import get_model_weights

    if arch not in TORCHVISION_ARCHS:
        raise ConfigError(f"arch: expected one of {', '.join(TORCHVISION_ARCHS)}, found {arch!r}")
    url = get_model_weights(arch).DEFAULT.url
    return Path(torch.hub.get_dir()) / "checkpoints" / url.rsplit("/", 1)[-1]


def _load_torch_state(path: Path) -> dict:
    import torch

    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises many types for foreign or unsafe files
        raise SourceFormatError(f"not a torch state dict loadable with weights_only=True: {exc}", path=path) from exc
    if isinstance(state, dict) and isinstance(state.get("model"), dict):
        state = state["model"]  # torchvision's reference training scripts wrap it
    if not isinstance(state, dict):
        raise SourceFormatError(f"expected a state dict, found {type(state).__name__}", path=path)
    return state


def load_detector(source: str | Path, *, arch: str | None = None,
                  options: InferenceOptions | None = None) -> TorchvisionDetector:
    """Load a learned detector (see the module docstring for ``source``).

    Args:
        source: ``detector.json``, its folder, a ``.pth`` file, or ``torchvision:<arch>``.
        arch: Architecture of a ``.pth`` file (guessed from its name when omitted).
        options: Inference options.

    Raises:
        SourceFormatError: Unreadable or mismatching files.
        ConfigError: Unknown architecture, or torchvision weights that are not on this machine.
    """
    options = options or InferenceOptions()
    text = str(source)
    if text.startswith("torchvision:"):
        arch = text.split(":", 1)[1]
        path = torchvision_cache_file(arch)
        if not path.is_file():
            raise ConfigError(
                f"torchvision weights for {arch!r} are not in the cache ({path}) and cannot be downloaded here; "
                "copy the file there, pass a .pth file, or train one with `rs2v train-detector`"
            )
    else:
        path = Path(source)
        if path.is_dir():
            path = path / "detector.json"
    if path.suffix in (".json", ".safetensors"):
        spec, weights, _ = read_detector_json(path.with_suffix(".json"))
        model = build_model(spec)
        _load_safetensors(model, weights)
        kinds = list(kinds_for_names(spec.class_names).values())
        return TorchvisionDetector(model, spec, kinds, options, f"rs2v:{spec.arch}")
    if path.suffix not in (".pth", ".pt"):
        raise ConfigError(f"detector weights: expected detector.json, a .pth/.pt file or torchvision:<arch>, found {text!r}")
    if not path.is_file():
        raise SourceFormatError("no such weights file", path=path)
    arch = arch or guess_arch(path)
    if arch is None:
        raise ConfigError(f"{path}: cannot tell the architecture from the file name; pass arch (--arch)")
    state = _load_torch_state(path)
    num_classes = _num_classes(state, path)
    names = TORCHVISION_COCO_NAMES if num_classes == 91 else ("__background__",) + tuple(
        f"class_{i}" for i in range(1, num_classes))
    spec = ModelSpec(arch=arch, class_names=names, anchor_sizes_px=None, min_size_px=800, max_size_px=1333)
    model = build_model(spec)
    _load_state(model, state, path)
    kinds = list(kinds_for_names(names).values())
    return TorchvisionDetector(model, spec, kinds, options, f"torchvision:{arch}")


def _num_classes(state: dict, path: Path) -> int:
    key = "roi_heads.box_predictor.cls_score.weight"
    if key not in state:
        raise SourceFormatError(f"expected a Faster/Mask R-CNN state dict with {key!r}", path=path)
    return int(state[key].shape[0])
