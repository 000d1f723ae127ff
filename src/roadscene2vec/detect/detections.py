"""What every detector returns, and the one interface they share.

A detector turns a batch of :class:`ImageFrame` (an image of one clip frame, decoded or not) into
one :class:`Detections` per frame. Labels are roadscene2vec's detection kinds
(:data:`DETECTION_KINDS`: the :class:`~roadscene2vec.types.ActorKind` values plus
``"traffic_light"`` and ``"sign"``, the vocabulary of the renderer's ground-truth boxes), so every
detector - COCO-trained, YOLO, our own trained one, a JSON file, the oracle - speaks the same
language; each backend maps its own class names with :mod:`roadscene2vec.detect.coco` or its
metadata.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np

from roadscene2vec.errors import ValidationError

#: Labels a detector may output (actor kinds first, then lights and signs).
DETECTION_KINDS: tuple[str, ...] = (
    "car", "truck", "bus", "motorcycle", "bicycle", "pedestrian", "traffic_light", "sign",
)
#: Labels that become :class:`~roadscene2vec.types.Actor` objects.
ACTOR_KINDS: tuple[str, ...] = DETECTION_KINDS[:6]


@dataclass(frozen=True, slots=True, eq=False)
class ImageFrame:
    """One frame handed to a detector.

    Attributes:
        frame_index: Frame number (image stem).
        path: Image file, if the frame comes from a folder (precomputed detections match on it).
        image: ``[H, W, 3]`` uint8 BGR pixels; ``None`` to decode ``path`` on demand.
        clip_folder: Clip folder the frame belongs to (the oracle reads its sidecar).
    """

    frame_index: int
    path: Path | None = None
    image: np.ndarray | None = None
    clip_folder: Path | None = None

    def pixels(self) -> np.ndarray:
        """The BGR image ``[H, W, 3]`` uint8 (decoded from ``path`` when not given)."""
        if self.image is not None:
            return self.image
        if self.path is None:
            raise ValidationError(f"frame {self.frame_index}: no image and no path to read one from")
        from roadscene2vec.sources.original import decode_image

        return decode_image(self.path)


@dataclass(frozen=True, slots=True, eq=False)
class Detections:
    """Detections of one image, sorted by decreasing score.

    Attributes:
        boxes_xyxy_px: float32 ``[D, 4]`` ``(x_min, y_min, x_max, y_max)`` [px].
        labels: ``D`` labels from :data:`DETECTION_KINDS`.
        scores: float32 ``[D]`` confidences in [0, 1] (1 for the oracle).
        masks: Optional bool ``[D, H, W]`` instance masks (Mask R-CNN).
        ids: Optional ``D`` identities (the oracle's ground-truth actor ids); ``None`` for
            detectors, which do not know who they see.
        image_size_px: ``(width, height)`` of the image the boxes refer to.
    """

    boxes_xyxy_px: np.ndarray
    labels: tuple[str, ...]
    scores: np.ndarray
    image_size_px: tuple[int, int]
    masks: np.ndarray | None = None
    ids: tuple[str, ...] | None = field(default=None)

    def __post_init__(self) -> None:
        boxes = np.asarray(self.boxes_xyxy_px, dtype=np.float32).reshape(-1, 4)
        n = boxes.shape[0]
        labels = tuple(self.labels)
        scores = np.asarray(self.scores, dtype=np.float32).reshape(-1)
        if len(labels) != n or scores.shape[0] != n:
            raise ValidationError(
                f"Detections: {n} boxes but {len(labels)} labels and {scores.shape[0]} scores"
            )
        unknown = sorted(set(labels) - set(DETECTION_KINDS))
        if unknown:
            raise ValidationError(f"Detections.labels: expected labels from {DETECTION_KINDS}, found {unknown}")
        if n and not np.isfinite(boxes).all():
            raise ValidationError("Detections.boxes_xyxy_px: non-finite coordinates")
        if n and ((boxes[:, 2] < boxes[:, 0]) | (boxes[:, 3] < boxes[:, 1])).any():
            raise ValidationError("Detections.boxes_xyxy_px: expected x_max >= x_min and y_max >= y_min")
        if self.masks is not None:
            masks = np.asarray(self.masks, dtype=bool)
            if masks.ndim != 3 or masks.shape[0] != n:
                raise ValidationError(f"Detections.masks: expected [{n}, H, W], found {masks.shape}")
            object.__setattr__(self, "masks", masks)
        if self.ids is not None:
            ids = tuple(str(i) for i in self.ids)
            if len(ids) != n:
                raise ValidationError(f"Detections.ids: expected {n} ids, found {len(ids)}")
            object.__setattr__(self, "ids", ids)
        w, h = self.image_size_px
        object.__setattr__(self, "image_size_px", (int(w), int(h)))
        object.__setattr__(self, "boxes_xyxy_px", boxes)
        object.__setattr__(self, "labels", labels)
        object.__setattr__(self, "scores", scores)

    def __len__(self) -> int:
        return len(self.labels)

    @staticmethod
    def empty(image_size_px: tuple[int, int]) -> Detections:
        """No detections in an image of ``(width, height)``."""
        return Detections(np.zeros((0, 4), np.float32), (), np.zeros(0, np.float32), image_size_px)

    def select(self, keep: np.ndarray) -> Detections:
        """The detections at the indices or boolean mask ``keep`` (order kept)."""
        index = np.flatnonzero(keep) if np.asarray(keep).dtype == bool else np.asarray(keep, dtype=np.int64)
        return Detections(
            boxes_xyxy_px=self.boxes_xyxy_px[index],
            labels=tuple(self.labels[i] for i in index.tolist()),
            scores=self.scores[index],
            image_size_px=self.image_size_px,
            masks=None if self.masks is None else self.masks[index],
            ids=None if self.ids is None else tuple(self.ids[i] for i in index.tolist()),
        )

    def bottom_centres_px(self) -> np.ndarray:
        """Bottom-centre pixel of every box, float64 ``[D, 2]`` (where an object meets the road)."""
        b = self.boxes_xyxy_px.astype(np.float64)
        return np.column_stack([(b[:, 0] + b[:, 2]) / 2.0, b[:, 3]])


def sort_and_filter(boxes: np.ndarray, labels: Sequence[str | None], scores: np.ndarray, image_size_px: tuple[int, int],
                    threshold: float, masks: np.ndarray | None = None) -> Detections:
    """Build :class:`Detections` keeping known labels with ``score >= threshold``, best first.

    Args:
        boxes: ``[D, 4]`` xyxy [px].
        labels: ``D`` labels; ``None`` entries (classes the mapping drops) are removed.
        scores: ``[D]``.
        image_size_px: ``(width, height)``.
        threshold: Minimum score kept.
        masks: Optional ``[D, H, W]``.
    """
    scores = np.asarray(scores, dtype=np.float32).reshape(-1)
    keep = np.array([lab is not None for lab in labels], dtype=bool) & (scores >= threshold)
    index = np.flatnonzero(keep)
    index = index[np.argsort(-scores[index], kind="stable")]
    return Detections(
        boxes_xyxy_px=np.asarray(boxes, dtype=np.float32).reshape(-1, 4)[index],
        labels=tuple(str(labels[i]) for i in index.tolist()),  # None entries are not kept
        scores=scores[index],
        image_size_px=image_size_px,
        masks=None if masks is None else np.asarray(masks)[index],
    )


@runtime_checkable
class Detector(Protocol):
    """Anything that detects road users in frames.

    Attributes:
        name: Short description for reports (``"torchvision:fasterrcnn_mobilenet_v3_large_fpn"``).
    """

    name: str

    def detect(self, frames: Sequence[ImageFrame]) -> list[Detections]:
        """Detections of every frame, in order (batched inside where the backend can)."""
        ...
