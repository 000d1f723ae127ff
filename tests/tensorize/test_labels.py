"""LabelPolicy: exclusions, clip labels, and horizon frame labels with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from roadscene2vec.errors import ConfigError
from roadscene2vec.store import ClipRecord
from roadscene2vec.tensorize import LabelPolicy
from roadscene2vec.types import Labels


def _record(labels: Labels, frames: int = 5) -> ClipRecord:
    return ClipRecord("1_x", 1, "x", frames, 0.1, labels, False, "/p", {})


RATED_RISKY = Labels(risk_mean=3.0, risk_count=1)  # neutral counts as risky (original)
UNRATED = Labels()
CRASH = Labels(risk_mean=2.0, risk_count=1, collision=True, collision_frame=14)


def test_exclusions():
    assert LabelPolicy().exclusion_reason(_record(UNRATED)) == "unrated"
    assert LabelPolicy(unrated="safe").exclusion_reason(_record(UNRATED)) is None
    assert LabelPolicy().exclusion_reason(_record(RATED_RISKY, frames=0)) == "no frames"
    horizon = LabelPolicy(task="collision", frame_label_mode="horizon")
    assert horizon.exclusion_reason(_record(UNRATED)) == "collision unknown"
    assert horizon.exclusion_reason(_record(Labels(collision=False))) is None  # risk label not needed
    assert horizon.exclusion_reason(_record(Labels(collision=True))) == "collision without collision frame"


def test_clip_labels():
    assert LabelPolicy().clip_label(_record(RATED_RISKY)) == 1
    assert LabelPolicy().clip_label(_record(CRASH)) == 0
    assert LabelPolicy(unrated="risky").clip_label(_record(UNRATED)) == 1
    assert LabelPolicy(task="collision", frame_label_mode="horizon").clip_label(_record(UNRATED)) == -1


def test_frame_labels_clip_mode_broadcasts():
    frames = np.array([10, 11, 12])
    assert LabelPolicy().frame_labels(_record(RATED_RISKY, 3), frames, np.array([0, 0.1, 0.2]), 1).tolist() == [1, 1, 1]


def test_frame_labels_horizon_known_answer():
    policy = LabelPolicy(task="collision", frame_label_mode="horizon", horizon_s=0.25)
    frames = np.arange(10, 16)  # collision at frame 14, t = 0.4 s
    stamps = (frames - 10) * 0.1
    assert policy.frame_labels(_record(CRASH, 6), frames, stamps, 0).tolist() == [0, 0, 1, 1, 1, 1]
    # Collision frame dropped by subsampling: its time is extrapolated with the frame period.
    kept = np.array([10, 12, 16])
    assert policy.frame_labels(_record(CRASH, 3), kept, np.array([0.0, 0.2, 0.6]), 0).tolist() == [0, 1, 1]
    no_crash = Labels(risk_mean=2.0, risk_count=1, collision=False)
    assert policy.frame_labels(_record(no_crash, 6), frames, stamps, 0).tolist() == [0] * 6


def test_invalid_policy():
    with pytest.raises(ConfigError, match="frame_label_mode"):
        LabelPolicy(frame_label_mode="sometimes")
    with pytest.raises(ConfigError, match="horizon_s"):
        LabelPolicy(horizon_s=-1.0)
