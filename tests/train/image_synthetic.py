"""Tiny image clip datasets whose risk label is visible in every frame (bright = risky, dark = safe).

Clip folders are written as the generator writes them (``raw_images/``, ``label.txt``,
``rs2v/clip.json``) and turned into preprocessed datasets with ``rs2v preprocess``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from typer.testing import CliRunner

from roadscene2vec.cli.main import app
from roadscene2vec.sources.original import write_clip
from roadscene2vec.types import Actor, ActorKind, Clip, Frame, Labels


def _frames(num_frames: int) -> tuple[Frame, ...]:
    ego = [Actor("ego", ActorKind.CAR, (2.5 * f, 0.0, 0.0), 0.0, velocity_mps=(25.0, 0.0, 0.0)) for f in range(num_frames)]
    return tuple(Frame(f, 0.1 * f, ego[f], ()) for f in range(num_frames))


def write_clips(root: Path, n_clips: int, *, num_frames: int = 4, size_px: tuple[int, int] = (40, 40),
                seed: int = 0) -> list[int]:
    """Write ``n_clips`` clip folders (even: safe and dark, odd: risky, bright, colliding at the last frame).

    Returns:
        The risk label of each clip.
    """
    rng = np.random.default_rng(seed)
    width, height = size_px
    labels = []
    for k in range(n_clips):
        risky = k % 2 == 1
        base = 190.0 if risky else 60.0
        images = {}
        for f in range(num_frames):
            noise = rng.normal(0.0, 25.0, (height, width, 3))
            images[f] = np.clip(base + noise, 0, 255).astype(np.uint8)
        clip_labels = Labels(risk_mean=4.0 if risky else 2.0, risk_count=1, collision=risky,
                             collision_frame=num_frames - 1 if risky else None)
        clip = Clip(f"{k}_synthetic", _frames(num_frames), frame_period_s=0.1, labels=clip_labels)
        write_clip(clip, root, images=images, image_format="png")
        labels.append(int(risky))
    return labels


def preprocess(clips: Path, out: Path, *args: str) -> Path:
    """``rs2v preprocess --input clips --out out *args``; returns ``out``."""
    result = CliRunner().invoke(app, ["preprocess", "--input", str(clips), "--out", str(out), *args])
    if result.exit_code != 0:
        raise RuntimeError(f"rs2v preprocess failed: {result.output}")
    return out
