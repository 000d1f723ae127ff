"""ResNet-50 baseline (torchvision; random weights or a local ImageNet weights file)."""

from __future__ import annotations

from pathlib import Path

import torch
from torch import Tensor, nn

from roadscene2vec.errors import ValidationError
from roadscene2vec.models.cnn.base import ImageSequenceModel, resolve_channels
from roadscene2vec.models.registry import register_model


def load_backbone_weights(backbone: nn.Module, path: str | Path) -> None:
    """Load torchvision ResNet-50 weights (``.pth`` read with ``weights_only=True``, or ``.safetensors``).

    The classifier (``fc.*``) of the file is ignored.

    Raises:
        ValidationError: Missing file, foreign format, or weights that do not fit ResNet-50.
    """
    path = Path(path)
    if not path.is_file():
        raise ValidationError(f"{path}: no such weights file (no weights can be downloaded here)")
    try:
        if path.suffix == ".safetensors":
            from safetensors.torch import load_file

            state = load_file(str(path))
        else:
            state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises many types for foreign files
        raise ValidationError(f"{path}: not a ResNet-50 state dict loadable with weights_only=True ({exc})") from exc
    if not isinstance(state, dict):
        raise ValidationError(f"{path}: expected a state dict, found {type(state).__name__}")
    state = {k: v for k, v in state.items() if not k.startswith("fc.")}
    missing, unexpected = backbone.load_state_dict(state, strict=False)
    missing = [k for k in missing if not k.startswith("fc.")]
    if missing or unexpected:
        raise ValidationError(f"{path}: weights do not fit ResNet-50: missing {missing[:5]}, unexpected {unexpected[:5]}")


@register_model("resnet50")
class ResNet50Baseline(ImageSequenceModel):
    r"""ResNet-50 features per frame (2048-d), then a temporal head.

    ``temporal="mean"`` averages the frame features of a clip (the original concatenated a fixed
    number of them, which ties the model to one clip length); ``"none"`` classifies every frame on
    its own (the original's collision mode); ``"lstm_last"`` / ``"lstm_seq"`` are the original's
    ``resnet50_lstm``. Inputs are ImageNet-normalised (the original fed raw 0-255 pixels to an
    ImageNet network).

    Args:
        weights_path: Local torchvision ImageNet weights; ``None`` starts from random weights.
        freeze_backbone: Train only the heads (sensible with ImageNet weights).
        num_classes: Output classes.
        temporal: A temporal head name.
        lstm_input_dim: Width the 2048-d features are projected to (512: the original's hidden).
        lstm_hidden_dim: Width of the temporal head's output.
        dropout: Dropout rate.
        activation: Activation of the projection and heads.
        in_channels: 3 (colour) or 1 (grey; the first convolution is rebuilt for one channel);
            ``None``: ``num_node_features`` (the trainer sets it to the dataset's channels), else 3.
        num_node_features: Channels of the training data (used when ``in_channels`` is ``None``).
        num_relations: Ignored.

    Shapes:
        See :class:`~roadscene2vec.models.cnn.base.ImageSequenceModel`.
    """

    def __init__(self, weights_path: str | None = None, freeze_backbone: bool = False, num_classes: int = 2,
                 temporal: str = "mean", lstm_input_dim: int = 512, lstm_hidden_dim: int = 512, dropout: float = 0.1,
                 activation: str = "relu", in_channels: int | None = None, num_node_features: int | None = None,
                 num_relations: int | None = None) -> None:
        super().__init__(2048, num_classes, temporal, lstm_input_dim, lstm_hidden_dim, activation, dropout)
        from torchvision.models import resnet50  # torchvision only when a ResNet is built

        in_channels = resolve_channels(in_channels, num_node_features)
        self.hparams = {"weights_path": weights_path, "freeze_backbone": bool(freeze_backbone),
                        "num_classes": num_classes, "temporal": temporal, "lstm_input_dim": lstm_input_dim,
                        "lstm_hidden_dim": lstm_hidden_dim, "dropout": dropout, "activation": activation,
                        "in_channels": in_channels}
        self.backbone = resnet50(weights=None)
        if weights_path is not None:
            load_backbone_weights(self.backbone, weights_path)
        if in_channels != 3:
            self.backbone.conv1 = nn.Conv2d(in_channels, 64, kernel_size=7, stride=2, padding=3, bias=False)
        self.backbone.fc = nn.Identity()
        self.freeze_backbone = bool(freeze_backbone)
        if self.freeze_backbone:
            self.backbone.requires_grad_(False)

    def reset_parameters(self) -> None:
        """Re-initialise the heads (and the backbone unless it is frozen pretrained weights)."""
        for name, module in self.named_children():
            if name == "backbone" and self.freeze_backbone:
                continue
            for sub in module.modules():
                reset = getattr(sub, "reset_parameters", None)
                if callable(reset):
                    reset()

    def embed_images(self, images: Tensor) -> Tensor:
        """``[G, ch, H, W]`` -> ``[G, 2048]``."""
        if self.freeze_backbone:
            self.backbone.eval()  # frozen batch-norm statistics
        return self.backbone(images)
