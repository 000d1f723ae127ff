"""The edges of a batch, prepared once for every relational convolution that reads them.

An MRGCN forward pass runs its convolutions and its SAGPool scorer over the same edges. Each
:class:`~roadscene2vec.models.gnn.rgcn_conv.VectorizedRGCNConv` needs some of: the
(target node, relation) slot of every edge, the mean weight 1 / (same-relation edges into the target) of
every edge, and the edges grouped by relation. :class:`RelationalEdges` computes each of these the
first time a convolution asks and hands the same tensors to the next one, instead of every layer
sorting and counting the edges again.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import Tensor

#: Relation ids up to this bound are sorted as int16 by numpy's radix sort (CPU tensors).
_RADIX_MAX_RELATIONS = 2**15


def stable_argsort_small_ints(values: Tensor, bound: int) -> Tensor:
    """Stable ascending argsort of non-negative integers below ``bound``.

    On the CPU, with ``bound <= 2**15``, numpy's stable sort of int16 values (a radix sort, about
    10x faster than ``torch.argsort(stable=True)`` for the edge counts of a training batch);
    otherwise ``torch.argsort``. Both give the same permutation (stable: ties keep input order).

    Args:
        values: int64 ``[E]``, every value in ``0..bound-1``.
        bound: Exclusive upper bound of the values.

    Returns:
        int64 ``[E]`` on ``values.device``.
    """
    if values.device.type == "cpu" and bound <= _RADIX_MAX_RELATIONS and not values.requires_grad:
        order = np.argsort(values.numpy().astype(np.int16), kind="stable")
        return torch.from_numpy(order.astype(np.int64, copy=False))
    return torch.argsort(values, stable=True)


class RelationalEdges:
    """Typed edges of a batch with the derived index tensors the relational convolutions use.

    Every derived tensor is computed on first use and cached, so one object is built per forward
    pass and shared by all the layers that read the same edges (not across batches: the
    tensors belong to one batch). Nothing here needs gradients.

    Args:
        edge_index: ``[2, E]`` (source, target) node rows, int64.
        edge_type: Relation of every edge ``[E]``, int64 in ``0..R-1``.
        num_nodes: ``N``, the number of node rows the edges index.
        num_relations: ``R``.

    Shapes:
        - ``slot``: ``[E]``, ``target * R + relation``
        - ``mean_norm``: ``[E, 1]``, one over the number of same-relation edges into the target
        - ``grouped()``: edges sorted by relation (stable) as ``(src [E], dst [E], edge_type [E],
          mean_norm [E, 1], sizes)``, ``sizes[r]`` = edges of relation ``r`` (a list of ``R`` ints)
    """

    def __init__(self, edge_index: Tensor, edge_type: Tensor, num_nodes: int, num_relations: int) -> None:
        self.edge_index = edge_index
        self.edge_type = edge_type
        self.num_nodes = num_nodes
        self.num_relations = num_relations
        self._slot: Tensor | None = None
        self._mean_norm: Tensor | None = None
        self._grouped: tuple[Tensor, Tensor, Tensor, Tensor, list[int]] | None = None

    @property
    def num_edges(self) -> int:
        """``E``."""
        return int(self.edge_type.numel())

    def matches(self, edge_index: Tensor, edge_type: Tensor, num_nodes: int, num_relations: int) -> bool:
        """Whether these are the prepared edges of exactly these tensors (same objects and sizes)."""
        return (
            edge_index is self.edge_index
            and edge_type is self.edge_type
            and num_nodes == self.num_nodes
            and num_relations == self.num_relations
        )

    @property
    def slot(self) -> Tensor:
        """``target * R + relation`` of every edge, int64 ``[E]`` (input order)."""
        if self._slot is None:
            self._slot = self.edge_index[1] * self.num_relations + self.edge_type
        return self._slot

    def mean_norm(self, dtype: torch.dtype) -> Tensor:
        r"""``1 / |N_r(i)|`` of every edge ``(j, i, r)``, ``[E, 1]`` of ``dtype`` (input order)."""
        norm = self._mean_norm
        if norm is None or norm.dtype != dtype:
            count = torch.bincount(self.slot, minlength=self.num_nodes * self.num_relations)
            norm = count.clamp_(min=1).to(dtype).reciprocal_()[self.slot].unsqueeze(-1)
            self._mean_norm = norm
        return norm

    def grouped(self, dtype: torch.dtype) -> tuple[Tensor, Tensor, Tensor, Tensor, list[int]]:
        """The edges grouped by relation (see the class docstring); one host sync, on first use."""
        grouped = self._grouped
        if grouped is None or grouped[3].dtype != dtype:
            order = stable_argsort_small_ints(self.edge_type, self.num_relations).to(self.edge_type.device)
            sizes = torch.bincount(self.edge_type, minlength=self.num_relations).tolist()
            src, dst = self.edge_index[0][order], self.edge_index[1][order]
            grouped = (src, dst, self.edge_type[order], self.mean_norm(dtype)[order], sizes)
            self._grouped = grouped
        return grouped
