"""Graph models and layers: relational convolutions, pooling, readout, MRGCN and MRGIN."""

from roadscene2vec.models.gnn.mrgcn import MRGCN, POOLINGS
from roadscene2vec.models.gnn.mrgin import MRGIN
from roadscene2vec.models.gnn.readout import READOUTS, GraphReadout
from roadscene2vec.models.gnn.relational_model import RelationalGraphModel
from roadscene2vec.models.gnn.rgcn_conv import CONV_TYPES, VectorizedRGCNConv, build_relational_conv
from roadscene2vec.models.gnn.rgin_conv import RelationalGINConv, SharedMLPRelationalGINConv
from roadscene2vec.models.gnn.sag_pool import RelationalSAGPooling, filter_edges, select_topk

__all__ = [
    "CONV_TYPES",
    "MRGCN",
    "MRGIN",
    "POOLINGS",
    "READOUTS",
    "GraphReadout",
    "RelationalGINConv",
    "SharedMLPRelationalGINConv",
    "RelationalGraphModel",
    "RelationalSAGPooling",
    "VectorizedRGCNConv",
    "build_relational_conv",
    "filter_edges",
    "select_topk",
]
