"""Probability over time for sequence models: the clip's risk after each frame (prefix runs)."""

from __future__ import annotations

import numpy as np
import torch

from roadscene2vec.explain.inputs import prefix
from roadscene2vec.explain.outputs import ClipOutputs, run_model


@torch.no_grad()
def probability_over_time(model, clip, outputs: ClipOutputs) -> np.ndarray:
    """P(positive) at every frame, float64 ``[T]``.

    Per-frame heads already give one probability per frame. For sequence heads the clip is run
    on its growing prefixes (frames ``0..t`` for every ``t``, one batch), so the value at frame
    ``t`` is the risk the model assigns having seen the clip up to ``t``; the last value is the
    clip's prediction.

    Args:
        model: The model (eval mode).
        clip: The clip's ``ClipGraphs``.
        outputs: The clip's :class:`ClipOutputs`.
    """
    from roadscene2vec.tensorize import collate_clips

    if outputs.frame_prob is not None:
        return outputs.frame_prob
    prefixes = [prefix(clip, t) for t in range(1, clip.num_frames + 1)]
    return np.array([o.clip_prob for o in run_model(model, [collate_clips(prefixes)])], dtype=np.float64)
