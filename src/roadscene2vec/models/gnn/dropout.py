"""Dropout of node embeddings with a mask drawn from uniform samples.

``torch.nn.functional.dropout`` draws its CPU mask with ``bernoulli_``, one element at a time:
on the ``[nodes, 64]`` embeddings of a training batch (about 9,600 x 64) that took 3.9-6 ms
against 1.9 ms for the same mask from ``rand_like`` (2026-12-25, 2 threads), and the two dropout
calls of an MRGCN step were 17 % of its CPU time in ``torch.profiler``. The mask here has the
same law: each element kept with probability ``1 - p`` (a uniform sample in ``[0, 1)`` is at
least ``p``), kept ones scaled by ``1 / (1 - p)``, from torch's global generator (so a seeded run
repeats itself). The draws differ from ``F.dropout``'s, so a seed gives other masks than it did.
"""

from __future__ import annotations

import torch
from torch import Tensor

__all__ = ["dropout"]


def dropout(x: Tensor, p: float, training: bool) -> Tensor:
    """``x`` with each element zeroed with probability ``p`` and the others scaled by ``1 / (1 - p)``.

    Args:
        x: Float tensor of any shape.
        p: Drop probability in ``[0, 1]``.
        training: Dropout only in training; in evaluation ``x`` itself is returned.

    Returns:
        A tensor shaped like ``x``; gradients flow through the kept elements (times the scale).
    """
    if not 0.0 <= p <= 1.0:
        raise ValueError(f"dropout probability: expected a number in [0, 1], found {p!r}")
    if not training or p == 0.0:
        return x
    if p == 1.0:
        return x * 0.0
    keep = (torch.rand_like(x) >= p).to(x.dtype).mul_(1.0 / (1.0 - p))
    return x * keep
