"""``frames_limit``: the original's subsampling of a clip's frames.

The original keeps at most ``limit`` frames: with ``step = max(1, len(frames) // limit)`` it keeps
the frames whose position is a multiple of ``step``, in order, until ``limit`` are kept (its config
comment's "1 frame every n frames" is wrong, §2.4). Both rule sets use it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TypeVar

T = TypeVar("T")


def subsample(frames: Sequence[T], limit: int | None) -> list[T]:
    """The frames the original keeps for ``frames_limit = limit`` (all of them for ``None``).

    Example: 10 frames and ``limit=3`` give step 3 and positions 0, 3, 6.
    """
    if limit is None:
        return list(frames)
    step = max(1, len(frames) // limit)
    return [frame for position, frame in enumerate(frames) if position % step == 0][:limit]
