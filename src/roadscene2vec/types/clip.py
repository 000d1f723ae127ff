"""A driving clip (the original's "sequence"): ordered frames plus labels and metadata."""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from roadscene2vec.errors import ValidationError
from roadscene2vec.types import _checks
from roadscene2vec.types.frame import Frame

#: Folder names of clips: ``<integer>`` or ``<integer>_<suffix>`` (original contract).
CLIP_ID_PATTERN = re.compile(r"^(?P<number>\d+)(?:_(?P<suffix>[^/\\]+))?$")

#: The original binarisation: a mean rating of at least 3 ("neutral") counts as risky.
DEFAULT_RISKY_THRESHOLD = 3.0

#: Outcome classes of rated clips, by risk score: below 3 safe, 3 up to 4 risky, from 4 near
#: miss, and any ego collision (whatever the score). Unrated clips without a collision are
#: ``"unrated"``.
OUTCOMES: tuple[str, ...] = ("safe", "risky", "near_miss", "collision")


def outcome_class(risk_score: float | None, collision: bool | None) -> str:
    """The outcome class of a clip (see :data:`OUTCOMES`) from its 1..5 score and collision flag."""
    if collision:
        return "collision"
    if risk_score is None:
        return "unrated"
    if risk_score >= 4:
        return "near_miss"
    if risk_score >= 3:
        return "risky"
    return "safe"


@dataclass(frozen=True, slots=True)
class Labels:
    """Labels of one clip.

    Attributes:
        risk_mean: Mean of the annotators' risk ratings on the 1 (safe) .. 5 (risky) scale;
            ``None`` when nobody rated the clip. The original's ``label.txt`` stores
            ``risk_mean - 3``.
        risk_count: Number of ratings averaged into ``risk_mean``.
        risky_threshold: A clip is risky when ``risk_mean >= risky_threshold``. The default 3.0
            reproduces the original, which counts an exactly neutral mean as risky.
        collision: Whether the clip contains a collision of the ego; ``None`` if unknown.
        collision_frame: Frame index of the first ego collision, if any.
    """

    risk_mean: float | None = None
    risk_count: int = 0
    risky_threshold: float = DEFAULT_RISKY_THRESHOLD
    collision: bool | None = None
    collision_frame: int | None = None

    def __post_init__(self) -> None:
        owner = "Labels"
        if isinstance(self.risk_count, bool) or not isinstance(self.risk_count, int) or self.risk_count < 0:
            raise ValidationError(f"{owner}.risk_count: expected an integer >= 0, found {self.risk_count!r}")
        if self.risk_mean is None:
            if self.risk_count:
                raise ValidationError(
                    f"{owner}.risk_mean: is None but risk_count is {self.risk_count}; "
                    "expected a mean whenever there are ratings"
                )
        else:
            mean = _checks.finite(owner, "risk_mean", self.risk_mean)
            if not 1.0 <= mean <= 5.0:
                raise ValidationError(f"{owner}.risk_mean: expected a value in [1, 5], found {mean!r}")
            if self.risk_count == 0:
                raise ValidationError(f"{owner}.risk_count: expected >= 1 when risk_mean is set, found 0")
            object.__setattr__(self, "risk_mean", mean)
        threshold = _checks.finite(owner, "risky_threshold", self.risky_threshold)
        if not 1.0 <= threshold <= 5.0:
            raise ValidationError(f"{owner}.risky_threshold: expected a value in [1, 5], found {threshold!r}")
        object.__setattr__(self, "risky_threshold", threshold)
        if self.collision is not None and not isinstance(self.collision, bool):
            raise ValidationError(f"{owner}.collision: expected a bool or None, found {self.collision!r}")
        _checks.optional_int(owner, "collision_frame", self.collision_frame)
        if self.collision_frame is not None and self.collision is not True:
            raise ValidationError(
                f"{owner}.collision_frame: is {self.collision_frame} but collision is "
                f"{self.collision!r}; expected collision=True when a collision frame is given"
            )

    @property
    def is_rated(self) -> bool:
        """True when at least one annotator rated the clip."""
        return self.risk_count > 0

    @property
    def risky(self) -> bool | None:
        """Binary risk label (``None`` when the clip is not rated)."""
        if self.risk_mean is None:
            return None
        return self.risk_mean >= self.risky_threshold

    @property
    def outcome(self) -> str:
        """Outcome class: ``"safe"``, ``"risky"``, ``"near_miss"``, ``"collision"`` or ``"unrated"``."""
        return outcome_class(self.risk_mean, self.collision)

    @property
    def centred_mean(self) -> float | None:
        """The mean on the original's centred scale (-2 .. 2), as written to ``label.txt``."""
        return None if self.risk_mean is None else self.risk_mean - 3.0

    def with_rating(self, rating: int) -> Labels:
        """Return labels with one more annotator rating (1..5) folded into the running mean."""
        if isinstance(rating, bool) or not isinstance(rating, int) or not 1 <= rating <= 5:
            raise ValidationError(f"rating: expected an integer 1..5, found {rating!r}")
        count = self.risk_count + 1
        previous = 0.0 if self.risk_mean is None else self.risk_mean * self.risk_count
        return Labels(
            risk_mean=(previous + rating) / count,
            risk_count=count,
            risky_threshold=self.risky_threshold,
            collision=self.collision,
            collision_frame=self.collision_frame,
        )


@dataclass(frozen=True, slots=True)
class Clip:
    """A driving clip.

    Attributes:
        clip_id: Folder name, ``<integer>`` or ``<integer>_<suffix>`` (e.g. ``"22_lanechange"``).
        frames: Frames ordered by strictly increasing ``frame_index``; at least one.
        frame_period_s: Time between consecutive source frames [s] (0.05 for the original's 20 Hz).
        labels: Risk and collision labels.
        metadata: JSON-compatible metadata (the original's ``metadata.txt``: weather, lane-change
            direction; ours adds the scenario record).
        ignored: The clip is flagged to be left out (``ignore.txt`` non-zero).
        image_paths: Camera image per frame index, where the clip has images.
    """

    clip_id: str
    frames: tuple[Frame, ...]
    frame_period_s: float = 0.1
    labels: Labels = field(default_factory=Labels)
    metadata: Mapping[str, Any] = field(default_factory=dict)
    ignored: bool = False
    image_paths: Mapping[int, Path] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.clip_id, str) or CLIP_ID_PATTERN.match(self.clip_id) is None:
            raise ValidationError(
                f"Clip.clip_id: expected '<integer>' or '<integer>_<suffix>', found {self.clip_id!r}"
            )
        owner = f"Clip({self.clip_id!r})"
        frames = tuple(self.frames)
        if not frames:
            raise ValidationError(f"{owner}.frames: expected at least one frame, found none")
        for frame in frames:
            if not isinstance(frame, Frame):
                raise ValidationError(f"{owner}.frames: expected Frame items, found {type(frame).__name__}")
        for before, after in zip(frames, frames[1:], strict=False):
            if after.frame_index <= before.frame_index:
                problem = "duplicate" if after.frame_index == before.frame_index else "decreasing"
                raise ValidationError(
                    f"{owner}.frames: {problem} frame index {after.frame_index} after "
                    f"{before.frame_index}; expected strictly increasing frame indices"
                )
        object.__setattr__(self, "frames", frames)
        period = _checks.finite(owner, "frame_period_s", self.frame_period_s)
        if period <= 0 or not math.isfinite(period):
            raise ValidationError(f"{owner}.frame_period_s: expected a positive period, found {period!r}")
        object.__setattr__(self, "frame_period_s", period)
        if not isinstance(self.labels, Labels):
            raise ValidationError(f"{owner}.labels: expected Labels, found {type(self.labels).__name__}")
        if not isinstance(self.ignored, bool):
            raise ValidationError(f"{owner}.ignored: expected a bool, found {self.ignored!r}")
        object.__setattr__(self, "metadata", dict(self.metadata))
        images = {int(k): Path(v) for k, v in dict(self.image_paths).items()}
        indices = {frame.frame_index for frame in frames}
        stray = sorted(set(images) - indices)
        if stray:
            raise ValidationError(
                f"{owner}.image_paths: images for frames {stray[:5]} that the clip does not have"
            )
        object.__setattr__(self, "image_paths", images)
        collision_frame = self.labels.collision_frame
        if collision_frame is not None and collision_frame not in indices:
            raise ValidationError(
                f"{owner}.labels.collision_frame: frame {collision_frame} is not among the clip's frames"
            )

    @property
    def sequence_number(self) -> int:
        """The integer before the first ``_`` of the folder name (the original's sort key)."""
        match = CLIP_ID_PATTERN.match(self.clip_id)
        assert match is not None  # validated in __post_init__
        return int(match.group("number"))

    @property
    def action(self) -> str:
        """The folder-name suffix (the original's "action type"), ``""`` for a bare integer."""
        match = CLIP_ID_PATTERN.match(self.clip_id)
        assert match is not None
        return match.group("suffix") or ""

    @property
    def num_frames(self) -> int:
        """Number of frames."""
        return len(self.frames)

    @property
    def duration_s(self) -> float:
        """Time from the first to the last frame [s]."""
        return self.frames[-1].timestamp_s - self.frames[0].timestamp_s
