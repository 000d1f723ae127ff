"""The functions of the top-level API: read clips, extract graphs, load a model, draw."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

from roadscene2vec.api.model import Model
from roadscene2vec.api.scene import ClipScene, FrameScene, Picture


def read_clip(folder: str | Path) -> Any:
    """Read one clip folder (the original layout, either recorder version, or ours) into a ``types.Clip``."""
    from roadscene2vec.sources import read_clip as read

    return read(Path(folder))


def load_dataset(root: str | Path, *, on_error: str = "raise") -> list[Any]:
    """Every clip of a dataset folder, in sequence order (``on_error="skip"`` leaves bad clips out)."""
    from roadscene2vec.sources import load_dataset as load

    return load(Path(root), on_error=on_error).clips  # type: ignore[arg-type]


def open_store(root: str | Path) -> Any:
    """A scene-graph store (``store.SceneGraphStore``) for reading."""
    from roadscene2vec.store import SceneGraphStore

    return SceneGraphStore(root)


def _config(config: Any) -> Any:
    from roadscene2vec.extract import ExtractionConfig, load_extraction_config

    if isinstance(config, ExtractionConfig):
        return config
    from roadscene2vec.extract.loader import PRESETS

    if isinstance(config, str) and config in PRESETS:
        return load_extraction_config(preset=config)
    return load_extraction_config(config)


def extract(clip: Any, config: Any = "default") -> ClipScene:
    """Scene graphs of a clip.

    Args:
        clip: A ``types.Clip`` (e.g. from :func:`read_clip`) or a clip folder.
        config: A preset name (``"default"``, ``"compat"``, ``"metres"``, ``"risk"``), a YAML path, or an
            ``ExtractionConfig``.

    Returns:
        A :class:`ClipScene`; ``.frame(i)`` gives one frame to draw.
    """
    from roadscene2vec.extract import GraphExtractor

    if isinstance(clip, str | Path):
        clip = read_clip(clip)
    cfg = _config(config)
    graphs = GraphExtractor(cfg).extract_clip(clip)
    return ClipScene(clip.clip_id, graphs, tuple(cfg.node_kinds), tuple(cfg.relations),
                     dict(getattr(cfg, "relation_colors", {}) or {}), cfg)


def load_model(checkpoint: str | Path) -> Model:
    """Load a checkpoint folder (or a run folder: its ``best/``) through ``train.checkpoint.load_checkpoint``,
    so every name that function resolves works here too."""
    from roadscene2vec.explain.inputs import load_model_checkpoint

    module, meta, config = load_model_checkpoint(checkpoint)
    return Model(module, meta, config, str(checkpoint))


def draw(scene: FrameScene | ClipScene, out: str | Path | None = None, *, layout: Literal["dot", "neato"] = "dot") -> Picture:
    """Draw a frame's scene graph (a clip's first frame if given a clip); shown inline in Jupyter.

    Args:
        scene: ``graphs.frame(i)`` of :func:`extract`, or a whole :class:`ClipScene`.
        out: Also write the picture here (``.png`` / ``.svg``).
        layout: ``"dot"`` (layered) or ``"neato"`` (actors at their ego-frame positions).
    """
    frame = scene.frame(0) if isinstance(scene, ClipScene) else scene
    return frame.draw(out, layout=layout)
