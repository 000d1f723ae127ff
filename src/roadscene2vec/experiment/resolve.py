"""Resolve the parts of an experiment file into the package's own configs.

* datasets -> :class:`~roadscene2vec.generate.config.GenerateConfig` (fields passed through by
  name, so new generator fields work without changes here; unknown ones are the generator's
  :class:`ConfigError`);
* extraction variants -> :class:`~roadscene2vec.extract.ExtractionConfig` through
  ``load_extraction_config`` (so new presets work), then the dotted overrides;
* models x tasks -> :class:`~roadscene2vec.train.config.TrainConfig` through
  ``load_train_config`` with the experiment's, the model's and the task's overrides, in that order.

Every error names the experiment file and the field.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from roadscene2vec.errors import ConfigError
from roadscene2vec.experiment.config import FramesSpec
from roadscene2vec.experiment.loader import ExperimentFile
from roadscene2vec.types.task import Task

IMAGE_INPUT = "image-tensors"


def _wrap(file: ExperimentFile, field: str, exc: Exception) -> ConfigError:
    return ConfigError(f"{file.path}: field '{field}': {exc}")


def generate_config(file: ExperimentFile, name: str, out_dir: Path, *, workers: int = 1):
    """The ``GenerateConfig`` of generated dataset ``name``, writing to ``out_dir``.

    ``workers`` is used unless the spec sets it (the generated data does not depend on it).

    Raises:
        ConfigError: An unknown generator field or a bad value (names ``datasets.<name>.generate``).
    """
    from roadscene2vec.generate.config import GenerateConfig

    spec = dict(file.config.datasets[name].generate or {})
    spec.setdefault("workers", workers)
    try:
        return GenerateConfig.from_mapping({**spec, "out_dir": Path(out_dir)})
    except (ConfigError, TypeError, ValueError) as exc:
        raise _wrap(file, f"datasets.{name}.generate", exc) from None


def extraction_config(file: ExperimentFile, name: str):
    """The resolved ``ExtractionConfig`` of variant ``name`` (preset or file, then overrides).

    Raises:
        ConfigError: Unknown preset, unreadable file or an invalid value after the overrides.
    """
    from roadscene2vec.extract import load_extraction_config
    from roadscene2vec.extract.loader import validate_config
    from roadscene2vec.train.overrides import set_dotted

    spec = file.config.extraction[name]
    field = f"extraction.{name}"
    path = file.resolve_path(spec.config, f"{field}.config") if spec.config else None
    try:
        config = load_extraction_config(path, rules=spec.rules)  # type: ignore[arg-type]
    except ConfigError as exc:
        raise _wrap(file, field, exc) from None
    if not spec.overrides:
        return config
    data = config.to_json()
    try:
        for key, value in spec.overrides.items():
            data = set_dotted(data, key, value)
        return validate_config(data, source="overrides")
    except ConfigError as exc:
        raise _wrap(file, f"{field}.overrides", exc) from None


@functools.cache
def _input_kind(model_name: str) -> str:
    from roadscene2vec.models import get_model

    return getattr(get_model(model_name), "input_kind", "scene-graphs")


def reads_images(model_name: str) -> bool:
    """True for models that read frame tensors (``input_kind == "image-tensors"``)."""
    return _input_kind(model_name) == IMAGE_INPUT


def model_overrides(file: ExperimentFile, model: str, task: str, cell: Mapping[str, str] | None = None) -> list[str]:
    """The overrides of ``model`` on ``task``: experiment-wide, model, task, model-on-task, then
    the ``grid.overrides`` entries matching ``cell`` (``{"dataset", "extraction"}``; none without it)."""
    config = file.config
    task_spec = config.tasks[task]
    on_cell = [o for entry in config.grid.overrides
               if cell is not None and entry.selects(**cell, task=task, model=model) for o in entry.overrides]
    return [*config.overrides, *config.models[model].overrides, *task_spec.overrides,
            *task_spec.model_overrides.get(model, ()), *on_cell]


def train_config(file: ExperimentFile, model: str, task: str, cell: Mapping[str, str] | None = None):
    """The resolved ``TrainConfig`` of ``model`` on ``task`` (before the per-split seed).

    With ``cell`` (``{"dataset": ..., "extraction": ...}``), the ``grid.overrides`` matching it
    are applied too: the config of that cell's runs.

    Raises:
        ConfigError: Unreadable training config, a bad override, an unknown model, a task that
            differs from the task's ``kind``, or ``frames`` set on a graph model.
    """
    from roadscene2vec.train.config import load_train_config
    from roadscene2vec.train.runtime import model_kwargs

    spec = file.config.models[model]
    field = f"models.{model}"
    path = file.resolve_path(spec.train_config, f"{field}.train_config") if spec.train_config else None
    overrides = model_overrides(file, model, task, cell)
    seeded = [o for o in overrides if o.split("=", 1)[0].strip() == "seed"]
    if seeded:  # the run would silently train with the split's seed instead
        raise ConfigError(f"{file.path}: field '{field}' (on task {task}): override {seeded[0]!r}: the seed of "
                          "every run is set by the protocol (protocol.seed + the split's index); change "
                          "protocol.seed instead")
    try:
        loaded = load_train_config(path, overrides)
        images = reads_images(loaded.config.model.name)
        model_kwargs(loaded.config, num_node_features=1, num_relations=1)  # the model takes every set field
    except ConfigError as exc:
        on = f"on task {task}" + "".join(f", {k} {v}" for k, v in (cell or {}).items() if v is not None)
        raise _wrap(file, f"{field} ({on})", exc) from None
    config = loaded.config
    wanted = file.config.task_kind(task)
    if config.task != wanted:
        hint = f"task={Task.COLLISION_PREDICTION.value} model.temporal=lstm_seq data.frame_labels=horizon" \
            if wanted == Task.COLLISION_PREDICTION else f"task={wanted}"
        raise ConfigError(
            f"{file.path}: field 'tasks.{task}': expected training task {wanted!r} for model {model!r}, found "
            f"{config.task!r} (from {path or 'the defaults'} with overrides {overrides}); give the model a "
            f"{wanted} training config, or add tasks.{task}.overrides such as [{hint}]"
        )
    if spec.frames is not None and not images:
        raise ConfigError(f"{file.path}: field '{field}.frames': only for models that read images; "
                          f"{config.model.name!r} reads scene graphs")
    return config


def frames_spec(file: ExperimentFile, model: str) -> FramesSpec:
    """Frame settings of an image model (its ``frames``, else the defaults)."""
    return file.config.models[model].frames or FramesSpec()


def label_kind(config: Any) -> str:
    """What the stratified splits are stratified on for a training config.

    ``"collision"`` for per-frame tasks with horizon labels (a clip is positive when it
    collides), ``"risky"`` otherwise (the clip's risk label).
    """
    return "collision" if config.per_frame and config.data.frame_labels == "horizon" else "risky"


def validate_experiment(file: ExperimentFile) -> None:
    """Resolve every part once, so a bad field stops the run before any work.

    Raises:
        ConfigError: The first problem found (named by file and field).
    """
    config = file.config
    for name, spec in config.datasets.items():
        if spec.kind == "generate":
            generate_config(file, name, Path("<DIR>") / "datasets" / name)
        else:
            file.resolve_path(spec.path or spec.store or "", f"datasets.{name}.{spec.kind}")
    for name in config.extraction:
        extraction_config(file, name)
    for task in config.tasks:
        for model in config.task_models(task):
            train_config(file, model, task)
            for entry in config.grid.overrides:
                if entry.selects(task=task, model=model, dataset=entry.dataset, extraction=entry.extraction):
                    train_config(file, model, task, {"dataset": entry.dataset, "extraction": entry.extraction})
