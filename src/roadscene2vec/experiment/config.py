"""The experiment file of ``rs2v experiment``: a frozen, validated pydantic schema.

Layout (see ``configs/experiments/tiny.yaml``)::

    name: paper-risk
    datasets:   {NAME: {generate: {...GenerateConfig fields}} | {path: DATASET} | {store: STORE}}
    extraction: {VARIANT: {rules: default, config: FILE, overrides: {dotted.key: value},
                           kinematic_features: true, source: ground_truth | images,
                           detector: oracle | trained:NAME | FOLDER}}
    detectors:  {NAME: {simulate: 40, examples: 100, steps: 1500, seed: 0, ...}}  # trained by the runner
    models:     {NAME: {train_config: FILE, overrides: [dotted=value, ...], frames: {size: 64x64}}}
    tasks:      {risk: {kind: sequence_classification, models: [...], overrides: [...],
                        model_overrides: {MODEL: [...]}}}
    grid:       {cells: [{task, dataset, extraction, model}, ...], exclude: [{model: resnet50}, ...],
                 overrides: [{dataset: syn-271, model: mrgcn, overrides: [training.restarts=3]}, ...]}
    protocol:   {kind: paper, splits: 5, test_fraction: 0.3, val_fraction: 0.15, seed: 0}
                | {kind: kfold, folds: 5, val_fraction: 0.15, seed: 0}
    transfer:   [{train: DATASET/VARIANT, test: DATASET/VARIANT, tasks: [...], models: [...]}]
    overrides:  [dotted=value, ...]   # applied to every run's training config

Only the shape is checked here (read by :mod:`roadscene2vec.experiment.loader`);
:mod:`roadscene2vec.experiment.resolve` checks what needs the other parts of the package
(generator fields, extraction presets, training configs, models).
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, StringConstraints, field_validator, model_validator

from roadscene2vec.detect.recipe import DEFAULT_ARCH
from roadscene2vec.train.config import TaskName
from roadscene2vec.types.task import TASK_ALIASES, TASK_NAMES

#: Names of datasets, variants, models and tasks: used as folder names.
Name = Annotated[str, StringConstraints(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$", max_length=64)]
#: Variant name of cells whose data is not extracted by a variant: image frames, existing stores.
IMAGE_VARIANT = "frames"
STORE_VARIANT = "store"


class _Section(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class DatasetSpec(_Section):
    """One dataset: generated from a spec, or an existing dataset folder, or an existing store.

    Attributes:
        generate: ``GenerateConfig`` fields by name (``simulator``, ``scenarios``, ``clips``,
            ``seed``, ``duration_s`` [s], ``fps_hz`` [Hz], ``images``, ``risky_share``, ...; any
            field the generator has); the runner sets ``out_dir``.
        path: Existing dataset folder (clip folders in the original layout).
        store: Existing scene-graph store (graph models only; its extraction is fixed).
    """

    generate: dict[str, Any] | None = None
    path: str | None = None
    store: str | None = None

    @model_validator(mode="after")
    def _one_source(self) -> DatasetSpec:
        given = [k for k in ("generate", "path", "store") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(f"expected exactly one of generate, path, store; found {given or 'none'}")
        if self.generate is not None and "out_dir" in self.generate:
            raise ValueError("generate.out_dir is set by the runner (DIR/datasets/<name>); remove it")
        return self

    @property
    def kind(self) -> str:
        """``"generate"``, ``"path"`` or ``"store"``."""
        return next(k for k in ("generate", "path", "store") if getattr(self, k) is not None)


class ExtractionSpec(_Section):
    """One extraction variant (how a dataset becomes a store).

    Attributes:
        rules: Preset name (``default``, ``compat`` or any preset of ``extract/presets/``); default
            ``default``, or the ``rules`` of ``config`` when a file is given.
        config: Extraction YAML (keys left out come from ``rules``).
        overrides: ``{dotted.key: value}`` applied to the resolved config (mappings only).
        kinematic_features: Ego-relative kinematic node features on top of the one-hot kinds.
        source: ``ground_truth`` (the clips' scene files) or ``images`` (camera images through
            ``detector``).
        detector: With ``source: images``: ``oracle``, ``trained:NAME`` (an entry of ``detectors``,
            trained by the runner), ``precomputed:FILE``, a detector folder, ...
        bev: With ``source: images``: a BEV file (default: each clip's camera model).
        score_threshold: With ``source: images``: minimum detection confidence.
        lanes: With ``source: images``: ``auto``, ``offsets`` or ``markings``.
        ego_speed: With ``source: images``: the ego's own speed from the clip's record
            (``auto``: when there is one, ``recorded``: required) or ``none`` (relative
            velocities only: TTC, no headway).
    """

    rules: str | None = None
    config: str | None = None
    overrides: dict[str, Any] = Field(default_factory=dict)
    kinematic_features: bool = False
    source: Literal["ground_truth", "images"] = "ground_truth"
    detector: str | None = None
    bev: str | None = None
    score_threshold: float | None = Field(None, ge=0.0, le=1.0)
    lanes: Literal["auto", "offsets", "markings"] | None = None
    ego_speed: Literal["auto", "recorded", "none"] | None = None

    @model_validator(mode="after")
    def _image_options(self) -> ExtractionSpec:
        image_only = [k for k in ("detector", "bev", "score_threshold", "lanes", "ego_speed") if getattr(self, k) is not None]
        if self.source == "ground_truth" and image_only:
            raise ValueError(f"{image_only} only apply with source: images (this variant reads ground truth)")
        if self.source == "images" and self.detector is None:
            raise ValueError("source: images needs a detector (oracle for generated clips, or a detector folder)")
        return self


class DetectorSpec(_Section):
    """A detector the runner trains (``rs2v train-detector`` with the same settings), named by
    ``detector: trained:NAME`` in image extraction variants. Besides ``dataset``, the fields are
    those of :class:`roadscene2vec.detect.recipe.DetectorRecipe`, checked here so that a bad
    value stops the experiment before any work.

    Attributes:
        dataset: Train on the images of this experiment dataset (its clips need camera images).
        simulate: Also simulate and render this many SUMO clips in memory.
        scenario: Scenario of ``simulate``.
        examples: Also render this many hand-built example scenes.
        every: Use every ``every``-th frame of each clip.
        val_fraction: Clips (and scenes) held out to choose the score threshold.
        steps: Optimiser steps.
        batch_size: Images per step.
        learning_rate: Peak AdamW learning rate.
        arch: Torchvision architecture.
        seed: Seed of the simulated clips, initialisation, sampling and augmentation.
        score_threshold: Detection threshold of the held-out scores (``null``: the best F1).
    """

    dataset: Name | None = None
    simulate: int = Field(0, ge=0)
    scenario: str = "highway-lanechange"
    examples: int = Field(0, ge=0)
    every: int = Field(4, ge=1)
    val_fraction: float = Field(0.1, ge=0.0, le=0.5)
    steps: int = Field(2000, ge=1)
    batch_size: int = Field(4, ge=1)
    learning_rate: float = Field(1e-3, gt=0.0)
    arch: str = DEFAULT_ARCH
    seed: int = Field(0, ge=0)
    score_threshold: float | None = Field(None, ge=0.0, le=1.0)

    @model_validator(mode="after")
    def _some_data(self) -> DetectorSpec:
        if self.dataset is None and not self.simulate and not self.examples:
            raise ValueError("no training data: give dataset, simulate or examples")
        return self


#: Prefix of an extraction variant's ``detector`` that names a ``detectors`` entry.
TRAINED_PREFIX = "trained:"


class FramesSpec(_Section):
    """Frame tensors of the image baselines (``rs2v preprocess``), cached per dataset and settings.

    Attributes:
        size: ``WIDTHxHEIGHT`` [px].
        color: ``rgb``, ``bgr`` or ``gray``.
        every: Keep every ``every``-th frame first.
        frames_limit: Then at most this many frames per clip, evenly spaced (``null``: all).
        crop: ``[left, top, right, bottom]`` fractions of each image kept before resizing
            (``null``: the whole image; see ``images.preprocess.PreprocessConfig.crop``).
    """

    size: Annotated[str, StringConstraints(pattern=r"^\d+x\d+$")] = "64x64"
    color: Literal["rgb", "bgr", "gray"] = "rgb"
    every: int = Field(1, ge=1)
    frames_limit: int | None = Field(8, ge=1)
    crop: tuple[float, float, float, float] | None = None

    @field_validator("crop")
    @classmethod
    def _crop(cls, value: tuple[float, float, float, float] | None) -> tuple[float, float, float, float] | None:
        if value is not None and not (0.0 <= value[0] < value[2] <= 1.0 and 0.0 <= value[1] < value[3] <= 1.0):
            raise ValueError(f"expected 0 <= left < right <= 1 and 0 <= top < bottom <= 1, found {list(value)}")
        return value

    @property
    def width_height(self) -> tuple[int, int]:
        """``(width, height)`` [px]."""
        width, height = self.size.split("x")
        return int(width), int(height)

    @property
    def key(self) -> str:
        """Folder name of the cached frames (one per setting)."""
        crop = "" if self.crop is None else "-crop" + "_".join(f"{v:g}" for v in self.crop)
        return f"{self.size}-{self.color}-every{self.every}-limit{self.frames_limit or 'all'}{crop}"


class ModelSpec(_Section):
    """One model: a training config plus overrides (the model kind comes from ``model.name``).

    Attributes:
        train_config: Training YAML, relative to the experiment file (or the working folder).
        overrides: ``dotted.key=value`` strings applied on top.
        frames: Frame settings, for models that read images (default 64x64, 8 frames).
    """

    train_config: str | None = None
    overrides: tuple[str, ...] = ()
    frames: FramesSpec | None = None


class TaskSpec(_Section):
    """One task of the grid.

    Attributes:
        kind: Training task (a :class:`~roadscene2vec.types.task.Task` value or short name,
            stored as the long name); a task named ``risk`` or ``collision`` (the short names of
            :data:`~roadscene2vec.types.task.TASK_ALIASES`) defaults to the task of that name.
        models: Models run on this task (default: every model).
        overrides: ``dotted=value`` for every model of the task (e.g. ``data.horizon_s=2``).
        model_overrides: Model name -> extra overrides on this task.
    """

    kind: TaskName | None = None
    models: tuple[Name, ...] | None = None
    overrides: tuple[str, ...] = ()
    model_overrides: dict[Name, tuple[str, ...]] = Field(default_factory=dict)


class CellSelector(_Section):
    """A (partial) cell: unset fields match anything (in ``exclude``)."""

    task: Name | None = None
    dataset: Name | None = None
    extraction: Name | None = None
    model: Name | None = None

    def selects(self, **cell: str | None) -> bool:
        """True when every field set here equals ``cell``'s (``task``, ``dataset``, ``extraction``, ``model``)."""
        return all(getattr(self, k) in (None, cell.get(k)) for k in ("task", "dataset", "extraction", "model"))


class CellOverrides(CellSelector):
    """Training overrides for the cells a selector matches (unset selector fields match anything).

    ``{dataset: syn-271, model: mrgcn, overrides: [training.restarts=3]}``: applied after the
    experiment's, model's and task's overrides, in the order listed.
    """

    overrides: tuple[str, ...]


class GridSpec(_Section):
    """Which (dataset, extraction, model, task) combinations run.

    Attributes:
        cells: Explicit cells (instead of the full product); ``extraction`` may be left out for
            image models.
        exclude: Cells matching any of these are dropped.
        overrides: Training overrides for the cells each selector matches.
    """

    cells: tuple[CellSelector, ...] | None = None
    exclude: tuple[CellSelector, ...] = ()
    overrides: tuple[CellOverrides, ...] = ()


class PaperProtocol(_Section):
    """The paper's protocol: ``splits`` stratified train/test splits, validation from the train part.

    Split ``i`` uses seed ``seed + i``; the test part is ``test_fraction`` of all clips, the
    validation part ``val_fraction`` of the training part (model selection only).
    """

    kind: Literal["paper"] = "paper"
    splits: int = Field(5, ge=1, le=100)
    test_fraction: float = Field(0.3, gt=0.0, lt=1.0)
    val_fraction: float = Field(0.15, gt=0.0, lt=1.0)
    seed: int = Field(0, ge=0, lt=2**31)


class KFoldProtocol(_Section):
    """Stratified k-fold: fold ``i`` is the test part; validation comes from the other folds."""

    kind: Literal["kfold"] = "kfold"
    folds: int = Field(5, ge=2, le=100)
    val_fraction: float = Field(0.15, gt=0.0, lt=1.0)
    seed: int = Field(0, ge=0, lt=2**31)

    @property
    def splits(self) -> int:
        """Number of runs per cell (one per fold)."""
        return self.folds


class TransferSpec(_Section):
    """Train on ``train``'s split-i training part, score on all of ``test`` (and ``train``'s test part).

    ``train`` and ``test`` are ``DATASET/VARIANT`` (the variant is ignored by image models).
    """

    train: Annotated[str, StringConstraints(pattern=r"^[^/]+/[^/]+$")]
    test: Annotated[str, StringConstraints(pattern=r"^[^/]+/[^/]+$")]
    tasks: tuple[Name, ...] | None = None
    models: tuple[Name, ...] | None = None


class ExperimentConfig(_Section):
    """Root of an experiment file (see the module docstring)."""

    name: Name | None = None
    description: str = ""
    datasets: dict[Name, DatasetSpec] = Field(min_length=1)
    extraction: dict[Name, ExtractionSpec] = Field(default_factory=lambda: {"default": ExtractionSpec()})
    models: dict[Name, ModelSpec] = Field(min_length=1)
    tasks: dict[Name, TaskSpec] = Field(default_factory=lambda: {"risk": TaskSpec()})
    grid: GridSpec = GridSpec()
    protocol: Annotated[PaperProtocol | KFoldProtocol, Field(discriminator="kind")] = PaperProtocol()
    transfer: tuple[TransferSpec, ...] = ()
    detectors: dict[Name, DetectorSpec] = Field(default_factory=dict)
    overrides: tuple[str, ...] = ()
    run_reports: bool = False

    @model_validator(mode="after")
    def _references(self) -> ExperimentConfig:
        for name, task in self.tasks.items():
            if task.kind is None and name not in TASK_ALIASES:
                raise ValueError(f"tasks.{name}.kind: expected one of {list(TASK_NAMES)} "
                                 f"(only tasks named {sorted(TASK_ALIASES)} have a default), found none")
            _known(f"tasks.{name}.models", task.models or (), self.models)
            _known(f"tasks.{name}.model_overrides", tuple(task.model_overrides), self.models)
        for where, selectors in (("grid.cells", self.grid.cells or ()), ("grid.exclude", self.grid.exclude),
                                 ("grid.overrides", self.grid.overrides)):
            for i, cell in enumerate(selectors):
                for field, known in (("task", self.tasks), ("dataset", self.datasets),
                                     ("extraction", self.extraction), ("model", self.models)):
                    value = getattr(cell, field)
                    if value is not None:
                        _known(f"{where}[{i}].{field}", (value,), known)
        for name, variant in self.extraction.items():
            detector = variant.detector or ""
            if detector.startswith(TRAINED_PREFIX):
                _known(f"extraction.{name}.detector", (detector[len(TRAINED_PREFIX):],), self.detectors)
        for name, detector in self.detectors.items():
            if detector.dataset is not None:
                _known(f"detectors.{name}.dataset", (detector.dataset,), self.datasets)
                if self.datasets[detector.dataset].kind == "store":
                    raise ValueError(f"detectors.{name}.dataset: {detector.dataset!r} is a store; "
                                     "a detector trains on clip folders with camera images")
        for i, pair in enumerate(self.transfer):
            for side in ("train", "test"):
                dataset, variant = getattr(pair, side).split("/")
                _known(f"transfer[{i}].{side} (dataset)", (dataset,), self.datasets)
                if self.datasets[dataset].kind != "store" and variant != IMAGE_VARIANT:
                    _known(f"transfer[{i}].{side} (extraction variant)", (variant,), self.extraction)
            _known(f"transfer[{i}].tasks", pair.tasks or (), self.tasks)
            _known(f"transfer[{i}].models", pair.models or (), self.models)
        return self

    def task_kind(self, task: str) -> str:
        """The training task of task ``task``."""
        return self.tasks[task].kind or TASK_ALIASES[task].value

    def task_models(self, task: str) -> tuple[str, ...]:
        """Models of task ``task``, in the order of ``models``."""
        chosen = self.tasks[task].models
        return tuple(chosen) if chosen is not None else tuple(self.models)


def _known(field: str, values: tuple[str, ...], known: dict[str, Any]) -> None:
    unknown = [v for v in values if v not in known]
    if unknown:
        raise ValueError(f"{field}: expected names among {sorted(known)}, found {unknown}")
