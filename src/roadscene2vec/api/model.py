"""A trained model as a notebook object: ``predict``, ``explain`` and ``embed`` on any clips."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from roadscene2vec.api.scene import Picture


@dataclass(frozen=True, eq=False)
class Prediction:
    """What the model says about one clip.

    Attributes:
        clip_id: Clip id.
        risk_prob: P(risky) of the clip (sequence tasks) or the highest P(collision) over its
            frames (per-frame tasks).
        label: Predicted class at the checkpoint's threshold (1 risky / alarm).
        frame_index: Source frame numbers ``[T]``.
        frame_prob: P(positive) per frame ``[T]``: per-frame heads give it directly; for sequence
            heads it is the risk after seeing frames ``0..t`` (the last value is ``risk_prob``).
        attention: Temporal attention per frame ``[T]`` summing to one (``lstm_attn``), else ``None``.
        frame_embeddings: Per-frame graph embeddings ``[T, D]``.
        clip_embedding: The clip's vector ``[D']``, or ``None``.
        node_scores: Per node of every frame: ``frame``, ``node_id``, ``kind``, pooling ``score``
            (NaN when dropped), ``kept`` (see docs/explain.md).
        threshold: Decision threshold used.
    """

    clip_id: str
    risk_prob: float
    label: int
    frame_index: np.ndarray
    frame_prob: np.ndarray
    attention: np.ndarray | None
    frame_embeddings: np.ndarray
    clip_embedding: np.ndarray | None
    node_scores: list[dict[str, Any]]
    threshold: float

    def to_json(self) -> dict[str, Any]:
        """JSON object of the scalar and per-frame fields (embeddings and node scores left out)."""
        return {"clip_id": self.clip_id, "risk_prob": self.risk_prob, "label": self.label,
                "frame_index": self.frame_index.tolist(), "frame_prob": [round(float(p), 6) for p in self.frame_prob],
                "attention": None if self.attention is None else [round(float(a), 6) for a in self.attention]}

    def plot(self) -> Picture:
        """The timeline picture (probability and attention per frame)."""
        import tempfile

        from roadscene2vec.viz.explain_plots import plot_timeline

        with tempfile.TemporaryDirectory(prefix="rs2v-plot-") as tmp:
            path = plot_timeline(self.frame_index, self.frame_prob, Path(tmp) / "timeline.png",
                                 attention=self.attention, threshold=self.threshold, title=self.clip_id)
            return Picture(path.read_bytes())

    def _repr_png_(self) -> bytes:
        return self.plot().data

    def __repr__(self) -> str:
        return f"Prediction(clip={self.clip_id!r}, risk_prob={self.risk_prob:.3f}, label={self.label})"


def _single(source: Any) -> bool:
    from roadscene2vec.train.predict import is_clip_folder

    if isinstance(source, str | Path):
        return is_clip_folder(source)
    return hasattr(source, "frames")


class Model:
    """A checkpoint loaded for use (:func:`roadscene2vec.load_model`).

    Args:
        module: The ``torch.nn.Module`` (eval mode).
        meta: Its ``CheckpointMeta``.
        config: Its training config.
        source: Where it was loaded from.
    """

    def __init__(self, module: Any, meta: Any, config: Any, source: str = "") -> None:
        self.module, self.meta, self.config, self.source = module, meta, config, source

    @property
    def task(self) -> str:
        """Training task (``sequence_classification``, ``collision_prediction`` ...)."""
        return self.meta.task

    @property
    def threshold(self) -> float:
        """Decision threshold of the training config."""
        return float(self.config.training.threshold)

    def _inputs(self, source: Any, clip_ids: Sequence[str] | None):
        from roadscene2vec.explain.inputs import open_inputs

        return open_inputs((self.module, self.meta, self.config), source, clip_ids=clip_ids)

    def predict(self, source: Any, *, clip_ids: Sequence[str] | None = None) -> Prediction | list[Prediction]:
        """Predict a clip (``types.Clip`` or clip folder) or many (a list of clips, a dataset, a store).

        Returns:
            One :class:`Prediction` for a single clip, else a list in clip order.
        """
        from roadscene2vec.explain import tables
        from roadscene2vec.explain.outputs import run_model
        from roadscene2vec.explain.timeline import probability_over_time
        from roadscene2vec.train.runtime import run_settings

        out = []
        with self._inputs(source, clip_ids) as inputs, run_settings(self.config):
            for i, o in enumerate(run_model(self.module, inputs.batches())):
                nodes = tables.node_rows(o, inputs.store.graphs(o.clip_id), inputs.store.node_kinds)
                out.append(Prediction(
                    clip_id=o.clip_id, risk_prob=o.clip_prob, label=int(o.clip_prob >= self.threshold),
                    frame_index=o.frame_index, frame_prob=probability_over_time(self.module, inputs.dataset[i], o),
                    attention=o.attention, frame_embeddings=o.frame_embeddings, clip_embedding=o.clip_embedding,
                    node_scores=nodes, threshold=self.threshold,
                ))  # fmt: skip
        return out[0] if _single(source) and len(out) == 1 else out

    def explain(self, source: Any, out: str | Path, *, clip_ids: Sequence[str] | None = None, top_k: int = 3):
        """Write explanations (CSVs, pictures, index) as ``rs2v explain`` does; returns them per clip."""
        from roadscene2vec.explain.report import explain_all
        from roadscene2vec.train.runtime import run_settings

        with self._inputs(source, clip_ids) as inputs, run_settings(self.config):
            return explain_all(inputs, out, top_k=top_k)

    def embed(self, source: Any, *, level: str = "clip", clip_ids: Sequence[str] | None = None):
        """Embedding table (``pyarrow.Table``) of the clips or frames, as ``rs2v embed`` writes it."""
        from roadscene2vec.explain.embed import embedding_table
        from roadscene2vec.train.runtime import run_settings

        with self._inputs(source, clip_ids) as inputs, run_settings(self.config):
            return embedding_table(inputs, level)  # type: ignore[arg-type]

    def __repr__(self) -> str:
        return f"Model({self.meta.model_name}, task={self.task}, source={self.source!r})"
