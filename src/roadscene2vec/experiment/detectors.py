"""Detectors an experiment trains itself (its ``detectors:`` section), once, under ``DIR/detectors/<name>/``.

An image extraction variant with ``detector: trained:NAME`` gets the detector that
``rs2v train-detector`` would train with the entry's settings (the same function,
:func:`roadscene2vec.detect.recipe.train_from_recipe`). The folder holds ``detector.json`` and
its weights, and ``recipe.json``: the settings it was trained with (and the hash of the
dataset it read). A rerun reuses a finished detector whose recipe is unchanged. A training run
that was killed left a snapshot marked ``partial``, which is not used: the training starts
again from the beginning (the optimiser state is not saved). A finished detector with other
settings is an error, not silently replaced: every store extracted with it would change.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

from roadscene2vec.errors import ConfigError
from roadscene2vec.experiment.config import TRAINED_PREFIX
from roadscene2vec.experiment.loader import ExperimentFile

__all__ = ["RECIPE_FILE", "detector_path", "prepare_detector", "trained_name"]

#: The settings a detector folder was trained with.
RECIPE_FILE = "recipe.json"


def trained_name(detector: str | None) -> str | None:
    """The ``detectors`` entry an extraction variant's ``detector`` names (``trained:NAME``), else ``None``."""
    if detector is None or not detector.startswith(TRAINED_PREFIX):
        return None
    return detector[len(TRAINED_PREFIX) :]


def detector_path(out: Path, name: str) -> Path:
    """Where the runner keeps detector ``name``: ``DIR/detectors/<name>/detector.json``."""
    return out / "detectors" / name / "detector.json"


def _silent(description: str, total: int | None) -> Callable[[int, int, str], None]:
    return lambda done, total, item: None


def _finished(path: Path) -> bool:
    """True when ``path`` is a detector file written at the end of a training run (not a snapshot)."""
    try:
        meta = json.loads(path.read_text())
    except (OSError, ValueError):
        return False
    training = meta.get("training") if isinstance(meta, dict) else None
    return isinstance(training, dict) and not training.get("partial", False) and "losses" in training


def prepare_detector(file: ExperimentFile, name: str, out: Path, *, dataset_folder: Path | None = None,
                     dataset_sha256: str | None = None,
                     bar: Callable[[str, int | None], Callable[[int, int, str], None]] | None = None) -> Path:  # fmt: skip
    """Train detector ``name`` of the experiment (or reuse the finished one); returns its ``detector.json``.

    Args:
        file: The experiment file.
        name: An entry of its ``detectors`` section.
        out: The experiment's output folder.
        dataset_folder: The clip folders of the entry's ``dataset`` (prepared by the caller).
        dataset_sha256: That dataset's content hash (part of the recipe: other clips, other detector).
        bar: Progress display factory (see :mod:`roadscene2vec.experiment.prepare`).

    Raises:
        ConfigError: The folder holds a finished detector trained with other settings.
    """
    from roadscene2vec.detect.recipe import DetectorRecipe, train_from_recipe
    from roadscene2vec.util.atomic import write_json

    spec = file.config.detectors[name]
    if spec.dataset is not None and dataset_folder is None:
        raise ConfigError(f"{file.path}: field 'detectors.{name}.dataset': the dataset {spec.dataset!r} was not prepared")
    recipe = DetectorRecipe(input_root=dataset_folder, **spec.model_dump(exclude={"dataset"}))
    # The folder moves with the experiment: the dataset enters by its hash, not by its path.
    wanted = {**recipe.to_json(), "input_root": None, "dataset": spec.dataset, "dataset_sha256": dataset_sha256}
    target = detector_path(out, name)
    recipe_file = target.parent / RECIPE_FILE
    if _finished(target):
        try:
            stored = json.loads(recipe_file.read_text())
        except (OSError, ValueError):
            stored = None
        if stored == wanted:
            return target
        raise ConfigError(
            f"{target.parent}: holds detector {name!r} trained with other settings ({RECIPE_FILE}: {stored}); "
            f"the experiment now asks for {wanted}. Remove that folder to train it again, or use another --out"
        )
    target.parent.mkdir(parents=True, exist_ok=True)
    write_json(recipe_file, wanted)
    advance = (bar or _silent)(f"train detector {name}", spec.steps)
    train_from_recipe(recipe, target, progress=lambda step, steps, loss: advance(step, steps, f"loss {loss:.3f}"))
    return target
