"""Predict with a checkpoint: risk per clip, or collision probability per frame.

The input is a scene-graph store, a raw clip-folder dataset, a single clip folder, or clips in
memory (``types.Clip``); the graphs of raw clips are extracted on the fly with the extraction
config recorded in the checkpoint (written to a temporary store, then read back exactly as at
training time, :func:`prepare_store`). Labels are not needed. Pre-loaded clips (the image
baselines' preprocessed datasets) go through :func:`predict_clip_data`.
"""

from __future__ import annotations

import tempfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from roadscene2vec.errors import ConfigError
from roadscene2vec.train import checkpoint as ckpt
from roadscene2vec.train.config import validate_config
from roadscene2vec.train.devices import resolve_device
from roadscene2vec.train.runtime import run_settings
from roadscene2vec.train.step import forward


@dataclass(frozen=True)
class ClipPrediction:
    """Prediction for one clip.

    Attributes:
        clip_id: Clip id.
        risk_prob: P(risky) for sequence classification; for per-frame tasks the max over frames.
        frame_index: Source frame numbers ``[T]`` (per-frame tasks), else ``None``.
        frame_prob: P(positive) per frame ``[T]`` (per-frame tasks), else ``None``.
        first_alarm_frame: First frame with ``frame_prob >= threshold`` (per-frame tasks), else ``None``.
        label: Predicted class at the threshold (1 risky / alarm).
    """

    clip_id: str
    risk_prob: float
    frame_index: list[int] | None
    frame_prob: list[float] | None
    first_alarm_frame: int | None
    label: int

    def to_json(self) -> dict[str, Any]:
        """JSON object."""
        return {k: v for k, v in self.__dict__.items() if v is not None}


def is_store(path: str | Path) -> bool:
    """True when ``path`` holds a scene-graph store (``manifest.json``)."""
    return (Path(path) / "manifest.json").is_file()


def is_clip_folder(path: str | Path) -> bool:
    """True when ``path`` is one clip folder (it holds ``scene_raw/``), not a dataset of them."""
    return (Path(path) / "scene_raw").is_dir()


def _checkpoint_extraction(meta: ckpt.CheckpointMeta):
    from roadscene2vec.extract.loader import validate_config as validate_extraction

    config_json = meta.extraction.get("config")
    if not config_json:
        raise ConfigError("checkpoint.json: no extraction config recorded; extract the dataset with `rs2v extract` first")
    config = validate_extraction(config_json, source="checkpoint.json: extraction.config")
    notes = []
    if meta.extraction.get("sha256") and config.sha256 != meta.extraction["sha256"]:
        notes.append("the rebuilt extraction config hashes differently from the recorded one")
    return config, notes


def _write_outcomes(outcomes: Iterable[Any], meta: ckpt.CheckpointMeta, config: Any, out: str | Path,
                    source: dict[str, str], notes: list[str], chunk_clips: int) -> Path:
    """Write extracted clips (``ClipOutcome`` s) into a new store, a part every ``chunk_clips``."""
    from roadscene2vec.store import ExtractionInfo, FeatureSpec, StoreWriter

    spec = FeatureSpec.from_json(meta.feature_spec)
    with StoreWriter.open(out, extraction=ExtractionInfo.from_config(config), feature_spec=spec,
                          source=source) as writer:
        clips = []
        for outcome in outcomes:
            if outcome.skip is not None:
                notes.append(f"skipped {outcome.skip.clip_id}: {outcome.skip.reason}")
            elif outcome.clip is not None:
                clips.append(outcome.clip)
            if len(clips) >= chunk_clips:  # a part at a time: memory stays bounded
                writer.write(clips)
                clips = []
        if clips:
            writer.write(clips)
    return Path(out)


def extract_to_store(dataset_root: str | Path, meta: ckpt.CheckpointMeta, out: str | Path, *,
                     on_error: str = "skip", chunk_clips: int = 32) -> tuple[Path, list[str]]:
    """Extract a raw dataset's clips (or one clip folder) with the checkpoint's extraction config.

    Every clip folder is processed as by ``rs2v extract`` (each clip records its own folder as
    ``source_path``), except that clips flagged in ``ignore.txt`` are kept.

    Args:
        dataset_root: Dataset folder of clip folders, or a single clip folder.
        meta: Checkpoint metadata (its extraction config and feature spec are used).
        out: Store folder to write.
        on_error: ``"skip"`` bad clips (listed in the notes) or ``"raise"``.
        chunk_clips: Clips per written part.

    Returns:
        ``(store folder, notes)``; notes list skipped clips.

    Raises:
        ConfigError: The checkpoint records no extraction config.
    """
    from roadscene2vec.ingest.pipeline import list_clip_folders
    from roadscene2vec.ingest.work import process_folder

    config, notes = _checkpoint_extraction(meta)
    root = Path(dataset_root)
    folders = [root] if is_clip_folder(root) else list_clip_folders(root)
    # The same per-folder work as `rs2v extract` (each clip records its own folder), but keeping
    # clips flagged in ignore.txt: a prediction needs no label.
    outcomes = (process_folder(str(f.resolve()), config, include_ignored=True, skip_errors=on_error == "skip")
                for f in folders)
    source = {"root": str(root.resolve()), "name": root.name}
    return _write_outcomes(outcomes, meta, config, out, source, notes, chunk_clips), notes


def clips_to_store(clips: Sequence[Any], meta: ckpt.CheckpointMeta, out: str | Path, *,
                   chunk_clips: int = 32) -> tuple[Path, list[str]]:
    """Extract in-memory clips (``types.Clip``) with the checkpoint's extraction config into a store.

    Returns:
        ``(store folder, notes)``; clips whose extraction keeps no frame are skipped with a note.
    """
    from roadscene2vec.ingest.work import ExtractionOutcome as ClipOutcome
    from roadscene2vec.ingest.work import default_extractor
    from roadscene2vec.store.records import ExtractedClip, SkipRecord

    config, notes = _checkpoint_extraction(meta)
    extractor = default_extractor(config)

    def outcomes():
        for clip in clips:
            where = f"memory:{clip.clip_id}"
            graphs = extractor.extract_clip(clip)
            if graphs.num_frames == 0:
                yield ClipOutcome(where, skip=SkipRecord(clip.clip_id, where, "no frames: the extractor kept none"))
            else:
                yield ClipOutcome(where, clip=ExtractedClip.from_clip(clip, graphs, source_path=where))

    source = {"root": "memory", "name": "in-memory clips"}
    return _write_outcomes(outcomes(), meta, config, out, source, notes, chunk_clips), notes


def prepare_store(source: Any, meta: ckpt.CheckpointMeta, tmp: str | Path, *,
                  on_error: str = "skip") -> tuple[Path, list[str]]:
    """The store to run a checkpoint on: ``source`` itself if it is a store, else one built in ``tmp``.

    Args:
        source: A store folder, a raw dataset folder, one clip folder, a ``types.Clip`` or a
            sequence of them.
        meta: Checkpoint metadata (extraction config and feature spec of raw clips).
        tmp: Folder for the extracted store (``tmp/store``).
        on_error: Raw folders: ``"skip"`` bad clips (listed in the notes) or ``"raise"``.

    Returns:
        ``(store folder, notes)``.

    Raises:
        FileNotFoundError: A path that does not exist.
    """
    if isinstance(source, str | Path):
        if not Path(source).exists():
            raise FileNotFoundError(f"{source}: no such store, dataset or clip folder")
        if is_store(source):
            return Path(source), []
        return extract_to_store(source, meta, Path(tmp) / "store", on_error=on_error)
    clips = [source] if hasattr(source, "frames") else list(source)
    return clips_to_store(clips, meta, Path(tmp) / "store")


def predict(checkpoint: str | Path, source: Any, *, batch_size: int = 32, threshold: float | None = None,
            on_error: str = "skip", device: str | None = None) -> tuple[list[ClipPrediction], list[str]]:
    """Predict every clip of a store, a raw dataset, one clip folder or in-memory clips.

    Args:
        checkpoint: Checkpoint folder.
        source: Store folder; raw dataset folder or single clip folder (graphs extracted on the
            fly); or a ``types.Clip`` / sequence of clips.
        batch_size: Clips per forward pass.
        threshold: Alarm / risky threshold (default: the training config's).
        on_error: Raw datasets: ``"skip"`` bad clips (listed in the notes) or ``"raise"``.
        device: ``cpu`` (default), ``cuda``, ``cuda:N``, ``mps`` or ``auto`` (``train.devices``).

    Returns:
        ``(predictions in clip order, notes)``.

    Raises:
        FeatureSpecMismatchError: A store with other features or relations than the checkpoint's.
        ConfigError: A device this machine does not have.
    """
    from roadscene2vec.store import SceneGraphStore

    target = resolve_device(device)
    meta = ckpt.read_meta(checkpoint)
    kind = ckpt.data_kind(meta.feature_spec)
    if kind != ckpt.GRAPH_KIND:
        raise ConfigError(f"{checkpoint}: the model reads {kind}, not scene graphs; predict on its preprocessed "
                          "dataset with `rs2v predict --input DATASET` or `predict_clip_data`")
    config = validate_config(meta.training, "checkpoint.json: training")
    thr = config.training.threshold if threshold is None else threshold
    notes: list[str] = []
    with tempfile.TemporaryDirectory(prefix="rs2v-predict-") as tmp:
        root, extra = prepare_store(source, meta, tmp, on_error=on_error)
        notes += extra
        store = SceneGraphStore(root)
        if len(store) == 0:
            return [], notes + [f"{_name(source)}: no clips to predict"]
        ckpt.check_compatible(meta, store.feature_spec, store.relations, store=_name(source))
        model, _ = ckpt.load_checkpoint(checkpoint)  # on the CPU; then moved
        with run_settings(config):
            return _run(model.to(target), store, config, batch_size, thr), notes


def _name(source: Any) -> str:
    return str(source) if isinstance(source, str | Path) else "in-memory clips"


def predict_clip_data(checkpoint: str | Path, data: Any, *, name: str | None = None, batch_size: int = 32,
                      threshold: float | None = None, device: str | None = None) -> tuple[list[ClipPrediction], list[str]]:
    """Predict every clip of pre-loaded data (e.g. a preprocessed image dataset for the CNN baselines).

    Args:
        checkpoint: Checkpoint folder.
        data: A ``ClipData`` (labels are not used: load unrated clips as safe to keep them all).
        name: Name of the data in messages (default: its recorded root).
        batch_size: Clips per forward pass.
        threshold: Alarm / risky threshold (default: the training config's).
        device: As :func:`predict`.

    Returns:
        ``(predictions in clip order, notes)``.

    Raises:
        FeatureSpecMismatchError: Data of another kind or format than the checkpoint's.
    """
    target = resolve_device(device)
    meta = ckpt.read_meta(checkpoint)
    config = validate_config(meta.training, "checkpoint.json: training")
    thr = config.training.threshold if threshold is None else threshold
    ckpt.check_compatible(meta, data.feature_spec, data.relations, store=name or str(data.store.get("root", "data")))
    if len(data) == 0:
        return [], list(data.notes) + ["no clips to predict"]
    model, _ = ckpt.load_checkpoint(checkpoint)
    model = model.to(target)
    with run_settings(config):
        batches = (data.collate(data.items[s:s + batch_size]) for s in range(0, len(data), batch_size))
        return _predict_batches(model, batches, thr), list(data.notes)


def _run(model, store, config, batch_size: int, thr: float) -> list[ClipPrediction]:
    from roadscene2vec.tensorize import SceneGraphDataset, collate_clips
    from roadscene2vec.train.data import dataset_task, frame_transform

    task = dataset_task(config)
    dataset = SceneGraphDataset(store, store.feature_spec, task, unrated="safe", frame_label_mode="clip",
                                transform=frame_transform(config)).preload()
    batches = (collate_clips([dataset[i] for i in range(start, min(start + batch_size, len(dataset)))])
               for start in range(0, len(dataset), batch_size))
    return _predict_batches(model, batches, thr)


@torch.no_grad()
def _predict_batches(model, batches, thr: float) -> list[ClipPrediction]:
    out: list[ClipPrediction] = []
    model.eval()
    for batch in batches:
        output = forward(model, batch)
        prob = output.logits.float().softmax(dim=-1)[:, 1].cpu().numpy().astype(np.float64)
        for c, clip_id in enumerate(batch.clip_ids):
            if not output.per_frame:
                out.append(ClipPrediction(clip_id, float(prob[c]), None, None, None, int(prob[c] >= thr)))
                continue
            mask = (batch.frame_clip == c).cpu().numpy()
            frames, p = batch.frame_index.cpu().numpy()[mask], prob[mask]
            alarms = np.flatnonzero(p >= thr)
            out.append(ClipPrediction(clip_id, float(p.max()), frames.tolist(), [round(float(v), 6) for v in p],
                                      int(frames[alarms[0]]) if alarms.size else None, int(alarms.size > 0)))
    return out
