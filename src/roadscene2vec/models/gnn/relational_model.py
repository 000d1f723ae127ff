"""Shared constructor of the relational graph models (MRGCN, MRGIN): validated arguments, pooling.

Both models take the same arguments and differ only in their spatial layers (built by
:meth:`RelationalGraphModel.build_layers`) and in :meth:`embed_frames`.
"""

from __future__ import annotations

from collections.abc import Sequence

from torch import nn
from torch_geometric.nn import TopKPooling

from roadscene2vec.models._checks import (
    check_bool,
    check_choice,
    check_dims,
    check_fraction,
    check_optional_int,
)
from roadscene2vec.models.base import SpatioTemporalModel
from roadscene2vec.models.gnn.readout import READOUTS, GraphReadout
from roadscene2vec.models.gnn.rgcn_conv import CONV_TYPES
from roadscene2vec.models.gnn.sag_pool import RelationalSAGPooling

#: Node pooling choices of the graph models.
POOLINGS: tuple[str, ...] = ("sagpool", "topk", "none")


def build_pooling(
    pooling: str, in_channels: int, num_relations: int, ratio: float, conv: str, num_bases: int | None
) -> nn.Module | None:
    """The pooling module by name (``None`` for ``"none"``)."""
    if pooling == "sagpool":
        return RelationalSAGPooling(in_channels, num_relations, ratio=ratio, conv=conv, num_bases=num_bases)
    if pooling == "topk":
        return TopKPooling(in_channels, ratio=ratio)
    return None


class RelationalGraphModel(SpatioTemporalModel):
    """Base of MRGCN and MRGIN: checks the arguments, records ``hparams``, builds the readout.

    Args: as :class:`~roadscene2vec.models.gnn.mrgcn.MRGCN` (both models document them).

    Raises:
        ValidationError: Any argument outside what it accepts (the message names it).
    """

    def __init__(
        self,
        num_node_features: int,
        num_relations: int,
        num_classes: int = 2,
        hidden_dims: Sequence[int] = (64, 64),
        conv: str = "rgcn",
        num_bases: int | None = None,
        activation: str = "relu",
        dropout: float = 0.1,
        pooling: str = "sagpool",
        pooling_ratio: float = 0.5,
        readout: str = "add",
        temporal: str = "lstm_attn",
        lstm_input_dim: int = 50,
        lstm_hidden_dim: int = 20,
        concat_layers: bool = True,
    ) -> None:
        dims = check_dims("hidden_dims", hidden_dims)
        check_bool("concat_layers", concat_layers)
        super().__init__(
            num_node_features,
            num_relations,
            frame_dim=sum(dims) if concat_layers else dims[-1],
            num_classes=num_classes,
            temporal=temporal,
            lstm_input_dim=lstm_input_dim,
            lstm_hidden_dim=lstm_hidden_dim,
            activation=activation,
        )
        self.hidden_dims = dims
        self.conv_type = check_choice("conv", conv, CONV_TYPES)
        self.num_bases = check_optional_int("num_bases", num_bases)
        self.dropout = check_fraction("dropout", dropout, low=0.0, high=1.0, low_open=False, high_open=True)
        self.pooling = check_choice("pooling", pooling, POOLINGS)
        self.pooling_ratio = check_fraction(
            "pooling_ratio", pooling_ratio, low=0.0, high=1.0, low_open=True, high_open=False
        )
        self.concat_layers = concat_layers
        self.build_layers()
        self.readout = GraphReadout(check_choice("readout", readout, READOUTS))
        self.hparams = {
            "num_node_features": num_node_features,
            "num_relations": num_relations,
            "num_classes": num_classes,
            "hidden_dims": list(dims),
            "conv": conv,
            "num_bases": num_bases,
            "activation": activation,
            "dropout": self.dropout,
            "pooling": pooling,
            "pooling_ratio": self.pooling_ratio,
            "readout": readout,
            "temporal": temporal,
            "lstm_input_dim": lstm_input_dim,
            "lstm_hidden_dim": lstm_hidden_dim,
            "concat_layers": concat_layers,
        }

    def layer_widths(self) -> tuple[int, ...]:
        """``(F, d_1, ..., d_L)``: input and output width of every spatial layer."""
        return (self.num_node_features, *self.hidden_dims)

    def make_pooling(self, in_channels: int) -> nn.Module | None:
        """A pooling module of this model's kind for ``in_channels`` features (``None``: no pooling)."""
        return build_pooling(
            self.pooling, in_channels, self.num_relations, self.pooling_ratio, self.conv_type, self.num_bases
        )

    def build_layers(self) -> None:  # pragma: no cover - abstract
        """Create the spatial layers and pooling (subclasses; called after the checks)."""
        raise NotImplementedError(f"{type(self).__name__} must implement build_layers()")
