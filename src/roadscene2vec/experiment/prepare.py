"""Make the data of an experiment once, in the main process: datasets, stores, frame tensors.

``DIR/datasets/<dataset>/`` (generated), ``DIR/detectors/<name>/`` (trained for image variants
with ``detector: trained:NAME``, see :mod:`.detectors`), ``DIR/stores/<dataset>/<variant>/``
(extracted) and ``DIR/frames/<dataset>/<frames key>/`` (preprocessed for the image models). Generation and
extraction resume by themselves (finished clips are kept); preprocessed frames are reused when
their manifest lists the same clips with the same settings, and redone otherwise.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from roadscene2vec.errors import ConfigError
from roadscene2vec.experiment import provenance
from roadscene2vec.experiment.config import FramesSpec
from roadscene2vec.experiment.loader import ExperimentFile
from roadscene2vec.experiment.resolve import extraction_config, generate_config

#: ``bar(description, total) -> advance(done, total, item)``, or ``None`` for no progress display.
BarFactory = Callable[[str, int | None], Callable[[int, int, str], None]]


def _no_bar(description: str, total: int | None) -> Callable[[int, int, str], None]:
    return lambda done, total, item: None


@dataclass(frozen=True)
class DatasetData:
    """A dataset ready to use: its folder of clips (``None`` for a store) or its store, and hash."""

    name: str
    folder: Path | None
    store: Path | None
    sha256: str
    notes: tuple[str, ...] = ()


@dataclass(frozen=True)
class StoreData:
    """A store of one dataset and variant, with its content hash and extraction hash."""

    path: Path
    sha256: str
    extraction_sha256: str
    notes: tuple[str, ...] = ()


@dataclass(frozen=True)
class FramesData:
    """Preprocessed frames of one dataset, with their fingerprint."""

    path: Path
    sha256: str


def prepare_dataset(file: ExperimentFile, name: str, out: Path, *, workers: int = 1,
                    bar: BarFactory | None = None) -> DatasetData:
    """Generate (or finish generating) dataset ``name``, or check the given folder or store.

    Raises:
        ConfigError: Bad generator settings, or a folder from an earlier run with other settings.
    """
    from roadscene2vec.generate.runner import generate_dataset

    spec = file.config.datasets[name]
    if spec.kind == "store":
        root = file.resolve_path(spec.store or "", f"datasets.{name}.store")
        return DatasetData(name, None, root, provenance.store_sha256(root))
    if spec.kind == "path":
        root = file.resolve_path(spec.path or "", f"datasets.{name}.path")
        return DatasetData(name, root, None, provenance.dataset_sha256(root))
    config = generate_config(file, name, out / "datasets" / name, workers=workers)
    advance = (bar or _no_bar)(f"generate {name}", config.clips)
    done = [0]

    def step(outcome) -> None:
        done[0] += 1
        advance(done[0], config.clips, outcome.clip_id)

    report = generate_dataset(config, progress=step)
    notes = tuple(f"clip {o.clip_id}: generation failed ({o.error})" for o in report.failed)
    return DatasetData(name, config.out_dir, None, provenance.dataset_sha256(config.out_dir), notes)


def _image_setup(file: ExperimentFile, variant: str, config: Any, workers: int, out: Path,
                 datasets: dict[str, DatasetData], bar: BarFactory | None) -> tuple[dict | None, dict]:  # fmt: skip
    """``(work_kwargs, source_info)`` of ``extract_dataset`` for the variant's source."""
    spec = file.config.extraction[variant]
    if spec.source == "ground_truth":
        return None, {"kind": "scenes"}
    from functools import partial

    from roadscene2vec.experiment.detectors import prepare_detector, trained_name
    from roadscene2vec.images.pipeline import ImageSource, read_image_clip

    field = f"extraction.{variant}"
    detector = str(spec.detector)
    prefix, sep, rest = detector.partition(":")
    trained = trained_name(detector)
    if trained is not None:  # trained here, once (or reused)
        source_data = file.config.detectors[trained].dataset
        if source_data is not None and source_data not in datasets:
            datasets[source_data] = prepare_dataset(file, source_data, out, workers=workers, bar=bar)
        data = None if source_data is None else datasets[source_data]
        detector = str(prepare_detector(file, trained, out, dataset_folder=None if data is None else data.folder,
                                        dataset_sha256=None if data is None else data.sha256, bar=bar))  # fmt: skip
    elif sep and prefix in ("precomputed", "yolo"):
        detector = f"{prefix}:{file.resolve_path(rest, field + '.detector')}"
    elif not sep and detector != "oracle":
        detector = str(file.resolve_path(detector, field + ".detector"))
    bev = None if spec.bev is None else str(file.resolve_path(spec.bev, field + ".bev"))
    try:
        source = ImageSource(detector, bev=bev, score_threshold=spec.score_threshold, lanes=spec.lanes or "auto",
                             ego_speed=spec.ego_speed or "auto", frames_limit=config.frames_limit, threads=1 if workers > 1 else None).resolved()
    except ConfigError as exc:
        raise ConfigError(f"{file.path}: field '{field}': {exc}") from None
    return {"read_clip": partial(read_image_clip, source=source)}, source.provenance()


def prepare_store(file: ExperimentFile, dataset: DatasetData, variant: str, out: Path, *, workers: int = 1,
                  scheduler: str | None = None, bar: BarFactory | None = None,
                  datasets: dict[str, DatasetData] | None = None) -> StoreData:  # fmt: skip
    """Extract (or finish extracting) ``dataset`` with extraction ``variant`` (an existing store as is).

    ``datasets``: the datasets prepared so far, by name; a dataset a trained detector of the
    variant needs is prepared (and added) only when it is not among them.

    With ``scheduler``, the clip folders must be readable at the same path on the Dask workers.
    """
    from roadscene2vec.ingest.pipeline import ExtractOptions, extract_dataset, list_clip_folders
    from roadscene2vec.store import read_manifest

    if dataset.store is not None:
        sha = read_manifest(dataset.store).extraction.sha256
        return StoreData(dataset.store, dataset.sha256, sha)
    assert dataset.folder is not None
    spec = file.config.extraction[variant]
    config = extraction_config(file, variant)
    work_kwargs, source_info = _image_setup(file, variant, config, workers, out, {} if datasets is None else datasets, bar)
    options = ExtractOptions(workers=workers, scheduler=scheduler, on_error="skip",
                             kinematic_features=spec.kinematic_features)
    folders = list_clip_folders(dataset.folder)
    target = out / "stores" / dataset.name / variant
    advance = (bar or _no_bar)(f"extract {dataset.name} ({variant})", len(folders))
    report = extract_dataset(dataset.folder, target, config, options, folders=folders,
                             progress=lambda done, total, clip: advance(done, total, clip),
                             work_kwargs=work_kwargs, source_info=source_info)
    advance(len(folders), len(folders), "")  # also when every clip was already stored
    notes = tuple(f"clip {s.clip_id}: not extracted ({s.reason})" for s in report.skipped)
    return StoreData(target, provenance.store_sha256(target), str(config.sha256), notes)


def _frames_current(path: Path, config: Any, clip_ids: list[str]) -> bool:

    from roadscene2vec.errors import RoadScene2VecError
    from roadscene2vec.images.preprocess import read_manifest

    try:
        manifest = read_manifest(path)
    except RoadScene2VecError:
        return False
    return manifest.get("config") == config.to_json() and list(manifest.get("clips", [])) == clip_ids


def prepare_frames(dataset: DatasetData, frames: FramesSpec, out: Path, *, model: str,
                   bar: BarFactory | None = None) -> FramesData:
    """Preprocessed frames of ``dataset`` for ``frames`` (made once, reused while current).

    Raises:
        ConfigError: The dataset has no camera images (the message names the model that needs them).
    """
    from roadscene2vec.images.preprocess import PreprocessConfig, preprocess_dataset
    from roadscene2vec.ingest.pipeline import list_clip_folders

    if dataset.folder is None:
        raise ConfigError(f"dataset {dataset.name!r} is a store; model {model!r} needs its camera images")
    folders = list_clip_folders(dataset.folder)
    if not folders or not any((f / "raw_images").is_dir() for f in folders[:1]):
        raise ConfigError(f"dataset {dataset.name!r} has no camera images (raw_images/), but model {model!r} reads "
                          "images; generate it with images: true or leave the model out of its cells")
    width, height = frames.width_height
    config = PreprocessConfig(width_px=width, height_px=height, color=frames.color, every=frames.every,
                              frames_limit=frames.frames_limit, crop=frames.crop)
    target = out / "frames" / dataset.name / frames.key
    if not _frames_current(target, config, [f.name for f in folders]):
        advance = (bar or _no_bar)(f"preprocess {dataset.name} ({frames.size})", len(folders))
        preprocess_dataset(folders, target, config, progress=advance, source=str(dataset.folder))
    return FramesData(target, provenance.frames_sha256(target))
