"""Map the original's ``graph_learning_config.yaml`` keys onto :class:`TrainConfig`'s layout.

Every original key is either mapped, or ignored with a note saying why (``device: cuda`` on a CPU
machine, pickle paths, ...). Unknown sections or keys and values the original silently replaced
(an unknown ``conv_type`` became ``RGCNConv``) are rejected with a :class:`ConfigError`.
"""

from __future__ import annotations

from typing import Any

from roadscene2vec.errors import ConfigError

SECTIONS = ("location_data", "model_configuration", "training_configuration", "wandb_configuration", "use_case_5_data")

_CONV = {"fastrgcnconv": "fast_rgcn", "rgcnconv": "rgcn", "rgcn": "rgcn", "fast_rgcn": "fast_rgcn"}
_POOL = {"sagpool": "sagpool", "topk": "topk", "none": "none", "": "none"}
_TEMPORAL = ("mean", "lstm_last", "lstm_sum", "lstm_attn", "lstm_seq", "none")
_ACTIVATION = {"relu": "relu", "leaky_relu": "leaky_relu", "leakyrelu": "leaky_relu"}

# Keys read only for information: (section, key) -> why they are ignored.
_IGNORED = {
    ("model_configuration", "load_model"): "use `rs2v evaluate --checkpoint` to load a model",
    ("model_configuration", "model_load_path"): "use `rs2v evaluate --checkpoint` to load a model",
    ("model_configuration", "model_save_path"): "checkpoints go to the output folder (`--out`)",
    ("model_configuration", "num_relations"): "the relation count comes from the store's feature spec",
    ("model_configuration", "num_of_classes"): "the node feature size comes from the store's feature spec",
    ("training_configuration", "scenegraph_dataset_type"): "the store records how its graphs were made",
    ("wandb_configuration", "*"): "",
    ("use_case_5_data", "*"): "explainability output (use case 5) is not part of training",
}


def is_original(tree: dict[str, Any]) -> bool:
    """True when the top-level keys are the original's sections."""
    return bool(tree) and set(tree) <= set(SECTIONS) and bool({"model_configuration", "training_configuration"} & set(tree))


def _where(source: str, section: str, key: str) -> str:
    return f"{source}: {section}.{key}"


def _lookup(table: dict[str, str], value: Any, where: str, expected: str) -> str:
    """Our name for the original's ``value`` (case-insensitive), or a ConfigError naming ``where``."""
    ours = table.get(str(value).lower())
    if ours is None:
        raise ConfigError(f"{where}: expected {expected}, found {value!r}")
    return ours


def _model(section: dict[str, Any], source: str, notes: list[str]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    sec = "model_configuration"
    for key, value in section.items():
        where = _where(source, sec, key)
        if (sec, key) in _IGNORED:
            if value not in (None, "", False):
                notes.append(f"{where} = {value!r} ignored: {_IGNORED[(sec, key)]}")
        elif key == "model":
            out["name"] = str(value).lower()
        elif key == "conv_type":
            out["conv"] = _lookup(_CONV, value, where, "FastRGCNConv or RGCNConv")
            if out["conv"] == "fast_rgcn":
                notes.append(f"{where}: FastRGCNConv is 15-20x slower than RGCNConv on a CPU")
        elif key == "pooling_type":
            out["pooling"] = _lookup(_POOL, "none" if value is None else value, where, "sagpool, topk or none")
        elif key == "readout_type":
            out["readout"] = value
        elif key == "temporal_type":
            out["temporal"] = _lookup({t: t for t in _TEMPORAL}, value, where, f"one of {list(_TEMPORAL)}")
        elif key == "activation":
            out["activation"] = _lookup(_ACTIVATION, value, where, "relu or leaky_relu")
        elif key == "lstm_output_dim":
            out["lstm_hidden_dim"] = value
        elif key in ("lstm_input_dim", "dropout", "pooling_ratio"):
            out[key] = value
        elif key == "nclass":
            if value != 2:
                raise ConfigError(f"{where}: only binary tasks are supported; expected 2, found {value!r}")
        elif key == "device":
            if value not in (None, "cpu"):
                notes.append(f"{where} = {value!r} ignored: training runs on the CPU")
        elif key not in ("num_layers", "hidden_dim", "layer_spec"):
            raise ConfigError(f"{where}: unknown key of the original learning config")
    dims = _hidden_dims(section, source, notes)
    if dims is not None:
        out["hidden_dims"] = dims
    return out


def _hidden_dims(section: dict[str, Any], source: str, notes: list[str]) -> list[int] | None:
    sec = "model_configuration"
    layers, width, spec = section.get("num_layers"), section.get("hidden_dim"), section.get("layer_spec")
    if spec not in (None, ""):
        try:
            dims = [int(part) for part in str(spec).split(",")]
        except ValueError:
            raise ConfigError(f"{_where(source, sec, 'layer_spec')}: expected widths like '64,32', found {spec!r}") from None
        if layers is not None and layers != len(dims):
            notes.append(f"{_where(source, sec, 'num_layers')} = {layers} ignored: layer_spec gives {len(dims)} layers")
        return dims
    if layers is None and width is None:
        return None
    if layers is not None and (not isinstance(layers, int) or isinstance(layers, bool) or layers < 1):
        raise ConfigError(f"{_where(source, sec, 'num_layers')}: expected an integer >= 1, found {layers!r}")
    if width is not None and (not isinstance(width, int) or isinstance(width, bool) or width < 1):
        raise ConfigError(f"{_where(source, sec, 'hidden_dim')}: expected an integer >= 1, found {width!r}")
    return [width or 64] * (layers or 2)


_TRAINING_KEYS = {
    "task_type": ("task", None),
    "n_fold": ("training", "n_folds"),
    "learning_rate": ("training", "learning_rate"),
    "epochs": ("training", "epochs"),
    "split_ratio": ("data", "test_fraction"),
    "downsample": ("data", "downsample"),
    "seed": ("seed", None),
    "batch_size": ("data", "batch_size"),
    "test_step": ("training", "eval_every"),
    "weight_decay": ("training", "weight_decay"),
}


def _training(section: dict[str, Any], source: str, notes: list[str], out: dict[str, Any]) -> None:
    sec = "training_configuration"
    for key, value in section.items():
        where = _where(source, sec, key)
        if (sec, key) in _IGNORED:
            notes.append(f"{where} = {value!r} ignored: {_IGNORED[(sec, key)]}")
        elif key == "dataset_type":
            if str(value).lower() != "scenegraph":
                raise ConfigError(f"{where}: only scene-graph training is supported; expected 'scenegraph', found {value!r}")
        elif key in _TRAINING_KEYS:
            top, sub = _TRAINING_KEYS[key]
            if sub is None:
                out[top] = value
            else:
                out.setdefault(top, {})[sub] = value
        else:
            raise ConfigError(f"{where}: unknown key of the original learning config")
    n_fold = section.get("n_fold")
    if isinstance(n_fold, int) and n_fold < 1:
        out["training"]["n_folds"] = 1
        notes.append(f"{_where(source, sec, 'n_fold')} = {n_fold} read as 1 (no cross-validation)")


def _location(section: dict[str, Any], source: str, notes: list[str], out: dict[str, Any]) -> None:
    for key, value in section.items():
        where = _where(source, "location_data", key)
        if key not in ("input_path", "transfer_path"):
            raise ConfigError(f"{where}: unknown key; expected input_path or transfer_path")
        if value in (None, ""):
            continue
        if str(value).endswith((".pkl", ".pickle", ".pt")):
            notes.append(f"{where} = {value!r} ignored: pickles are never loaded; pass a scene-graph store")
            continue
        out.setdefault("data", {})["store" if key == "input_path" else "transfer_store"] = str(value)


def map_original(tree: dict[str, Any], source: str = "<config>") -> tuple[dict[str, Any], list[str]]:
    """Translate an original learning config into our nested layout.

    Args:
        tree: The original YAML as a dict.
        source: File name used in messages.

    Returns:
        ``(tree in our layout, notes about ignored or adjusted keys)``.

    Raises:
        ConfigError: Unknown key, unsupported value, or a value the original silently replaced.
    """
    notes: list[str] = []
    out: dict[str, Any] = {}
    for name, section in tree.items():
        if section is None:
            continue
        if not isinstance(section, dict):
            raise ConfigError(f"{source}: {name}: expected a mapping, found {section!r}")
        if name == "model_configuration":
            out["model"] = _model(section, source, notes)
        elif name == "training_configuration":
            _training(section, source, notes, out)
        elif name == "location_data":
            _location(section, source, notes, out)
        elif name == "wandb_configuration":
            entity, project = section.get("entity"), section.get("project")
            unknown = set(section) - {"entity", "project"}
            if unknown:
                raise ConfigError(f"{source}: wandb_configuration: unknown keys {sorted(unknown)}")
            if project:
                out["logging"] = {"wandb": {"mode": "offline", "project": project, "entity": entity or None}}
                notes.append(
                    f"{source}: wandb_configuration: logging to W&B offline (project {project!r}); "
                    "set logging.wandb.mode=online to upload or =disabled to turn it off"
                )
        elif section:
            notes.append(f"{source}: {name} ignored: {_IGNORED[(name, '*')]}")
    return out, notes
