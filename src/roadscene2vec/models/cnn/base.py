"""Base class of the image baselines: a CNN per frame, then the graph models' temporal heads.

``forward(x, edge_index, edge_type, batch, frame_clip, num_clips)`` - the call the trainer makes
for every model, with ``x`` the padded frames ``[C, T, ch, H, W]`` and no graph tensors - encodes
the real frames of every clip (``frame_clip`` gives the clip lengths) with a shared CNN (:meth:`ImageSequenceModel.embed_images`), projects them to the temporal head's width
and runs the same temporal heads as the scene-graph models (``mean``, ``lstm_last``,
``lstm_seq`` ...), so the trainer, metrics and checkpoints treat both alike. Per-frame heads
(``lstm_seq``, ``none``) give collision-prediction logits; ``lstm_seq`` keeps the temporal
context the original's collision mode lost (it fed each frame as its own length-1 sequence).
Inputs are expected normalised (:func:`roadscene2vec.train.image_dataset.collate_image_clips`).
"""

from __future__ import annotations

from typing import ClassVar

import torch
from torch import Tensor, nn

from roadscene2vec.errors import ValidationError
from roadscene2vec.models._checks import check_int
from roadscene2vec.models.classifier import TemporalClassifier
from roadscene2vec.models.output import ModelOutput
from roadscene2vec.models.sequence import ClipLayout


def resolve_channels(in_channels: int | None, num_node_features: int | None) -> int:
    """The frame channel count: ``in_channels`` if given, else the trainer's ``num_node_features``
    (set to the dataset's channels for image data), else 3.

    Raises:
        ValidationError: Not a positive integer.
    """
    channels = in_channels if in_channels is not None else (num_node_features or 3)
    return check_int("in_channels", channels)


#: Training-time augmentations of whole clips (:func:`augment_clips`).
AUGMENTATIONS: tuple[str, ...] = ("hflip", "shift")

#: Largest shift of ``"shift"`` [pixels] each way.
SHIFT_PX = 4


def augment_clips(frames: Tensor, augment: tuple[str, ...], generator: torch.Generator | None = None) -> Tensor:
    """Randomly mirror and shift each clip, the same way on all of its frames.

    ``"hflip"`` mirrors a clip left-right with probability 1/2 (a lane change to the left is as
    risky as one to the right; a few hundred training clips show each case only so often);
    ``"shift"`` moves it by up to :data:`SHIFT_PX` pixels each way, padding with the edge pixels
    (the camera's pitch and the road band's crop vary a little between clips).

    Args:
        frames: ``[C, T, ch, H, W]``.
        augment: Names from :data:`AUGMENTATIONS`.
        generator: Random source (default: torch's global one, which the trainer seeds).

    Returns:
        A new tensor of the same shape (``frames`` itself when ``augment`` is empty).
    """
    if not augment:
        return frames
    c, _, _, h, w = frames.shape
    out = frames
    if "hflip" in augment:
        flip = torch.rand(c, generator=generator) < 0.5
        out = torch.where(flip.to(frames.device)[:, None, None, None, None], out.flip(-1), out)
    if "shift" in augment:
        padded = nn.functional.pad(out.flatten(0, 1), (SHIFT_PX,) * 4, mode="replicate").view(
            *out.shape[:3], h + 2 * SHIFT_PX, w + 2 * SHIFT_PX)
        offsets = torch.randint(0, 2 * SHIFT_PX + 1, (c, 2), generator=generator).tolist()
        out = torch.stack([padded[k, :, :, dy:dy + h, dx:dx + w] for k, (dy, dx) in enumerate(offsets)])
    return out


class ImageSequenceModel(TemporalClassifier):
    """Frames -> CNN vector per frame -> temporal head -> raw class logits.

    Args:
        frame_dim: Width ``D`` of the vectors :meth:`embed_images` returns.
        num_classes: Output classes (at least 2).
        temporal: One of :data:`~roadscene2vec.models.temporal.TEMPORAL_HEADS`.
        lstm_input_dim: Width of the temporal head's input (``D`` keeps the CNN vector as is).
        lstm_hidden_dim: Width of the temporal head's output.
        activation: Activation of the projection and of the ``mean``/``none`` heads.
        dropout: Dropout before the classifier.
        augment: Training-time clip augmentations (:func:`augment_clips`; none in ``eval()``).

    Shapes:
        - **input:** ``x [C, T, ch, H, W]`` float; ``frame_clip [G]`` (clip of every real frame,
          clip-major, a clip's frames first in its row) and ``num_clips`` = ``C``, or
          ``lengths [C]`` int64 (``1..T``); ``edge_index``, ``edge_type``, ``batch`` unused (``None``)
        - **output:** :class:`~roadscene2vec.models.output.ModelOutput`, logits ``[C, K]`` or
          ``[G, K]`` (``G = lengths.sum()``) for per-frame heads
    """

    #: What the model reads (the CLI matches it with the data: image tensors, not scene graphs).
    input_kind: ClassVar[str] = "image-tensors"

    def __init__(self, frame_dim: int, num_classes: int = 2, temporal: str = "lstm_last", lstm_input_dim: int = 50,
                 lstm_hidden_dim: int = 20, activation: str = "relu", dropout: float = 0.1,
                 augment: tuple[str, ...] | list[str] = ()) -> None:
        super().__init__()
        for name in augment:
            if name not in AUGMENTATIONS:
                raise ValidationError(f"augment: expected names from {list(AUGMENTATIONS)}, found {name!r}")
        self.augment = tuple(dict.fromkeys(augment))
        self.build_head(frame_dim, num_classes, temporal, lstm_input_dim, lstm_hidden_dim, activation,
                        identity_projection=True)
        self.dropout = nn.Dropout(float(dropout))

    def embed_images(self, images: Tensor) -> Tensor:  # pragma: no cover - abstract
        """``[G, ch, H, W]`` -> ``[G, frame_dim]`` (subclasses implement this)."""
        raise NotImplementedError

    def forward(self, x: Tensor, edge_index: Tensor | None = None, edge_type: Tensor | None = None,
                batch: Tensor | None = None, frame_clip: Tensor | None = None, num_clips: int | None = None, *,
                lengths: Tensor | None = None) -> ModelOutput:
        """Run the model on a padded batch of clips (see the class docstring)."""
        frames = x
        if frames.dim() != 5:
            raise ValidationError(f"x: expected frames [C, T, ch, H, W], found {list(frames.shape)}")
        c, t = frames.shape[:2]
        if lengths is None:
            if frame_clip is None:
                raise ValidationError("forward: give frame_clip (and num_clips) or lengths")
            lengths = torch.bincount(frame_clip.cpu(), minlength=num_clips or c)
        lengths = torch.as_tensor(lengths, dtype=torch.long).cpu()
        if lengths.shape != (c,) or int(lengths.min()) < 1 or int(lengths.max()) > t:
            raise ValidationError(f"lengths: expected {c} values in 1..{t}, found {lengths.tolist()}")
        valid = torch.arange(t)[None, :] < lengths[:, None]  # [C, T]
        if self.training:
            frames = augment_clips(frames, self.augment)
        images = frames[valid.to(frames.device)]  # [G, ch, H, W], clip-major, time order
        frame_clip = torch.repeat_interleave(torch.arange(c), lengths).to(frames.device)
        layout = ClipLayout.from_frame_clip(frame_clip, c)
        vectors = self.act(self.frame_proj(self.embed_images(images)))
        head = self.temporal(vectors, layout)
        return ModelOutput(
            logits=self.classifier(self.dropout(head.features)),
            per_frame=self.temporal.per_frame,
            frame_embeddings=vectors,
            clip_embeddings=head.clip_features,
            temporal_weights=head.weights,
        )
