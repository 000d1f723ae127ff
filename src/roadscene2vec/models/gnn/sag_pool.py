"""Self-attention graph pooling with a relational scorer (the original's RGCN-SAGPool)."""

from __future__ import annotations

import torch
from torch import Tensor, nn

from roadscene2vec.models._checks import check_fraction, check_int, check_optional_int
from roadscene2vec.models.gnn.rgcn_conv import build_relational_conv


def select_topk(score: Tensor, batch: Tensor, ratio: float, num_graphs: int | None = None) -> Tensor:
    """Indices of the ``ceil(ratio * n_g)`` highest-scoring nodes of every graph ``g`` (at least one).

    Args:
        score: Node scores ``[N]``.
        batch: Graph of every node ``[N]`` (need not be sorted).
        ratio: Fraction of each graph's nodes to keep, in ``(0, 1]``.
        num_graphs: Number of graphs (default: ``batch.max() + 1``).

    Returns:
        Kept node indices ``[N_kept]``, grouped by graph in increasing graph id, highest score
        first within a graph (ties keep the input order).
    """
    if score.numel() == 0:
        return batch.new_zeros(0)
    num_graphs = int(batch.max()) + 1 if num_graphs is None else num_graphs
    counts = torch.bincount(batch, minlength=num_graphs)
    # float64 and a small slack so that e.g. 0.3 * 10 keeps 3 nodes, not ceil(3.0000000000000004)
    keep = torch.ceil(ratio * counts.double() - 1e-9).to(torch.long)
    keep = torch.maximum(keep, counts.clamp(max=1)).clamp_(max=counts)
    order = torch.sort(score, descending=True, stable=True).indices
    order = order[torch.sort(batch[order], stable=True).indices]
    start = torch.cumsum(counts, 0) - counts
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

    def forward(
        self,
        x: Tensor,
        edge_index: Tensor,
        edge_type: Tensor,
        batch: Tensor | None = None,
        num_graphs: int | None = None,
    ) -> tuple[Tensor, Tensor, Tensor, Tensor, Tensor, Tensor]:
        """Score, keep the top nodes of every graph and filter the edges (see the class docstring)."""
        if batch is None:
            batch = x.new_zeros(x.size(0), dtype=torch.long)
        score = torch.tanh(self.scorer(x, edge_index, edge_type)).view(-1)
        perm = select_topk(score, batch, self.ratio, num_graphs)
        kept_score = score[perm]
        out = x[perm] * kept_score.unsqueeze(-1)
        if self.multiplier != 1.0:
            out = out * self.multiplier
        edge_index, edge_type = filter_edges(edge_index, edge_type, perm, x.size(0))
        return out, edge_index, edge_type, batch[perm], perm, kept_score

    def __repr__(self) -> str:
        return (
            f"{self.__class__.__name__}({self.scorer.__class__.__name__}, {self.in_channels}, "
            f"ratio={self.ratio}, multiplier={self.multiplier})"
        )
