"""Spatio-temporal scene-graph models (PyG), their registry, weights files and streaming prediction."""

from roadscene2vec.models import _pyg  # noqa: F401  (first: PyG imported quietly)
from roadscene2vec.models.base import SpatioTemporalModel
from roadscene2vec.models.gnn import MRGCN, MRGIN
from roadscene2vec.models.output import FrameEncoding, ModelOutput
from roadscene2vec.models.registry import (
    available_models,
    build_model,
    get_model,
    register_model,
    unregister_model,
)
from roadscene2vec.models.sequence import ClipLayout
from roadscene2vec.models.streaming import StreamingPredictor
from roadscene2vec.models.temporal import CAUSAL_HEADS, TEMPORAL_HEADS, TemporalHead, build_temporal_head
from roadscene2vec.models.weights import load_weights, read_metadata, save_weights

__all__ = [
    "CAUSAL_HEADS",
    "MRGCN",
    "MRGIN",
    "TEMPORAL_HEADS",
    "ClipLayout",
    "FrameEncoding",
    "ModelOutput",
    "SpatioTemporalModel",
    "StreamingPredictor",
    "TemporalHead",
    "available_models",
    "build_model",
    "build_temporal_head",
    "get_model",
    "load_weights",
    "read_metadata",
    "register_model",
    "save_weights",
    "unregister_model",
]
