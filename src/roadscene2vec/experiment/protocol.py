"""The evaluation protocol: per dataset, one list of splits by clip id, shared by every run.

The splits are made once per dataset (and stratification label) from the clips' labels, before
any model runs, and saved as ``DIR/splits/<dataset>/<label>.json``. Every model and extraction
variant of the dataset then trains, selects and tests on the same clips, so comparisons between
them are paired. A run maps the clip ids onto the clips its data actually has (a clip an
extraction skipped is left out of that run's parts, and counted).

* ``paper``: ``splits`` stratified splits; split ``i`` draws its test part (``test_fraction`` of
  all clips) with seed ``seed + i`` and its validation part (``val_fraction`` of the rest, for
  model selection only) from the training part.
* ``kfold``: stratified ``folds``-fold; fold ``i`` is the test part, validation from the rest.
"""

from __future__ import annotations

import hashlib
import json
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from roadscene2vec.errors import ConfigError
from roadscene2vec.experiment.config import KFoldProtocol, PaperProtocol


@dataclass(frozen=True)
class SplitIds:
    """Clip ids of one split's parts (each sorted)."""

    index: int
    train: tuple[str, ...]
    val: tuple[str, ...]
    test: tuple[str, ...]

    def to_json(self) -> dict[str, Any]:
        """``{"index", "train", "val", "test"}``."""
        return {"index": self.index, "train": list(self.train), "val": list(self.val), "test": list(self.test)}

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> SplitIds:
        """Inverse of :meth:`to_json`."""
        return cls(int(data["index"]), tuple(data["train"]), tuple(data["val"]), tuple(data["test"]))

    @property
    def sha256(self) -> str:
        """Hash of the three id lists (identifies the split in results)."""
        text = json.dumps([self.train, self.val, self.test], separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    def sizes(self) -> dict[str, int]:
        """Clips per part."""
        return {"train": len(self.train), "val": len(self.val), "test": len(self.test)}


def dataset_labels(folder: Path, kind: str) -> dict[str, int]:
    """Clip id -> 0/1 stratification label of a dataset folder (unlabelled and ignored clips left out).

    Args:
        folder: Dataset folder of clip folders.
        kind: ``"risky"`` (risk label) or ``"collision"`` (the clip collides).
    """
    from roadscene2vec.images.preprocess import clip_labels
    from roadscene2vec.ingest.pipeline import list_clip_folders

    out = {}
    for clip in list_clip_folders(folder):
        labels = clip_labels(clip)
        value = labels.get(kind)
        if value is not None and not labels.get("ignored"):
            out[clip.name] = int(bool(value))
    return out


def store_labels(root: Path, kind: str) -> dict[str, int]:
    """Clip id -> 0/1 stratification label of the clips of a store (unlabelled ones left out)."""
    from roadscene2vec.store import SceneGraphStore

    out = {}
    for clip_id, record in SceneGraphStore(root).records().items():
        value = record.labels.risky if kind == "risky" else record.labels.collision
        if value is not None:
            out[clip_id] = int(bool(value))
    return out


def make_splits(labels: dict[str, int], protocol: PaperProtocol | KFoldProtocol, *, name: str,
                notes: list[str] | None = None) -> list[SplitIds]:
    """The protocol's splits of the clips in ``labels`` (deterministic for the protocol's seed).

    A part too small to stratify is split without stratification; that is added to ``notes``.

    Raises:
        ConfigError: Too few clips, or a class too small for the protocol (the message names the
            dataset, the protocol field and the class counts).
    """
    from roadscene2vec.train.split import kfold_splits, stratified_split

    ids = list(labels)
    y = np.array([labels[c] for c in ids], dtype=np.int64)
    counts = {"negative": int((y == 0).sum()), "positive": int((y == 1).sum())}
    if min(counts.values()) == 0:
        raise ConfigError(f"dataset {name!r}: expected clips of both classes to split on, found {counts}")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            if isinstance(protocol, KFoldProtocol):
                parts = kfold_splits(y, n_folds=protocol.folds, val_fraction=protocol.val_fraction,
                                     seed=protocol.seed)
            else:
                share_of_all = protocol.val_fraction * (1.0 - protocol.test_fraction)
                parts = [stratified_split(y, val_fraction=share_of_all, test_fraction=protocol.test_fraction,
                                          seed=protocol.seed + i) for i in range(protocol.splits)]
        except ValueError as exc:
            raise ConfigError(f"dataset {name!r}: protocol ({protocol.kind}) cannot split {len(ids)} clips "
                              f"{counts}: {exc}") from None
    if notes is not None:
        messages = dict.fromkeys(str(w.message) for w in caught if issubclass(w.category, UserWarning))
        notes += [f"dataset {name!r}: {m}" for m in messages]

    def names(idx: np.ndarray) -> tuple[str, ...]:
        return tuple(sorted(ids[int(i)] for i in idx))

    return [SplitIds(i, names(s.train), names(s.val), names(s.test)) for i, s in enumerate(parts)]


def split_indices(clip_ids: list[str], split: SplitIds) -> tuple[Any, list[str]]:
    """The ``train.split.Split`` of a run's data (positions in ``clip_ids``) and notes.

    Clips of the split that the data lacks are left out (and reported); clips of the data that
    are in no part are not used.
    """
    from roadscene2vec.train.split import Split

    where = {c: i for i, c in enumerate(clip_ids)}
    notes = []
    parts = {}
    for part in ("train", "val", "test"):
        wanted = getattr(split, part)
        found = [where[c] for c in wanted if c in where]
        if len(found) < len(wanted):
            notes.append(f"{len(wanted) - len(found)} {part} clip(s) of the split are not in this data")
        parts[part] = np.array(sorted(found), dtype=np.int64)
    if not len(parts["train"]) or not len(parts["val"]):
        raise ConfigError(f"split {split.index}: no training or validation clip of the split is in this data")
    return Split(parts["train"], parts["val"], parts["test"]), notes


def save_splits(path: Path, splits: list[SplitIds], *, dataset: str, kind: str, protocol: dict[str, Any]) -> None:
    """Write the splits of a dataset atomically (for the record and for other tools)."""
    from roadscene2vec.util.atomic import write_json

    write_json(path, {"dataset": dataset, "label": kind, "protocol": protocol,
                      "splits": [s.to_json() | {"sha256": s.sha256} for s in splits]})
