"""Evaluate a checkpoint on any store (use case 4, transfer learning: no adaptation).

On the store it was trained on, the default is its held-out test clips (recorded in the
checkpoint); on any other store, every labelled clip. Data that is not a scene-graph store (the
image baselines' preprocessed datasets) is passed pre-loaded as ``ClipData``. The report puts the checkpoint's original
test metrics beside the new ones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import torch

from roadscene2vec.errors import ConfigError
from roadscene2vec.train import checkpoint as ckpt
from roadscene2vec.train.config import config_to_yaml, validate_config
from roadscene2vec.train.data import ClipData, load_clip_data
from roadscene2vec.train.predictions import Predictions, collect_predictions, score_predictions
from roadscene2vec.train.report import TABLE_METRICS, write_report
from roadscene2vec.train.runtime import run_settings

Part = Literal["auto", "all", "train", "val", "test"]


@dataclass
class Report:
    """Result of :func:`evaluate_checkpoint`.

    Attributes:
        checkpoint: Checkpoint folder.
        store: Store folder evaluated.
        task: Task of the checkpoint.
        part: Which clips were scored (``"test"`` of the training store, or ``"all"``, ...).
        same_store: The store is the one the checkpoint was trained on.
        metrics: Metrics on this store (``score_predictions`` dict).
        original: The checkpoint's own test (else validation) metrics, if recorded.
        transfer: Rows ``{"metric", "original", "transfer", "change"}``.
        predictions: The predictions behind ``metrics``.
        notes: What the evaluation assumed or skipped.
    """

    checkpoint: Path
    store: str
    task: str
    part: str
    same_store: bool
    metrics: dict[str, Any]
    original: dict[str, Any] | None
    transfer: list[dict[str, Any]]
    predictions: Predictions
    notes: list[str] = field(default_factory=list)


def transfer_table(original: dict[str, Any] | None, new: dict[str, Any]) -> list[dict[str, Any]]:
    """Original vs transfer metrics, one row per metric (``change`` = transfer - original)."""
    original = original or {}
    rows = []
    lead_o, lead_n = original.get("lead_time") or {}, new.get("lead_time") or {}
    pairs = [(m, original.get(m), new.get(m)) for m in TABLE_METRICS]
    pairs += [(m, lead_o.get(m), lead_n.get(m)) for m in ("mean_lead_time_s", "alarm_rate")] if lead_n else []
    for name, before, after in pairs:
        if before is None and after is None:
            continue
        change = None if before is None or after is None or math.isnan(after) else float(after) - float(before)
        rows.append({"metric": name, "original": before, "transfer": after, "change": change})
    return rows


def _same_store(meta: ckpt.CheckpointMeta, store: Any) -> bool:
    split = meta.split or {}
    if split.get("extraction_sha256") != store.extraction.sha256:
        return False
    ids = set(store.clip_ids)
    return bool(split.get("train")) and set(split["train"]) <= ids and set(split.get("test", [])) <= ids


def _same_root(a: Any, b: Any) -> bool:
    if not a or not b:
        return False
    try:
        return Path(a).resolve() == Path(b).resolve()
    except OSError:
        return False


def same_data(meta: ckpt.CheckpointMeta, data: ClipData) -> bool:
    """True when ``data`` is the data the checkpoint was trained on.

    Scene graphs: the same extraction hash; other data (preprocessed images, which have no
    extraction): the same dataset folder (the recorded root, resolved). In both cases the
    recorded training and test clips must all be in ``data``.
    """
    split = meta.split or {}
    if ckpt.data_kind(meta.feature_spec) == ckpt.GRAPH_KIND:
        if split.get("extraction_sha256") != data.store.get("extraction_sha256"):
            return False
    elif not _same_root(split.get("store"), data.store.get("root")):
        return False
    ids = set(data.clip_ids)
    return bool(split.get("train")) and set(split["train"]) <= ids and set(split.get("test", [])) <= ids


def evaluate_checkpoint(checkpoint: str | Path, store: Any = None, *, data: ClipData | None = None,
                        data_name: str | None = None, part: Part = "auto", batch_size: int | None = None,
                        threshold: float | None = None, output_dir: str | Path | None = None) -> Report:
    """Score a checkpoint on a store (or pre-loaded clips) and optionally write a report.

    Args:
        checkpoint: Checkpoint folder (``best/`` of a run).
        store: ``SceneGraphStore`` or its folder (ignored when ``data`` is given).
        data: Pre-loaded clips, labelled for the checkpoint's task (e.g. a preprocessed image
            dataset's ``train.image_dataset.load_image_clip_data(root, config)`` with the checkpoint's
            config); their ``feature_spec`` must match the checkpoint's.
        data_name: Name of ``data`` in messages and reports (default: its recorded root).
        part: ``"auto"`` (test clips of the training data, else all), or an explicit part of the
            recorded split (``"train"``, ``"val"``, ``"test"``) or ``"all"``.
        batch_size: Clips per batch (default: the training config's).
        threshold: Decision threshold (default: the training config's).
        output_dir: Write ``metrics.json``, curves, ``report.md`` there.

    Raises:
        FeatureSpecMismatchError: The data's kind (scene graphs / image tensors), features or
            relations differ from the checkpoint's.
        CheckpointError: Unreadable checkpoint.
        ConfigError: No store or data; ``data`` labelled for another task; ``part`` names a split
            part of data the checkpoint was not trained on.
    """
    from roadscene2vec.store import SceneGraphStore

    folder = Path(checkpoint)
    meta = ckpt.read_meta(folder)
    if data is None:
        if store is None:
            raise ConfigError("evaluate_checkpoint: give a store or pre-loaded data")
        store = store if isinstance(store, SceneGraphStore) else SceneGraphStore(Path(store))
        name = str(store.root)
        ckpt.check_compatible(meta, store.feature_spec, store.relations, store=name)
    else:
        name = data_name or str(data.store.get("root") or "data")
        ckpt.check_compatible(meta, data.feature_spec, data.relations, store=name)
    model, meta = ckpt.load_checkpoint(folder)
    config = validate_config(meta.training, f"{folder / ckpt.META_FILE}: training")
    with run_settings(config):
        if data is None:
            data = load_clip_data(store, config, feature_spec=store.feature_spec)
            same = _same_store(meta, store)
        else:
            _check_task(data, config, name)
            same = same_data(meta, data)
        return _evaluate(folder, name, data, same, model, meta, config, part, batch_size, threshold, output_dir)


def _check_task(data: ClipData, config, name: str) -> None:
    """Refuse clips labelled per clip for a per-frame task, or the other way round."""
    has_frames = any(len(f) for f in data.frame_labels)
    if len(data) and has_frames != config.per_frame:
        wanted = "per-frame" if config.per_frame else "per-clip"
        raise ConfigError(f"{name}: the clips are not labelled for task {config.task!r} ({wanted} labels); "
                          "load them with the checkpoint's training config")


def _evaluate(folder, name, data, same, model, meta, config, part, batch_size, threshold, output_dir) -> Report:
    notes = list(data.notes)
    has_test = bool((meta.split or {}).get("test"))
    chosen = ("test" if same and has_test else "all") if part == "auto" else part
    if chosen != "all":
        if not same:
            raise ConfigError(f"part={chosen!r}: {name} is not the store this checkpoint was trained on; use part='all'")
        wanted = set((meta.split or {}).get(chosen, []))
        indices = [i for i, c in enumerate(data.clip_ids) if c in wanted]
    else:
        indices = list(range(len(data)))
        if same:
            notes.append("scoring every clip of the training store, including the clips it was trained on")
    if not indices:
        raise ConfigError(f"{name}: no usable clips in part {chosen!r}")
    loader = data.loader(indices, batch_size=batch_size or config.data.batch_size, shuffle=False)
    # The loss with the training run's class weights, so that it compares with the checkpoint's metrics.
    recorded = (meta.extra or {}).get("class_weights")
    weights = torch.tensor(recorded, dtype=torch.float32) if recorded else None
    pred = collect_predictions(model, loader, task=config.task, class_weights=weights)
    thr = config.training.threshold if threshold is None else threshold
    metrics = score_predictions(pred, threshold=thr, frame_period_s=data.frame_period_s,
                                lead_time_rule=config.training.lead_time_rule)
    original = meta.metrics.get("test") or meta.metrics.get("validation")
    rows = transfer_table(original, metrics)
    current_sha = data.store.get("extraction_sha256")
    if current_sha is not None and meta.extraction.get("sha256") not in (None, current_sha):
        notes.append("the store was extracted with another extraction config than the training store "
                     "(same vocabularies and features, so the model can read it)")
    report = Report(folder, name, config.task, chosen, same, metrics, original, rows, pred, notes)
    if output_dir is not None:
        write_report(output_dir, sections={f"evaluation ({chosen})": metrics}, predictions=pred,
                     title=f"Evaluation of {folder} on {name}", config_yaml=config_to_yaml(config),
                     transfer=None if same and chosen == "test" else rows, notes=notes,
                     extra={"checkpoint": str(folder), "store": name, "part": chosen,
                            "same_store": same, "original": original})
    return report
