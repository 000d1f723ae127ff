"""Model weights as safetensors files (no pickle): ``save_weights`` / ``load_weights``.

Only the tensors are stored; the constructor arguments that rebuild the model belong in the
JSON file the trainer writes next to it (built-in models expose them as ``model.hparams``).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from safetensors import SafetensorError
from safetensors.torch import load_file, save_file
from torch import nn

from roadscene2vec.errors import ValidationError
from roadscene2vec.util.atomic import atomic_path

#: Written into every file's metadata, checked on load.
FORMAT = "roadscene2vec.model-weights"
FORMAT_VERSION = "1"


def save_weights(model: nn.Module, path: str | Path, metadata: Mapping[str, str] | None = None) -> Path:
    """Write ``model.state_dict()`` to ``path`` atomically (a reader never sees a partial file).

    Args:
        model: Any module.
        path: Target file (``.safetensors`` by convention); parent folders are created.
        metadata: Extra string pairs stored in the file header (e.g. ``{"model": "mrgcn"}``).

    Returns:
        ``path`` as a :class:`~pathlib.Path`.
    """
    path = Path(path)
    # Own copies on the CPU: safetensors refuses tensors that share memory, and a file must not
    # depend on the device the model trained on.
    tensors = {
        name: value.detach().to("cpu", copy=True).contiguous() for name, value in model.state_dict().items()
    }
    header = {str(k): str(v) for k, v in (metadata or {}).items()}
    header.update(format=FORMAT, format_version=FORMAT_VERSION)
    with atomic_path(path) as tmp:
        save_file(tensors, str(tmp), metadata=header)
    return path


def read_metadata(path: str | Path) -> dict[str, str]:
    """The string metadata stored in a weights file's header."""
    from safetensors import safe_open

    with safe_open(str(path), framework="pt") as handle:
        return dict(handle.metadata() or {})


def load_weights(model: nn.Module, path: str | Path, *, strict: bool = True) -> nn.Module:
    """Load weights written by :func:`save_weights` into ``model`` (on the model's device).

    Args:
        model: A module built with the same constructor arguments as the saved one.
        path: The weights file.
        strict: Require exactly the model's parameter names (otherwise missing and unexpected
            names are ignored; shapes must still match).

    Returns:
        ``model``.

    Raises:
        FileNotFoundError: ``path`` does not exist.
        ValidationError: Not a weights file, or names/shapes that do not fit ``model`` (the
            message lists them).
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such weights file")
    param = next(model.parameters(), None)
    device = "cpu" if param is None else str(param.device)
    try:
        tensors = load_file(str(path), device=device)
    except (SafetensorError, OSError, ValueError) as exc:
        raise ValidationError(f"{path}: not a safetensors weights file ({exc})") from exc
    expected = model.state_dict()
    missing = sorted(set(expected) - set(tensors))
    unexpected = sorted(set(tensors) - set(expected))
    if strict and (missing or unexpected):
        raise ValidationError(
            f"{path}: weights do not fit {type(model).__name__}: missing {missing[:10]}, "
            f"unexpected {unexpected[:10]} (was the model built with the same arguments?)"
        )
    wrong = [
        f"{name}: expected {list(expected[name].shape)}, found {list(value.shape)}"
        for name, value in tensors.items()
        if name in expected and expected[name].shape != value.shape
    ]
    if wrong:
        raise ValidationError(
            f"{path}: weight shapes do not fit {type(model).__name__}: " + "; ".join(wrong[:10])
        )
    model.load_state_dict(tensors, strict=strict)
    return model
