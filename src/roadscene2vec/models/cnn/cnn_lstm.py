"""CNN+LSTM baseline (Yurtsever et al. 2019; the original's ``cnn_lstm``)."""

from __future__ import annotations

from torch import Tensor, nn

from roadscene2vec.models._checks import check_choice
from roadscene2vec.models.cnn.base import ImageSequenceModel, resolve_channels
from roadscene2vec.models.registry import register_model

#: Frame encoders: ``original`` (the original's two convolutions and an 8×8 average pool) and
#: ``deep`` (four conv blocks and a global max pool).
ENCODERS: tuple[str, ...] = ("original", "deep")

#: Channel widths of the ``deep`` encoder's four blocks.
DEEP_WIDTHS: tuple[int, ...] = (16, 32, 64, 64)


def original_encoder(in_channels: int, out_dim: int, batch_norm: bool, dropout: float) -> nn.Sequential:
    """The original's per-frame CNN: ``[G, ch, H, W]`` -> ``[G, out_dim]``."""
    return nn.Sequential(
        nn.Conv2d(in_channels, 16, 3), nn.ReLU(), nn.Conv2d(16, 16, 3), nn.ReLU(), nn.MaxPool2d(2),
        nn.BatchNorm2d(16) if batch_norm else nn.Identity(), nn.Dropout(dropout),
        nn.AdaptiveAvgPool2d((8, 8)), nn.Flatten(),
        nn.Linear(16 * 8 * 8, 200), nn.ReLU(), nn.Dropout(dropout),
        nn.Linear(200, out_dim),
    )


def deep_encoder(in_channels: int, batch_norm: bool) -> nn.Sequential:
    """Four blocks of Conv(3×3, same size) → [BatchNorm] → ReLU → MaxPool(2), then the maximum over
    the image: ``[G, ch, H, W]`` -> ``[G, 64]`` (non-negative).

    The global max asks "is there a close car anywhere in this frame?" - what risk hinges on - and
    keeps the parameter count small (61,000 with batch-norm on colour frames), which matters with a few hundred training clips.
    No dense layer follows: with ``lstm_input_dim=64`` the vectors go to the LSTM as they are (a
    projection to 50 and a ReLU in between learnt much more slowly on the generated risk set).
    Inputs should be at least 16 pixels each way (four halvings).
    """
    layers: list[nn.Module] = []
    width = in_channels
    for out in DEEP_WIDTHS:
        layers += [nn.Conv2d(width, out, 3, padding=1), nn.BatchNorm2d(out) if batch_norm else nn.Identity(),
                   nn.ReLU(), nn.MaxPool2d(2)]
        width = out
    return nn.Sequential(*layers, nn.AdaptiveMaxPool2d(1), nn.Flatten())


@register_model("cnn_lstm")
class CNNLSTM(ImageSequenceModel):
    r"""A small CNN shared by all frames, then an LSTM over the frames.

    Per frame, ``encoder="original"``: Conv(ch→16, 3×3) → ReLU → Conv(16→16, 3×3) → ReLU →
    MaxPool(2) → [BatchNorm] → dropout → adaptive average pool to 8×8 → Linear(1024→200) → ReLU →
    dropout → Linear(200→50) → ReLU; ``encoder="deep"``: see :func:`deep_encoder` (64 values,
    projected to ``lstm_input_dim`` with a ReLU unless that is 64). Then LSTM(50→20) and
    Linear(20→classes).

    Differences from the original: batch-norm normalises the feature channels (the original
    used the *frame* axis as channels); the adaptive pool makes the model independent of the
    image size (the original's first Linear was sized for one resolution); ``temporal="lstm_seq"``
    classifies every frame with the context of the frames before it (the original's collision
    mode ran each frame alone). Inputs are normalised pixels, not 0-255. The original encoder
    blurs a 64×64 frame to 8×8 before its first dense layer, where a car 30 m ahead is gone; on
    generated risk sets it never left chance (README), hence the ``deep`` option.

    Args:
        in_channels: Frame channels (3 colour, 1 grey); ``None``: ``num_node_features`` (the trainer
            sets it to the dataset's channels), else 3.
        batch_norm: Batch-norm after the convolutions (the original's ``bnorm``).
        encoder: One of :data:`ENCODERS` (``original``: the default, so that earlier checkpoints,
            whose hyper-parameters do not name it, load as they were trained).
        num_classes: Output classes.
        temporal: ``lstm_last`` (risk, one label per clip) or ``lstm_seq`` (collision, per frame);
            any head of the graph models works.
        lstm_input_dim: Width of the per-frame vector (50).
        lstm_hidden_dim: LSTM width (20).
        dropout: Dropout rate.
        activation: Activation of the heads.
        num_node_features: Channels of the training data (used when ``in_channels`` is ``None``).
        num_relations: Ignored.
        augment: Training-time clip augmentations, names from
            :data:`~roadscene2vec.models.cnn.base.AUGMENTATIONS` (none by default, as the original).

    Shapes:
        See :class:`~roadscene2vec.models.cnn.base.ImageSequenceModel`.
    """

    def __init__(self, in_channels: int | None = None, batch_norm: bool = True, num_classes: int = 2, temporal: str = "lstm_last",
                 lstm_input_dim: int = 50, lstm_hidden_dim: int = 20, dropout: float = 0.1, activation: str = "relu",
                 num_node_features: int | None = None, num_relations: int | None = None, encoder: str = "original",
                 augment: tuple[str, ...] | list[str] = ()) -> None:
        check_choice("encoder", encoder, ENCODERS)
        frame_dim = lstm_input_dim if encoder == "original" else DEEP_WIDTHS[-1]
        super().__init__(frame_dim, num_classes, temporal, lstm_input_dim, lstm_hidden_dim, activation, dropout,
                         augment)
        in_channels = resolve_channels(in_channels, num_node_features)
        self.hparams = {"in_channels": in_channels, "batch_norm": bool(batch_norm), "num_classes": num_classes,
                        "temporal": temporal, "lstm_input_dim": lstm_input_dim, "lstm_hidden_dim": lstm_hidden_dim,
                        "dropout": dropout, "activation": activation}
        if encoder != "original":  # earlier checkpoints' hyper-parameters stay as they were
            self.hparams["encoder"] = encoder
        if self.augment:
            self.hparams["augment"] = list(self.augment)
        self.encoder = (original_encoder(in_channels, lstm_input_dim, bool(batch_norm), float(dropout))
                        if encoder == "original" else deep_encoder(in_channels, bool(batch_norm)))

    def embed_images(self, images: Tensor) -> Tensor:
        """``[G, ch, H, W]`` -> ``[G, D]`` (``lstm_input_dim``, or 64 for the deep encoder; the base
        class's projection and ReLU follow)."""
        return self.encoder(images)
