"""Store -> PyTorch / PyG tensors: a dataset of clips and a collate that batches many clips."""

from roadscene2vec.tensorize import _pyg  # noqa: F401  (first: PyG imported quietly)
from roadscene2vec.tensorize.clip_graphs import ClipGraphs, FrameStride
from roadscene2vec.tensorize.collate import ClipBatch, collate_clips
from roadscene2vec.tensorize.convert import part_to_clip_graphs
from roadscene2vec.tensorize.dataset import SceneGraphDataset
from roadscene2vec.tensorize.labels import LabelPolicy

__all__ = ["ClipBatch", "ClipGraphs", "FrameStride", "LabelPolicy", "SceneGraphDataset", "collate_clips", "part_to_clip_graphs"]
