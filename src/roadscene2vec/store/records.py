"""What the store keeps per clip: a :class:`ClipRecord` (one ``clips`` row) and its graphs."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from roadscene2vec.errors import ValidationError
from roadscene2vec.types import Clip, Labels
from roadscene2vec.types.columns import JoinedColumns
from roadscene2vec.types.graph import GraphBatch


@dataclass(frozen=True, slots=True)
class SkipRecord:
    """A clip that was not written, and why.

    Attributes:
        clip_id: Clip id (folder name).
        path: Clip folder as given to the extraction.
        reason: Human-readable reason (``"ignored (ignore.txt)"``, ``"SourceFormatError: ..."``).
    """

    clip_id: str
    path: str
    reason: str

    def to_json(self) -> dict[str, str]:
        """JSON object for the manifest."""
        return {"clip_id": self.clip_id, "path": self.path, "reason": self.reason}


@dataclass(frozen=True, slots=True)
class ClipRecord:
    """The ``clips`` row of a clip: identity, labels and metadata (see ``schema.CLIPS_SCHEMA``)."""

    clip_id: str
    sequence_number: int
    action: str
    num_frames: int
    frame_period_s: float
    labels: Labels
    ignored: bool
    source_path: str
    metadata: Mapping[str, Any]

    @staticmethod
    def from_clip(clip: Clip, *, num_frames: int, source_path: str) -> ClipRecord:
        """The record of ``clip`` whose extraction kept ``num_frames`` frames."""
        return ClipRecord(
            clip_id=clip.clip_id,
            sequence_number=clip.sequence_number,
            action=clip.action,
            num_frames=num_frames,
            frame_period_s=clip.frame_period_s,
            labels=clip.labels,
            ignored=clip.ignored,
            source_path=str(source_path),
            metadata=dict(clip.metadata),
        )

    def to_row(self) -> dict[str, Any]:
        """Column values of the ``clips`` table."""
        labels = self.labels
        return {
            "clip_id": self.clip_id,
            "sequence_number": self.sequence_number,
            "action": self.action,
            "num_frames": self.num_frames,
            "frame_period_s": self.frame_period_s,
            "risk_mean": labels.risk_mean,
            "risk_count": labels.risk_count,
            "risky_threshold": labels.risky_threshold,
            "risky": labels.risky,
            "collision": labels.collision,
            "collision_frame": labels.collision_frame,
            "ignored": self.ignored,
            "source_path": self.source_path,
            "metadata_json": json.dumps(dict(self.metadata), sort_keys=True, allow_nan=False, default=str),
        }

    @staticmethod
    def from_row(row: Mapping[str, Any]) -> ClipRecord:
        """Inverse of :meth:`to_row` (``row`` from ``pyarrow.Table.to_pylist``)."""
        mean = row["risk_mean"]
        labels = Labels(
            risk_mean=None if mean is None or (isinstance(mean, float) and math.isnan(mean)) else float(mean),
            risk_count=int(row["risk_count"]),
            risky_threshold=float(row["risky_threshold"]),
            collision=None if row["collision"] is None else bool(row["collision"]),
            collision_frame=None if row["collision_frame"] is None else int(row["collision_frame"]),
        )
        return ClipRecord(
            clip_id=str(row["clip_id"]),
            sequence_number=int(row["sequence_number"]),
            action=str(row["action"]),
            num_frames=int(row["num_frames"]),
            frame_period_s=float(row["frame_period_s"]),
            labels=labels,
            ignored=bool(row["ignored"]),
            source_path=str(row["source_path"]),
            metadata=json.loads(row["metadata_json"]),
        )


@dataclass(frozen=True, slots=True, eq=False)
class ExtractedClip:
    """One clip ready to be written: its record, its frame graphs and their timestamps.

    Attributes:
        record: The ``clips`` row.
        graphs: One graph per kept frame, in time order.
        timestamps_s: Time of each kept frame since the clip start [s], float64 ``[F]``.
        raw: All source frames (before ``frames_limit``), for the raw-frames tables; ``None``
            when the source has none (image extraction).
        raw_joined: The raw frames of the group of clips this one was read with, one after the
            other (one :class:`~roadscene2vec.types.columns.JoinedColumns` shared by the group's
            records), when the reader built that concatenation: a part of exactly those clips
            takes its raw tables from it.
    """

    record: ClipRecord
    graphs: GraphBatch
    timestamps_s: np.ndarray
    raw: Any = None
    raw_joined: JoinedColumns | None = None

    def __post_init__(self) -> None:
        owner = f"ExtractedClip({self.record.clip_id!r})"
        stamps = np.asarray(self.timestamps_s, dtype=np.float64).reshape(-1)
        frames = self.graphs.num_frames
        if stamps.shape != (frames,):
            raise ValidationError(f"{owner}.timestamps_s: {stamps.shape[0]} values for {frames} frames")
        if self.record.num_frames != frames:
            raise ValidationError(f"{owner}: record says {self.record.num_frames} frames, graphs have {frames}")
        if not np.all(np.isfinite(stamps)):
            raise ValidationError(f"{owner}.timestamps_s: expected finite times, found {stamps.tolist()[:5]}...")
        index = np.asarray(self.graphs.frame_index)
        if index.size > 1 and np.any(np.diff(index) <= 0):
            raise ValidationError(f"{owner}: frame indices must increase strictly, found {index.tolist()[:10]}...")
        object.__setattr__(self, "timestamps_s", stamps)

    @property
    def clip_id(self) -> str:
        """The clip id."""
        return self.record.clip_id

    @staticmethod
    def from_clip(clip: Clip, graphs: GraphBatch, *, source_path: str) -> ExtractedClip:
        """Pair ``clip`` with the graphs extracted from it (timestamps looked up by frame index).

        Raises:
            ValidationError: A graph's frame index is not a frame of the clip.
        """
        times = {frame.frame_index: frame.timestamp_s for frame in clip.frames}
        try:
            stamps = np.asarray([times[int(k)] for k in graphs.frame_index], dtype=np.float64)
        except KeyError as exc:
            raise ValidationError(
                f"clip {clip.clip_id!r}: extracted graph for frame {exc.args[0]}, which the clip does not have"
            ) from None
        record = ClipRecord.from_clip(clip, num_frames=graphs.num_frames, source_path=source_path)
        return ExtractedClip(record=record, graphs=graphs, timestamps_s=stamps)

    @staticmethod
    def from_columns(clip: Any, graphs: GraphBatch, *, source_path: str,
                     raw_joined: JoinedColumns | None = None) -> ExtractedClip:  # fmt: skip
        """Pair a :class:`~roadscene2vec.types.columns.ColumnarClip` with its graphs (keeping its raw
        frames; ``raw_joined``: see the class docstring).

        Raises:
            ValidationError: A graph's frame index is not a frame of the clip.
        """
        columns = clip.columns
        index = np.asarray(graphs.frame_index, dtype=np.int64)
        at = np.searchsorted(columns.frame_index, index)
        if index.size and (at.max() >= columns.num_frames or np.any(columns.frame_index[np.minimum(at, columns.num_frames - 1)] != index)):
            raise ValidationError(f"clip {clip.clip_id!r}: extracted graphs for frames the clip does not have")
        record = ClipRecord(
            clip_id=clip.clip_id, sequence_number=clip.sequence_number, action=clip.action,
            num_frames=graphs.num_frames, frame_period_s=clip.frame_period_s, labels=clip.labels,
            ignored=clip.ignored, source_path=str(source_path), metadata=dict(clip.metadata),
        )  # fmt: skip
        return ExtractedClip(record=record, graphs=graphs, timestamps_s=columns.timestamp_s[at], raw=columns,
                             raw_joined=raw_joined)  # fmt: skip
