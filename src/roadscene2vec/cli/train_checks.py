"""``rs2v train``'s warnings about one-class data: a store or split with one class trains silently.

A model trained on one class learns a constant and its AUC is undefined; without a warning the
run just ends with a useless checkpoint. These checks read what the training stage returns (the
targets of the validation and test predictions) and the store's clip labels; they never refuse
(a one-class store can be a deliberate smoke test).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any


def store_class_counts(task: str, store: Path, data: Any = None) -> dict[str, int] | None:
    """Clips per training label (``{"positive": n, "negative": m}``) of a store, or ``None``.

    Args:
        task: The training task (``sequence_classification`` uses the risk label; the per-frame
            tasks use "the clip collides").
        store: The scene-graph store (read for its clip labels only).
        data: Pre-loaded ``ClipData`` (image datasets): its ``clip_labels`` are used instead.

    Returns:
        ``None`` when the labels cannot be read here (the split checks still apply).
    """
    if data is not None:
        labels = [int(v) for v in data.clip_labels]
        return {"positive": sum(1 for v in labels if v == 1), "negative": sum(1 for v in labels if v == 0)}
    from roadscene2vec.errors import RoadScene2VecError
    from roadscene2vec.store import SceneGraphStore

    try:
        records = list(SceneGraphStore(store).records().values())
    except (RoadScene2VecError, OSError):
        return None  # training reports an unreadable store with its own message
    from roadscene2vec.types.task import Task

    kind = Task.parse(task)
    if kind is Task.SEQUENCE_CLASSIFICATION:
        values = [r.labels.risky for r in records if r.labels.risky is not None]
    elif kind is Task.COLLISION_PREDICTION:
        values = [bool(r.labels.collision) for r in records]
    else:  # graph classification labels frames; its split check below covers it
        return None
    return {"positive": sum(1 for v in values if v), "negative": sum(1 for v in values if not v)}


def one_class_warnings(what: str, counts: dict[str, int] | None) -> list[str]:
    """A warning when ``counts`` (see :func:`store_class_counts`) hold one class only."""
    if counts is None or sum(counts.values()) == 0:
        return []
    present = [name for name, n in counts.items() if n > 0]
    if len(present) > 1:
        return []
    return [f"{what} has one class only ({sum(counts.values())} {present[0]} clip(s), no "
            f"{'negative' if present[0] == 'positive' else 'positive'}): the model can only learn a constant "
            "and AUC is undefined; add clips of the other class (e.g. rs2v generate --risky-share 0.5)"]


def split_warnings(result: Any) -> list[str]:
    """Warnings for a validation or test part with one class (from a ``FitResult``)."""
    import numpy as np

    warnings = []
    for name, predictions in (("validation", result.val_predictions), ("test", result.test_predictions)):
        if predictions is None or len(predictions.target) == 0:
            continue
        classes = np.unique(np.asarray(predictions.target))
        if len(classes) == 1:
            warnings.append(f"the {name} part of the split has one class only ({len(predictions.target)} "
                            f"target(s), all {int(classes[0])}): its AUC is undefined and its accuracy says "
                            "little; use a store with more clips of the rarer class")
    return warnings
