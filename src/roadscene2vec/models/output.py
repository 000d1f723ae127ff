"""What the models return: :class:`ModelOutput` (whole batch) and :class:`FrameEncoding` (spatial part)."""

from __future__ import annotations

from dataclasses import dataclass

from torch import Tensor


@dataclass(frozen=True, slots=True, eq=False)
class FrameEncoding:
    """One vector per frame graph, plus the pooling scores that explain it.

    Attributes:
        frames: Per-frame readout, ``[G, D]``.
        node_scores: Pooling score of every kept node, ``[N_kept]``, or ``None`` without pooling.
        kept_nodes: Index of every kept node into the input node rows, ``[N_kept]``, or ``None``.
    """

    frames: Tensor
    node_scores: Tensor | None = None
    kept_nodes: Tensor | None = None


@dataclass(frozen=True, slots=True, eq=False)
class ModelOutput:
    """Everything a spatio-temporal model computes for one batch of clips.

    ``logits`` are raw (no softmax): train with ``torch.nn.CrossEntropyLoss``.

    Attributes:
        logits: ``[C, num_classes]`` for sequence heads (``lstm_last``, ``lstm_sum``,
            ``lstm_attn``, ``mean``), ``[G, num_classes]`` for per-frame heads (``lstm_seq``,
            ``none``).
        per_frame: True when ``logits`` has one row per frame graph.
        frame_embeddings: Input of the temporal head, one row per frame graph, ``[G, D]``.
        clip_embeddings: One row per clip, ``[C, D']`` (the vector the classifier reads for
            sequence heads; the last LSTM state for ``lstm_seq``), or ``None`` for ``none``.
        node_scores: Pooling score of each kept node, ``[N_kept]``, or ``None`` without pooling.
        kept_nodes: Input node row of each kept node, ``[N_kept]``, or ``None`` without pooling.
            Kept nodes are grouped by frame graph, highest score first within a frame.
        temporal_weights: Attention weight of each frame within its clip, ``[G]`` (each clip's
            weights sum to one), for ``lstm_attn``; else ``None``.
    """

    logits: Tensor
    per_frame: bool
    frame_embeddings: Tensor
    clip_embeddings: Tensor | None = None
    node_scores: Tensor | None = None
    kept_nodes: Tensor | None = None
    temporal_weights: Tensor | None = None

    def probabilities(self) -> Tensor:
        """Softmax of ``logits`` over classes, same shape as ``logits``."""
        return self.logits.softmax(dim=-1)
