"""Training configuration: frozen pydantic sections, loaded from YAML with dotted overrides.

Our own layout (see ``configs/train-risk.yaml``)::

    task: sequence_classification      # | collision_prediction | graph_classification (Task)
    seed: 0
    model:    {name: mrgcn, hidden_dims: [64, 64], temporal: lstm_attn, ...}
    data:     {val_fraction: 0.15, test_fraction: 0.15, batch_size: 32, class_weights: balanced, ...}
    training: {epochs: 30, learning_rate: 1e-3, monitor: val_loss, patience: 10, n_folds: 1, ...}
    logging:  {csv: true, tensorboard: true, wandb: {mode: disabled}}

The original's ``graph_learning_config.yaml`` (sections ``model_configuration``,
``training_configuration``, ``location_data``, ``wandb_configuration``) is accepted too and mapped
by :mod:`roadscene2vec.train.original_config`.
"""

from __future__ import annotations

import secrets
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, PositiveInt, model_validator
from pydantic import ValidationError as PydanticValidationError

from roadscene2vec.errors import ConfigError
from roadscene2vec.train.overrides import apply_overrides, parse_overrides
from roadscene2vec.types.task import AfterCollision, Task, task_value
from roadscene2vec.util.atomic import write_text
from roadscene2vec.util.safe_load import load_yaml

#: Lightning precisions the trainer accepts. Mixed precision only: the "-true" kinds (64-true,
#: bf16-true) make Lightning convert every batch field by field, which the frozen ClipBatch
#: refuses. 16-mixed needs a CUDA GPU.
Precision = Literal["32-true", "16-mixed", "bf16-mixed"]
#: A class weight: finite and within twelve orders of magnitude (1e-300 vs 1e300 makes NaN losses).
ClassWeight = Annotated[float, Field(ge=1e-6, le=1e6, allow_inf_nan=False)]
#: A layer width: positive and buildable on a workstation.
LayerSize = Annotated[int, Field(gt=0, le=65536)]

#: A task by the values of :class:`Task`; a short name (:data:`TASK_ALIASES`) is stored as its
#: long name, and the field holds the plain string (see :func:`task_value`).
TaskName = Annotated[str, BeforeValidator(task_value)]
#: Temporal heads that give one output per clip, and those that give one per frame.
SEQUENCE_HEADS = ("mean", "lstm_last", "lstm_sum", "lstm_max", "lstm_attn")
FRAME_HEADS = ("lstm_seq", "none")
DEFAULT_HEAD: dict[Task, str] = {
    Task.SEQUENCE_CLASSIFICATION: "lstm_attn",
    Task.COLLISION_PREDICTION: "lstm_seq",
    Task.GRAPH_CLASSIFICATION: "none",
}
ALLOWED_HEADS: dict[Task, tuple[str, ...]] = {
    Task.SEQUENCE_CLASSIFICATION: SEQUENCE_HEADS,
    Task.COLLISION_PREDICTION: FRAME_HEADS,
    Task.GRAPH_CLASSIFICATION: ("none",),
}


class _Section(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class ModelSection(_Section):
    """Model name and constructor arguments (input sizes come from the store's feature spec).

    Fields that the chosen model's constructor does not take are left out when they are at their
    default and rejected when set explicitly. ``options`` passes extra keyword arguments through.
    """

    name: str = "mrgcn"
    hidden_dims: tuple[LayerSize, ...] = Field((64, 64), min_length=1, max_length=64)
    conv: str = "rgcn"
    num_bases: PositiveInt | None = None
    activation: str = "relu"
    dropout: float = Field(0.1, ge=0.0, lt=1.0)
    pooling: Literal["sagpool", "topk", "none"] = "sagpool"
    pooling_ratio: float = Field(0.5, gt=0.0, le=1.0)
    readout: Literal["add", "mean", "max"] = "add"
    temporal: Literal["mean", "lstm_last", "lstm_sum", "lstm_max", "lstm_attn", "lstm_seq", "none"] | None = None
    lstm_input_dim: LayerSize = 50
    lstm_hidden_dim: LayerSize = 20
    concat_layers: bool = True
    options: dict[str, Any] = Field(default_factory=dict)

    def constructor_kwargs(self) -> dict[str, Any]:
        """The keyword arguments for ``build_model(name, ...)`` except the data-given sizes."""
        kwargs = self.model_dump(exclude={"name", "options"})
        kwargs["hidden_dims"] = list(self.hidden_dims)
        kwargs.update(self.options)
        return kwargs


class DataSection(_Section):
    """Which clips train, validate and test the model, and how they are labelled and batched."""

    store: str | None = None
    transfer_store: str | None = None
    val_fraction: float = Field(0.15, gt=0.0, lt=1.0)
    test_fraction: float = Field(0.15, ge=0.0, lt=1.0)
    downsample: bool = False
    class_weights: Literal["balanced", "none"] | tuple[ClassWeight, ClassWeight] = "balanced"
    frame_labels: Literal["clip", "horizon"] = "clip"
    horizon_s: float = Field(2.0, gt=0.0, allow_inf_nan=False)
    # Frames after the collision frame: "drop" (default for collision prediction: predicting a
    # crash that already happened is trivial) or "keep" (default for risk: raters saw the crash).
    after_collision: AfterCollision | None = None
    # Keep every k-th frame of each clip (from its first), for training and for every later use
    # of the model (evaluate, predict, explain read it from the checkpoint). Generated clips are
    # 10 Hz; risk and collision cues change over seconds, so 2.5-5 Hz keeps them at 2-4x less work.
    frame_stride: PositiveInt = 1
    batch_size: PositiveInt = 32

    @model_validator(mode="after")
    def _fractions(self) -> DataSection:
        if self.val_fraction + self.test_fraction >= 0.9:
            raise ValueError(
                f"val_fraction + test_fraction must leave at least 10% for training, found "
                f"{self.val_fraction} + {self.test_fraction}"
            )
        return self


class TrainingSection(_Section):
    """Optimisation, model selection and early stopping."""

    epochs: PositiveInt = 30
    learning_rate: float = Field(1e-3, gt=0.0, le=10.0, allow_inf_nan=False)
    weight_decay: float = Field(5e-4, ge=0.0, le=1e3, allow_inf_nan=False)
    n_folds: PositiveInt = 1
    monitor: Literal["val_loss", "val_auc"] = "val_loss"
    patience: PositiveInt | None = 10
    # Independent initialisations (seeds seed, seed + RESTART_SEED_STEP, ...) trained on the same
    # split; the one with the best monitored validation score is kept (fit.py). Small training
    # sets have initialisations that never leave the loss plateau (README: syn-271's split 4).
    restarts: PositiveInt = 1
    min_delta: float = Field(0.0, ge=0.0, allow_inf_nan=False)
    eval_every: PositiveInt = 1
    grad_clip_norm: float | None = Field(None, gt=0.0, allow_inf_nan=False)
    threshold: float = Field(0.5, gt=0.0, lt=1.0)
    lead_time_rule: Literal["sustained", "first"] = "sustained"
    num_threads: PositiveInt = 1  # intra-op threads; more are slower on shared cores (see runtime.py)
    deterministic: bool = True
    # Where and how it trains (train/devices.py resolves them; the checkpoint never depends on them).
    accelerator: Literal["auto", "cpu", "gpu", "mps"] = "auto"  # auto: a GPU when there is one, else CPU
    devices: PositiveInt = 1  # devices per node; more than 1 needs strategy ddp
    strategy: Literal["auto", "ddp"] = "auto"  # auto: one process; ddp: one process per device
    num_nodes: PositiveInt = 1  # > 1: multi-node DDP started by torchrun/srun (docs/cluster.md)
    precision: Precision = "32-true"  # see Precision

    @model_validator(mode="after")
    def _placement(self) -> TrainingSection:
        processes = self.devices * self.num_nodes
        if self.strategy == "ddp" and processes < 2:
            raise ValueError(
                f"strategy 'ddp' needs devices * num_nodes >= 2, found devices={self.devices}, "
                f"num_nodes={self.num_nodes}; use strategy 'auto' for one process"
            )
        if self.strategy != "ddp" and processes > 1:
            raise ValueError(
                f"devices={self.devices}, num_nodes={self.num_nodes} need strategy 'ddp' (one process per device), "
                f"found strategy {self.strategy!r}"
            )
        if self.strategy == "ddp" and self.restarts > 1:
            raise ValueError(f"restarts={self.restarts} is not supported with strategy 'ddp' (one process group per fit); "
                             "use strategy 'auto' or restarts 1")
        if self.strategy == "ddp" and self.accelerator == "mps":
            raise ValueError("strategy 'ddp' does not run on accelerator 'mps' (one Apple GPU); use 'cpu' or 'gpu'")
        return self


class WandbSection(_Section):
    """Weights & Biases: off unless ``mode`` is ``offline`` (no login needed) or ``online``."""

    mode: Literal["disabled", "offline", "online"] = "disabled"
    project: str | None = "roadscene2vec"
    entity: str | None = None
    name: str | None = None
    tags: tuple[str, ...] = ()


class LoggingSection(_Section):
    """Metric loggers: CSV and TensorBoard by default, W&B when configured."""

    csv: bool = True
    tensorboard: bool = True
    progress_bar: bool = False
    wandb: WandbSection = WandbSection()


class TrainConfig(_Section):
    """Root training configuration (resolved: ``seed`` is always an integer)."""

    task: TaskName = Task.SEQUENCE_CLASSIFICATION.value
    seed: int = Field(0, ge=0, lt=2**31)  # below 2**31: splits and folds derive seed + 1 + k
    output_dir: str | None = None
    model: ModelSection = ModelSection()
    data: DataSection = DataSection()
    training: TrainingSection = TrainingSection()
    logging: LoggingSection = LoggingSection()

    @model_validator(mode="after")
    def _head_matches_task(self) -> TrainConfig:
        head = self.model.temporal
        allowed = ALLOWED_HEADS[self.task_kind]
        if head is not None and head not in allowed:
            raise ValueError(
                f"model.temporal {head!r} does not fit task {self.task!r}; expected one of {list(allowed)}"
            )
        return self

    @property
    def task_kind(self) -> Task:
        """:attr:`task` as the enum member."""
        return Task(self.task)

    @property
    def temporal_head(self) -> str:
        """The temporal head in use (the task's default when ``model.temporal`` is unset)."""
        return self.model.temporal or DEFAULT_HEAD[self.task_kind]

    @property
    def after_collision(self) -> AfterCollision:
        """``data.after_collision``, or the task's default (drop for collision prediction)."""
        if self.data.after_collision is not None:
            return self.data.after_collision
        return "drop" if self.task_kind is Task.COLLISION_PREDICTION else "keep"

    @property
    def per_frame(self) -> bool:
        """True for tasks scored per frame (collision prediction, graph classification)."""
        return self.task_kind.per_frame

    def to_dict(self) -> dict[str, Any]:
        """JSON-compatible nested dict."""
        return self.model_dump(mode="json")


@dataclass(frozen=True)
class LoadedConfig:
    """A validated config plus what the loader had to say about it.

    Attributes:
        config: The resolved configuration.
        warnings: Human-readable notes (ignored original keys, a drawn seed, ...).
        source_format: ``"roadscene2vec"``, ``"original"`` or ``"defaults"``.
        path: The file read, if any.
    """

    config: TrainConfig
    warnings: tuple[str, ...] = field(default_factory=tuple)
    source_format: str = "defaults"
    path: Path | None = None


def _allowed_keys(loc: tuple[Any, ...]) -> list[str]:
    model: Any = TrainConfig
    for part in loc:
        info = getattr(model, "model_fields", {}).get(part)
        annotation = getattr(info, "annotation", None)
        if not (isinstance(annotation, type) and issubclass(annotation, BaseModel)):
            return []
        model = annotation
    return sorted(getattr(model, "model_fields", {}))


def format_validation_error(exc: PydanticValidationError, source: str) -> ConfigError:
    """Turn a pydantic error into a :class:`ConfigError` naming file, field, expected and found."""
    lines = []
    for err in exc.errors():
        loc = tuple(p for p in err["loc"] if not isinstance(p, int) or err["type"] != "extra_forbidden")
        name = ".".join(str(p) for p in loc) or "<root>"
        if err["type"] == "extra_forbidden":
            allowed = _allowed_keys(loc[:-1])
            lines.append(f"{name}: unknown key; expected one of {allowed}")
        else:
            found = err.get("input")
            msg = err["msg"].removeprefix("Value error, ")
            lines.append(f"{name}: {msg}; found {found!r}")
    return ConfigError(f"{source}: invalid training config:\n  " + "\n  ".join(lines))


def validate_config(tree: dict[str, Any], source: str = "<config>") -> TrainConfig:
    """Validate a nested dict into a :class:`TrainConfig` (seed must already be resolved)."""
    try:
        return TrainConfig.model_validate(tree)
    except PydanticValidationError as exc:
        raise format_validation_error(exc, source) from None


def read_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping with the safe loader.

    Raises:
        ConfigError: The file is missing, not YAML, or not a mapping at the top.
    """
    path = Path(path)
    tree = load_yaml(path)  # size/depth limits, duplicate keys refused (util.safe_load)
    if tree is None:
        return {}
    if not isinstance(tree, dict):
        raise ConfigError(f"{path}: expected a mapping of sections at the top, found {type(tree).__name__}")
    return tree


def load_train_config(path: str | Path | None = None, overrides: list[str] | tuple[str, ...] = ()) -> LoadedConfig:
    """Load our YAML or the original's learning config, apply dotted overrides, validate.

    Overrides whose first part is an original section (``training_configuration.epochs=5``) apply
    to the original tree before mapping; all others apply to our layout.

    Args:
        path: YAML file; ``None`` starts from the defaults.
        overrides: ``"dotted.key=value"`` strings.

    Returns:
        The validated config with loader warnings.

    Raises:
        ConfigError: Unreadable file, unknown keys, values out of range or inconsistent.
    """
    from roadscene2vec.train import original_config

    source = str(path) if path is not None else "<defaults>"
    tree = read_yaml(path) if path is not None else {}
    pairs = parse_overrides(overrides)
    notes: list[str] = []
    fmt = "defaults" if path is None else "roadscene2vec"
    if original_config.is_original(tree):
        fmt = "original"
        raw = [(k, v) for k, v in pairs if k.split(".")[0] in original_config.SECTIONS]
        pairs = [(k, v) for k, v in pairs if k.split(".")[0] not in original_config.SECTIONS]
        tree, notes = original_config.map_original(apply_overrides(tree, raw), source)
    tree = apply_overrides(tree, pairs)
    if "seed" in tree and tree["seed"] is None:
        tree["seed"] = secrets.randbelow(2**31)
        notes.append(f"seed: null in the config; drew seed {tree['seed']} (recorded in the saved config)")
    config = validate_config(tree, source + (" (with overrides)" if overrides else ""))
    return LoadedConfig(config, tuple(notes), fmt, None if path is None else Path(path))


def config_to_yaml(config: TrainConfig) -> str:
    """The resolved config as YAML text (what is saved beside checkpoints and reports)."""
    return yaml.safe_dump(config.to_dict(), sort_keys=False)


def save_config(config: TrainConfig, path: str | Path) -> Path:
    """Write the resolved config atomically as YAML; return the path."""
    write_text(path, config_to_yaml(config))
    return Path(path)
