"""The Python API (re-exported by ``roadscene2vec``): clips, graphs, models and pictures for notebooks."""

from roadscene2vec.api.functions import draw, extract, load_dataset, load_model, open_store, read_clip
from roadscene2vec.api.model import Model, Prediction
from roadscene2vec.api.scene import ClipScene, FrameScene, Picture

__all__ = [
    "ClipScene",
    "FrameScene",
    "Model",
    "Picture",
    "Prediction",
    "draw",
    "extract",
    "load_dataset",
    "load_model",
    "open_store",
    "read_clip",
]
