"""Training data in memory: per-clip items, their labels, and loaders over clip subsets.

Stores used for training are small enough (thousands of short clips) to hold as tensors, which
on two CPU cores is far faster than re-reading Parquet every epoch. Batching is by clips: one
``ClipBatch`` of ``batch_size`` clips per optimiser step.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np
import torch
from torch.utils.data import DataLoader

from roadscene2vec.errors import ConfigError
from roadscene2vec.train.config import TrainConfig
from roadscene2vec.types.task import Task

if TYPE_CHECKING:
    from torch.utils.data import Dataset

    from roadscene2vec.tensorize.labels import UnratedPolicy


@dataclass
class ClipData:
    """All clips of a store, tensorized, with what splitting and weighting need.

    Attributes:
        items: Per-clip items (``tensorize.SceneGraphDataset`` elements), ``[C]``.
        clip_ids: ``[C]``.
        clip_labels: Binary stratification label per clip ``[C]``: the risk label for sequence
            classification, "has a positive frame" for per-frame tasks.
        frame_labels: Per clip, its frame labels ``[T_c]`` (per-frame tasks; else empty arrays).
        collate: ``items -> ClipBatch``.
        feature_spec: The store's ``FeatureSpec``.
        relations: Relation vocabulary (edge type ``i`` is ``relations[i]``).
        num_node_features: ``F``.
        frame_period_s: Clip id -> time between source frames [s].
        store: Store description (root, extraction hash/config/vocabularies) for checkpoints.
        notes: What the loader dropped or assumed.
    """

    items: list[Any]
    clip_ids: list[str]
    clip_labels: np.ndarray
    frame_labels: list[np.ndarray]
    collate: Callable[[list[Any]], Any]
    feature_spec: Any
    relations: tuple[str, ...]
    num_node_features: int
    frame_period_s: dict[str, float]
    store: dict[str, Any] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.items)

    @classmethod
    def from_items(cls, items: Sequence[Any], collate: Callable[[list[Any]], Any], *, per_frame: bool,
                   feature_spec: Any, relations: Sequence[str], num_node_features: int,
                   frame_period_s: float | dict[str, float] = 0.1, store: dict[str, Any] | None = None) -> ClipData:
        """Collect labels by collating each item alone; drop clips without a usable label.

        A clip is dropped when its label is negative (unrated clip, unknown collision).
        """
        kept, ids, labels, frames, notes = [], [], [], [], []
        for item in items:
            one = item if hasattr(item, "y_frame") and hasattr(item, "clip_id") else _Single(collate([item]))
            clip_id = str(one.clip_id)
            if per_frame:
                y = one.y_frame.detach().cpu().numpy().astype(np.int64)
                if y.size == 0 or (y < 0).any():
                    notes.append(f"clip {clip_id}: dropped (no frame labels)")
                    continue
                label = int(y.max())
            else:
                label = int(one.y_clip)
                y = np.zeros(0, dtype=np.int64)
                if label < 0:
                    notes.append(f"clip {clip_id}: dropped (no risk label)")
                    continue
            kept.append(item)
            ids.append(clip_id)
            labels.append(label)
            frames.append(y)
        periods = frame_period_s if isinstance(frame_period_s, dict) else {c: float(frame_period_s) for c in ids}
        return cls(kept, ids, np.asarray(labels, dtype=np.int64), frames, collate, feature_spec,
                   tuple(relations), int(num_node_features), periods, dict(store or {}), notes)

    def subset(self, indices: np.ndarray) -> list[Any]:
        """The items at ``indices``."""
        return [self.items[int(i)] for i in indices]

    def labels_for_weights(self, indices: np.ndarray, per_frame: bool) -> np.ndarray:
        """The labels class weights are computed over: clip labels, or all frames' labels."""
        if per_frame:
            parts = [self.frame_labels[int(i)] for i in indices]
            return np.concatenate(parts) if parts else np.zeros(0, dtype=np.int64)
        return self.clip_labels[np.asarray(indices, dtype=np.int64)]

    def loader(self, indices: np.ndarray, *, batch_size: int, shuffle: bool, seed: int = 0) -> DataLoader:
        """A ``DataLoader`` of ``ClipBatch`` es over the clips at ``indices`` (single process)."""
        generator = torch.Generator().manual_seed(int(seed)) if shuffle else None
        # A list is a map-style dataset (``__len__`` and ``__getitem__``), which is all DataLoader reads.
        items = cast("Dataset[Any]", self.subset(indices))
        return DataLoader(items, batch_size=batch_size, shuffle=shuffle, generator=generator,
                          collate_fn=self.collate, num_workers=0)


class _Single:
    """Clip-level view of a one-clip batch (for items that are not ``ClipGraphs``)."""

    def __init__(self, batch: Any) -> None:
        self.clip_id, self.y_clip, self.y_frame = batch.clip_ids[0], int(batch.y_clip[0]), batch.y_frame


def dataset_task(config: TrainConfig) -> Task:
    """The ``SceneGraphDataset`` label task of a training task (per-frame tasks use frame labels)."""
    return Task.COLLISION_PREDICTION if config.per_frame else Task.SEQUENCE_CLASSIFICATION


def frame_transform(config: TrainConfig):
    """The dataset transform ``config`` asks for (``data.frame_stride``), or ``None``."""
    from roadscene2vec.tensorize import FrameStride

    return FrameStride(config.data.frame_stride) if config.data.frame_stride > 1 else None


def open_dataset(store: Any, config: TrainConfig, *, feature_spec: Any = None, unrated: UnratedPolicy = "exclude"):
    """A ``SceneGraphDataset`` labelled for ``config``'s task (frame-label mode and horizon) and
    thinned to its ``data.frame_stride``."""
    from roadscene2vec.store import SceneGraphStore
    from roadscene2vec.tensorize import SceneGraphDataset

    if not isinstance(store, SceneGraphStore):
        store = SceneGraphStore(Path(store))
    return SceneGraphDataset(store, feature_spec, dataset_task(config), unrated=unrated,
                             frame_label_mode=config.data.frame_labels, horizon_s=config.data.horizon_s,
                             after_collision=config.after_collision, transform=frame_transform(config))


def load_clip_data(store: Any, config: TrainConfig, *, feature_spec: Any = None) -> ClipData:
    """Read and tensorize every usable clip of a store into memory.

    Args:
        store: A ``SceneGraphStore`` or its folder.
        config: Training config (task, frame-label mode and horizon).
        feature_spec: Node features to build (default: the store's).

    Raises:
        ConfigError: The store has no usable clips for the task.
    """
    from roadscene2vec.tensorize import collate_clips

    dataset = open_dataset(store, config, feature_spec=feature_spec).preload()
    store = dataset.store
    periods = {cid: float(rec.frame_period_s) for cid, rec in store.records().items()}
    extraction = store.extraction.to_json()
    info = {"root": str(store.root), "extraction_sha256": extraction.get("sha256"), "extraction": extraction}
    data = ClipData.from_items(
        [dataset[i] for i in range(len(dataset))], collate_clips, per_frame=config.per_frame,
        feature_spec=dataset.feature_spec, relations=tuple(dataset.relations),
        num_node_features=int(dataset.num_features), frame_period_s=periods, store=info,
    )
    data.notes[:0] = [f"{count} clip(s) left out: {reason}" for reason, count in dataset.exclusion_counts().items()]
    if len(data) == 0:
        raise ConfigError(f"{store.root}: no clip has a label usable for task {config.task!r}")
    return data
