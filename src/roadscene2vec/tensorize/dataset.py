"""``SceneGraphDataset``: a torch ``Dataset`` over a store, one :class:`ClipGraphs` per clip.

Tensors are built once per dataset instance, a whole store part at a time, and kept in memory
(the original rebuilt them at every step of every epoch, §8.3). Batch clips with
``torch.utils.data.DataLoader(dataset, batch_size=..., collate_fn=collate_clips)``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import Dataset

from roadscene2vec.errors import ConfigError
from roadscene2vec.store.feature_spec import FeatureSpec
from roadscene2vec.store.reader import SceneGraphStore
from roadscene2vec.tensorize.clip_graphs import ClipGraphs
from roadscene2vec.tensorize.convert import part_to_clip_graphs
from roadscene2vec.tensorize.labels import AfterCollision, FrameLabelMode, LabelPolicy, UnratedPolicy
from roadscene2vec.types.task import Task


class SceneGraphDataset(Dataset):
    """The clips of a store as tensors.

    Args:
        store: A :class:`SceneGraphStore` or its folder.
        feature_spec: Node features to build; ``None`` = the store's saved spec. Its node kinds
            must be the store's vocabulary.
        task: A :class:`~roadscene2vec.types.task.Task` or its name (short names accepted; see
            :class:`LabelPolicy`).
        clip_ids: Clips to use (e.g. one split), in this order; ``None`` = every clip of the store.
        unrated: Policy for unrated clips (default: excluded, counted in :attr:`excluded`).
        frame_label_mode: ``"clip"`` (original) or ``"horizon"``.
        horizon_s: Horizon of ``"horizon"`` mode [s].
        after_collision: ``"drop"`` ends colliding clips at their collision frame (see :class:`LabelPolicy`).
        transform: Applied to each :class:`ClipGraphs` on access.

    Attributes:
        clip_ids: The clips kept, in dataset order.
        excluded: Clips left out, ``{clip_id: reason}``.
        policy: The label policy.

    Raises:
        ConfigError: ``feature_spec`` does not match the store's vocabulary, or ``clip_ids``
            names clips that are not in the store.
    """

    def __init__(
        self,
        store: SceneGraphStore | str | Path,
        feature_spec: FeatureSpec | None = None,
        task: Task | str = Task.SEQUENCE_CLASSIFICATION,
        *,
        clip_ids: Sequence[str] | None = None,
        unrated: UnratedPolicy = "exclude",
        frame_label_mode: FrameLabelMode = "clip",
        horizon_s: float = 2.0,
        after_collision: AfterCollision = "keep",
        transform: Callable[[ClipGraphs], ClipGraphs] | None = None,
    ) -> None:
        self.store = store if isinstance(store, SceneGraphStore) else SceneGraphStore(store)
        self.feature_spec = feature_spec or self.store.feature_spec
        if self.feature_spec.node_kinds != self.store.node_kinds:
            raise ConfigError(
                f"{self.store.root}: feature spec node kinds {list(self.feature_spec.node_kinds)} differ from "
                f"the store's vocabulary {list(self.store.node_kinds)}; build the spec from store.node_kinds"
            )
        try:
            task = Task.parse(task)
        except ValueError as err:
            raise ConfigError(f"SceneGraphDataset.{err}") from None
        self.policy = LabelPolicy(task=task, unrated=unrated, frame_label_mode=frame_label_mode, horizon_s=horizon_s,
                                  after_collision=after_collision)
        self.transform = transform
        wanted = self.store.clip_ids if clip_ids is None else list(clip_ids)
        missing = [c for c in wanted if c not in self.store]
        if missing:
            raise ConfigError(f"{self.store.root}: clip_ids not in the store: {missing[:10]}")
        records = self.store.records()
        self.excluded: dict[str, str] = {}
        kept = []
        for clip_id in wanted:
            reason = self.policy.exclusion_reason(records[clip_id])
            if reason is None:
                kept.append(clip_id)
            else:
                self.excluded[clip_id] = reason
        self.clip_ids: list[str] = kept
        self._kept = set(kept)
        self._cache: dict[str, ClipGraphs] = {}

    # -- metadata --------------------------------------------------------------------------

    @property
    def task(self) -> Task:
        """The task of the label policy."""
        return self.policy.task

    @property
    def num_features(self) -> int:
        """Node feature dimension ``F``."""
        return self.feature_spec.num_features

    @property
    def num_relations(self) -> int:
        """Number of relation types (``edge_type`` values are ``0..num_relations-1``)."""
        return len(self.store.relations)

    @property
    def relations(self) -> tuple[str, ...]:
        """Relation vocabulary."""
        return self.store.relations

    def exclusion_counts(self) -> dict[str, int]:
        """Number of excluded clips per reason."""
        counts: dict[str, int] = {}
        for reason in self.excluded.values():
            counts[reason] = counts.get(reason, 0) + 1
        return counts

    def clip_labels(self) -> np.ndarray:
        """``y_clip`` of every kept clip in dataset order, int64 ``[len(self)]`` (no tensors built)."""
        records = self.store.records()
        return np.asarray([self.policy.clip_label(records[c]) for c in self.clip_ids], dtype=np.int64)

    def check_feature_spec(self, expected: FeatureSpec) -> None:
        """Refuse to serve a model trained on other features.

        Raises:
            ConfigError: Listing every difference between ``expected`` and this dataset's spec.
        """
        problems = expected.compatible_with(self.feature_spec)
        if problems:
            raise ConfigError(
                f"{self.store.root}: the model expects other node features: {'; '.join(problems)}"
            )

    # -- access ----------------------------------------------------------------------------

    def __len__(self) -> int:
        return len(self.clip_ids)

    def __getitem__(self, index: int) -> ClipGraphs:
        if not -len(self) <= index < len(self):
            raise IndexError(f"dataset index {index} outside 0..{len(self) - 1}")
        return self.get(self.clip_ids[index])

    def get(self, clip_id: str) -> ClipGraphs:
        """The tensors of one kept clip (converted with its whole part on first access)."""
        item = self._cache.get(clip_id)
        if item is None:
            if clip_id not in self._kept:
                reason = self.excluded.get(clip_id, "not selected")
                raise KeyError(f"clip {clip_id!r} is not in this dataset ({reason})")
            part, _ = self.store.part_of(clip_id)
            self._load_part(part)
            item = self._cache[clip_id]
        return item if self.transform is None else self.transform(item)

    def preload(self, progress: Callable[[int, int], None] | None = None) -> SceneGraphDataset:
        """Convert every kept clip now (before forking DataLoader workers, for instance).

        Args:
            progress: Called with ``(parts done, parts total)``.
        """
        parts = sorted({self.store.part_of(c)[0] for c in self.clip_ids if c not in self._cache})
        for done, part in enumerate(parts, start=1):
            self._load_part(part)
            if progress is not None:
                progress(done, len(parts))
        return self

    def _load_part(self, part: int) -> None:
        converted = part_to_clip_graphs(self.store.read_part(part), self.feature_spec, self.policy, self._kept)
        self._cache.update(converted)

    def memory_bytes(self) -> int:
        """Bytes held by the cached tensors."""
        total = 0
        for item in self._cache.values():
            for name in ("x", "edge_index", "edge_type", "pos", "pos_mask", "node_ptr", "edge_ptr", "frame_index", "timestamp_s", "y_frame"):
                tensor: torch.Tensor = getattr(item, name)
                total += tensor.element_size() * tensor.nelement()
        return total
