"""Base class of the spatio-temporal scene-graph models: spatial part per frame, temporal head per clip.

A subclass implements only :meth:`SpatioTemporalModel.embed_frames` (frame graphs -> one vector
per frame); the base class adds the projection to the temporal head's width, the temporal head,
the classifier, input validation and what the streaming predictor needs.
"""

from __future__ import annotations

from torch import Tensor

from roadscene2vec.models._checks import check_graph_inputs, check_int
from roadscene2vec.models.classifier import TemporalClassifier
from roadscene2vec.models.output import FrameEncoding, ModelOutput
from roadscene2vec.models.sequence import ClipLayout


class SpatioTemporalModel(TemporalClassifier):
    r"""Frame graphs -> per-frame vectors -> temporal head -> raw class logits.

    .. math::
        \mathbf{f}_g = \sigma\left(\mathbf{W}_1\,\mathrm{embed}(\mathcal{G}_g) + \mathbf{b}_1\right),
        \qquad \mathbf{z} = \mathrm{temporal}(\mathbf{f}_{g \in c}), \qquad
        \mathrm{logits} = \mathbf{W}_2\mathbf{z} + \mathbf{b}_2

    Args:
        num_node_features: Width ``F`` of the node feature matrix ``x``.
        num_relations: Number of relations ``R``; ``edge_type`` lies in ``0..R-1``.
        frame_dim: Width of the vectors :meth:`embed_frames` returns.
        num_classes: Number of output classes (at least 2).
        temporal: Temporal head, one of :data:`~roadscene2vec.models.temporal.TEMPORAL_HEADS`.
        lstm_input_dim: Width of the per-frame vectors the temporal head reads.
        lstm_hidden_dim: Width of the temporal head's output (the LSTM state).
        activation: ``"relu"``, ``"leaky_relu"``, ``"elu"`` or ``"gelu"``.

    Shapes:
        - **input:** ``x [N, F]`` float, ``edge_index [2, E]``, ``edge_type [E]``, ``batch [N]``
          (frame graph of each node, ``0..G-1``), ``frame_clip [G]`` (clip of each frame graph,
          ``0..C-1``; a clip's frames contiguous and in time order), ``num_clips`` = ``C``
        - **output:** :class:`~roadscene2vec.models.output.ModelOutput`, logits ``[C, classes]``
          or ``[G, classes]`` for per-frame heads
    """

    def __init__(
        self,
        num_node_features: int,
        num_relations: int,
        frame_dim: int,
        num_classes: int = 2,
        temporal: str = "lstm_attn",
        lstm_input_dim: int = 50,
        lstm_hidden_dim: int = 20,
        activation: str = "relu",
    ) -> None:
        super().__init__()
        self.num_node_features = check_int("num_node_features", num_node_features)
        self.num_relations = check_int("num_relations", num_relations)
        self.build_head(frame_dim, num_classes, temporal, lstm_input_dim, lstm_hidden_dim, activation)

    def embed_frames(
        self, x: Tensor, edge_index: Tensor, edge_type: Tensor, batch: Tensor, num_graphs: int
    ) -> FrameEncoding:  # pragma: no cover - abstract
        """One vector of width ``frame_dim`` per frame graph (subclasses implement this).

        Args:
            x: Node features ``[N, F]``.
            edge_index: ``[2, E]`` global node rows.
            edge_type: Relation of every edge ``[E]``.
            batch: Frame graph of every node ``[N]``.
            num_graphs: ``G``; a frame graph may have no nodes (its vector is the readout of nothing).

        Returns:
            A :class:`FrameEncoding` with ``frames [G, frame_dim]`` and optional pooling scores.
        """
        raise NotImplementedError(f"{type(self).__name__} must implement embed_frames()")

    def encode_frames(
        self, x: Tensor, edge_index: Tensor, edge_type: Tensor, batch: Tensor, num_graphs: int
    ) -> tuple[Tensor, FrameEncoding]:
        """The temporal head's input ``[G, lstm_input_dim]``, and the spatial part's encoding."""
        encoding = self.embed_frames(x, edge_index, edge_type, batch, num_graphs)
        return self.act(self.frame_proj(encoding.frames)), encoding

    def check_inputs(
        self, x: Tensor, edge_index: Tensor, edge_type: Tensor, batch: Tensor, num_graphs: int
    ) -> None:
        """Raise :class:`~roadscene2vec.errors.ValidationError` if the tensors do not fit the model."""
        check_graph_inputs(
            x,
            edge_index,
            edge_type,
            batch,
            num_node_features=self.num_node_features,
            num_relations=self.num_relations,
            num_graphs=num_graphs,
        )

    def forward(
        self,
        x: Tensor,
        edge_index: Tensor,
        edge_type: Tensor,
        batch: Tensor,
        frame_clip: Tensor,
        num_clips: int,
    ) -> ModelOutput:
        """Run the whole model on a batch of clips (see the class docstring)."""
        layout = ClipLayout.from_frame_clip(frame_clip, num_clips)
        num_graphs = frame_clip.numel()
        self.check_inputs(x, edge_index, edge_type, batch, num_graphs)
        frames, encoding = self.encode_frames(x, edge_index, edge_type, batch, num_graphs)
        head = self.temporal(frames, layout)
        return ModelOutput(
            logits=self.classifier(head.features),
            per_frame=self.temporal.per_frame,
            frame_embeddings=frames,
            clip_embeddings=head.clip_features,
            node_scores=encoding.node_scores,
            kept_nodes=encoding.kept_nodes,
            temporal_weights=head.weights,
        )
