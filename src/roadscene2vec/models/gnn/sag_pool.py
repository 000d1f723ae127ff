"""Self-attention graph pooling with a relational scorer (the original's RGCN-SAGPool)."""

from __future__ import annotations

import math

import torch
from torch import Tensor, nn

from roadscene2vec.models._checks import check_fraction, check_int, check_optional_int
from roadscene2vec.models.gnn.relational_edges import RelationalEdges
from roadscene2vec.models.gnn.rgcn_conv import VectorizedRGCNConv, build_relational_conv

#: Largest padding overhead (padded cells per node) at which :func:`select_topk` sorts per graph.
_MAX_PAD_PER_NODE = 4


def select_topk(score: Tensor, batch: Tensor, ratio: float, num_graphs: int | None = None) -> Tensor:
    """Indices of the ``ceil(ratio * n_g)`` highest-scoring nodes of every graph ``g`` (at least one).

    When every graph's nodes are contiguous and in graph order (as batches of frame graphs are),
    the scores are laid out as one padded row per graph and sorted row by row, which is much
    cheaper than two stable sorts of all ``N`` scores; otherwise (or when one graph is far
    bigger than the others, so the padding would dominate) all scores are sorted at once. Both
    give the same indices in the same order.

    Args:
        score: Node scores ``[N]``.
        batch: Graph of every node ``[N]`` (need not be sorted).
        ratio: Fraction of each graph's nodes to keep, in ``(0, 1]``.
        num_graphs: Number of graphs (default: ``batch.max() + 1``).

    Returns:
        Kept node indices ``[N_kept]``, grouped by graph in increasing graph id, highest score
        first within a graph (ties keep the input order).
    """
    num_nodes = score.numel()
    if num_nodes == 0:
        return batch.new_zeros(0)
    if num_graphs == 1:  # one frame (streaming): one sort, the count known on the host
        keep_one = min(num_nodes, max(1, math.ceil(ratio * float(num_nodes) - 1e-9)))
        return torch.sort(score, descending=True, stable=True).indices[:keep_one]
    num_graphs = int(batch.max()) + 1 if num_graphs is None else num_graphs
    counts = torch.bincount(batch, minlength=num_graphs)
    # float64 and a small slack so that e.g. 0.3 * 10 keeps 3 nodes, not ceil(3.0000000000000004)
    keep = torch.ceil(ratio * counts.double() - 1e-9).to(torch.long)
    keep = torch.maximum(keep, counts.clamp(max=1)).clamp_(max=counts)
    start = torch.cumsum(counts, 0) - counts
    largest, unsorted = torch.stack([counts.max(), (batch[1:] < batch[:-1]).sum()]).tolist()
    if not unsorted and num_graphs * largest <= _MAX_PAD_PER_NODE * num_nodes:
        # One row per graph, padded with -inf after the graph's nodes: a stable descending sort of
        # each row puts the real nodes first (a real -inf ties with the padding and precedes it).
        column = torch.arange(num_nodes, device=score.device) - start[batch]
        rows = score.new_full((num_graphs, largest), float("-inf")).index_put_((batch, column), score)
        order = torch.sort(rows, dim=1, descending=True, stable=True).indices
        kept = torch.arange(largest, device=score.device).unsqueeze(0) < keep.unsqueeze(1)
        return (order + start.unsqueeze(1))[kept]
    order = torch.sort(score, descending=True, stable=True).indices
    order = order[torch.sort(batch[order], stable=True).indices]
    graph = batch[order]
    rank = torch.arange(order.numel(), device=order.device) - start[graph]
    return order[rank < keep[graph]]


def filter_edges(
    edge_index: Tensor, edge_type: Tensor, kept: Tensor, num_nodes: int
) -> tuple[Tensor, Tensor]:
    """Edges whose two ends are both kept, renumbered to the kept nodes' positions in ``kept``."""
    new_row = torch.full((num_nodes,), -1, dtype=torch.long, device=kept.device)
    new_row[kept] = torch.arange(kept.numel(), device=kept.device)
    src, dst = new_row[edge_index[0]], new_row[edge_index[1]]
    mask = (src >= 0) & (dst >= 0)
    return torch.stack([src[mask], dst[mask]]), edge_type[mask]


class RelationalSAGPooling(nn.Module):
    r"""SAGPool (Lee et al., 2019) whose attention scores come from a relational convolution.

    .. math::
        \mathbf{y} = \tanh\left(\mathrm{RGCN}(\mathbf{X}, \mathcal{E})\right), \qquad
        \mathbf{i} = \mathrm{top}_k(\mathbf{y}) \text{ per graph}, \quad
        k_g = \lceil \mathrm{ratio} \cdot N_g \rceil, \qquad
        \mathbf{X}' = m \cdot \mathbf{X}_{\mathbf{i}} \odot \mathbf{y}_{\mathbf{i}}

    and the edges are restricted to the kept nodes. Written on public torch operations only (the
    original imported PyG's internal ``topk``/``filter_adj`` helpers, which later moved).

    Args:
        in_channels: Size of each node vector ``F``.
        num_relations: Number of relations ``R``.
        ratio: Fraction of each graph's nodes to keep, in ``(0, 1]``.
        conv: Scorer convolution, ``"rgcn"`` or ``"fast_rgcn"``.
        num_bases: Basis decomposition of the scorer (``None``: none).
        multiplier: Factor :math:`m` applied to the kept features.

    Shapes:
        - **input:** node features ``[N, F]``, edge indices ``[2, E]``, edge types ``[E]``,
          graph of every node ``[N]``
        - **output:** ``(x [N', F], edge_index [2, E'], edge_type [E'], batch [N'],
          perm [N'], score [N'])`` -- the PyG pooling convention; ``perm`` indexes the input
          nodes and ``score`` is the kept nodes' score.
    """

    def __init__(
        self,
        in_channels: int,
        num_relations: int,
        ratio: float = 0.5,
        conv: str = "rgcn",
        num_bases: int | None = None,
        multiplier: float = 1.0,
    ) -> None:
        super().__init__()
        self.in_channels = check_int("in_channels", in_channels)
        self.num_relations = check_int("num_relations", num_relations)
        self.ratio = check_fraction("pooling_ratio", ratio, low=0.0, high=1.0, low_open=True, high_open=False)
        self.multiplier = float(multiplier)
        self.scorer = build_relational_conv(
            conv, in_channels, 1, num_relations, check_optional_int("num_bases", num_bases)
        )

    def reset_parameters(self) -> None:
        """Re-initialise the scorer."""
        self.scorer.reset_parameters()

    def select(
        self,
        x: Tensor,
        edge_index: Tensor,
        edge_type: Tensor,
        batch: Tensor | None = None,
        num_graphs: int | None = None,
        edges: RelationalEdges | None = None,
    ) -> tuple[Tensor, Tensor, Tensor, Tensor]:
        """Score and keep the top nodes of every graph, without filtering the edges.

        For a model that reads the pooled nodes out and does not convolve them again (MRGCN),
        which need not pay for the edge filtering of :meth:`forward`.

        Args:
            x: Node features ``[N, F]``.
            edge_index: ``[2, E]`` (source, target) node rows.
            edge_type: Relation of every edge ``[E]``.
            batch: Graph of every node ``[N]`` (default: one graph).
            num_graphs: Number of graphs (default: ``batch.max() + 1``).
            edges: The same edges prepared for the scorer
                (:class:`~roadscene2vec.models.gnn.relational_edges.RelationalEdges`), optional.

        Returns:
            ``(x [N', F], batch [N'], perm [N'], score [N'])`` as in :meth:`forward`.
        """
        if batch is None:
            batch = x.new_zeros(x.size(0), dtype=torch.long)
        if edges is not None and isinstance(self.scorer, VectorizedRGCNConv):
            raw = self.scorer(x, edge_index, edge_type, edges=edges)
        else:
            raw = self.scorer(x, edge_index, edge_type)
        score = torch.tanh(raw).view(-1)
        perm = select_topk(score, batch, self.ratio, num_graphs)
        kept_score = score.index_select(0, perm)  # index_select: a cheaper backward than x[perm]
        out = x.index_select(0, perm) * kept_score.unsqueeze(-1)
        if self.multiplier != 1.0:
            out = out * self.multiplier
        return out, batch.index_select(0, perm), perm, kept_score

    def forward(
        self,
        x: Tensor,
        edge_index: Tensor,
        edge_type: Tensor,
        batch: Tensor | None = None,
        num_graphs: int | None = None,
        edges: RelationalEdges | None = None,
    ) -> tuple[Tensor, Tensor, Tensor, Tensor, Tensor, Tensor]:
        """Score, keep the top nodes of every graph and filter the edges (see the class docstring)."""
        out, kept_batch, perm, kept_score = self.select(x, edge_index, edge_type, batch, num_graphs, edges)
        edge_index, edge_type = filter_edges(edge_index, edge_type, perm, x.size(0))
        return out, edge_index, edge_type, kept_batch, perm, kept_score

    def __repr__(self) -> str:
        return (
            f"{self.__class__.__name__}({self.scorer.__class__.__name__}, {self.in_channels}, "
            f"ratio={self.ratio}, multiplier={self.multiplier})"
        )
