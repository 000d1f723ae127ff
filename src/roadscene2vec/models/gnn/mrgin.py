"""MRGIN: relational GIN layers with a readout after every layer (GIN-style), a temporal head per clip."""

from __future__ import annotations

import inspect
from typing import Any

import torch
from torch import Tensor, nn

from roadscene2vec.models._checks import check_choice
from roadscene2vec.models.gnn.dropout import dropout
from roadscene2vec.models.gnn.relational_edges import RelationalEdges
from roadscene2vec.models.gnn.relational_model import RelationalGraphModel
from roadscene2vec.models.gnn.rgin_conv import GIN_MLPS, RelationalGINConv, SharedMLPRelationalGINConv
from roadscene2vec.models.gnn.sag_pool import RelationalSAGPooling
from roadscene2vec.models.output import FrameEncoding
from roadscene2vec.models.registry import register_model


@register_model("mrgin")
class MRGIN(RelationalGraphModel):
    r"""Multi-relational GIN of roadscene2vec: one GIN per relation, summed, read out after every layer.

    Per frame graph, for every layer :math:`l`: relational GIN convolution, activation, dropout;
    the layer's output is pooled and read out (the unpooled features continue to the next
    layer); the readouts of all layers are concatenated (or only the last one's,
    ``concat_layers=False``). The rest is as :class:`~roadscene2vec.models.gnn.mrgcn.MRGCN`.

    .. math::
        \mathbf{H}^{(l)} = \mathrm{dropout}\left(\sigma\left(\mathrm{RGIN}^{(l)}
        (\mathbf{H}^{(l-1)}, \mathcal{E})\right)\right), \qquad
        \mathbf{r}_g = \left[\mathrm{readout}(\mathrm{pool}^{(1)}(\mathbf{H}^{(1)}))_g \Vert \dots
        \Vert \mathrm{readout}(\mathrm{pool}^{(L)}(\mathbf{H}^{(L)}))_g\right]

    Fixes of the original: the per-layer pooling modules are registered (trained and saved),
    and the ``mean`` head has consistent widths (it is the same head as MRGCN's).

    Args:
        num_node_features: Width ``F`` of ``x``.
        num_relations: Number of relations ``R``.
        num_classes: Output classes.
        hidden_dims: Width of every GIN layer (at least one layer).
        conv: Convolution of the SAGPool scorers, ``"rgcn"`` or ``"fast_rgcn"`` (the spatial
            layers are always :class:`~roadscene2vec.models.gnn.rgin_conv.RelationalGINConv`).
        num_bases: Basis decomposition of the SAGPool scorers.
        activation: ``"relu"``, ``"leaky_relu"``, ``"elu"`` or ``"gelu"``.
        dropout: Dropout probability after every layer, in ``[0, 1)``.
        pooling: ``"sagpool"``, ``"topk"`` or ``"none"`` (one pooling module per read-out layer).
        pooling_ratio: Fraction of each frame's nodes kept, in ``(0, 1]``.
        readout: ``"add"``, ``"mean"`` or ``"max"``.
        temporal: Temporal head (see :mod:`roadscene2vec.models.temporal`).
        lstm_input_dim: Width of the per-frame vectors entering the temporal head.
        lstm_hidden_dim: Width of the temporal head's output.
        concat_layers: Concatenate every layer's readout (the original) or read out the last only.
        gin_mlp: ``"shared"`` (default): relation-specific first layers and one normalised MLP,
            :class:`~roadscene2vec.models.gnn.rgin_conv.SharedMLPRelationalGINConv`;
            ``"per_relation"``: one whole MLP per relation, summed,
            :class:`~roadscene2vec.models.gnn.rgin_conv.RelationalGINConv` (the form of earlier
            releases, whose checkpoints need it; it diverged on some splits of the ``risk``
            graphs). Set it in a train config as ``model.options.gin_mlp``.

    Shapes:
        See :class:`~roadscene2vec.models.base.SpatioTemporalModel`. ``node_scores`` and
        ``kept_nodes`` of the output come from the last layer's pooling.

    Raises:
        ValidationError: Any argument outside what it accepts (the message names it).
    """

    def __init__(self, *args: Any, gin_mlp: str = "shared", **kwargs: Any) -> None:
        # Set before the base constructor, which calls build_layers().
        self.gin_mlp = check_choice("gin_mlp", gin_mlp, GIN_MLPS)
        super().__init__(*args, **kwargs)
        self.hparams["gin_mlp"] = self.gin_mlp

    def build_layers(self) -> None:
        """Relational GIN layers ``convs`` and one pooling module per read-out layer ``pools``."""
        widths = self.layer_widths()
        if self.gin_mlp == "shared":
            self.convs = nn.ModuleList(
                SharedMLPRelationalGINConv(widths[i], widths[i + 1], self.num_relations, num_bases=self.num_bases)
                for i in range(len(self.hidden_dims))
            )
        else:
            self.convs = nn.ModuleList(
                RelationalGINConv(widths[i], widths[i + 1], self.num_relations) for i in range(len(self.hidden_dims))
            )
        # Only layers whose readout is used get a pooling module, so every parameter is trained.
        read_out = self.hidden_dims if self.concat_layers else self.hidden_dims[-1:]
        self.pools = nn.ModuleList(p for p in map(self.make_pooling, read_out) if p is not None)

    def embed_frames(
        self, x: Tensor, edge_index: Tensor, edge_type: Tensor, batch: Tensor, num_graphs: int
    ) -> FrameEncoding:
        """Per layer: convolution, (pooling,) readout; the readouts concatenated, ``[G, frame_dim]``."""
        first_read = len(self.convs) - (len(self.hidden_dims) if self.concat_layers else 1)
        readouts, score, kept = [], None, None
        edges = RelationalEdges(edge_index, edge_type, x.size(0), self.num_relations)  # shared by all layers
        h = x
        for index, conv in enumerate(self.convs):
            if isinstance(conv, SharedMLPRelationalGINConv):
                out = conv(h, edge_index, edge_type, edges=edges)
            else:
                out = conv(h, edge_index, edge_type)
            h = dropout(self.act(out), self.dropout, self.training)
            if index < first_read:
                continue
            if self.pools:
                pool = self.pools[index - first_read]
                if isinstance(pool, RelationalSAGPooling):  # the pooled edges are not used: skip them
                    pooled, pooled_batch, kept, score = pool.select(
                        h, edge_index, edge_type, batch, num_graphs, edges=edges
                    )
                else:
                    pooled, _, _, pooled_batch, kept, score = pool(h, edge_index, edge_type, batch)
            else:
                pooled, pooled_batch = h, batch
            readouts.append(self.readout(pooled, pooled_batch, num_graphs))
        frames = torch.cat(readouts, dim=-1) if len(readouts) > 1 else readouts[0]
        return FrameEncoding(frames, score, kept)


# The trainer matches config fields to constructor parameters by signature: show the base
# class's parameters plus gin_mlp rather than *args/**kwargs.
MRGIN.__signature__ = inspect.signature(RelationalGraphModel).replace(  # type: ignore[attr-defined]
    parameters=[
        *inspect.signature(RelationalGraphModel).parameters.values(),
        inspect.Parameter("gin_mlp", inspect.Parameter.KEYWORD_ONLY, default="shared", annotation="str"),
    ]
)
