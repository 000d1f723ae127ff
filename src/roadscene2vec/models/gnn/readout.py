"""Per-graph readout: one vector per frame graph from its (kept) nodes."""

from __future__ import annotations

from torch import Tensor, nn
from torch_geometric.nn import global_add_pool, global_max_pool, global_mean_pool

from roadscene2vec.models._checks import check_choice

_POOLS = {"add": global_add_pool, "mean": global_mean_pool, "max": global_max_pool}
#: Readout names accepted by the models.
READOUTS: tuple[str, ...] = tuple(_POOLS)


class GraphReadout(nn.Module):
    r"""Sum, mean or maximum of each graph's node vectors.

    .. math::
        \mathbf{r}_g = \bigoplus_{i : b_i = g} \mathbf{x}_i, \qquad
        \bigoplus \in \{\textstyle\sum, \mathrm{mean}, \max\}

    A graph without nodes (e.g. an empty frame) reads out as zeros.

    Args:
        mode: ``"add"``, ``"mean"`` or ``"max"``.

    Shapes:
        - **input:** node features ``[N, F]``, graph of every node ``[N]``, number of graphs ``G``
        - **output:** ``[G, F]``
    """

    def __init__(self, mode: str = "add") -> None:
        super().__init__()
        self.mode = check_choice("readout", mode, READOUTS)
        self._pool = _POOLS[mode]

    def forward(self, x: Tensor, batch: Tensor, num_graphs: int) -> Tensor:
        """Read out every graph (see the class docstring)."""
        if num_graphs == 1 and x.size(0) > 0:  # one frame (streaming): a plain reduction, no scatter
            if self.mode == "add":
                return x.sum(dim=0, keepdim=True)
            if self.mode == "mean":
                return x.mean(dim=0, keepdim=True)
            return x.amax(dim=0, keepdim=True)
        return self._pool(x, batch, size=num_graphs)

    def extra_repr(self) -> str:
        return repr(self.mode)
