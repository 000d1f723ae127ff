"""CNN+LSTM baseline (Yurtsever et al. 2019; the original's ``cnn_lstm``)."""

from __future__ import annotations

from torch import Tensor, nn

from roadscene2vec.models.cnn.base import ImageSequenceModel, resolve_channels
from roadscene2vec.models.registry import register_model


@register_model("cnn_lstm")
class CNNLSTM(ImageSequenceModel):
    r"""A small CNN shared by all frames, then an LSTM over the frames.

    Per frame: Conv(ch→16, 3×3) → ReLU → Conv(16→16, 3×3) → ReLU → MaxPool(2) → [BatchNorm] →
    dropout → adaptive average pool to 8×8 → Linear(1024→200) → ReLU → dropout →
    Linear(200→50) → ReLU; then LSTM(50→20) and Linear(20→classes).

    Differences from the original: batch-norm normalises the 16 feature channels (the original
    used the *frame* axis as channels); the adaptive pool makes the model independent of the
    image size (the original's first Linear was sized for one resolution); ``temporal="lstm_seq"``
    classifies every frame with the context of the frames before it (the original's collision
    mode ran each frame alone). Inputs are normalised pixels, not 0-255.

    Args:
        in_channels: Frame channels (3 colour, 1 grey); ``None``: ``num_node_features`` (the trainer
            sets it to the dataset's channels), else 3.
        batch_norm: Batch-norm after the convolutions (the original's ``bnorm``).
        num_classes: Output classes.
        temporal: ``lstm_last`` (risk, one label per clip) or ``lstm_seq`` (collision, per frame);
            any head of the graph models works.
        lstm_input_dim: Width of the per-frame vector (50).
        lstm_hidden_dim: LSTM width (20).
        dropout: Dropout rate.
        activation: Activation of the heads.
        num_node_features: Channels of the training data (used when ``in_channels`` is ``None``).
        num_relations: Ignored.

    Shapes:
        See :class:`~roadscene2vec.models.cnn.base.ImageSequenceModel`.
    """

    def __init__(self, in_channels: int | None = None, batch_norm: bool = True, num_classes: int = 2, temporal: str = "lstm_last",
                 lstm_input_dim: int = 50, lstm_hidden_dim: int = 20, dropout: float = 0.1, activation: str = "relu",
                 num_node_features: int | None = None, num_relations: int | None = None) -> None:
        super().__init__(lstm_input_dim, num_classes, temporal, lstm_input_dim, lstm_hidden_dim, activation, dropout)
        in_channels = resolve_channels(in_channels, num_node_features)
        self.hparams = {"in_channels": in_channels, "batch_norm": bool(batch_norm), "num_classes": num_classes,
                        "temporal": temporal, "lstm_input_dim": lstm_input_dim, "lstm_hidden_dim": lstm_hidden_dim,
                        "dropout": dropout, "activation": activation}
        self.encoder = nn.Sequential(
            nn.Conv2d(in_channels, 16, 3), nn.ReLU(), nn.Conv2d(16, 16, 3), nn.ReLU(), nn.MaxPool2d(2),
            nn.BatchNorm2d(16) if batch_norm else nn.Identity(), nn.Dropout(dropout),
            nn.AdaptiveAvgPool2d((8, 8)), nn.Flatten(),
            nn.Linear(16 * 8 * 8, 200), nn.ReLU(), nn.Dropout(dropout),
            nn.Linear(200, lstm_input_dim),
        )

    def embed_images(self, images: Tensor) -> Tensor:
        """``[G, ch, H, W]`` -> ``[G, lstm_input_dim]`` (the ReLU follows in the base class)."""
        return self.encoder(images)
