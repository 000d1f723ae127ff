"""Explanation tables: node scores and temporal attention per frame, and the original's clip row.

Column meanings are documented in ``docs/explain.md``. Where the original tool's use-case-5 CSV
had a column (``safe_level``, ``risk_level``, ``prediction``, ``label``, ``folder_name``,
``attn_weights``, ``node_attns_score``) the same name and meaning is used.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from roadscene2vec.explain.outputs import ClipOutputs

NODE_COLUMNS = ("folder_name", "frame", "position", "node_id", "kind", "score", "kept")
ATTENTION_COLUMNS = ("folder_name", "frame", "position", "timestamp_s", "attn_weights", "risk_prob", "label",
                     "collision_frame")
CLIP_COLUMNS = ("folder_name", "safe_level", "risk_level", "prediction", "label", "risk_prob", "collision",
                "collision_frame", "attn_weights", "node_attns_score")


def node_rows(outputs: ClipOutputs, graphs: Any, node_kinds: Sequence[str]) -> list[dict[str, Any]]:
    """One row per node of every frame: its pooling score and whether pooling kept it.

    Args:
        outputs: The clip's outputs.
        graphs: The clip's ``GraphBatch`` (node ids and kinds, same rows as the model's input).
        node_kinds: Node vocabulary.

    Returns:
        Rows with :data:`NODE_COLUMNS`; ``score`` is NaN for nodes pooling dropped (and for
        every node of a model without pooling, where ``kept`` is True for all).
    """
    n = int(graphs.node_ptr[-1])
    score = np.full(n, math.nan)
    kept = np.ones(n, bool) if outputs.node_rows is None else np.zeros(n, bool)
    if outputs.node_rows is not None:
        score[outputs.node_rows] = outputs.node_scores
        kept[outputs.node_rows] = True
    rows = []
    for t in range(graphs.num_frames):
        for r in range(int(graphs.node_ptr[t]), int(graphs.node_ptr[t + 1])):
            rows.append({"folder_name": outputs.clip_id, "frame": int(graphs.frame_index[t]), "position": t,
                         "node_id": graphs.node_ids[r], "kind": node_kinds[int(graphs.node_kind[r])],
                         "score": float(score[r]), "kept": bool(kept[r])})
    return rows


def attention_rows(outputs: ClipOutputs, risk_prob: np.ndarray) -> list[dict[str, Any]]:
    """One row per frame: temporal attention (NaN without an attention head) and P(positive) over time.

    Args:
        outputs: The clip's outputs.
        risk_prob: P(positive) at every frame ``[T]`` (``explain.timeline.probability_over_time``).
    """
    attention = outputs.attention if outputs.attention is not None else np.full(outputs.num_frames, math.nan)
    return [{"folder_name": outputs.clip_id, "frame": int(outputs.frame_index[t]), "position": t,
             "timestamp_s": round(float(outputs.timestamp_s[t]), 6), "attn_weights": float(attention[t]),
             "risk_prob": float(risk_prob[t]), "label": outputs.y_clip, "collision_frame": outputs.collision_frame}
            for t in range(outputs.num_frames)]


def clip_row(outputs: ClipOutputs, nodes: list[dict[str, Any]], threshold: float) -> dict[str, Any]:
    """The clip's row in the original's layout (plus ``risk_prob``, ``collision``, ``collision_frame``).

    ``safe_level``/``risk_level`` are the two log-probabilities, ``attn_weights`` is
    ``{frame: weight}`` and ``node_attns_score`` is ``{frame: ["node_id:score", ...]}`` (kept
    nodes, highest score first), both as JSON.
    """
    attention = {} if outputs.attention is None else {
        int(f): round(float(w), 6) for f, w in zip(outputs.frame_index, outputs.attention, strict=True)}
    scored: dict[int, list[str]] = {}
    for row in sorted((r for r in nodes if r["kept"] and not math.isnan(r["score"])), key=lambda r: -r["score"]):
        scored.setdefault(row["frame"], []).append(f"{row['node_id']}:{row['score']:.4f}")
    return {"folder_name": outputs.clip_id, "safe_level": round(float(outputs.log_prob[0]), 6),
            "risk_level": round(float(outputs.log_prob[1]), 6), "prediction": int(outputs.clip_prob >= threshold),
            "label": outputs.y_clip, "risk_prob": round(outputs.clip_prob, 6), "collision": outputs.collision,
            "collision_frame": outputs.collision_frame, "attn_weights": json.dumps(attention),
            "node_attns_score": json.dumps(dict(sorted(scored.items())))}


def to_csv(rows: list[dict[str, Any]], columns: Sequence[str]) -> str:
    """CSV text with a header (NaN written as an empty field)."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(columns), lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: ("" if isinstance(v, float) and math.isnan(v) else v) for k, v in row.items()})
    return buffer.getvalue()
