"""Relational graph convolution with every relation handled in one pass."""

from __future__ import annotations

import torch
from torch import Tensor
from torch_geometric.nn import FastRGCNConv, RGCNConv

from roadscene2vec.models._checks import check_choice
from roadscene2vec.models.gnn.grouped_messages import grouped_relational_messages
from roadscene2vec.models.gnn.relational_edges import RelationalEdges

#: Edge count from which :class:`VectorizedRGCNConv` groups edges by relation.
GROUPED_MIN_EDGES = 2048


class VectorizedRGCNConv(RGCNConv):
    r"""The relational graph convolution of Schlichtkrull et al. (2018), all relations at once.

    .. math::
        \mathbf{x}^{\prime}_i = \mathbf{\Theta}_{\textrm{root}} \mathbf{x}_i + \mathbf{b} +
        \sum_{r \in \mathcal{R}} \frac{1}{|\mathcal{N}_r(i)|}
        \sum_{j \in \mathcal{N}_r(i)} \mathbf{\Theta}_r \mathbf{x}_j

    with optional basis decomposition :math:`\mathbf{\Theta}_r = \sum_b a_{rb}\mathbf{V}_b`.

    This is :class:`torch_geometric.nn.RGCNConv` with ``aggr="mean"`` (the same parameters, the
    same ``state_dict`` keys, the same function), but its forward pass avoids PyG's Python loop
    of one message-passing call per relation, where small frame graphs with a dozen relations
    spend most of their time:

    * narrow layers, ``R * out_channels <= in_channels`` (e.g. a pooling scorer with one
      output), at any size: every node is transformed by every relation in one matrix product
      and the narrow messages averaged;
    * small graphs (fewer than :data:`GROUPED_MIN_EDGES` edges, e.g. one frame while streaming):
      messages are averaged per (target node, relation) slot with one scatter and transformed
      with one matrix product; when the layer narrows (``in_channels > out_channels``) the nodes
      are transformed first as above;
    * big sparse batches: edges are grouped by relation and every group gets one matrix
      product, so the work grows with the number of edges rather than nodes x relations.

    The grouping, the slots and the mean weights depend on the edges only: a model passes one
    :class:`~roadscene2vec.models.gnn.relational_edges.RelationalEdges` to all of its layers
    (``edges=``), so that they are computed once per batch.

    All paths compute the same function (by linearity), up to float rounding.

    Args:
        in_channels: Size of each input node vector ``F``.
        out_channels: Size of each output node vector ``H``.
        num_relations: Number of relations ``R``; ``edge_type`` must lie in ``0..R-1``.
        num_bases: Use the basis decomposition with this many bases (``None``: one full matrix
            per relation).
        root_weight: Add the transformed node itself (:math:`\mathbf{\Theta}_{\textrm{root}}`).
        bias: Add a learnable bias.
        aggr: ``"mean"`` (the formula above, the paper's RGCN) or ``"add"``: the plain sum over each
            relation's neighbours, which keeps how many there are (what a GIN layer needs).

    Shapes:
        - **input:** node features ``[N, F]``, edge indices ``[2, E]``, edge types ``[E]``
        - **output:** node features ``[N, H]``
    """

    def __init__(
        self,
        in_channels: int,
        out_channels: int,
        num_relations: int,
        num_bases: int | None = None,
        root_weight: bool = True,
        bias: bool = True,
        aggr: str = "mean",
    ) -> None:
        check_choice("aggr", aggr, ("mean", "add"))
        super().__init__(
            in_channels,
            out_channels,
            num_relations,
            num_bases=num_bases,
            aggr=aggr,
            root_weight=root_weight,
            bias=bias,
        )

    def relation_weights(self) -> Tensor:
        """The per-relation matrices ``[R, F, H]`` (expanded from the bases if any)."""
        weight = self.weight
        if self.num_bases is not None:
            weight = (self.comp @ weight.view(self.num_bases, -1)).view(
                self.num_relations, self.in_channels_l, self.out_channels
            )
        return weight

    def forward(
        self, x: Tensor, edge_index: Tensor, edge_type: Tensor, edges: RelationalEdges | None = None
    ) -> Tensor:
        """Convolve (see the class docstring); ``x`` must be a float tensor.

        Args:
            x: Node features ``[N, F]``.
            edge_index: ``[2, E]`` (source, target) node rows.
            edge_type: Relation of every edge ``[E]``.
            edges: The same edges prepared by :class:`RelationalEdges` (optional), shared by
                the layers of a model that read them so that they are grouped and counted once.
                Ignored unless it was built from these very ``edge_index``/``edge_type`` tensors.

        Returns:
            ``[N, H]``.
        """
        if (
            isinstance(x, tuple)
            or x is None
            or not torch.is_floating_point(x)
            or not isinstance(edge_index, Tensor)
        ):
            return super().forward(x, edge_index, edge_type)  # node-index inputs, sparse adjacency
        num_nodes, num_rel = x.size(0), self.num_relations
        if edges is None or not edges.matches(edge_index, edge_type, num_nodes, num_rel):
            edges = RelationalEdges(edge_index, edge_type, num_nodes, num_rel)
        in_dim, out_dim = self.in_channels_l, self.out_channels
        weight = self.relation_weights()
        num_edges = edges.num_edges
        if num_rel * out_dim <= in_dim or (
            in_dim > out_dim and not (num_edges >= GROUPED_MIN_EDGES and 2 * num_edges < num_nodes * num_rel)
        ):
            # Narrow layers (e.g. a pooling scorer with one output): transform every node by every
            # relation (and the root weight, as one more "relation") in one product, then average
            # the narrow messages. One product [N, F] @ [F, (R + 1) * H] instead of two, and no
            # [N, 1] @ [1, F] outer product in the backward, which BLAS does slowly.
            transforms = weight.permute(1, 0, 2).reshape(in_dim, num_rel * out_dim)
            width = num_rel + (self.root is not None)
            if self.root is not None:
                transforms = torch.cat([transforms, self.root], dim=1)
            per_rel = (x @ transforms).view(num_nodes * width, out_dim)
            message = per_rel.index_select(0, edge_index[0] * width + edge_type)
            if self.aggr != "add":
                message = message * edges.mean_norm(x.dtype)
            out = x.new_zeros(num_nodes, out_dim).index_add_(0, edge_index[1], message)
            if self.root is not None:
                out = out + per_rel.view(num_nodes, width, out_dim)[:, num_rel]
            return out + self.bias if self.bias is not None else out
        elif num_edges >= GROUPED_MIN_EDGES and 2 * num_edges < num_nodes * num_rel:
            # Big sparse batches: group the edges by relation, one [E_r, F] @ [F, H] product each.
            # Work grows with the number of edges, not with nodes x relations.
            src, dst, _, norm, sizes = edges.grouped(x.dtype)
            edge_weight = None if self.aggr == "add" else norm
            if x.dtype == weight.dtype and not torch.is_autocast_enabled(x.device.type):
                out = grouped_relational_messages(x, weight, src, dst, edge_weight, sizes)
            else:  # mixed precision: the same with autograd, so that autocast casts every product
                inputs = x.index_select(0, src)
                parts = zip(inputs.split(sizes), weight.unbind(0), strict=True)
                message = torch.cat([part @ w for part, w in parts])
                if edge_weight is not None:
                    message = message * edge_weight
                out = x.new_zeros(num_nodes, out_dim).index_add_(0, dst, message.to(x.dtype))
        else:  # average the inputs per slot, then one [N, R*F] @ [R*F, H] product
            inputs = x.index_select(0, edge_index[0])
            if self.aggr != "add":
                inputs = inputs * edges.mean_norm(x.dtype)
            mean = x.new_zeros(num_nodes * num_rel, in_dim).index_add_(0, edges.slot, inputs)
            out = mean.view(num_nodes, num_rel * in_dim) @ weight.reshape(num_rel * in_dim, out_dim)
        if self.root is not None:
            out = out + x @ self.root
        if self.bias is not None:
            out = out + self.bias
        return out


#: Relational convolutions selectable by name (``conv=`` of the models).
CONV_TYPES: tuple[str, ...] = ("rgcn", "fast_rgcn")


def build_relational_conv(
    conv: str, in_channels: int, out_channels: int, num_relations: int, num_bases: int | None = None
) -> RGCNConv:
    """A relational convolution by name.

    ``"rgcn"`` is :class:`VectorizedRGCNConv`; ``"fast_rgcn"`` is PyG's ``FastRGCNConv``, which
    computes the same function by gathering one weight matrix per edge (far slower on a CPU, kept
    for comparison with the original, whose default it was). The two share parameter names, so
    weights move between them.
    """
    check_choice("conv", conv, CONV_TYPES)
    if conv == "fast_rgcn":
        return FastRGCNConv(in_channels, out_channels, num_relations, num_bases=num_bases)
    return VectorizedRGCNConv(in_channels, out_channels, num_relations, num_bases=num_bases)
