"""Risk labels from surrogate safety measures: minimum TTC, minimum headway, maximum DRAC, collision.

Every simulator adapter (SUMO, highway-env, CARLA) scores its clips with :func:`score_clip`, so a
risk score means the same thing whatever produced the clip.

Measures, computed per frame between the ego and every other actor (world frame, SI units):

* **Car-following conflicts** (vehicles whose heading differs from the ego's by at most 45°): an
  actor is *in the ego's path* when, in the ego frame, the two boxes overlap laterally, or the
  ego is changing into the actor's lane, or the actor signals (blinker) a change from a
  neighbouring lane into the ego's lane. For the actors
  in the path ahead (leaders) and behind (followers), with bumper-to-bumper gap ``g`` [m] and
  closing speed ``dv`` [m/s]:
  ``TTC = g / dv`` (only while closing), ``DRAC = dv² / (2 g)`` (the deceleration the rear
  vehicle needs to avoid the collision), and the time headway ``h = g / v_rear`` of whichever
  of the two drives behind (only while it drives faster than 5 m/s and the gap does not open
  faster than 1 m/s, i.e. while it is really following). The clip's headway is the
  smallest value *held for 1 s* (a lane change briefly overlapping another car is not
  tailgating).
* **Crossing conflicts** (every other actor, pedestrians included): each road user is covered by
  discs (three along a vehicle, one for a pedestrian) moving at constant velocity; ``TTC`` is
  the first time two discs touch, within a 5 s horizon. Because constant-velocity extrapolation
  also "predicts" collisions with cars that are about to stop at a red light, a crossing
  conflict counts only if the two actually come within 2 m of each other within ``TTC + 1 s``
  (the clip's own future is known when labelling).

The clip's measures are the extremes over its frames up to the ego's collision frame (after a
crash the wrecks overlap, which says nothing new). Each measure gives a level, the score is the
highest level, and an ego collision is always 5:

========================  ======  ======  ======
level                      2       3       4
========================  ======  ======  ======
minimum TTC below [s]      5.0     3.0     1.5
minimum headway below [s]  1.5     1.0     0.5
maximum DRAC from [m/s²]   1.5     3.35    5.0
========================  ======  ======  ======

Level 1 means none of the thresholds is reached. With the original binarisation (risky when the
score is at least 3) every level-3 conflict (TTC under 3 s, headway under 1 s, DRAC of at least
3.35 m/s², the classic threshold) is risky.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from roadscene2vec.errors import ValidationError
from roadscene2vec.types import Frame, Labels

#: Value reported for a time measure when no conflict occurred within the horizon [s].
NO_CONFLICT_S = 10.0
_ALIGNED_RAD = math.radians(45.0)
_HEADWAY_MIN_SPEED_MPS = 5.0
_HEADWAY_HOLD_S = 1.0
_HEADWAY_OPENING_MPS = 1.0
_CROSSING_HORIZON_S = 5.0
_CONFIRM_GAP_M = 2.0
_CONFIRM_EXTRA_S = 1.0
_DRAC_CAP_MPS2 = 50.0
_MIN_GAP_M = 0.05


@dataclass(frozen=True, slots=True)
class RiskThresholds:
    """Thresholds mapping surrogate safety measures to risk levels 2, 3 and 4.

    Attributes:
        ttc_s: Minimum TTC below these values [s] gives levels 2, 3, 4 (decreasing).
        headway_s: Minimum time headway below these values [s] gives levels 2, 3, 4 (decreasing).
        drac_mps2: Maximum DRAC at or above these values [m/s²] gives levels 2, 3, 4 (increasing).
    """

    ttc_s: tuple[float, float, float] = (5.0, 3.0, 1.5)
    headway_s: tuple[float, float, float] = (1.5, 1.0, 0.5)
    drac_mps2: tuple[float, float, float] = (1.5, 3.35, 5.0)

    def __post_init__(self) -> None:
        for name, descending in (("ttc_s", True), ("headway_s", True), ("drac_mps2", False)):
            values = tuple(float(v) for v in getattr(self, name))
            ordered = sorted(values, reverse=descending)
            if len(values) != 3 or list(values) != ordered or min(values) <= 0:
                order = "decreasing" if descending else "increasing"
                raise ValidationError(
                    f"RiskThresholds.{name}: expected three positive {order} numbers, found {values!r}"
                )
            object.__setattr__(self, name, values)


DEFAULT_THRESHOLDS = RiskThresholds()


@dataclass(frozen=True, slots=True)
class FrameSafety:
    """Surrogate safety measures of one frame (see the module docstring).

    Attributes:
        frame_index: Frame number.
        ttc_s: Smallest TTC with any actor [s] (:data:`NO_CONFLICT_S` if none).
        headway_s: Time headway to the nearest leader [s] (:data:`NO_CONFLICT_S` if none).
        drac_mps2: Largest deceleration rate to avoid a crash, ego or its follower [m/s²].
        ttc_actor: Actor id giving ``ttc_s`` ("" if none).
    """

    frame_index: int
    ttc_s: float = NO_CONFLICT_S
    headway_s: float = NO_CONFLICT_S
    drac_mps2: float = 0.0
    ttc_actor: str = ""


@dataclass(frozen=True, slots=True)
class RiskAssessment:
    """Labels and the measures behind them.

    Attributes:
        labels: ``risk_mean`` = the 1..5 score (``risk_count`` 1), collision flag and frame.
        measures: ``min_ttc_s``, ``min_headway_s``, ``max_drac_mps2``, ``collision`` (0/1),
            ``ttc_level``, ``headway_level``, ``drac_level``, ``risk_score``; all finite floats.
        per_frame: The measures of every scored frame.
    """

    labels: Labels
    measures: Mapping[str, float]
    per_frame: tuple[FrameSafety, ...] = field(default=())


def _discs(actor) -> tuple[np.ndarray, float]:
    """Disc centres ``[D, 2]`` [m] and radius [m] covering the actor's ground box."""
    length, width, _ = actor.size_m
    centre = np.array(actor.position_m[:2])
    if length <= 2.0 * width:
        return centre[None, :], 0.5 * max(length, width)
    axis = np.array([math.cos(actor.heading_rad), math.sin(actor.heading_rad)])
    offsets = np.array([-length / 3.0, 0.0, length / 3.0])
    radius = math.hypot(length / 6.0, width / 2.0)
    return centre[None, :] + offsets[:, None] * axis[None, :], radius


def _disc_ttc(ego, other, horizon_s: float) -> float:
    """First contact time of the two disc sets at constant velocity [s]; inf if none in horizon."""
    ce, re = _discs(ego)
    co, ro = _discs(other)
    dp = (co[None, :, :] - ce[:, None, :]).reshape(-1, 2)
    dv = np.array(other.velocity_mps[:2]) - np.array(ego.velocity_mps[:2])
    reach = re + ro
    c = np.einsum("ij,ij->i", dp, dp) - reach * reach
    if (c <= 0).any():
        return 0.0
    a = float(dv @ dv)
    if a < 1e-9:
        return math.inf
    b = 2.0 * dp @ dv
    disc = b * b - 4.0 * a * c
    ok = (disc >= 0) & (b < 0)
    if not ok.any():
        return math.inf
    t = (-b[ok] - np.sqrt(disc[ok])) / (2.0 * a)
    best = float(t.min())
    return best if best <= horizon_s else math.inf


def _disc_gap(ego, other) -> float:
    """Smallest distance between the two actors' disc sets [m] (negative when overlapping)."""
    ce, re = _discs(ego)
    co, ro = _discs(other)
    d = np.linalg.norm(co[None, :, :] - ce[:, None, :], axis=-1)
    return float(d.min() - re - ro)


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def _merging(frame: Frame, other) -> bool:
    """The ego changes into the actor's lane, or the actor signals a change into the ego's lane."""
    lane, ego_lane = other.lane_index, frame.ego.lane_index
    if lane is None or ego_lane is None:
        return False
    if frame.ego_invading_lane is not None and lane == frame.ego_invading_lane:
        return True
    signals = other.signals
    if lane == ego_lane + 1:  # one lane to the right (index 0 is the leftmost lane)
        return bool(signals.left_blinker) and not signals.right_blinker
    if lane == ego_lane - 1:
        return bool(signals.right_blinker) and not signals.left_blinker
    return False


def _following(frame: Frame, other) -> tuple[float, float, float, bool] | None:
    """(gap [m], closing speed [m/s], ego-frame x [m], other is ahead) for an in-path actor."""
    ego = frame.ego
    c, s = math.cos(ego.heading_rad), math.sin(ego.heading_rad)
    dx = other.position_m[0] - ego.position_m[0]
    dy = other.position_m[1] - ego.position_m[1]
    x_rel = c * dx + s * dy
    y_rel = -s * dx + c * dy
    overlapping = abs(y_rel) < 0.5 * (ego.size_m[1] + other.size_m[1])
    if not overlapping and not _merging(frame, other):
        return None
    gap = abs(x_rel) - 0.5 * (ego.size_m[0] + other.size_m[0])
    if not overlapping and gap <= _MIN_GAP_M:
        return None  # side by side in the next lane: a side conflict, not a following one
    vxe = c * ego.velocity_mps[0] + s * ego.velocity_mps[1]
    vxo = c * other.velocity_mps[0] + s * other.velocity_mps[1]
    ahead = x_rel > 0
    closing = (vxe - vxo) if ahead else (vxo - vxe)
    return gap, closing, x_rel, ahead


def frame_safety(frame: Frame, future: Sequence[Frame] = (), *, frame_period_s: float = 0.1) -> FrameSafety:
    """Surrogate safety measures between the ego and the other actors of one frame.

    Args:
        frame: The frame to measure.
        future: The frames that follow it (used to confirm crossing conflicts).
        frame_period_s: Time between consecutive frames [s].

    Returns:
        The frame's measures.
    """
    ego = frame.ego
    best_ttc, best_actor = math.inf, ""
    headway = math.inf
    drac = 0.0
    ego_speed = ego.speed_mps
    for other in frame.actors:
        dist = math.hypot(other.position_m[0] - ego.position_m[0], other.position_m[1] - ego.position_m[1])
        if dist > 80.0:
            continue
        aligned = abs(_wrap(other.heading_rad - ego.heading_rad)) <= _ALIGNED_RAD
        if aligned and other.kind.is_vehicle:
            follow = _following(frame, other)
            if follow is None:
                continue
            gap, closing, _, ahead = follow
            if gap <= _MIN_GAP_M:
                ttc, rate = 0.0, _DRAC_CAP_MPS2
            elif closing > 0:
                ttc, rate = gap / closing, min(closing * closing / (2.0 * gap), _DRAC_CAP_MPS2)
            else:
                ttc, rate = math.inf, 0.0
            rear_speed = ego_speed if ahead else other.speed_mps
            if rear_speed > _HEADWAY_MIN_SPEED_MPS and closing > -_HEADWAY_OPENING_MPS:
                headway = min(headway, max(gap, 0.0) / rear_speed)
            drac = max(drac, rate)
        else:
            ttc = _disc_ttc(ego, other, _CROSSING_HORIZON_S)
            if ttc > 0 and math.isfinite(ttc) and not _confirmed(other.actor_id, future, ttc, frame_period_s):
                ttc = math.inf
        if ttc < best_ttc:
            best_ttc, best_actor = ttc, other.actor_id
    return FrameSafety(
        frame_index=frame.frame_index,
        ttc_s=min(best_ttc, NO_CONFLICT_S),
        headway_s=min(headway, NO_CONFLICT_S),
        drac_mps2=drac,
        ttc_actor=best_actor if best_ttc <= NO_CONFLICT_S else "",
    )


def _confirmed(actor_id: str, future: Sequence[Frame], ttc_s: float, frame_period_s: float) -> bool:
    """True when the actor really comes within the confirmation gap of the ego soon enough."""
    steps = int(math.ceil((ttc_s + _CONFIRM_EXTRA_S) / frame_period_s))
    for later in future[:steps]:
        for other in later.actors:
            if other.actor_id == actor_id:
                if _disc_gap(later.ego, other) <= _CONFIRM_GAP_M:
                    return True
                break
    return False


def sustained_minimum(values: Sequence[float], window: int) -> float:
    """Smallest value that a series stays at or above for ``window`` consecutive samples.

    That is the minimum over all windows of the window maximum; a series shorter than the window
    gives its maximum.
    """
    series = np.asarray(values, dtype=np.float64)
    if series.size == 0:
        raise ValidationError("sustained_minimum: values: expected at least one value")
    if series.size <= window:
        return float(series.max())
    windows = np.lib.stride_tricks.sliding_window_view(series, window)
    return float(windows.max(axis=1).min())


def _level(value: float, thresholds: tuple[float, float, float], *, below: bool) -> int:
    level = 1
    for rank, limit in enumerate(thresholds, start=2):
        if (value < limit) if below else (value >= limit):
            level = rank
    return level


def score_measures(
    min_ttc_s: float,
    min_headway_s: float,
    max_drac_mps2: float,
    collision: bool,
    thresholds: RiskThresholds = DEFAULT_THRESHOLDS,
) -> tuple[int, dict[str, int]]:
    """Map clip measures to the 1..5 risk score (see the module docstring).

    Returns:
        The score and the level of each measure (``ttc_level``, ``headway_level``, ``drac_level``).
    """
    levels = {
        "ttc_level": _level(min_ttc_s, thresholds.ttc_s, below=True),
        "headway_level": _level(min_headway_s, thresholds.headway_s, below=True),
        "drac_level": _level(max_drac_mps2, thresholds.drac_mps2, below=False),
    }
    score = 5 if collision else max(levels.values())
    return score, levels


def score_clip(
    frames: Sequence[Frame],
    *,
    collision_frame: int | None,
    frame_period_s: float,
    thresholds: RiskThresholds = DEFAULT_THRESHOLDS,
) -> RiskAssessment:
    """Score one clip from its frames.

    Args:
        frames: The clip's frames in time order (at least one).
        collision_frame: Frame index of the ego's first collision as reported by the simulator,
            or ``None`` when the ego did not collide.
        frame_period_s: Time between consecutive frames [s].
        thresholds: Level thresholds.

    Returns:
        Labels (``risk_mean`` = score, ``risk_count`` = 1, ``collision``, ``collision_frame``)
        and the measures.

    Raises:
        ValidationError: No frames, a non-positive period or an unknown collision frame.
    """
    frames = tuple(frames)
    if not frames:
        raise ValidationError("score_clip: frames: expected at least one frame, found none")
    if not (isinstance(frame_period_s, int | float) and frame_period_s > 0 and math.isfinite(frame_period_s)):
        raise ValidationError(f"score_clip: frame_period_s: expected a positive number, found {frame_period_s!r}")
    indices = [f.frame_index for f in frames]
    if collision_frame is not None and collision_frame not in indices:
        raise ValidationError(
            f"score_clip: collision_frame: expected one of the clip's frame indices "
            f"({indices[0]}..{indices[-1]}), found {collision_frame!r}"
        )
    last = indices.index(collision_frame) if collision_frame is not None else len(frames) - 1
    per_frame = tuple(
        frame_safety(frames[k], frames[k + 1 :], frame_period_s=frame_period_s) for k in range(last + 1)
    )
    min_ttc = min(f.ttc_s for f in per_frame)
    window = max(1, int(round(_HEADWAY_HOLD_S / frame_period_s)))
    min_headway = sustained_minimum([f.headway_s for f in per_frame], window)
    max_drac = max(f.drac_mps2 for f in per_frame)
    collision = collision_frame is not None
    score, levels = score_measures(min_ttc, min_headway, max_drac, collision, thresholds)
    measures = {
        "min_ttc_s": float(min_ttc),
        "min_headway_s": float(min_headway),
        "max_drac_mps2": float(max_drac),
        "collision": 1.0 if collision else 0.0,
        **{k: float(v) for k, v in levels.items()},
        "risk_score": float(score),
    }
    labels = Labels(risk_mean=float(score), risk_count=1, collision=collision, collision_frame=collision_frame)
    return RiskAssessment(labels=labels, measures=measures, per_frame=per_frame)


def safety_record(assessment: RiskAssessment) -> dict:
    """JSON-compatible safety sidecar: the clip measures and the per-frame series."""
    return {
        "measures": {k: round(float(v), 4) for k, v in assessment.measures.items()},
        "per_frame": [
            {"frame": f.frame_index, "ttc_s": round(f.ttc_s, 4), "headway_s": round(f.headway_s, 4),
             "drac_mps2": round(f.drac_mps2, 4), "ttc_actor": f.ttc_actor}
            for f in assessment.per_frame
        ],
    }
