"""A detector training recipe, end to end: gather images, train, pick the threshold, save.

``rs2v train-detector`` and ``rs2v experiment`` (its ``detectors:`` section) both train through
:func:`train_from_recipe`, so a detector an experiment trains is the one the command would train
with the same settings. The recipe's images come from a generated dataset (clip folders with
``rs2v/boxes.json``), from SUMO clips simulated and rendered in memory, and from hand-built
example scenes; the held-out part is made of whole clips (no frame of a held-out clip is seen in
training). After training, the score threshold with the best F1 on the held-out images is
recorded in the detector file (``training.recommended_score_threshold``), which image
extraction then uses by default.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from roadscene2vec.errors import ConfigError

__all__ = ["DEFAULT_ARCH", "DetectorRecipe", "RecipeOutcome", "clip_folders", "recipe_samples", "train_from_recipe"]

#: The architecture trained by default (small enough to learn from scratch on a CPU).
DEFAULT_ARCH = "fasterrcnn_mobilenet_v3_large_fpn"


@dataclass(frozen=True, slots=True)
class DetectorRecipe:
    """What to train a detector on and how.

    Attributes:
        input_root: Generated dataset (clip folders with ``rs2v/boxes.json``), or ``None``.
        simulate: SUMO clips to simulate and render in memory (0: none).
        scenario: Scenario of the simulated clips.
        examples: Hand-built example scenes to render (0: none).
        every: Use every ``every``-th frame of each clip.
        val_fraction: Share of the clips (and example scenes) held out for evaluation, in [0, 0.5].
        steps: Optimiser steps.
        batch_size: Images per step.
        learning_rate: Peak AdamW learning rate.
        arch: Torchvision architecture.
        seed: Seed of the simulated clips, initialisation, sampling and augmentation.
        device: ``cpu``, ``cuda``, ``cuda:N``, ``mps`` or ``auto``.
        score_threshold: Minimum confidence of the held-out evaluation (``None``: the best F1).
        init: A ``detector.json`` of the same architecture to start from (``None``: random weights).
    """

    input_root: Path | None = None
    simulate: int = 0
    scenario: str = "highway-lanechange"
    examples: int = 0
    every: int = 4
    val_fraction: float = 0.1
    steps: int = 2000
    batch_size: int = 4
    learning_rate: float = 1e-3
    arch: str = DEFAULT_ARCH
    seed: int = 0
    device: str = "cpu"
    score_threshold: float | None = None
    init: Path | None = None

    def __post_init__(self) -> None:
        if self.input_root is None and not self.simulate and not self.examples:
            raise ConfigError("train-detector: no training data: give an input dataset, simulate N or examples N")
        for name in ("simulate", "examples", "seed"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ConfigError(f"train-detector {name}: expected an integer >= 0, found {value!r}")
        for name in ("every", "steps", "batch_size"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"train-detector {name}: expected an integer >= 1, found {value!r}")
        if not 0.0 <= self.val_fraction <= 0.5:
            raise ConfigError(f"train-detector val_fraction: expected a value in [0, 0.5], found {self.val_fraction!r}")
        if not (math.isfinite(self.learning_rate) and self.learning_rate > 0):
            raise ConfigError(f"train-detector learning_rate: expected a positive number, found {self.learning_rate!r}")
        if self.score_threshold is not None and not 0.0 <= self.score_threshold <= 1.0:
            raise ConfigError(f"train-detector score_threshold: expected a value in [0, 1], found {self.score_threshold!r}")

    def to_json(self) -> dict[str, Any]:
        """The recipe as JSON (paths as strings): what an experiment compares to reuse a detector."""
        out = asdict(self)
        for key in ("input_root", "init"):
            out[key] = None if out[key] is None else str(out[key])
        return out


@dataclass(frozen=True, slots=True)
class RecipeOutcome:
    """A trained and saved detector.

    Attributes:
        path: The written ``detector.json`` (weights beside it).
        training: The training record saved in it (losses, held-out scores, threshold, data).
        train_images: Training images used.
        held_out_images: Held-out images evaluated.
        seconds: Training time [s].
        losses: Loss of every optimiser step.
        held_out: Per-kind precision/recall on the held-out images (empty when none are held out).
        recommended_score_threshold: The threshold with the best held-out F1 (``None``: nothing held out).
        score_threshold: The threshold ``held_out`` was scored at.
    """

    path: Path
    training: dict[str, Any]
    train_images: int
    held_out_images: int
    seconds: float
    losses: list[float] = field(default_factory=list)
    held_out: dict[str, dict[str, float]] = field(default_factory=dict)
    recommended_score_threshold: float | None = None
    score_threshold: float = 0.5


def clip_folders(root: Path) -> list[Path]:
    """Clip folders (``<integer>[_<suffix>]``) of a dataset, by clip number.

    Raises:
        ConfigError: ``root`` is not a folder.
    """
    from roadscene2vec.types import CLIP_ID_PATTERN

    if not root.is_dir():
        raise ConfigError(f"{root}: no such dataset folder")
    found = [(int(m.group("number")), p.name, p) for p in root.iterdir()
             if p.is_dir() and (m := CLIP_ID_PATTERN.match(p.name))]  # fmt: skip
    return [p for _, _, p in sorted(found, key=lambda item: (item[0], item[1]))]


def recipe_samples(recipe: DetectorRecipe) -> tuple[list, list]:
    """``(train, held_out)`` samples of ``recipe``; held out = the last clips and scenes, whole."""
    from roadscene2vec.detect.data import example_samples, samples_from_clips, simulated_samples

    train: list = []
    val: list = []
    if recipe.input_root is not None:
        folders = clip_folders(Path(recipe.input_root))
        held = int(round(len(folders) * recipe.val_fraction)) if len(folders) > 1 else 0
        train += list(samples_from_clips(folders[: len(folders) - held], every=recipe.every))
        val += list(samples_from_clips(folders[len(folders) - held :], every=recipe.every))
    if recipe.simulate:
        held = int(round(recipe.simulate * recipe.val_fraction)) if recipe.simulate > 1 else 0
        sim = list(simulated_samples(recipe.simulate, scenario=recipe.scenario, seed=recipe.seed, every=recipe.every))
        per_clip = max(len(sim) // recipe.simulate, 1)
        cut = len(sim) - held * per_clip
        train, val = train + sim[:cut], val + sim[cut:]
    if recipe.examples:
        scenes = example_samples(recipe.examples, seed=recipe.seed + 1)
        cut = len(scenes) - int(round(len(scenes) * recipe.val_fraction))
        train, val = train + scenes[:cut], val + scenes[cut:]
    return train, val


def train_from_recipe(
    recipe: DetectorRecipe,
    target: Path,
    *,
    samples: tuple[list, list] | None = None,
    progress: Callable[[int, int, float], None] | None = None,
    checkpoint_every: int = 250,
) -> RecipeOutcome:
    """Train the detector of ``recipe`` and save it as ``target`` (a ``detector.json``).

    Every ``checkpoint_every`` steps the model so far is written to ``target`` with
    ``training.partial: true``, so a killed run leaves a usable, marked snapshot; the final
    write replaces it.

    Args:
        recipe: What to train on and how.
        target: The ``detector.json`` to write (its ``.safetensors`` goes beside it).
        samples: ``(train, held_out)`` already gathered by :func:`recipe_samples` (``None``: gather them).
        progress: Called after every step with ``(step, steps, loss)``.
        checkpoint_every: Steps between snapshots (0: only the final write).

    Raises:
        ConfigError: No training images, an ``init`` detector of another architecture, bad settings.
    """
    from roadscene2vec.detect.detectors import InferenceOptions, load_detector, save_detector
    from roadscene2vec.detect.detectors.torchvision_detector import TorchvisionDetector
    from roadscene2vec.detect.evaluation import best_threshold, detection_scores
    from roadscene2vec.detect.training import DetectorTrainConfig, train_detector

    config = DetectorTrainConfig(arch=recipe.arch, steps=recipe.steps, batch_size=recipe.batch_size,
                                 learning_rate=recipe.learning_rate, seed=recipe.seed, device=recipe.device)  # fmt: skip
    train, val = samples if samples is not None else recipe_samples(recipe)
    init_state = None
    if recipe.init is not None:
        start = load_detector(recipe.init)
        if start.spec != config.model_spec():
            raise ConfigError(f"train-detector init: {recipe.init} was built with another architecture: {start.spec}")
        init_state = start.model.state_dict()

    def snapshot(model, step: int, losses: list[float]) -> None:
        save_detector(model, config.model_spec(), target,
                      training={"partial": True, "step": step, "losses": [round(v, 5) for v in losses]})  # fmt: skip

    result = train_detector(train, config, progress=progress, init_state=init_state, checkpoint=snapshot,
                            checkpoint_every=checkpoint_every)  # fmt: skip
    scores: dict[str, dict[str, float]] = {}
    recommended = None
    threshold = recipe.score_threshold
    if val:
        detector = TorchvisionDetector(result.model, result.spec, [None, *config.class_names[1:]],
                                       InferenceOptions(0.3, recipe.device), "trained")  # fmt: skip
        found = detector.detect_images([s.image for s in val])
        recommended, _ = best_threshold(val, found)
        threshold = recommended if threshold is None else threshold
        scores = detection_scores(val, [d.select(d.scores >= threshold) for d in found])
    threshold = 0.5 if threshold is None else threshold
    training = _finite({
        "config": {k: getattr(config, k) for k in ("arch", "steps", "batch_size", "learning_rate", "seed")},
        "images": len(train), "held_out_images": len(val), "seconds": round(result.seconds, 1),
        "losses": [round(v, 5) for v in result.losses], "held_out": scores,
        "recommended_score_threshold": recommended, "held_out_threshold": threshold,
        "init": None if recipe.init is None else str(recipe.init),
        "data": {"input": None if recipe.input_root is None else str(recipe.input_root), "simulate": recipe.simulate,
                 "scenario": recipe.scenario, "examples": recipe.examples, "every": recipe.every},
    })  # fmt: skip
    path = save_detector(result.model, result.spec, target, training=training)
    return RecipeOutcome(path=path, training=training, train_images=len(train), held_out_images=len(val),
                         seconds=result.seconds, losses=list(result.losses), held_out=scores,
                         recommended_score_threshold=recommended, score_threshold=threshold)  # fmt: skip


def _finite(value):
    """``value`` with NaN floats replaced by ``None`` (JSON has no NaN)."""
    if isinstance(value, float):
        return None if value != value else value
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value
