"""Checkpoints: a folder with safetensors weights and JSON metadata; loading never unpickles.

Layout of a checkpoint folder::

    model.safetensors      model weights (safetensors: tensors only, no code)
    checkpoint.json        schema version, model name + constructor kwargs, task, feature spec,
                           extraction hash + vocabularies, training config, metrics, split, versions
    config.yaml            the resolved training config (for people; the JSON holds the same)
    optimizer.safetensors  optional: optimizer tensors (``last/`` checkpoints, for resuming)
    state.json             optional: optimizer hyper-parameters and the training-loop state

A checkpoint refuses data whose feature spec or relation vocabulary differs from the one it was
trained on, and data of another kind (scene graphs vs preprocessed image tensors) outright
(:func:`check_compatible`).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import torch
from safetensors.torch import load_file, save_file
from torch import nn

from roadscene2vec import __version__
from roadscene2vec.errors import RoadScene2VecError, SchemaVersionError, ValidationError
from roadscene2vec.models.weights import load_weights, save_weights
from roadscene2vec.pretrained import resolve as resolve_pretrained
from roadscene2vec.train import checkpoint_checks as checks
from roadscene2vec.util import safe_load
from roadscene2vec.util.atomic import atomic_dir, write_json, write_text

SCHEMA_VERSION = 1
FORMAT_NAME = "roadscene2vec-checkpoint"
WEIGHTS_FILE = "model.safetensors"
META_FILE = "checkpoint.json"
OPTIMIZER_FILE = "optimizer.safetensors"
STATE_FILE = "state.json"


class CheckpointError(RoadScene2VecError, ValueError):
    """A checkpoint folder is missing, corrupt or does not fit what it is used with."""


class FeatureSpecMismatchError(CheckpointError):
    """A store's feature spec or relation vocabulary differs from the checkpoint's."""


@dataclass(frozen=True)
class CheckpointMeta:
    """What ``checkpoint.json`` holds.

    Attributes:
        model_name: Registered model name (``"mrgcn"``).
        model_kwargs: Full constructor kwargs, including data-given sizes.
        task: Training task.
        feature_spec: ``FeatureSpec.to_json()`` of the training store.
        relations: Relation vocabulary (edge type ``i`` is ``relations[i]``).
        extraction: ``{"sha256", "rules", "node_kinds", "relations", "config"}`` of the store.
        training: Resolved training config (``TrainConfig.to_dict()``).
        metrics: ``{"validation": {...}, "test": {...}}`` as computed at training time.
        epoch: Epoch the weights come from (1-based), if known.
        split: Clip ids per part ``{"train", "val", "test"}`` and the store they index.
        package_version: roadscene2vec version that wrote it.
        extra: Free-form JSON (fold number, selection score, ...).
    """

    model_name: str
    model_kwargs: dict[str, Any]
    task: str
    feature_spec: dict[str, Any]
    relations: list[str]
    extraction: dict[str, Any] = field(default_factory=dict)
    training: dict[str, Any] = field(default_factory=dict)
    metrics: dict[str, Any] = field(default_factory=dict)
    epoch: int | None = None
    split: dict[str, Any] | None = None
    package_version: str = __version__
    extra: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """JSON object with format name and schema version."""
        return {"format": FORMAT_NAME, "schema_version": SCHEMA_VERSION, **asdict(self)}

    @staticmethod
    def from_json(data: Mapping[str, Any], source: str = META_FILE) -> CheckpointMeta:
        """Inverse of :meth:`to_json`.

        Raises:
            SchemaVersionError: Another format or schema version.
            CheckpointError: A required field is missing.
        """
        if data.get("format") != FORMAT_NAME:
            raise CheckpointError(f"{source}: not a roadscene2vec checkpoint (format {data.get('format')!r})")
        if data.get("schema_version") != SCHEMA_VERSION:
            raise SchemaVersionError(
                f"{source}: checkpoint schema version {data.get('schema_version')!r}; this release reads "
                f"version {SCHEMA_VERSION}: retrain, or use the release that wrote it ({data.get('package_version')})"
            )
        fields = {k: v for k, v in data.items() if k not in ("format", "schema_version", "weights_sha256")}
        try:
            return CheckpointMeta(**fields)
        except TypeError as exc:
            raise CheckpointError(f"{source}: missing or unknown fields ({exc})") from None


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for chunk in iter(lambda: handle.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def _optimizer_to_files(optimizer: torch.optim.Optimizer) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    state = optimizer.state_dict()
    tensors: dict[str, torch.Tensor] = {}
    scalars: dict[str, dict[str, Any]] = {}
    for pid, entry in state["state"].items():
        for name, value in entry.items():
            if isinstance(value, torch.Tensor):
                tensors[f"{pid}.{name}"] = value.detach().cpu().contiguous()
            else:
                scalars.setdefault(str(pid), {})[name] = value
    return tensors, {"param_groups": state["param_groups"], "scalars": scalars}


def save_checkpoint(path: str | Path, model: nn.Module, meta: CheckpointMeta, *,
                    optimizer: torch.optim.Optimizer | None = None, state: dict[str, Any] | None = None,
                    config_yaml: str | None = None) -> Path:
    """Write a checkpoint folder atomically (an existing one at ``path`` is replaced).

    Args:
        path: Checkpoint folder.
        model: The model; its ``state_dict`` goes to ``model.safetensors``.
        meta: Metadata for ``checkpoint.json``.
        optimizer: Also save its state (for resuming).
        state: Training-loop state for ``state.json`` (epoch, best score, ...).
        config_yaml: Resolved config text for ``config.yaml``.

    Returns:
        The folder.
    """
    path = Path(path)
    with atomic_dir(path, replace=True) as tmp:
        save_weights(model, tmp / WEIGHTS_FILE, metadata={"model": meta.model_name, "task": meta.task})
        write_json(tmp / META_FILE, {**meta.to_json(), "weights_sha256": _sha256(tmp / WEIGHTS_FILE)})
        if config_yaml is not None:
            write_text(tmp / "config.yaml", config_yaml)
        if optimizer is not None or state is not None:
            opt_json = None
            if optimizer is not None:
                tensors, opt_json = _optimizer_to_files(optimizer)
                save_file(tensors, str(tmp / OPTIMIZER_FILE))
            write_json(tmp / STATE_FILE, {"loop": state or {}, "optimizer": opt_json})
    return path


def read_meta(path: str | Path) -> CheckpointMeta:
    """Read ``checkpoint.json`` of a checkpoint folder (or the file itself).

    Raises:
        CheckpointError: Missing or unreadable file.
    """
    path = resolve_pretrained(path)
    meta_path = path / META_FILE if path.is_dir() else path
    if not meta_path.is_file():
        raise CheckpointError(f"{meta_path}: checkpoint metadata not found; expected a folder with {META_FILE} and {WEIGHTS_FILE}")
    data = _read_json(meta_path)
    return CheckpointMeta.from_json(checks.check_meta_json(data, str(meta_path), CheckpointError), str(meta_path))


def _read_json(path: Path) -> Any:
    """A checkpoint's JSON file through the safe loader (size, depth, duplicate keys, NaN)."""
    return safe_load.load_json(path, max_bytes=64 * 1024 * 1024, max_depth=64,
                               error=lambda message, where: CheckpointError(f"{where}: {message}"))  # fmt: skip


def _default_builder(name: str, kwargs: dict[str, Any]) -> nn.Module:
    from roadscene2vec.models import build_model

    return build_model(name, **kwargs)


def load_checkpoint(path: str | Path, *, builder: Callable[[str, dict[str, Any]], nn.Module] | None = None,
                    verify_hash: bool = True) -> tuple[nn.Module, CheckpointMeta]:
    """Rebuild the model from ``checkpoint.json`` and load its safetensors weights (eval mode).

    Args:
        path: Checkpoint folder.
        builder: ``(name, kwargs) -> nn.Module``; default ``roadscene2vec.models.build_model``.
        verify_hash: Compare the weights file with the hash recorded at save time.

    Raises:
        CheckpointError: Missing files, a hash mismatch, or weights that do not fit the model.
    """
    folder = resolve_pretrained(path)
    meta = read_meta(folder)
    weights = folder / WEIGHTS_FILE
    if not weights.is_file():
        raise CheckpointError(f"{weights}: weights file not found")
    recorded = _read_json(folder / META_FILE).get("weights_sha256")
    if verify_hash and recorded and recorded != _sha256(weights):
        raise CheckpointError(f"{weights}: content does not match the hash in {META_FILE} (corrupt or replaced)")
    checks.check_weights_fit(meta.model_kwargs, weights, str(folder / META_FILE), CheckpointError)  # before building
    try:
        model = (builder or _default_builder)(meta.model_name, dict(meta.model_kwargs))
    except (RoadScene2VecError, ValueError, TypeError, KeyError) as exc:  # kwargs from a file: its error
        raise CheckpointError(f"{folder / META_FILE}: model_kwargs do not build a {meta.model_name!r} model "
                              f"({type(exc).__name__}: {str(exc)[:300]})") from None  # fmt: skip
    load_weights_into(model, folder)
    for name, tensor in model.state_dict().items():
        if tensor.is_floating_point() and not bool(torch.isfinite(tensor).all()):
            raise CheckpointError(f"{weights}: tensor {name!r} holds NaN or infinite values; the weights are damaged")
    model.eval()
    return model, meta


def load_weights_into(model: nn.Module, folder: str | Path) -> nn.Module:
    """Load a checkpoint folder's ``model.safetensors`` into ``model`` (strict names and shapes).

    Raises:
        CheckpointError: Missing file or weights that do not fit ``model``.
    """
    try:
        return load_weights(model, resolve_pretrained(folder) / WEIGHTS_FILE, strict=True)
    except (FileNotFoundError, ValidationError) as exc:
        raise CheckpointError(f"{folder}: {exc}") from None


def load_training_state(path: str | Path, optimizer: torch.optim.Optimizer | None = None) -> dict[str, Any]:
    """Read ``state.json`` (and restore ``optimizer`` from ``optimizer.safetensors``); ``{}`` if absent."""
    folder = Path(path)
    state_path = folder / STATE_FILE
    if not state_path.is_file():
        return {}
    state = checks.check_state_json(_read_json(state_path), str(state_path), CheckpointError)
    opt = state.get("optimizer")
    if optimizer is not None and opt is not None:
        try:
            _restore_optimizer(optimizer, folder, opt)
        except CheckpointError:
            raise
        except Exception as exc:  # safetensors/torch errors of a damaged or foreign resume state
            raise CheckpointError(f"{folder}: cannot restore the optimizer from {OPTIMIZER_FILE} and {STATE_FILE} "
                                  f"({type(exc).__name__}: {str(exc)[:200]}); resume from another checkpoint "
                                  "or start again") from None  # fmt: skip
    return dict(state.get("loop", {}))


def _restore_optimizer(optimizer: torch.optim.Optimizer, folder: Path, opt: Mapping[str, Any]) -> None:
    """Load ``optimizer.safetensors`` + the JSON hyper-parameters into ``optimizer``."""
    tensors = load_file(str(folder / OPTIMIZER_FILE))
    entries: dict[int, dict[str, Any]] = {}
    for key, value in tensors.items():
        pid, name = key.split(".", 1)
        entries.setdefault(int(pid), {})[name] = value
    for pid, extra in opt["scalars"].items():
        entries.setdefault(int(pid), {}).update(extra)
    ordered = {pid: entries[pid] for pid in sorted(entries)}
    # JSON turned tuples (Adam's betas) into lists; "params" is the only list-valued entry.
    groups = [{k: (v if k == "params" or not isinstance(v, list) else tuple(v)) for k, v in g.items()}
              for g in opt["param_groups"]]
    optimizer.load_state_dict({"state": ordered, "param_groups": groups})


#: ``feature_spec["kind"]`` of data that is not scene graphs; graph feature specs carry no kind.
GRAPH_KIND = "scene-graphs"
_REMEDY = {
    GRAPH_KIND: "a scene-graph store (`rs2v extract`)",
    "image-tensors": "a preprocessed image dataset (`rs2v preprocess`)",
}


def data_kind(feature_spec: Any) -> str:
    """What a feature spec (object or JSON) describes: ``"scene-graphs"`` or its ``kind``."""
    spec = feature_spec if isinstance(feature_spec, Mapping) else feature_spec.to_json()
    return str(spec.get("kind", GRAPH_KIND))


def _kind_mismatch(saved: str, found: str, store: str) -> FeatureSpecMismatchError:
    return FeatureSpecMismatchError(
        f"{store}: this checkpoint was trained on {saved} and cannot read {found}; evaluate or predict it on "
        f"{_REMEDY.get(saved, saved + ' data')}, or train a model on this data"
    )


def _tensor_spec_problems(saved: Mapping[str, Any], found: Mapping[str, Any]) -> list[str]:
    return [f"{key}: expected {saved.get(key)!r}, found {found.get(key)!r}"
            for key in sorted(set(saved) | set(found)) if saved.get(key) != found.get(key)]


def _tensor_remedy(saved: Mapping[str, Any]) -> str:
    if saved.get("kind") == "image-tensors":
        crop = saved.get("crop")
        crop_option = "" if crop is None else " --crop " + ",".join(f"{v:g}" for v in crop)
        return (f"re-run `rs2v preprocess --size {saved.get('width_px')}x{saved.get('height_px')} --color "
                f"{saved.get('color')}{crop_option}` on the clips (the checkpoint's frame format), or retrain on this dataset")
    return f"prepare the data as recorded in checkpoint.json ({json.dumps(dict(saved), sort_keys=True)}), or retrain on it"


def check_compatible(meta: CheckpointMeta, feature_spec: Any, relations: list[str] | tuple[str, ...],
                     *, store: str = "store") -> None:
    """Refuse data whose features or relation vocabulary differ from the checkpoint's.

    Scene-graph checkpoints compare ``FeatureSpec`` s (node kinds, kinematic columns) and the
    relation vocabulary; checkpoints of other data (``feature_spec["kind"]``, e.g. the image
    baselines' ``"image-tensors"``: channels, frame size, colour order, normalisation) compare
    the recorded JSON field by field. Data of another kind is refused outright.

    Args:
        meta: Checkpoint metadata.
        feature_spec: The data's ``FeatureSpec`` / ``ImageFeatureSpec`` (or its JSON dict).
        relations: The data's relation vocabulary (empty for images).
        store: Name for messages.

    Raises:
        FeatureSpecMismatchError: Listing every difference.
    """
    saved_kind, found_kind = data_kind(meta.feature_spec), data_kind(feature_spec)
    if saved_kind != found_kind:
        raise _kind_mismatch(saved_kind, found_kind, store)
    if saved_kind != GRAPH_KIND:
        found = feature_spec if isinstance(feature_spec, Mapping) else feature_spec.to_json()
        problems = _tensor_spec_problems(meta.feature_spec, found)
        if problems:
            raise FeatureSpecMismatchError(
                f"{store}: its {'frames' if found_kind == 'image-tensors' else found_kind} do not fit this checkpoint "
                "(trained on another format):\n  "
                + "\n  ".join(problems) + "\n" + _tensor_remedy(meta.feature_spec)
            )
        return
    _check_graph_features(meta, feature_spec, relations, store)


def _check_graph_features(meta: CheckpointMeta, feature_spec: Any, relations: list[str] | tuple[str, ...],
                          store: str) -> None:
    from roadscene2vec.store.feature_spec import FeatureSpec

    saved = FeatureSpec.from_json(meta.feature_spec)
    current = feature_spec if isinstance(feature_spec, FeatureSpec) else FeatureSpec.from_json(feature_spec)
    problems = saved.compatible_with(current)
    if list(relations) != list(meta.relations):
        problems.append(f"relations: expected {list(meta.relations)}, found {list(relations)}")
    if problems:
        raise FeatureSpecMismatchError(
            f"{store}: its graphs do not fit this checkpoint (trained on other features):\n  "
            + "\n  ".join(problems)
            + "\nre-extract the store with the checkpoint's extraction config (`rs2v extract --config` "
            "with the config in checkpoint.json), or retrain on this store"
        )
