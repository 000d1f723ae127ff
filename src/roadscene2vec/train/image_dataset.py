"""Preprocessed image clips as a torch dataset, and their batches for the CNN baselines.

Items carry what the trainer's ``ClipData`` reads from any item (``clip_id``, ``y_clip``,
``y_frame``), so ``ClipData.from_items(dataset.items, collate_image_clips, ...)`` works as for
scene graphs. A batch (:class:`ImageClipBatch`) has the same label and bookkeeping fields as the
graph ``ClipBatch`` (``y_clip``, ``y_frame``, ``frame_clip``, ``frame_index``,
``collision_frame``, ``clip_ids``, ``num_clips``), with the padded frames as ``x`` and ``None``
for the graph tensors, so the trainer's call ``model(batch.x, batch.edge_index, batch.edge_type,
batch.batch, batch.frame_clip, batch.num_clips)`` runs the models of
:mod:`roadscene2vec.models.cnn` unchanged.

Labels follow :class:`roadscene2vec.tensorize.labels.LabelPolicy`: the clip label is the risk
label; per-frame labels are the clip label on every frame (``"clip"``, the original) or 1 from
``horizon_s`` before the first collision on (``"horizon"``). Pixels are normalised with the
ImageNet mean and standard deviation (the original fed raw 0-255 values to its CNNs).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import Dataset

from roadscene2vec.errors import ConfigError
from roadscene2vec.images.preprocess import read_clip_tensors, read_manifest
from roadscene2vec.types.task import Task

#: ImageNet statistics (RGB order), used for every baseline.
MEAN_RGB = (0.485, 0.456, 0.406)
STD_RGB = (0.229, 0.224, 0.225)


@dataclass(frozen=True, slots=True, eq=False)
class ImageClipItem:
    """One clip's frames and labels.

    Attributes:
        clip_id: Clip folder name.
        frames: uint8 ``[T, C, H, W]``.
        y_clip: 1 risky, 0 safe, -1 unknown.
        y_frame: int64 ``[T]``.
        frame_index: int64 ``[T]`` source frame numbers.
        collision_frame: First collision frame, -1 none.
    """

    clip_id: str
    frames: torch.Tensor
    y_clip: int
    y_frame: torch.Tensor
    frame_index: torch.Tensor
    collision_frame: int


@dataclass(frozen=True, slots=True, eq=False)
class ImageClipBatch:
    """``C`` clips of up to ``T`` frames (``G`` frames in total).

    Attributes:
        x: Frames, float32 ``[C, T, channels, H, W]``, normalised; zero past each clip's length.
        lengths: int64 ``[C]`` frames per clip (on the CPU).
        frame_clip: int64 ``[G]`` clip of each real frame (clips contiguous, in time order).
        frame_index: int64 ``[G]``.
        y_frame: int64 ``[G]``.
        y_clip: int64 ``[C]``.
        collision_frame: int64 ``[C]`` (-1 none).
        clip_ids: ``C`` ids.
    """

    x: torch.Tensor
    lengths: torch.Tensor
    frame_clip: torch.Tensor
    frame_index: torch.Tensor
    y_frame: torch.Tensor
    y_clip: torch.Tensor
    collision_frame: torch.Tensor
    clip_ids: list[str]
    #: Graph tensors of the trainer's model call; images have none.
    edge_index = None
    edge_type = None
    batch = None

    @property
    def frames(self) -> torch.Tensor:
        """The frames ``[C, T, channels, H, W]`` (same as ``x``)."""
        return self.x

    @property
    def num_clips(self) -> int:
        """``C``."""
        return len(self.clip_ids)

    @property
    def num_graphs(self) -> int:
        """``G`` (the trainer's name for the number of frames)."""
        return int(self.frame_clip.shape[0])

    def to(self, device) -> ImageClipBatch:
        """The batch on ``device`` (``lengths`` stays on the CPU, as packing wants)."""
        move = {k: getattr(self, k).to(device) for k in ("x", "frame_clip", "frame_index", "y_frame", "y_clip",
                                                         "collision_frame")}
        return ImageClipBatch(lengths=self.lengths, clip_ids=self.clip_ids, **move)


def _labels(meta: dict, index: np.ndarray, stamps: np.ndarray, task: Task, mode: str, horizon_s: float,
            unrated: str) -> tuple[int, np.ndarray] | None:
    risky = meta.get("risky")
    y_clip = int(risky) if risky is not None else {"safe": 0, "risky": 1}.get(unrated, -1)
    needs_clip = not task.per_frame or mode == "clip"
    if needs_clip and y_clip < 0:
        return None
    if mode == "clip" or not task.per_frame:
        return y_clip, np.full(len(index), max(y_clip, 0), dtype=np.int64)
    collision, frame = meta.get("collision"), meta.get("collision_frame")
    if collision is None:
        return None
    if not collision:
        return y_clip, np.zeros(len(index), dtype=np.int64)
    if frame is None:  # colliding, but when is unknown: no horizon labels
        return None
    hit = np.flatnonzero(index == frame)
    period = float(meta.get("frame_period_s", 0.1))
    t_hit = float(stamps[hit[0]]) if hit.size else float(stamps[0]) + (frame - int(index[0])) * period
    return y_clip, (stamps >= t_hit - horizon_s - 1e-9).astype(np.int64)


class ImageClipDataset(Dataset):
    """The clips of a preprocessed dataset (:mod:`.preprocess`), loaded into memory.

    Args:
        root: Dataset folder (``manifest.json``).
        task: A :class:`~roadscene2vec.types.task.Task` or its name (short names ``"risk"``:
            clip labels, ``"collision"``: frame labels, are accepted).
        frame_label_mode: ``"clip"`` or ``"horizon"``.
        horizon_s: Horizon of ``"horizon"`` mode [s].
        unrated: Unrated clips: ``"exclude"``, ``"safe"`` or ``"risky"``.
        include_ignored: Keep clips flagged in ``ignore.txt``.
        after_collision: ``"drop"`` ends colliding clips at their collision frame (as the graph
            datasets do for collision prediction), ``"keep"`` keeps every frame.

    Attributes:
        items: The usable clips.
        excluded: Clip id -> reason, for the clips left out.
        frame_period_s: Clip id -> source frame period [s].
        channels, height_px, width_px: Frame shape; ``color`` its channel order.
    """

    def __init__(self, root: str | Path, *, task: Task | str = Task.SEQUENCE_CLASSIFICATION, frame_label_mode: str = "clip",
                 horizon_s: float = 2.0, unrated: str = "exclude", include_ignored: bool = False,
                 after_collision: str = "keep") -> None:
        try:
            task = Task.parse(task)
        except ValueError as err:
            raise ConfigError(str(err)) from None
        if frame_label_mode not in ("clip", "horizon"):
            raise ConfigError(f"frame_label_mode: expected clip|horizon, found {frame_label_mode!r}")
        self.root = Path(root)
        manifest = read_manifest(self.root)
        self.channels = int(manifest["channels"])
        self.height_px, self.width_px = int(manifest["config"]["height_px"]), int(manifest["config"]["width_px"])
        self.color = str(manifest["config"]["color"])
        crop = manifest["config"].get("crop")
        self.crop = None if crop is None else tuple(float(v) for v in crop)
        self.items: list[ImageClipItem] = []
        self.excluded: dict[str, str] = {}
        self.frame_period_s: dict[str, float] = {}
        for clip_id in manifest["clips"]:
            tensors, meta = read_clip_tensors(self.root, clip_id)
            cut = meta.get("collision_frame")
            if after_collision == "drop" and meta.get("collision") and cut is not None:
                keep = int(np.count_nonzero(np.asarray(tensors["frame_index"]) <= int(cut)))
                tensors = {k: v[:keep] if k in ("frames", "frame_index", "timestamp_s") else v for k, v in tensors.items()}
            if meta.get("ignored") and not include_ignored:
                self.excluded[clip_id] = "ignored"
                continue
            labels = _labels(meta, tensors["frame_index"], tensors["timestamp_s"], task, frame_label_mode, horizon_s,
                             unrated)
            if labels is None:
                self.excluded[clip_id] = "no usable label"
                continue
            y_clip, y_frame = labels
            collision = meta.get("collision_frame")
            self.frame_period_s[clip_id] = float(meta.get("frame_period_s", 0.1))
            self.items.append(ImageClipItem(
                clip_id=clip_id, frames=torch.from_numpy(np.ascontiguousarray(tensors["frames"])), y_clip=y_clip,
                y_frame=torch.from_numpy(y_frame), frame_index=torch.from_numpy(tensors["frame_index"].astype(np.int64)),
                collision_frame=-1 if collision is None else int(collision),
            ))

    def feature_spec(self) -> ImageFeatureSpec:
        """The frame shape and colour, for checkpoints."""
        return ImageFeatureSpec(self.channels, self.height_px, self.width_px, self.color, self.crop)

    def collate(self, items: Sequence[ImageClipItem]) -> ImageClipBatch:
        """:func:`collate_image_clips` with this dataset's colour order."""
        return collate_image_clips(items, self.color)

    def __len__(self) -> int:
        return len(self.items)

    def __getitem__(self, index: int) -> ImageClipItem:
        return self.items[index]


@dataclass(frozen=True, slots=True)
class ImageFeatureSpec:
    """What the trainer records as the "feature spec" of an image dataset (checkpoint metadata)."""

    channels: int
    height_px: int
    width_px: int
    color: str
    crop: tuple[float, ...] | None = None  # (left, top, right, bottom) fractions kept before resizing

    def to_json(self) -> dict:
        """JSON-compatible description (``crop`` only when set: earlier checkpoints have none)."""
        out = {"kind": "image-tensors", "channels": self.channels, "height_px": self.height_px,
               "width_px": self.width_px, "color": self.color, "normalisation": "imagenet"}
        if self.crop is not None:
            out["crop"] = list(self.crop)
        return out


def is_image_dataset(path: str | Path) -> bool:
    """True when ``path`` is a preprocessed image dataset (``rs2v preprocess`` output)."""
    try:
        read_manifest(Path(path))
    except Exception:  # any unreadable or foreign folder is simply not one
        return False
    return True


def normalisation(channels: int, color: str = "rgb") -> tuple[torch.Tensor, torch.Tensor]:
    """Per-channel mean and std ``[channels, 1, 1]`` for frames in ``color`` order."""
    if channels == 1:
        mean, std = [sum(MEAN_RGB) / 3], [sum(STD_RGB) / 3]
    else:
        mean, std = list(MEAN_RGB), list(STD_RGB)
        if color == "bgr":
            mean, std = mean[::-1], std[::-1]
    return torch.tensor(mean).view(-1, 1, 1), torch.tensor(std).view(-1, 1, 1)


def collate_image_clips(items: Sequence[ImageClipItem], color: str = "rgb") -> ImageClipBatch:
    """Pad and normalise clips into one :class:`ImageClipBatch`."""
    if not items:
        raise ConfigError("collate_image_clips: no clips")
    lengths = torch.tensor([it.frames.shape[0] for it in items], dtype=torch.long)
    t_max = int(lengths.max())
    _, c, h, w = items[0].frames.shape
    mean, std = normalisation(c, color)
    frames = torch.zeros((len(items), t_max, c, h, w), dtype=torch.float32)
    for k, it in enumerate(items):
        if tuple(it.frames.shape[1:]) != (c, h, w):
            raise ConfigError(f"clip {it.clip_id}: frames {tuple(it.frames.shape[1:])}, expected {(c, h, w)}")
        frames[k, : it.frames.shape[0]] = (it.frames.float() / 255.0 - mean) / std
    return ImageClipBatch(
        x=frames, lengths=lengths,
        frame_clip=torch.repeat_interleave(torch.arange(len(items)), lengths),
        frame_index=torch.cat([it.frame_index for it in items]),
        y_frame=torch.cat([it.y_frame for it in items]).long(),
        y_clip=torch.tensor([it.y_clip for it in items], dtype=torch.long),
        collision_frame=torch.tensor([it.collision_frame for it in items], dtype=torch.long),
        clip_ids=[it.clip_id for it in items],
    )


def load_image_clip_data(root: str | Path, config):
    """The trainer's ``ClipData`` of a preprocessed image dataset, labelled for ``config``'s task.

    Args:
        root: ``rs2v preprocess`` output.
        config: A ``roadscene2vec.train.TrainConfig`` (task, frame-label mode, horizon).

    Raises:
        ConfigError: No clip has a usable label.
    """
    from roadscene2vec.train.data import ClipData

    dataset = ImageClipDataset(root, task=config.task,
                               frame_label_mode=config.data.frame_labels, horizon_s=config.data.horizon_s,
                               after_collision=config.after_collision)
    data = ClipData.from_items(
        dataset.items, dataset.collate, per_frame=config.per_frame, feature_spec=dataset.feature_spec(),
        relations=(), num_node_features=dataset.channels, frame_period_s=dataset.frame_period_s,
        store={"root": str(Path(root)), "kind": "image-tensors"},
    )
    data.notes[:0] = [f"clip {cid} left out: {reason}" for cid, reason in dataset.excluded.items()]
    if len(data) == 0:
        raise ConfigError(f"{root}: no clip has a label usable for task {config.task!r}")
    return data
