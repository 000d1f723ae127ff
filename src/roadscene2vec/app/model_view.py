"""The model view: risk, per-frame probabilities, temporal attention and pooling scores of a clip.

The numbers are those ``rs2v explain`` writes (one computation, two views): the model runs
through :func:`roadscene2vec.explain.run_model`, then :func:`~roadscene2vec.explain.tables.node_rows`,
:func:`~roadscene2vec.explain.probability_over_time`, :func:`~roadscene2vec.explain.tables.attention_rows`
and :func:`~roadscene2vec.explain.tables.clip_row` turn its outputs into the same rows as the
explanation CSVs; here they are sent as JSON instead of written to files.
"""

from __future__ import annotations

import math
import threading
from pathlib import Path
from typing import Any


def _finite(value: float) -> float | None:
    return None if value is None or not math.isfinite(value) else round(float(value), 6)


class ModelView:
    """A checkpoint loaded once, and the explanation of each clip computed on first request.

    Args:
        checkpoint: Checkpoint or run folder.
        store: Store folder the clips' graphs are read from; ``None`` extracts each clip folder
            on the fly with the checkpoint's extraction config.
    """

    def __init__(self, checkpoint: Path, store: Path | None) -> None:
        from roadscene2vec.explain import load_model_checkpoint

        self.checkpoint = Path(checkpoint)
        self.store = store
        self.loaded = load_model_checkpoint(checkpoint)
        self._lock = threading.Lock()  # one forward pass at a time (torch threads are shared)
        self._cache: dict[str, dict[str, Any]] = {}

    def info(self) -> dict[str, Any]:
        """Model name, task, threshold and checkpoint folder."""
        _, meta, config = self.loaded
        return {"model": meta.model_name, "task": meta.task, "threshold": config.training.threshold,
                "per_frame": bool(config.per_frame), "checkpoint": self.checkpoint.name}

    def explain(self, clip_id: str, folder: Path) -> dict[str, Any]:
        """The model view of one clip (cached).

        Raises:
            KeyError: The store has no graphs of the clip.
        """
        with self._lock:
            if clip_id not in self._cache:
                self._cache[clip_id] = self._compute(clip_id, folder)
            return self._cache[clip_id]

    def _compute(self, clip_id: str, folder: Path) -> dict[str, Any]:
        from roadscene2vec.explain import open_inputs, probability_over_time, run_model, tables
        from roadscene2vec.store import SceneGraphStore

        model, _, config = self.loaded
        if self.store is not None and clip_id not in SceneGraphStore(self.store):
            raise KeyError(f"clip {clip_id!r}: the store has no graphs of it (extract it, or trimmed away)")
        source = self.store if self.store is not None else folder
        with open_inputs(self.loaded, source, clip_ids=[clip_id]) as inputs:
            (outputs,) = list(run_model(model, inputs.batches(1)))
            graphs = inputs.store.graphs(clip_id)
            nodes = tables.node_rows(outputs, graphs, inputs.store.node_kinds)
            prob = probability_over_time(model, inputs.dataset[0], outputs)
            frames = tables.attention_rows(outputs, prob)
            row = tables.clip_row(outputs, nodes, config.training.threshold)
        scores: dict[str, dict[str, Any]] = {}
        for r in nodes:
            scores.setdefault(str(r["frame"]), {})[r["node_id"]] = {"score": _finite(r["score"]), "kept": r["kept"]}
        return {
            "clip_id": clip_id, **self.info(),
            "risk_prob": _finite(outputs.clip_prob), "prediction": row["prediction"], "label": row["label"],
            "has_attention": outputs.attention is not None, "has_pooling": outputs.node_rows is not None,
            "prob_name": "P(collision)" if outputs.per_frame else "P(risky) so far",
            "frames": [{"frame": f["frame"], "attention": _finite(f["attn_weights"]), "prob": _finite(f["risk_prob"])}
                       for f in frames],
            "node_scores": scores,
        }
