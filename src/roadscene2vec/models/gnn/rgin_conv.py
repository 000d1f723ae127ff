"""Relational GIN convolutions: one GIN per relation summed, or relation-specific first layers with a shared MLP."""

from __future__ import annotations

import math

import torch
from torch import Tensor, nn

from roadscene2vec.models.gnn.relational_edges import RelationalEdges


class RelationalGINConv(nn.Module):
    r"""The graph isomorphism operator of Xu et al. (2019), one per relation, summed over relations.

    .. math::
        \mathbf{x}^{\prime}_i = \sum_{r \in \mathcal{R}} h_{\mathbf{\Theta}_r}\left(
        (1 + \epsilon_r)\,\mathbf{x}_i + \sum_{j \in \mathcal{N}_r(i)} \mathbf{x}_j \right),
        \qquad h_{\mathbf{\Theta}_r}(\mathbf{z}) = \mathbf{W}_{2,r}\,
        \mathrm{ReLU}(\mathbf{W}_{1,r}\mathbf{z} + \mathbf{b}_{1,r}) + \mathbf{b}_{2,r}

    This equals the sum over relations of :class:`torch_geometric.nn.GINConv` applied to each
    relation's edges, each with its own two-layer MLP; the relations are batched into one
    scatter and two batched matrix products instead of a Python loop.

    Args:
        in_channels: Size of each input node vector ``F``.
        out_channels: Size of each output node vector ``H`` (also the MLP's hidden width).
        num_relations: Number of relations ``R``; ``edge_type`` must lie in ``0..R-1``.
        eps: Initial :math:`\epsilon_r` (the weight of the node itself is ``1 + eps``).
        train_eps: Learn :math:`\epsilon_r` per relation instead of keeping it fixed.

    Shapes:
        - **input:** node features ``[N, F]``, edge indices ``[2, E]``, edge types ``[E]``
        - **output:** node features ``[N, H]``
    """

    def __init__(
        self,
        in_channels: int,
        out_channels: int,
        num_relations: int,
        eps: float = 0.0,
        train_eps: bool = False,
    ) -> None:
        super().__init__()
        self.in_channels = in_channels
        self.out_channels = out_channels
        self.num_relations = num_relations
        self.initial_eps = eps
        self.weight1 = nn.Parameter(torch.empty(num_relations, in_channels, out_channels))
        self.bias1 = nn.Parameter(torch.empty(num_relations, 1, out_channels))
        self.weight2 = nn.Parameter(torch.empty(num_relations, out_channels, out_channels))
        self.bias2 = nn.Parameter(torch.empty(num_relations, 1, out_channels))
        if train_eps:
            self.eps = nn.Parameter(torch.empty(num_relations))
        else:
            self.register_buffer("eps", torch.empty(num_relations))
        self.reset_parameters()

    def reset_parameters(self) -> None:
        """Initialise each relation's MLP as ``torch.nn.Linear`` does, and every eps to its start value."""
        for weight, bias in ((self.weight1, self.bias1), (self.weight2, self.bias2)):
            bound = 1.0 / math.sqrt(weight.size(1))
            nn.init.uniform_(weight, -bound, bound)
            nn.init.uniform_(bias, -bound, bound)
        with torch.no_grad():
            self.eps.fill_(self.initial_eps)

    def forward(self, x: Tensor, edge_index: Tensor, edge_type: Tensor) -> Tensor:
        """Convolve (see the class docstring)."""
        num_nodes, num_rel = x.size(0), self.num_relations
        src, dst = edge_index[0], edge_index[1]
        slot = dst * num_rel + edge_type
        summed = x.new_zeros(num_nodes * num_rel, self.in_channels).index_add_(0, slot, x[src])
        z = summed.view(num_nodes, num_rel, -1) + (1.0 + self.eps).view(1, -1, 1) * x.unsqueeze(1)
        hidden = torch.relu(torch.baddbmm(self.bias1, z.transpose(0, 1), self.weight1))
        return torch.baddbmm(self.bias2, hidden, self.weight2).sum(dim=0)

    def __repr__(self) -> str:
        return (
            f"{self.__class__.__name__}({self.in_channels}, {self.out_channels}, "
            f"num_relations={self.num_relations})"
        )


class SharedMLPRelationalGINConv(nn.Module):
    r"""A relational GIN layer whose first MLP layer is relation-specific and the rest shared.

    .. math::
        \mathbf{x}^{\prime}_i = \mathbf{W}_2\,\mathrm{ReLU}\left(\mathrm{LayerNorm}\left(
        \mathbf{\Theta}_{\textrm{root}}\mathbf{x}_i + \mathbf{b}_1 +
        \sum_{r \in \mathcal{R}} \sum_{j \in \mathcal{N}_r(i)} \mathbf{\Theta}_r \mathbf{x}_j
        \right)\right) + \mathbf{b}_2

    GIN's update is :math:`\mathrm{MLP}((1 + \epsilon)\mathbf{x}_i + \sum_j \mathbf{x}_j)`; by
    linearity its first layer splits into a root term and one term per neighbour, and here each
    relation gets its own matrix for that term (the root matrix absorbs :math:`1 + \epsilon`).
    Neighbours are summed, not averaged, so the layer still sees how many there are.

    Why not :class:`RelationalGINConv` (one whole MLP per relation, summed): there every node
    passes through all ``R`` MLPs even for relations it has no edge of, so activations grow with
    ``R`` layer after layer; with the ~20 relations of the ``risk`` preset that made MRGIN
    diverge on some splits. Here the scale is fixed by the normalisation, and the cost is one
    :class:`~roadscene2vec.models.gnn.rgcn_conv.VectorizedRGCNConv` plus one ``H x H`` product.

    Args:
        in_channels: Size of each input node vector ``F``.
        out_channels: Size of each output node vector ``H`` (also the MLP's hidden width).
        num_relations: Number of relations ``R``; ``edge_type`` must lie in ``0..R-1``.
        num_bases: Basis decomposition of the relation matrices (``None``: one per relation).

    Shapes:
        - **input:** node features ``[N, F]``, edge indices ``[2, E]``, edge types ``[E]``
        - **output:** node features ``[N, H]``
    """

    def __init__(self, in_channels: int, out_channels: int, num_relations: int, num_bases: int | None = None) -> None:
        super().__init__()
        # Imported here: rgcn_conv imports PyG, which this module otherwise does not need.
        from roadscene2vec.models.gnn.rgcn_conv import VectorizedRGCNConv

        self.in_channels = in_channels
        self.out_channels = out_channels
        self.num_relations = num_relations
        self.relational = VectorizedRGCNConv(in_channels, out_channels, num_relations, num_bases=num_bases, aggr="add")
        self.norm = nn.LayerNorm(out_channels)
        self.linear = nn.Linear(out_channels, out_channels)

    def reset_parameters(self) -> None:
        """Re-initialise the relational layer, the normalisation and the second layer."""
        self.relational.reset_parameters()
        self.norm.reset_parameters()
        self.linear.reset_parameters()

    def forward(self, x: Tensor, edge_index: Tensor, edge_type: Tensor, edges: RelationalEdges | None = None) -> Tensor:
        """Convolve (see the class docstring); ``edges``: the same edges prepared once for every layer."""
        return self.linear(torch.relu(self.norm(self.relational(x, edge_index, edge_type, edges=edges))))

    def __repr__(self) -> str:
        return (
            f"{self.__class__.__name__}({self.in_channels}, {self.out_channels}, "
            f"num_relations={self.num_relations})"
        )


#: Relational GIN layers selectable by ``MRGIN(gin_mlp=...)``.
GIN_MLPS: tuple[str, ...] = ("shared", "per_relation")
