"""Bookkeeping of one recorded lane-change clip, independent of the CARLA connection.

:class:`LaneChangeTracker` decides, tick by tick, when to request the lane change, which lane the
ego is invading, and when to stop (lane change done and settled, ego collision, or time limit).
:func:`assemble_clip` turns the recorded frames and sensor events into a labelled :class:`Clip`
plus the sidecar record. Both are plain Python and tested with hand-built frames.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from roadscene2vec.safety.risk import score_clip
from roadscene2vec.types import CLIP_ID_PATTERN, Clip, Frame

#: The original's ``metadata.txt`` weather keys (``carla.WeatherParameters`` attributes).
WEATHER_KEYS = ("wetness", "wind_intensity", "precipitation_deposits", "precipitation", "cloudiness",
                "fog_density", "fog_distance", "sun_altitude_angle", "sun_azimuth_angle")  # fmt: skip

#: The original keeps a lane invasion "active" for 10 ticks at 20 Hz after the last event [s].
INVASION_HOLD_S = 0.5
#: A forced lane change that has not started is requested again after this long [s].
RETRY_S = 1.0


@dataclass
class LaneChangeTracker:
    """State machine of one clip, advanced once per recorded tick.

    Args:
        direction: ``"left"`` or ``"right"``.
        fps_hz: Tick rate [Hz].
        request_after_s: The lane change is requested this long after the first tick [s].
        settle_s: Recording goes on this long after the ego reached the target lane [s].
        max_ticks: Recording stops after this many ticks at the latest.
    """

    direction: str
    fps_hz: float
    request_after_s: float
    settle_s: float
    max_ticks: int
    orig_lane: int | None = None
    requested_tick: int | None = None
    completed_tick: int | None = None
    last_invasion_frame: int | None = None
    stop_reason: str | None = None
    ticks: int = 0
    started: bool = False
    last_request_tick: int = -1
    requests: int = 0

    @property
    def step(self) -> int:
        """Lane index change of the manoeuvre (-1 left, +1 right)."""
        return -1 if self.direction == "left" else 1

    @property
    def target_lane(self) -> int | None:
        """Lane index the ego changes into."""
        return None if self.orig_lane is None else self.orig_lane + self.step

    def should_request(self, tick: int) -> bool:
        """Whether to call ``force_lane_change`` at ``tick`` (0-based).

        True at ``request_after_s``, then every :data:`RETRY_S` while the ego has neither
        touched a lane marking nor left its lane (the Traffic Manager drops a forced change it
        cannot start, e.g. near a junction).
        """
        if tick < int(round(self.request_after_s * self.fps_hz)):
            return False
        retry = (
            self.requested_tick is not None
            and not self.started
            and tick - self.last_request_tick >= int(round(RETRY_S * self.fps_hz))
        )
        if self.requested_tick is None or retry:
            self.requested_tick = tick if self.requested_tick is None else self.requested_tick
            self.last_request_tick = tick
            self.requests += 1
            return True
        return False

    def invading_lane(self, frame_index: int, invasion_frames: Sequence[int]) -> int | None:
        """Target lane while the change is under way (requested and not completed, or an invasion
        event within :data:`INVASION_HOLD_S`), else ``None``."""
        if invasion_frames:
            self.last_invasion_frame = max(invasion_frames)
            self.started = self.started or self.requested_tick is not None
        if self.requested_tick is None or self.target_lane is None:
            return None
        hold = int(math.ceil(INVASION_HOLD_S * self.fps_hz))
        recent = self.last_invasion_frame is not None and frame_index <= self.last_invasion_frame + hold
        return self.target_lane if self.completed_tick is None or recent else None

    def update(self, tick: int, frame: Frame, collided: bool) -> bool:
        """Account for the frame recorded at ``tick``; return ``True`` when recording should stop."""
        self.ticks = tick + 1
        if self.orig_lane is None:
            self.orig_lane = frame.ego.lane_index
        if self.requested_tick is not None and frame.ego.lane_index != self.orig_lane:
            self.started = True
        if (
            self.completed_tick is None
            and self.requested_tick is not None
            and frame.ego.lane_index is not None
            and frame.ego.lane_index == self.target_lane
        ):
            self.completed_tick = tick
        if collided:
            self.stop_reason = "collision"
        elif self.completed_tick is not None and tick - self.completed_tick >= int(
            round(self.settle_s * self.fps_hz)
        ):
            self.stop_reason = "lane_change_done"
        elif self.ticks >= self.max_ticks:
            self.stop_reason = "time_limit"
        return self.stop_reason is not None


def collision_frame_of(frames: Sequence[Frame], collisions: Sequence[Mapping[str, Any]]) -> int | None:
    """Recorded frame of the first ego collision: the first frame at or after the event's frame."""
    if not collisions:
        return None
    first = min(int(c["frame"]) for c in collisions)
    later = [f.frame_index for f in frames if f.frame_index >= first]
    return later[0] if later else frames[-1].frame_index


def next_clip_number(existing_names: Sequence[str]) -> int:
    """One more than the largest clip number among folder names (0 for none)."""
    numbers = [int(m.group("number")) for m in map(CLIP_ID_PATTERN.match, existing_names) if m]
    return max(numbers) + 1 if numbers else 0


def weather_dict(weather: Any) -> dict[str, float]:
    """The original's weather keys from a ``carla.WeatherParameters``."""
    return {key: float(getattr(weather, key)) for key in WEATHER_KEYS if hasattr(weather, key)}


def assemble_clip(
    *,
    clip_number: int,
    frames: Sequence[Frame],
    frame_period_s: float,
    tracker: LaneChangeTracker,
    collisions: Sequence[Mapping[str, Any]],
    invasions: Sequence[Mapping[str, Any]],
    metadata: Mapping[str, Any],
    record: Mapping[str, Any],
) -> tuple[Clip, dict[str, Any]]:
    """The labelled clip and its ``scenario`` sidecar.

    Labels come from :func:`roadscene2vec.safety.risk.score_clip` (risk 1..5, an ego collision
    is 5) with the collision frame from the collision sensor.
    """
    frames = tuple(frames)
    collision_frame = collision_frame_of(frames, collisions)
    assessment = score_clip(frames, collision_frame=collision_frame, frame_period_s=frame_period_s)
    meta = {**dict(metadata), "lane_change_direction": tracker.direction}
    clip = Clip(
        clip_id=f"{clip_number}_lanechange",
        frames=frames,
        frame_period_s=frame_period_s,
        labels=assessment.labels,
        metadata=meta,
    )

    def frame_at(tick: int | None) -> int | None:
        return None if tick is None or tick >= len(frames) else frames[tick].frame_index

    scenario = {
        **dict(record),
        "lane_change": {
            "direction": tracker.direction,
            "from_lane": tracker.orig_lane,
            "to_lane": tracker.target_lane,
            "requested_frame": frame_at(tracker.requested_tick),
            "completed_frame": frame_at(tracker.completed_tick),
            "requests": tracker.requests,
        },
        "stop_reason": tracker.stop_reason,
        "collisions": [dict(c) for c in collisions],
        "safety": {k: (round(v, 4) if math.isfinite(v) else None) for k, v in assessment.measures.items()},
        "lane_invasions": [dict(i) for i in invasions],
    }
    return clip, scenario
