"""Torchvision detection architectures: what to build (:class:`ModelSpec`) and building it.

Two kinds of spec exist:

* **torchvision's own** (``anchor_sizes_px=None``): exactly the model torchvision's builder makes,
  so a COCO state dict from torchvision (a local ``.pth`` file or torchvision's cache) loads.
* **roadscene2vec's** (``anchor_sizes_px`` set, MobileNet-V3 only): the same backbone with an
  extra stride-8 FPN level and smaller anchors, for the small, distant vehicles of a 640×360
  dash-cam (torchvision's 320 variant starts at 32-px anchors on stride-16 maps and misses cars
  beyond ~30 m). ``rs2v train-detector`` trains these from scratch.

Torch is imported inside the functions, so importing this module stays cheap.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from roadscene2vec.errors import ConfigError

#: Architectures with a torchvision builder of the same name.
TORCHVISION_ARCHS: tuple[str, ...] = (
    "fasterrcnn_mobilenet_v3_large_320_fpn",
    "fasterrcnn_mobilenet_v3_large_fpn",
    "fasterrcnn_resnet50_fpn",
    "fasterrcnn_resnet50_fpn_v2",
    "maskrcnn_resnet50_fpn",
    "maskrcnn_resnet50_fpn_v2",
)
_MOBILENET = ("fasterrcnn_mobilenet_v3_large_320_fpn", "fasterrcnn_mobilenet_v3_large_fpn")


@dataclass(frozen=True, slots=True)
class ModelSpec:
    """Everything needed to rebuild a detection model before loading its weights.

    Attributes:
        arch: One of :data:`TORCHVISION_ARCHS`.
        class_names: Label ``i`` of the model is ``class_names[i]`` (index 0 = background).
        min_size_px: Shorter image side after torchvision's internal resize [px].
        max_size_px: Longer side cap [px].
        anchor_sizes_px: One anchor size per FPN level (smallest first); ``None`` keeps
            torchvision's anchors (needed to load torchvision's weights).
        detections_per_image: Maximum boxes returned per image.
        rpn_proposals_test: Proposals kept after NMS at inference (torchvision default 1000).
        box_head_dim: Width of the two-layer box head (custom specs only; torchvision uses 1024,
            which costs most of the CPU time: 7.7 GFLOP per image at 300 proposals).
        fpn_channels: Width of the FPN and RPN convolutions (custom specs only; torchvision: 256,
            which at the stride-8 level costs ~2 GFLOP per 3×3 layer on a 640×360 image).
    """

    arch: str = "fasterrcnn_mobilenet_v3_large_fpn"
    class_names: tuple[str, ...] = ("__background__",)
    min_size_px: int = 360
    max_size_px: int = 640
    anchor_sizes_px: tuple[int, ...] | None = (16, 40, 100, 250)
    detections_per_image: int = 100
    rpn_proposals_test: int = 100
    box_head_dim: int = 256
    fpn_channels: int = 128

    def __post_init__(self) -> None:
        if self.arch not in TORCHVISION_ARCHS:
            raise ConfigError(f"detector.arch: expected one of {', '.join(TORCHVISION_ARCHS)}, found {self.arch!r}")
        names = tuple(str(n) for n in self.class_names)
        if len(names) < 2:
            raise ConfigError(f"detector.class_names: expected background plus at least one class, found {names!r}")
        object.__setattr__(self, "class_names", names)
        for name in ("min_size_px", "max_size_px", "detections_per_image", "rpn_proposals_test", "box_head_dim",
                     "fpn_channels"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"detector.{name}: expected a positive integer, found {value!r}")
        if self.max_size_px < self.min_size_px:
            raise ConfigError(f"detector.max_size_px: expected >= min_size_px ({self.min_size_px}), found {self.max_size_px}")
        if self.anchor_sizes_px is not None:
            sizes = tuple(int(s) for s in self.anchor_sizes_px)
            if self.arch not in _MOBILENET:
                raise ConfigError(f"detector.anchor_sizes_px: custom anchors need a MobileNet-V3 arch, found {self.arch!r}")
            if len(sizes) != 4 or any(s < 4 for s in sizes) or list(sizes) != sorted(sizes):
                raise ConfigError(
                    f"detector.anchor_sizes_px: expected 4 increasing sizes >= 4 px (one per FPN level), found {sizes!r}"
                )
            object.__setattr__(self, "anchor_sizes_px", sizes)

    @property
    def num_classes(self) -> int:
        """Number of model outputs including the background."""
        return len(self.class_names)

    @property
    def has_masks(self) -> bool:
        """True for Mask R-CNN."""
        return self.arch.startswith("maskrcnn")

    def to_json(self) -> dict[str, Any]:
        """JSON-compatible dictionary (the ``model`` block of a detector's JSON file)."""
        out = asdict(self)
        out["class_names"] = list(self.class_names)
        out["anchor_sizes_px"] = None if self.anchor_sizes_px is None else list(self.anchor_sizes_px)
        return out

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> ModelSpec:
        """Inverse of :meth:`to_json`; unknown keys are an error."""
        if not isinstance(data, dict):
            raise ConfigError(f"detector model: expected a JSON object, found {type(data).__name__}")
        known = set(cls.__dataclass_fields__)
        unknown = sorted(set(data) - known)
        if unknown:
            raise ConfigError(f"detector model: unknown keys {unknown}; expected a subset of {sorted(known)}")
        values = dict(data)
        if "class_names" in values:
            values["class_names"] = tuple(values["class_names"])
        if values.get("anchor_sizes_px") is not None:
            values["anchor_sizes_px"] = tuple(values["anchor_sizes_px"])
        return cls(**values)


def build_model(spec: ModelSpec):
    """Build the untrained ``torch.nn.Module`` described by ``spec`` (no weights are fetched).

    Returns:
        A torchvision ``FasterRCNN`` / ``MaskRCNN`` in training mode.
    """
    from torchvision.models import detection

    common: dict[str, Any] = dict(
        min_size=spec.min_size_px,
        max_size=spec.max_size_px,
        box_detections_per_img=spec.detections_per_image,
        rpn_pre_nms_top_n_test=max(spec.rpn_proposals_test, 1),
        rpn_post_nms_top_n_test=spec.rpn_proposals_test,
        box_score_thresh=0.01,
    )
    if spec.anchor_sizes_px is None:
        builder = getattr(detection, spec.arch)
        return builder(weights=None, weights_backbone=None, num_classes=spec.num_classes, **common)
    from torch import nn
    from torchvision.models import mobilenet_v3_large
    from torchvision.models.detection.anchor_utils import AnchorGenerator
    from torchvision.models.detection.backbone_utils import BackboneWithFPN
    from torchvision.models.detection.faster_rcnn import FastRCNNPredictor, TwoMLPHead

    features = mobilenet_v3_large(weights=None, norm_layer=nn.BatchNorm2d).features
    # The FPN reads the last block before each of the two final strided blocks (strides 8 and 16)
    # and the last block (stride 32), and adds a max-pooled stride-64 level. (torchvision's
    # mobilenet_backbone reads two stride-32 blocks, too coarse for distant cars.)
    strided = [i for i, b in enumerate(features) if getattr(b, "_is_cn", False)]
    returned = [strided[-2] - 1, strided[-1] - 1, len(features) - 1]
    backbone = BackboneWithFPN(
        features, {str(i): str(k) for k, i in enumerate(returned)},
        [features[i].out_channels for i in returned], spec.fpn_channels,
    )
    anchors = AnchorGenerator(tuple((s,) for s in spec.anchor_sizes_px), ((0.5, 1.0, 2.0),) * 4)
    head = TwoMLPHead(backbone.out_channels * 7 * 7, spec.box_head_dim)
    predictor = FastRCNNPredictor(spec.box_head_dim, spec.num_classes)
    # Few objects per dash-cam frame: fewer proposals and RoI samples than torchvision's defaults.
    return detection.FasterRCNN(
        backbone, None, rpn_anchor_generator=anchors, box_head=head, box_predictor=predictor,
        rpn_post_nms_top_n_train=600, box_batch_size_per_image=128, **common,
    )
