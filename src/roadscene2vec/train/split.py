"""Stratified train/validation/test splits, k-fold splits, downsampling and class weights.

All functions work on clip positions (``0..n-1``) and a binary label per clip, are deterministic
for a given seed, and never put a clip in two parts of one split. Unlike the original, model
selection has its own validation part, the majority class is downsampled *without* replacement
(training part only, so validation and test keep the natural class balance), and class weights
are recomputed for every split and fold.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from sklearn.model_selection import StratifiedKFold, train_test_split


@dataclass(frozen=True)
class Split:
    """Clip positions of one split (int64 arrays, sorted)."""

    train: np.ndarray
    val: np.ndarray
    test: np.ndarray

    def sizes(self) -> dict[str, int]:
        """Number of clips per part."""
        return {"train": len(self.train), "val": len(self.val), "test": len(self.test)}

    def to_json(self, clip_ids: list[str] | None = None) -> dict[str, list]:
        """Positions (or clip ids, when given) per part."""
        def name(idx: np.ndarray) -> list:
            return [clip_ids[i] for i in idx] if clip_ids is not None else [int(i) for i in idx]

        return {"train": name(self.train), "val": name(self.val), "test": name(self.test)}


def _can_stratify(labels: np.ndarray, n_take: int) -> bool:
    _, counts = np.unique(labels, return_counts=True)
    return len(counts) > 1 and counts.min() >= 2 and n_take >= len(counts) and len(labels) - n_take >= len(counts)


def _split_off(idx: np.ndarray, labels: np.ndarray, fraction: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Split ``idx`` into (rest, taken) with ``fraction`` of it taken, stratified when possible."""
    if fraction <= 0 or len(idx) == 0:
        return idx, idx[:0]
    n_take = max(1, int(round(fraction * len(idx))))
    if n_take >= len(idx):
        raise ValueError(f"cannot split off {fraction:.0%} of {len(idx)} clips and keep any for training")
    sub = labels[idx]
    stratify = sub if _can_stratify(sub, n_take) else None
    if stratify is None and len(np.unique(sub)) > 1:
        warnings.warn(
            f"a class has fewer than 2 of {len(idx)} clips: splitting without stratification", stacklevel=3
        )
    rest, taken = train_test_split(idx, test_size=n_take, shuffle=True, random_state=seed, stratify=stratify)
    return np.sort(rest), np.sort(taken)


def stratified_split(labels: np.ndarray, *, val_fraction: float, test_fraction: float, seed: int) -> Split:
    """Split clips into train, validation and test parts, stratified on ``labels``.

    Args:
        labels: Binary label per clip, shape ``[n]``.
        val_fraction: Share of all clips for validation (model selection), in (0, 1).
        test_fraction: Share of all clips for the final test, in [0, 1).
        seed: Random seed.

    Returns:
        The split; part sizes are the rounded shares (at least one clip each when non-zero).

    Raises:
        ValueError: Too few clips for the requested parts.
    """
    labels = np.asarray(labels).astype(np.int64)
    idx = np.arange(len(labels))
    rest, test = _split_off(idx, labels, test_fraction, seed)
    val_share = val_fraction / max(1e-12, 1.0 - test_fraction)
    train, val = _split_off(rest, labels, val_share, seed + 1)
    return Split(train, val, test)


def kfold_splits(labels: np.ndarray, *, n_folds: int, val_fraction: float, seed: int) -> list[Split]:
    """Stratified k-fold: fold ``k`` is the test part; validation is carved out of the rest.

    Every clip is in exactly one test part, so pooled test metrics cover the whole dataset once.

    Args:
        labels: Binary label per clip ``[n]``.
        n_folds: Number of folds (>= 2, at most the size of the smallest class).
        val_fraction: Share of each fold's non-test clips used for validation.
        seed: Random seed (shuffles before folding).

    Raises:
        ValueError: ``n_folds`` < 2 or larger than the smallest class.
    """
    labels = np.asarray(labels).astype(np.int64)
    _, counts = np.unique(labels, return_counts=True)
    if n_folds < 2:
        raise ValueError(f"n_folds: expected >= 2 for cross-validation, found {n_folds}")
    if counts.min() < n_folds:
        raise ValueError(
            f"n_folds={n_folds} but the smallest class has only {counts.min()} clips; "
            f"expected at most {counts.min()} folds"
        )
    folds = StratifiedKFold(n_splits=n_folds, shuffle=True, random_state=seed)
    out = []
    for k, (rest, test) in enumerate(folds.split(np.zeros(len(labels)), labels)):
        train, val = _split_off(rest, labels, val_fraction, seed + 1 + k)
        out.append(Split(np.sort(train), np.sort(val), np.sort(test)))
    return out


def downsample_majority(indices: np.ndarray, labels: np.ndarray, *, seed: int) -> np.ndarray:
    """Keep every minority clip and as many majority clips, drawn without replacement.

    Args:
        indices: Clip positions to balance ``[m]``.
        labels: Binary label per clip position ``[n]`` (indexed by ``indices``).
        seed: Random seed.

    Returns:
        Sorted positions, a subset of ``indices``; unchanged when one class is absent.
    """
    indices = np.asarray(indices, dtype=np.int64)
    sub = np.asarray(labels)[indices]
    classes, counts = np.unique(sub, return_counts=True)
    if len(classes) < 2:
        return np.sort(indices)
    rng = np.random.default_rng(seed)
    n_keep = counts.min()
    kept = [rng.choice(indices[sub == c], size=n_keep, replace=False) for c in classes]
    return np.sort(np.concatenate(kept))


def class_weights(labels: np.ndarray, num_classes: int = 2) -> np.ndarray:
    """Balanced class weights ``n / (K * n_k)`` (scikit-learn's "balanced").

    A class absent from ``labels`` gets weight 1.0 (it contributes no loss terms anyway).

    Args:
        labels: Integer labels ``[n]`` (clip labels, or frame labels for per-frame tasks).
        num_classes: ``K``.

    Returns:
        float32 weights ``[K]``.
    """
    labels = np.asarray(labels).astype(np.int64)
    counts = np.bincount(labels, minlength=num_classes).astype(np.float64)
    weights = np.ones(num_classes)
    present = counts > 0
    weights[present] = len(labels) / (present.sum() * counts[present])
    return weights.astype(np.float32)
