"""MRGCN: relational graph convolutions, pooling and readout per frame, a temporal head per clip."""

from __future__ import annotations

import torch
from torch import Tensor, nn

from roadscene2vec.models.gnn.dropout import dropout
from roadscene2vec.models.gnn.relational_edges import RelationalEdges
from roadscene2vec.models.gnn.relational_model import POOLINGS, RelationalGraphModel, build_pooling
from roadscene2vec.models.gnn.rgcn_conv import VectorizedRGCNConv, build_relational_conv
from roadscene2vec.models.gnn.sag_pool import RelationalSAGPooling
from roadscene2vec.models.output import FrameEncoding
from roadscene2vec.models.registry import register_model

__all__ = ["MRGCN", "POOLINGS", "build_pooling"]


@register_model("mrgcn")
class MRGCN(RelationalGraphModel):
    r"""Multi-relational GCN of roadscene2vec (Malawade et al., 2022), batched over many clips.

    Per frame graph: :math:`L` relational convolutions, each followed by the activation and
    dropout; the outputs of all layers concatenated (or only the last, ``concat_layers=False``);
    node pooling; readout. Then, per frame, ``Linear`` + activation to ``lstm_input_dim``; per
    clip, the temporal head; finally ``Linear`` to the classes (raw logits).

    .. math::
        \mathbf{H}^{(l)} = \mathrm{dropout}\left(\sigma\left(\mathrm{RGCN}^{(l)}
        (\mathbf{H}^{(l-1)}, \mathcal{E})\right)\right), \qquad
        \mathbf{r}_g = \mathrm{readout}\left(\mathrm{pool}\left(
        [\mathbf{H}^{(1)} \Vert \dots \Vert \mathbf{H}^{(L)}]\right)\right)_g

    Args:
        num_node_features: Width ``F`` of ``x`` (one-hot node kind, optionally kinematic columns).
        num_relations: Number of relations ``R``.
        num_classes: Output classes.
        hidden_dims: Width of every convolution layer (at least one layer).
        conv: ``"rgcn"`` (:class:`~roadscene2vec.models.gnn.rgcn_conv.VectorizedRGCNConv`) or
            ``"fast_rgcn"`` (PyG ``FastRGCNConv``, far slower on a CPU).
        num_bases: Basis decomposition of the convolutions (``None``: full matrices).
        activation: ``"relu"``, ``"leaky_relu"``, ``"elu"`` or ``"gelu"``.
        dropout: Dropout probability after every convolution, in ``[0, 1)``.
        pooling: ``"sagpool"`` (relational scorer), ``"topk"`` (PyG ``TopKPooling``) or ``"none"``.
        pooling_ratio: Fraction of each frame's nodes kept, in ``(0, 1]``.
        readout: ``"add"``, ``"mean"`` or ``"max"`` over each frame's kept nodes.
        temporal: ``"lstm_last"``, ``"lstm_sum"``, ``"lstm_attn"``, ``"lstm_seq"``, ``"mean"`` or
            ``"none"`` (see :mod:`roadscene2vec.models.temporal`).
        lstm_input_dim: Width of the per-frame vectors entering the temporal head.
        lstm_hidden_dim: Width of the temporal head's output.
        concat_layers: Pool the concatenation of all layers' outputs (the original) or only the
            last layer's.

    Shapes:
        See :class:`~roadscene2vec.models.base.SpatioTemporalModel`.

    Raises:
        ValidationError: Any argument outside what it accepts (the message names it).
    """

    def build_layers(self) -> None:
        """Relational convolutions ``convs`` and one pooling module ``pool`` (or ``None``)."""
        widths = self.layer_widths()
        self.convs = nn.ModuleList(
            build_relational_conv(self.conv_type, widths[i], widths[i + 1], self.num_relations, self.num_bases)
            for i in range(len(self.hidden_dims))
        )
        self.pool = self.make_pooling(sum(self.hidden_dims) if self.concat_layers else self.hidden_dims[-1])

    def embed_frames(
        self, x: Tensor, edge_index: Tensor, edge_type: Tensor, batch: Tensor, num_graphs: int
    ) -> FrameEncoding:
        """Convolutions -> (concatenation) -> pooling -> readout, ``[G, frame_dim]``."""
        edges = RelationalEdges(edge_index, edge_type, x.size(0), self.num_relations)
        layers = []
        h = x
        for conv in self.convs:
            out = conv(h, edge_index, edge_type, edges=edges) if isinstance(conv, VectorizedRGCNConv) else conv(
                h, edge_index, edge_type
            )
            h = dropout(self.act(out), self.dropout, self.training)
            layers.append(h)
        h = torch.cat(layers, dim=-1) if self.concat_layers and len(layers) > 1 else layers[-1]
        if self.pool is None:
            return FrameEncoding(self.readout(h, batch, num_graphs))
        if isinstance(self.pool, RelationalSAGPooling):  # the pooled edges are not used: skip them
            h, batch, kept, score = self.pool.select(h, edge_index, edge_type, batch, num_graphs, edges=edges)
        else:
            h, _, _, batch, kept, score = self.pool(h, edge_index, edge_type, batch)
        return FrameEncoding(self.readout(h, batch, num_graphs), score, kept)
