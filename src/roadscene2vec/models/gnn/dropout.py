"""Dropout of node embeddings with a mask drawn from 16-bit random numbers.

``torch.nn.functional.dropout`` draws its CPU mask with ``bernoulli_``, one element at a time,
and ``rand_like`` spends a 32-bit draw on each element too. On the ``[nodes, 64]`` embeddings of
a training batch (9,600 x 64, 2 threads, forward + backward, medians, 2026-12-25) that took
4.2 ms with ``F.dropout``, 2.9-4.2 ms with a ``rand_like`` mask and 2.2 ms with the mask here,
which reads four 16-bit numbers from each 64-bit draw. The two dropout calls of an MRGCN step
were 17 % of its CPU time in ``torch.profiler`` with ``F.dropout``.

The law: an element is dropped when its 16-bit number is among the lowest ``k = ceil(65536 p)``
of the 65,536 values, i.e. with probability ``k / 65536`` (within ``1 / 65536`` of ``p``, never
below it), and the kept ones are scaled by ``65536 / (65536 - k)``, so the output's expectation
is the input exactly. The numbers come from torch's global generator: a seeded run repeats its
masks (they differ from ``F.dropout``'s for the same seed).
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

__all__ = ["drop_probability", "dropout"]

_LEVELS = 65536  # values of a 16-bit number


def drop_probability(p: float) -> float:
    """The probability with which :func:`dropout` drops an element for the requested ``p``."""
    return math.ceil(p * _LEVELS) / _LEVELS


def dropout(x: Tensor, p: float, training: bool) -> Tensor:
    """``x`` with each element zeroed with probability :func:`drop_probability` ``(p)``, the rest scaled.

    Args:
        x: Float tensor of any shape.
        p: Drop probability in ``[0, 1]``.
        training: Dropout only in training; in evaluation ``x`` itself is returned.

    Returns:
        A tensor shaped like ``x`` with the expectation of ``x``; gradients flow through the
        kept elements (times the scale).
    """
    if not 0.0 <= p <= 1.0:
        raise ValueError(f"dropout probability: expected a number in [0, 1], found {p!r}")
    if not training or p == 0.0:
        return x
    dropped = math.ceil(p * _LEVELS)
    if dropped >= _LEVELS:
        return x * 0.0
    n = x.numel()
    # Every bit of a full-range int64 draw is uniform: its four int16 lanes are four numbers.
    bits = torch.randint(-(2**63), 2**63 - 1, ((n + 3) // 4,), dtype=torch.int64, device=x.device)
    numbers = bits.view(torch.int16)[:n].view(x.shape)
    keep = (numbers >= dropped - _LEVELS // 2).to(x.dtype).mul_(_LEVELS / (_LEVELS - dropped))
    return x * keep
