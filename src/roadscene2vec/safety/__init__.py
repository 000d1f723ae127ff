"""Surrogate safety measures and the risk labels derived from them (numpy only).

Below ``sources`` and ``generate``: every simulator adapter scores its clips here, so a risk score
means the same thing whatever produced the clip.
"""

from roadscene2vec.safety.risk import (
    DEFAULT_THRESHOLDS,
    NO_CONFLICT_S,
    FrameSafety,
    RiskAssessment,
    RiskThresholds,
    frame_safety,
    safety_record,
    score_clip,
    score_measures,
)

__all__ = [
    "DEFAULT_THRESHOLDS",
    "NO_CONFLICT_S",
    "FrameSafety",
    "RiskAssessment",
    "RiskThresholds",
    "frame_safety",
    "safety_record",
    "score_clip",
    "score_measures",
]
