"""MRGCN: relational graph convolutions, pooling and readout per frame, a temporal head per clip."""

from __future__ import annotations

from collections.abc import Sequence

import torch
import torch.nn.functional as F
from torch import Tensor, nn
from torch_geometric.nn import TopKPooling

from roadscene2vec.models._checks import (
    check_bool,
    check_choice,
    check_dims,
    check_fraction,
    check_optional_int,
)
from roadscene2vec.models.base import SpatioTemporalModel
from roadscene2vec.models.gnn.readout import READOUTS, GraphReadout
from roadscene2vec.models.gnn.rgcn_conv import CONV_TYPES, build_relational_conv
from roadscene2vec.models.gnn.sag_pool import RelationalSAGPooling
from roadscene2vec.models.output import FrameEncoding
from roadscene2vec.models.registry import register_model

#: Node pooling choices of the graph models.
POOLINGS: tuple[str, ...] = ("sagpool", "topk", "none")


def build_pooling(
    pooling: str, in_channels: int, num_relations: int, ratio: float, conv: str, num_bases: int | None
) -> nn.Module | None:
    """The pooling module by name (``None`` for ``"none"``)."""
    if pooling == "sagpool":
        return RelationalSAGPooling(in_channels, num_relations, ratio=ratio, conv=conv, num_bases=num_bases)
    if pooling == "topk":
        return TopKPooling(in_channels, ratio=ratio)
    return None


@register_model("mrgcn")
class MRGCN(SpatioTemporalModel):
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

    def __init__(
        self,
        num_node_features: int,
        num_relations: int,
        num_classes: int = 2,
        hidden_dims: Sequence[int] = (64, 64),
        conv: str = "rgcn",
        num_bases: int | None = None,
        activation: str = "relu",
        dropout: float = 0.1,
        pooling: str = "sagpool",
        pooling_ratio: float = 0.5,
        readout: str = "add",
        temporal: str = "lstm_attn",
        lstm_input_dim: int = 50,
        lstm_hidden_dim: int = 20,
        concat_layers: bool = True,
    ) -> None:
        dims = check_dims("hidden_dims", hidden_dims)
        check_bool("concat_layers", concat_layers)
        super().__init__(
            num_node_features,
            num_relations,
            frame_dim=sum(dims) if concat_layers else dims[-1],
            num_classes=num_classes,
            temporal=temporal,
            lstm_input_dim=lstm_input_dim,
            lstm_hidden_dim=lstm_hidden_dim,
            activation=activation,
        )
        self.hidden_dims = dims
        self.conv_type = check_choice("conv", conv, CONV_TYPES)
        self.num_bases = check_optional_int("num_bases", num_bases)
        self.dropout = check_fraction("dropout", dropout, low=0.0, high=1.0, low_open=False, high_open=True)
        self.pooling = check_choice("pooling", pooling, POOLINGS)
        self.pooling_ratio = check_fraction(
            "pooling_ratio", pooling_ratio, low=0.0, high=1.0, low_open=True, high_open=False
        )
        self.concat_layers = concat_layers
        widths = (num_node_features, *dims)
        self.convs = nn.ModuleList(
            build_relational_conv(conv, widths[i], widths[i + 1], num_relations, num_bases)
            for i in range(len(dims))
        )
        pooled_dim = sum(dims) if concat_layers else dims[-1]
        self.pool = build_pooling(pooling, pooled_dim, num_relations, self.pooling_ratio, conv, num_bases)
        self.readout = GraphReadout(check_choice("readout", readout, READOUTS))
        self.hparams = {
            "num_node_features": num_node_features,
            "num_relations": num_relations,
            "num_classes": num_classes,
            "hidden_dims": list(dims),
            "conv": conv,
            "num_bases": num_bases,
            "activation": activation,
            "dropout": self.dropout,
            "pooling": pooling,
            "pooling_ratio": self.pooling_ratio,
            "readout": readout,
            "temporal": temporal,
            "lstm_input_dim": lstm_input_dim,
            "lstm_hidden_dim": lstm_hidden_dim,
            "concat_layers": concat_layers,
        }

    def embed_frames(
        self, x: Tensor, edge_index: Tensor, edge_type: Tensor, batch: Tensor, num_graphs: int
    ) -> FrameEncoding:
        """Convolutions -> (concatenation) -> pooling -> readout, ``[G, frame_dim]``."""
        layers = []
        h = x
        for conv in self.convs:
            h = F.dropout(self.act(conv(h, edge_index, edge_type)), self.dropout, self.training)
            layers.append(h)
        h = torch.cat(layers, dim=-1) if self.concat_layers and len(layers) > 1 else layers[-1]
        if self.pool is None:
            return FrameEncoding(self.readout(h, batch, num_graphs))
        h, _, _, batch, kept, score = self.pool(h, edge_index, edge_type, batch)
        return FrameEncoding(self.readout(h, batch, num_graphs), score, kept)
