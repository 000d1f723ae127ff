"""Masked "general" (Luong) attention over the time steps of each clip."""

from __future__ import annotations

import torch
from torch import Tensor, nn


class TemporalAttention(nn.Module):
    r"""Attention of a query vector over a padded sequence, masked to each sequence's length.

    The "general" score of Luong et al. (2015), as the original's ``torchnlp`` ``Attention``:

    .. math::
        \mathbf{q}' = \mathbf{W}_{in}\mathbf{q}, \qquad
        \alpha_t = \operatorname{softmax}_{t < L}\left(\mathbf{q}'^\top \mathbf{h}_t\right), \qquad
        \mathbf{o} = \tanh\left(\mathbf{W}_{out}\left[\textstyle\sum_t \alpha_t \mathbf{h}_t
        \,\Vert\, \mathbf{q}'\right]\right)

    Steps ``t >= L`` (padding) get weight exactly zero.

    Args:
        dim: Size of the query and of every context vector.

    Shapes:
        - **input:** query ``[C, dim]``, context ``[C, T, dim]``, mask ``[C, T]`` bool
          (every row with at least one true entry)
        - **output:** attended ``[C, dim]``, weights ``[C, T]`` (rows sum to one)
    """

    def __init__(self, dim: int) -> None:
        super().__init__()
        self.dim = dim
        self.linear_in = nn.Linear(dim, dim, bias=False)
        self.linear_out = nn.Linear(2 * dim, dim, bias=False)
        self.reset_parameters()

    def reset_parameters(self) -> None:
        """Re-initialise both projections."""
        self.linear_in.reset_parameters()
        self.linear_out.reset_parameters()

    def forward(self, query: Tensor, context: Tensor, mask: Tensor) -> tuple[Tensor, Tensor]:
        """Attend ``query`` over ``context`` (see the class docstring)."""
        query = self.linear_in(query)
        scores = torch.bmm(context, query.unsqueeze(-1)).squeeze(-1)
        scores = scores.masked_fill(~mask, float("-inf"))
        weights = torch.softmax(scores, dim=-1)
        mix = torch.bmm(weights.unsqueeze(1), context).squeeze(1)
        attended = torch.tanh(self.linear_out(torch.cat([mix, query], dim=-1)))
        return attended, weights

    def __repr__(self) -> str:
        return f"{self.__class__.__name__}({self.dim})"
