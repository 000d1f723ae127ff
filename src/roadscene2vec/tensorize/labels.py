"""Training labels of a clip: the clip label, per-frame labels, and which clips a task excludes."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from roadscene2vec.errors import ConfigError
from roadscene2vec.store.records import ClipRecord
from roadscene2vec.types.task import AfterCollision, Task

UnratedPolicy = Literal["exclude", "safe", "risky"]
FrameLabelMode = Literal["clip", "horizon"]


@dataclass(frozen=True, slots=True)
class LabelPolicy:
    """How labels are made.

    Attributes:
        task: :class:`~roadscene2vec.types.task.Task` (its short names ``"risk"`` and
            ``"collision"`` are accepted too). Sequence classification makes one label per clip;
            the per-frame tasks (collision prediction, graph classification) per-frame labels.
        unrated: What an unrated clip becomes when the clip label is needed: left out of the
            dataset (``"exclude"``, counted with reason ``"unrated"``), ``"safe"`` or ``"risky"``.
        frame_label_mode: ``"clip"``: ``y_frame`` is the clip's risk label on every frame (the
            original, which had no collision times). ``"horizon"``: ``y_frame`` is 1 from
            ``horizon_s`` before the first ego collision onwards and 0 elsewhere (0 everywhere in
            a clip without collision); clips whose collision flag is unknown, or that collide
            without a collision frame, are excluded.
        horizon_s: Prediction horizon of ``"horizon"`` mode [s].
        after_collision: ``"drop"`` cuts a colliding clip after its collision frame (the clip
            then ends with the collision, as a prediction task needs: after the crash the wrecks
            overlap and "predicting" the collision is trivial); ``"keep"`` keeps every frame.
    """

    task: Task = Task.SEQUENCE_CLASSIFICATION
    unrated: UnratedPolicy = "exclude"
    frame_label_mode: FrameLabelMode = "clip"
    horizon_s: float = 2.0
    after_collision: AfterCollision = "keep"

    def __post_init__(self) -> None:
        try:
            object.__setattr__(self, "task", Task.parse(self.task))
        except ValueError as err:
            raise ConfigError(f"LabelPolicy.{err}") from None
        for name, allowed in (
            ("after_collision", ("keep", "drop")),
            ("unrated", ("exclude", "safe", "risky")),
            ("frame_label_mode", ("clip", "horizon")),
        ):
            if getattr(self, name) not in allowed:
                raise ConfigError(f"LabelPolicy.{name}: expected one of {allowed}, found {getattr(self, name)!r}")
        if not math.isfinite(self.horizon_s) or self.horizon_s < 0:
            raise ConfigError(f"LabelPolicy.horizon_s: expected a finite number >= 0 [s], found {self.horizon_s!r}")

    @property
    def needs_clip_label(self) -> bool:
        """Whether the risk label is used (risk task, or collision task with clip-broadcast labels)."""
        return not self.task.per_frame or self.frame_label_mode == "clip"

    def exclusion_reason(self, record: ClipRecord) -> str | None:
        """Why ``record``'s clip cannot be used, or ``None``."""
        if record.num_frames == 0:
            return "no frames"
        labels = record.labels
        if self.needs_clip_label and labels.risky is None and self.unrated == "exclude":
            return "unrated"
        if self.task.per_frame and self.frame_label_mode == "horizon":
            if labels.collision is None:
                return "collision unknown"
            if labels.collision and labels.collision_frame is None:
                return "collision without collision frame"
        return None

    def clip_label(self, record: ClipRecord) -> int:
        """1 risky, 0 safe, -1 unknown (unrated and not needed)."""
        risky = record.labels.risky
        if risky is not None:
            return int(risky)
        return {"safe": 0, "risky": 1}.get(self.unrated, -1)

    def frame_labels(
        self, record: ClipRecord, frame_index: np.ndarray, timestamp_s: np.ndarray, y_clip: int
    ) -> np.ndarray:
        """Per-frame labels, int64 ``[T]``.

        The collision time is the timestamp of the collision frame when it was kept, else
        extrapolated from the first kept frame with the clip's source frame period.
        """
        t = frame_index.shape[0]
        if self.frame_label_mode == "clip":
            return np.full(t, y_clip, dtype=np.int64)
        labels = record.labels
        if not labels.collision or labels.collision_frame is None or t == 0:
            return np.zeros(t, dtype=np.int64)
        hit = np.flatnonzero(frame_index == labels.collision_frame)
        if hit.size:
            t_collision = float(timestamp_s[hit[0]])
        else:
            t_collision = float(timestamp_s[0]) + (labels.collision_frame - int(frame_index[0])) * record.frame_period_s
        return (timestamp_s >= t_collision - self.horizon_s - 1e-9).astype(np.int64)

    def frame_count(self, record: ClipRecord, frame_index: np.ndarray) -> int:
        """How many of the clip's frames (in order) are used: all, or up to the collision frame."""
        labels = record.labels
        if self.after_collision == "keep" or not labels.collision or labels.collision_frame is None:
            return int(frame_index.shape[0])
        return int(np.count_nonzero(frame_index <= labels.collision_frame))
