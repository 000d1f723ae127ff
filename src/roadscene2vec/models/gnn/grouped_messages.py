"""Relational messages of edges grouped by relation, as one autograd node with a hand-written backward.

For big batches :class:`~roadscene2vec.models.gnn.rgcn_conv.VectorizedRGCNConv` groups the edges
by relation and multiplies every group by its relation's matrix. Written with autograd, that is a
gather, ``R`` products, a concatenation, a scaling and a scatter, each with its own backward
node, buffers and copies (the concatenation and its split, the scaled copies). Here the products
write into one preallocated buffer and the backward reuses the saved gathered inputs, which
halves the memory traffic of the layer; the function computed is the same.
"""

from __future__ import annotations

from typing import Any

import torch
from torch import Tensor
from torch.autograd.function import once_differentiable


class GroupedRelationalMessages(torch.autograd.Function):
    r"""``out[i] = sum over edges (j, i, r) of w_e * x[j] @ W[r]`` for edges sorted by relation.

    Call through :func:`grouped_relational_messages`.
    """

    @staticmethod
    def forward(
        ctx: Any,
        x: Tensor,
        weight: Tensor,
        src: Tensor,
        dst: Tensor,
        norm: Tensor | None,
        sizes: list[int],
        num_nodes: int,
    ) -> Tensor:
        in_dim, out_dim = weight.size(1), weight.size(2)
        inputs = x.index_select(0, src)
        # Scale whichever side is narrower (the same products, fewer multiplications).
        scale_inputs = norm is not None and in_dim < out_dim
        if norm is not None and scale_inputs:
            inputs.mul_(norm)
        message = x.new_empty(src.numel(), out_dim)
        for part, w, out in zip(inputs.split(sizes), weight.unbind(0), message.split(sizes), strict=True):
            if part.numel():
                torch.mm(part, w, out=out)
        if norm is not None and not scale_inputs:
            message.mul_(norm)
        ctx.save_for_backward(inputs, weight, src, dst, norm)
        ctx.sizes, ctx.scale_inputs, ctx.num_nodes, ctx.in_dim = sizes, scale_inputs, num_nodes, in_dim
        return x.new_zeros(num_nodes, out_dim).index_add_(0, dst, message)

    @staticmethod
    @once_differentiable
    def backward(ctx: Any, grad_out: Tensor) -> tuple[Tensor | None, ...]:
        inputs, weight, src, dst, norm = ctx.saved_tensors
        sizes, scale_inputs = ctx.sizes, ctx.scale_inputs
        grad_message = grad_out.index_select(0, dst)
        if norm is not None and not scale_inputs:
            grad_message.mul_(norm)
        grad_x = grad_weight = None
        parts, grads = inputs.split(sizes), grad_message.split(sizes)
        if ctx.needs_input_grad[1]:
            grad_weight = torch.zeros_like(weight)
            for part, grad, out in zip(parts, grads, grad_weight.unbind(0), strict=True):
                if part.numel():
                    torch.mm(part.t(), grad, out=out)
        if ctx.needs_input_grad[0]:
            grad_inputs = grad_message.new_empty(grad_message.size(0), ctx.in_dim)
            for grad, w, out in zip(grads, weight.unbind(0), grad_inputs.split(sizes), strict=True):
                if grad.numel():
                    torch.mm(grad, w.t(), out=out)
            if scale_inputs:
                grad_inputs.mul_(norm)
            grad_x = grad_out.new_zeros(ctx.num_nodes, ctx.in_dim).index_add_(0, src, grad_inputs)
        return grad_x, grad_weight, None, None, None, None, None


def grouped_relational_messages(
    x: Tensor, weight: Tensor, src: Tensor, dst: Tensor, norm: Tensor | None, sizes: list[int]
) -> Tensor:
    r"""Sum of the relation-transformed, weighted messages into every node.

    .. math::
        \mathbf{o}_i = \sum_{e = (j, i, r)} w_e \, \mathbf{x}_j \mathbf{W}_r

    Args:
        x: Node features ``[N, F]``.
        weight: Relation matrices ``[R, F, H]``.
        src: Source row of every edge ``[E]``, edges sorted by relation.
        dst: Target row of every edge ``[E]`` (same order).
        norm: Weight of every edge ``[E, 1]`` (same order), or ``None`` for weight one.
        sizes: Edges of each relation, ``R`` ints summing to ``E``.

    Returns:
        ``[N, H]``; differentiable in ``x`` and ``weight`` (once).
    """
    out: Tensor = GroupedRelationalMessages.apply(x, weight, src, dst, norm, sizes, x.size(0))
    return out
