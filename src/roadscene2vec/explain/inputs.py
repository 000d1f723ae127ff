"""Open a checkpoint and the clips to run it on (store, raw dataset, clip folder or clips in memory)."""

from __future__ import annotations

import tempfile
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from roadscene2vec.errors import ConfigError
from roadscene2vec.train import checkpoint as ckpt
from roadscene2vec.train.config import TrainConfig, validate_config


@dataclass
class ModelInputs:
    """A loaded checkpoint and the clips prepared for it.

    Attributes:
        model: The model (eval mode).
        meta: Its checkpoint metadata.
        config: Its training config.
        store: The ``SceneGraphStore`` the clips are read from (a temporary one for raw clips,
            valid inside :func:`open_inputs` only).
        dataset: ``SceneGraphDataset`` of the selected clips, tensors as at training time.
        notes: Things reported while preparing (skipped clips ...).
    """

    model: Any
    meta: ckpt.CheckpointMeta
    config: TrainConfig
    store: Any
    dataset: Any
    notes: list[str] = field(default_factory=list)

    def batches(self, batch_size: int = 16) -> Iterator[Any]:
        """``ClipBatch`` es of the dataset's clips, in order."""
        from roadscene2vec.tensorize import collate_clips

        n = len(self.dataset)
        for start in range(0, n, batch_size):
            yield collate_clips([self.dataset[i] for i in range(start, min(start + batch_size, n))])


def load_model_checkpoint(checkpoint: str | Path) -> tuple[Any, ckpt.CheckpointMeta, TrainConfig]:
    """``(model, meta, training config)`` of a checkpoint, through ``train.checkpoint.load_checkpoint``.

    A run folder means its ``best/`` checkpoint.
    """
    path = Path(checkpoint)
    if (path / "best" / ckpt.META_FILE).is_file():
        checkpoint = path / "best"
    model, meta = ckpt.load_checkpoint(checkpoint)
    kind = ckpt.data_kind(meta.feature_spec)
    if kind != ckpt.GRAPH_KIND:
        raise ConfigError(f"{checkpoint}: the model reads {kind}, not scene graphs; explanations and "
                          "embeddings need a scene-graph model")
    return model, meta, validate_config(meta.training, "checkpoint.json: training")


@contextmanager
def open_inputs(checkpoint: Any, source: Any, *, clip_ids: Sequence[str] | None = None,
                on_error: str = "skip") -> Iterator[ModelInputs]:
    """Load ``checkpoint`` and prepare ``source`` for it (see ``train.predict.prepare_store``).

    Args:
        checkpoint: Checkpoint folder (or run folder), or an already loaded
            ``(model, meta, config)`` triple.
        source: Store folder, raw dataset folder, one clip folder, a ``types.Clip`` or clips.
        clip_ids: Only these clips, in this order (``None``: all).
        on_error: Raw folders: ``"skip"`` bad clips (noted) or ``"raise"``.

    Yields:
        The :class:`ModelInputs`; a temporary store is deleted on exit.

    Raises:
        FeatureSpecMismatchError: The clips have other features than the checkpoint's.
        ConfigError: ``clip_ids`` names clips that are not in the source.
    """
    from roadscene2vec.store import SceneGraphStore
    from roadscene2vec.tensorize import SceneGraphDataset
    from roadscene2vec.train.data import frame_transform
    from roadscene2vec.train.predict import prepare_store

    model, meta, config = checkpoint if isinstance(checkpoint, tuple) else load_model_checkpoint(checkpoint)
    name = str(source) if isinstance(source, str | Path) else "in-memory clips"
    with tempfile.TemporaryDirectory(prefix="rs2v-explain-") as tmp:
        root, notes = prepare_store(source, meta, tmp, on_error=on_error)
        store = SceneGraphStore(root)
        ckpt.check_compatible(meta, store.feature_spec, store.relations, store=name)
        missing = [c for c in clip_ids or () if c not in store]
        if missing:
            raise ConfigError(f"--clips: {missing[:10]} not in {name}; it has {store.clip_ids[:10]}"
                              f"{' ...' if len(store) > 10 else ''}")
        dataset = SceneGraphDataset(store, store.feature_spec, config.task, clip_ids=clip_ids, unrated="safe",
                                    frame_label_mode="clip", transform=frame_transform(config)).preload()
        yield ModelInputs(model, meta, config, store, dataset, notes)


def prefix(clip: Any, frames: int) -> Any:
    """The first ``frames`` frame graphs of a ``ClipGraphs`` (what a causal model has seen so far)."""
    n, e = int(clip.node_ptr[frames]), int(clip.edge_ptr[frames])
    return replace(clip, x=clip.x[:n], edge_index=clip.edge_index[:, :e], edge_type=clip.edge_type[:e],
                   pos=clip.pos[:n], pos_mask=clip.pos_mask[:n], node_ptr=clip.node_ptr[: frames + 1],
                   edge_ptr=clip.edge_ptr[: frames + 1], frame_index=clip.frame_index[:frames],
                   timestamp_s=clip.timestamp_s[:frames], y_frame=clip.y_frame[:frames])
