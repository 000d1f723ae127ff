"""Pretrained models shipped in the package: ``pretrained:NAME`` checkpoint references.

Each model is a checkpoint folder under ``roadscene2vec/pretrained/models/NAME/``
(``model.safetensors`` + ``checkpoint.json`` + ``MODEL_CARD.md``), made by ``make pretrained``
from the shipped experiment configs on generated data. :func:`resolve` turns
``"pretrained:NAME"`` into that folder; every checkpoint loader accepts the reference
(``load_checkpoint("pretrained:risk-mrgcn")``, ``rs2v predict --checkpoint pretrained:risk-mrgcn``).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path, PurePath

from roadscene2vec.errors import RoadScene2VecError

PREFIX = "pretrained:"


class PretrainedNotFoundError(RoadScene2VecError, LookupError):
    """A ``pretrained:NAME`` reference names no shipped model."""


def models_root() -> Path:
    """The folder that holds the shipped checkpoint folders."""
    return Path(str(resources.files("roadscene2vec.pretrained").joinpath("models")))


def available() -> tuple[str, ...]:
    """Names of the shipped models (folders with a ``checkpoint.json``), sorted."""
    root = models_root()
    if not root.is_dir():
        return ()
    return tuple(sorted(p.name for p in root.iterdir() if (p / "checkpoint.json").is_file()))


def is_reference(path: object) -> bool:
    """Whether ``path`` is a ``pretrained:NAME`` reference (a string, or a path made from one)."""
    return isinstance(path, str | PurePath) and str(path).startswith(PREFIX)


def resolve(path: str | Path) -> Path:
    """The checkpoint folder of ``path``: a ``pretrained:NAME`` reference or a path as given.

    Raises:
        PretrainedNotFoundError: ``pretrained:NAME`` with no such shipped model (the message lists
            the names there are).
    """
    if not is_reference(path):
        return Path(path)
    name = str(path)[len(PREFIX):]
    names = available()
    if name not in names:
        shipped = ", ".join(f"pretrained:{n}" for n in names) or "none (run `make pretrained`)"
        raise PretrainedNotFoundError(f"checkpoint {path!r}: no such pretrained model; shipped: {shipped}")
    return models_root() / name


__all__ = ["PREFIX", "PretrainedNotFoundError", "available", "is_reference", "models_root", "resolve"]
