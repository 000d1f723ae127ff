"""Pictures of an explanation: a frame graph coloured by node score, and a clip's timeline.

Pure renderers: arrays in, a PNG out. Scores use matplotlib's ``YlOrRd`` colormap (pale yellow
= low, dark red = high), as the original's use-case-5 drawings did.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from roadscene2vec.types.graph import FrameGraph
from roadscene2vec.util import atomic
from roadscene2vec.viz.figure import new_figure, save_png

#: Fill of nodes without a score (dropped by pooling).
UNSCORED = "#f5f5f5"


def score_color(score: float, low: float = 0.0, high: float = 1.0) -> str:
    """``#rrggbb`` of ``score`` on ``YlOrRd`` between ``low`` and ``high``."""
    from matplotlib import colormaps, colors

    span = high - low
    level = 0.5 if span <= 0 or math.isnan(score) else min(1.0, max(0.0, (score - low) / span))
    return colors.to_hex(colormaps["YlOrRd"](0.1 + 0.85 * level))  # the ends are white / near black


def draw_scored_frame(graph: FrameGraph, scores: Mapping[int, float], out: str | Path, *,
                      node_kinds: Sequence[str], relations: Sequence[str],
                      relation_colors: Mapping[str, str] | None = None, title: str | None = None) -> dict[int, str]:
    """Draw ``graph`` with each scored node filled by its score (others pale grey) into a PNG.

    Args:
        graph: The frame graph.
        scores: Frame-local node row -> score (SAGPool: tanh of the attention logit, in (-1, 1);
            the colours span the frame's min..max).
        out: ``.png`` / ``.svg`` file.
        node_kinds, relations, relation_colors: Vocabularies and colours of the store.
        title: Drawing title.

    Returns:
        Node row -> fill colour used.
    """
    from roadscene2vec.viz.graph_draw import to_dot

    values = [v for v in scores.values() if not math.isnan(v)]
    low, high = (min(values), max(values)) if values else (0.0, 1.0)
    fills = {row: (score_color(scores[row], low, high) if row in scores and not math.isnan(scores[row]) else UNSCORED)
             for row in range(graph.num_nodes)}
    notes = {row: f"score {s:.3f}" for row, s in scores.items() if not math.isnan(s)}
    source = to_dot(graph, node_kinds=node_kinds, relations=relations, relation_colors=relation_colors,
                    title=title, node_colors=fills, node_notes=notes)
    _render(source, Path(out))
    return fills


def _render(source: str, out: Path) -> None:
    import graphviz

    fmt = out.suffix.lower().lstrip(".") or "png"
    try:
        data = graphviz.Source(source, engine="dot").pipe(format=fmt)
    except graphviz.ExecutableNotFound as exc:
        raise RuntimeError("Graphviz's `dot` is needed for scored drawings; install the graphviz package") from exc
    atomic.write_bytes(out, data)


def plot_timeline(frame_index: np.ndarray, prob: np.ndarray, out: str | Path, *, attention: np.ndarray | None,
                  prob_name: str = "P(risky)", label: int = -1, collision_frame: int = -1,
                  threshold: float = 0.5, title: str = "") -> Path:
    """Attention and predicted probability per frame, label and collision frame marked, as a PNG.

    Args:
        frame_index: Source frame numbers ``[T]`` (x axis).
        prob: Predicted probability per frame ``[T]`` in ``[0, 1]``.
        out: PNG file.
        attention: Temporal attention per frame ``[T]`` (bars), or ``None``.
        prob_name: Legend of ``prob``.
        label: Clip label (1 risky, 0 safe, -1 unknown), shown in the title.
        collision_frame: Source frame number of the collision (-1: none), a vertical line.
        threshold: Decision threshold, a dashed line.
        title: Title prefix (clip id).
    """
    fig, ax = new_figure(8, 3.6)
    x = np.asarray(frame_index)
    if attention is not None:
        width = 0.8 * (float(np.min(np.diff(x))) if x.size > 1 else 1.0)
        ax.bar(x, attention, width=width, color="#fdae61", alpha=0.8, label="temporal attention")
    ax.plot(x, prob, color="#b2182b", marker="o", ms=3, lw=2, label=prob_name)
    ax.axhline(threshold, color="#555555", ls="--", lw=1, label=f"threshold {threshold:g}")
    if collision_frame >= 0:
        ax.axvline(collision_frame, color="black", lw=2, label=f"collision (frame {collision_frame})")
    names = {1: "risky", 0: "safe", -1: "unlabelled"}
    ax.set_title(f"{title}  label: {names.get(label, label)}".strip())
    ax.set_xlabel("frame")
    ax.set_ylim(0, 1.05)
    ax.legend(loc="upper left", fontsize=8)
    return save_png(fig, out)
