"""Argument and input checks shared by the models (errors name the argument, expected and found)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import torch
import torch.nn.functional as F
from torch import Tensor

from roadscene2vec.errors import ValidationError

#: Activation names accepted by every built-in model, and the functions they select.
ACTIVATIONS: dict[str, Callable[[Tensor], Tensor]] = {
    "relu": F.relu,
    "leaky_relu": F.leaky_relu,
    "elu": F.elu,
    "gelu": F.gelu,
}


def check_int(name: str, value: Any, *, minimum: int = 1) -> int:
    """Return ``value`` if it is an ``int`` (not a ``bool``) of at least ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValidationError(f"{name}: expected an integer >= {minimum}, found {value!r}")
    if value < minimum:
        raise ValidationError(f"{name}: expected an integer >= {minimum}, found {value}")
    return value


def check_optional_int(name: str, value: Any, *, minimum: int = 1) -> int | None:
    """Like :func:`check_int`, but ``None`` is accepted and returned."""
    return None if value is None else check_int(name, value, minimum=minimum)


def check_choice(name: str, value: Any, choices: Sequence[str]) -> str:
    """Return ``value`` if it is one of ``choices``."""
    if not isinstance(value, str) or value not in choices:
        raise ValidationError(f"{name}: expected one of {list(choices)}, found {value!r}")
    return value


def check_fraction(
    name: str, value: Any, *, low: float, high: float, low_open: bool, high_open: bool
) -> float:
    """Return ``value`` as a float if it lies in the interval described by the bounds."""
    left, right = "(" if low_open else "[", ")" if high_open else "]"
    interval = f"{left}{low}, {high}{right}"
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValidationError(f"{name}: expected a number in {interval}, found {value!r}")
    value = float(value)
    too_low = value <= low if low_open else value < low
    too_high = value >= high if high_open else value > high
    if too_low or too_high or value != value:
        raise ValidationError(f"{name}: expected a number in {interval}, found {value}")
    return value


def check_bool(name: str, value: Any) -> bool:
    """Return ``value`` if it is a ``bool``."""
    if not isinstance(value, bool):
        raise ValidationError(f"{name}: expected True or False, found {value!r}")
    return value


def check_dims(name: str, value: Any) -> tuple[int, ...]:
    """Return layer widths as a tuple of positive ints; an empty list is refused.

    A comma string such as the original's ``layer_spec`` (``"64,32"``) is refused with a hint,
    because a ``str`` is a sequence of characters and would otherwise be misread.
    """
    if isinstance(value, str):
        raise ValidationError(
            f"{name}: expected a sequence of layer widths such as (64, 64), found the string {value!r}; "
            f"pass a list of ints instead"
        )
    if not isinstance(value, Sequence):
        raise ValidationError(f"{name}: expected a sequence of positive ints, found {value!r}")
    if len(value) == 0:
        raise ValidationError(
            f"{name}: expected at least one layer width, found an empty sequence "
            f"(a model without graph layers cannot see the graph structure)"
        )
    return tuple(check_int(f"{name}[{i}]", width) for i, width in enumerate(value))


def check_graph_inputs(
    x: Tensor,
    edge_index: Tensor,
    edge_type: Tensor,
    batch: Tensor,
    *,
    num_node_features: int,
    num_relations: int,
    num_graphs: int,
) -> None:
    """Check the tensors of a batch of frame graphs against the model's sizes.

    Shapes are checked for free; the value ranges cost one host synchronisation, which is
    cheap against a forward pass and stops an out-of-range relation id from silently reading
    another node's slot in the vectorised relational convolutions.

    Raises:
        ValidationError: Naming the tensor, what was expected and what was found.
    """
    if x.dim() != 2 or x.size(1) != num_node_features or not x.is_floating_point():
        raise ValidationError(
            f"x: expected a float tensor [N, {num_node_features}], found {x.dtype} {list(x.shape)}"
        )
    num_nodes = x.size(0)
    if edge_index.dim() != 2 or edge_index.size(0) != 2 or edge_index.dtype != torch.long:
        raise ValidationError(
            f"edge_index: expected an int64 tensor [2, E], found {edge_index.dtype} {list(edge_index.shape)}"
        )
    num_edges = edge_index.size(1)
    if edge_type.dim() != 1 or edge_type.numel() != num_edges or edge_type.dtype != torch.long:
        raise ValidationError(
            f"edge_type: expected an int64 tensor [{num_edges}], found {edge_type.dtype} {list(edge_type.shape)}"
        )
    if batch.dim() != 1 or batch.numel() != num_nodes or batch.dtype != torch.long:
        raise ValidationError(
            f"batch: expected an int64 tensor [{num_nodes}], found {batch.dtype} {list(batch.shape)}"
        )
    bounds = []
    if num_edges:
        bounds += [edge_index.min(), edge_index.max(), edge_type.min(), edge_type.max()]
    if num_nodes:
        bounds += [batch.min(), batch.max()]
    if not bounds:
        return
    values = torch.stack(bounds).tolist()
    if num_edges:
        (lo, hi, tlo, thi), values = values[:4], values[4:]
        if lo < 0 or hi >= num_nodes:
            raise ValidationError(f"edge_index: expected node rows in 0..{num_nodes - 1}, found {lo}..{hi}")
        if tlo < 0 or thi >= num_relations:
            raise ValidationError(
                f"edge_type: expected relation ids in 0..{num_relations - 1}, found {tlo}..{thi}"
            )
    if num_nodes:
        blo, bhi = values
        if blo < 0 or bhi >= num_graphs:
            raise ValidationError(
                f"batch: expected frame-graph ids in 0..{num_graphs - 1} (one per frame_clip entry), "
                f"found {blo}..{bhi}"
            )
