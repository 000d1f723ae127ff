"""Validation of a checkpoint's files before anything is built from them.

``checkpoint.json`` decides which model is constructed and how large it is, so a tampered file
could ask for terabytes (``hidden_dims: [200000, 200000]``) before a weight is read. Here each
field's type is checked, and every size the model kwargs declare is held against a sanity cap
and against the dimensions of the tensors actually stored in ``model.safetensors`` (read from
its header only: no tensor is loaded).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

#: Largest size a model kwarg may declare (features, channels, hidden units, classes...).
MAX_DECLARED_SIZE = 1 << 20
#: Declared sizes up to this are cheap to build, so they need not appear among the tensors'
#: dimensions (derived sizes such as an LSTM's four gates do not).
SMALL_SIZE = 1024
#: Most weight elements a checkpoint may hold (8 GB of float32).
MAX_ELEMENTS = 2_000_000_000

#: checkpoint.json field -> (accepted types, may be null).
_FIELDS: dict[str, tuple[tuple[type, ...], bool]] = {
    "model_name": ((str,), False), "model_kwargs": ((dict,), False), "task": ((str,), False),
    "feature_spec": ((dict,), False), "relations": ((list,), False), "extraction": ((dict,), False),
    "training": ((dict,), False), "metrics": ((dict,), False), "epoch": ((int,), True),
    "split": ((dict,), True), "package_version": ((str,), False), "extra": ((dict,), False),
}  # fmt: skip


def check_meta_json(data: Any, source: str, error: type[Exception]) -> Mapping[str, Any]:
    """Check the decoded ``checkpoint.json``: an object whose fields have the documented types.

    Raises:
        error: Naming ``source``, the field, the expected and the found type.
    """
    if not isinstance(data, Mapping):
        raise error(f"{source}: expected a JSON object, found {type(data).__name__}")
    for name, (types, nullable) in _FIELDS.items():
        if name not in data:
            continue  # a missing required field is reported by CheckpointMeta.from_json
        value = data[name]
        if (value is None and nullable) or (isinstance(value, types) and not isinstance(value, bool)):
            continue
        expected = " or ".join(t.__name__ for t in types) + (" or null" if nullable else "")
        raise error(f"{source}: field {name!r}: expected {expected}, found {type(value).__name__} {str(value)[:60]!r}")
    relations = data.get("relations", [])
    if not all(isinstance(r, str) for r in relations):
        raise error(f"{source}: field 'relations': expected a list of strings, found {str(relations)[:80]}")
    if isinstance(data.get("epoch"), int) and data["epoch"] < 0:
        raise error(f"{source}: field 'epoch': expected an integer >= 0, found {data['epoch']}")
    return data


def _declared_sizes(kwargs: Mapping[str, Any]) -> list[tuple[str, int]]:
    out = []
    for key, value in kwargs.items():
        if not ("dim" in key or key.startswith("num_") or "channels" in key or "size" in key):
            continue
        items = value if isinstance(value, list) else [value]
        out += [(key, v) for v in items if isinstance(v, int) and not isinstance(v, bool)]
    return out


def check_weights_fit(kwargs: Mapping[str, Any], weights: Path, source: str, error: type[Exception]) -> None:
    """Hold the sizes ``kwargs`` declares against a cap and the weight tensors' shapes (header only).

    Raises:
        error: An unreadable weights file, too many elements, a size beyond
            :data:`MAX_DECLARED_SIZE`, or a large size no weight tensor has.
    """
    from safetensors import safe_open

    try:
        with safe_open(str(weights), framework="pt") as handle:
            shapes = [tuple(handle.get_slice(k).get_shape()) for k in handle.keys()]  # noqa: SIM118 (not a dict)
    except Exception as exc:  # safetensors raises SafetensorError, OSError, ValueError... for a bad file
        raise error(f"{weights}: not a readable safetensors file ({type(exc).__name__}: {str(exc)[:200]})") from None
    elements = 0
    for shape in shapes:
        count = 1
        for dim in shape:
            count *= dim
        elements += count
    if elements > MAX_ELEMENTS:
        raise error(f"{weights}: expected at most {MAX_ELEMENTS:,} weight elements, found {elements:,}")
    dims = {d for shape in shapes for d in shape}
    for key, size in _declared_sizes(kwargs):
        if not 0 <= size <= MAX_DECLARED_SIZE:
            raise error(f"{source}: field 'model_kwargs.{key}': expected a size in 0..{MAX_DECLARED_SIZE}, found {size}")
        if size > SMALL_SIZE and size not in dims:
            raise error(f"{source}: field 'model_kwargs.{key}' declares {size}, but no tensor of {weights.name} "
                        "has that dimension (tampered metadata, or weights of another model)")  # fmt: skip


def check_state_json(data: Any, source: str, error: type[Exception]) -> Mapping[str, Any]:
    """Check the decoded ``state.json``: ``{"loop": {...}, "optimizer": null | {"param_groups": [...], "scalars": {...}}}``."""
    if not isinstance(data, Mapping):
        raise error(f"{source}: expected a JSON object, found {type(data).__name__}")
    if not isinstance(data.get("loop", {}), Mapping):
        raise error(f"{source}: field 'loop': expected an object, found {type(data.get('loop')).__name__}")
    opt = data.get("optimizer")
    if opt is None:
        return data
    if not isinstance(opt, Mapping):
        raise error(f"{source}: field 'optimizer': expected an object or null, found {type(opt).__name__}")
    groups, scalars = opt.get("param_groups"), opt.get("scalars", {})
    if not isinstance(groups, list) or not all(isinstance(g, Mapping) and isinstance(g.get("params"), list) for g in groups):
        raise error(f"{source}: field 'optimizer.param_groups': expected a list of objects with 'params' lists")
    if not isinstance(scalars, Mapping) or not all(k.isdigit() and isinstance(v, Mapping) for k, v in scalars.items()):
        raise error(f"{source}: field 'optimizer.scalars': expected an object of parameter index -> object")
    return data
