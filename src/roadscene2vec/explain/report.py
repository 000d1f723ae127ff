"""Write the explanation of every clip: CSVs, scored frame drawings, a timeline and an index.

Layout of the output folder::

    explanations.csv            one row per clip (the original's use-case-5 columns, docs/explain.md)
    index.md, index.html        every clip: prediction, label, timeline, most attended frames
    <clip>/node_scores.csv      frame, node id, kind, pooling score, kept
    <clip>/attention.csv        temporal attention and P(positive) per frame
    <clip>/timeline.png         attention and probability over the clip, label and collision marked
    <clip>/frame_<n>.png        scene graph of an attended frame, nodes coloured by score (YlOrRd)
"""

from __future__ import annotations

import html
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from roadscene2vec.explain import tables
from roadscene2vec.explain.inputs import ModelInputs
from roadscene2vec.explain.outputs import ClipOutputs, run_model
from roadscene2vec.explain.timeline import probability_over_time
from roadscene2vec.util.atomic import write_text


@dataclass
class ClipExplanation:
    """Files and numbers of one explained clip (paths relative to the output folder)."""

    clip_id: str
    row: dict[str, Any]
    timeline: str
    frames: list[str] = field(default_factory=list)
    node_scores: str = ""
    attention: str = ""


def _scores_of(nodes: list[dict[str, Any]], graphs: Any, position: int) -> dict[int, float]:
    start = int(graphs.node_ptr[position])
    return {i - start: r["score"] for i, r in enumerate(nodes)
            if r["position"] == position and r["kept"] and not math.isnan(r["score"])}


def explain_clip(inputs: ModelInputs, clip_index: int, outputs: ClipOutputs, out: Path, *,
                 top_k: int = 3) -> ClipExplanation:
    """Write the files of one clip into ``out/<clip id>/``."""
    from roadscene2vec.viz.explain_plots import draw_scored_frame, plot_timeline

    store, clip_id = inputs.store, outputs.clip_id
    folder = out / clip_id
    folder.mkdir(parents=True, exist_ok=True)
    graphs = store.graphs(clip_id)
    nodes = tables.node_rows(outputs, graphs, store.node_kinds)
    prob = probability_over_time(inputs.model, inputs.dataset[clip_index], outputs)
    write_text(folder / "node_scores.csv", tables.to_csv(nodes, tables.NODE_COLUMNS))
    write_text(folder / "attention.csv", tables.to_csv(tables.attention_rows(outputs, prob), tables.ATTENTION_COLUMNS))
    threshold = inputs.config.training.threshold
    prob_name = "P(collision)" if outputs.per_frame else "P(risky) so far"
    plot_timeline(outputs.frame_index, prob, folder / "timeline.png", attention=outputs.attention,
                  prob_name=prob_name, label=outputs.y_clip, collision_frame=outputs.collision_frame,
                  threshold=threshold, title=clip_id)
    explanation = ClipExplanation(clip_id, tables.clip_row(outputs, nodes, threshold), f"{clip_id}/timeline.png",
                                  node_scores=f"{clip_id}/node_scores.csv", attention=f"{clip_id}/attention.csv")
    colors = dict(store.extraction.relation_colors)
    for position in outputs.most_attended(top_k):
        frame = int(outputs.frame_index[position])
        weight = "" if outputs.attention is None else f", attention {outputs.attention[position]:.3f}"
        draw_scored_frame(graphs.frame(position), _scores_of(nodes, graphs, position), folder / f"frame_{frame}.png",
                          node_kinds=store.node_kinds, relations=store.relations, relation_colors=colors,
                          title=f"{clip_id} frame {frame}{weight}")
        explanation.frames.append(f"{clip_id}/frame_{frame}.png")
    return explanation


def explain_all(inputs: ModelInputs, out: str | Path, *, top_k: int = 3, batch_size: int = 16,
                progress: Callable[[str], None] | None = None) -> list[ClipExplanation]:
    """Explain every clip of ``inputs`` into ``out`` (see the module docstring).

    Args:
        inputs: Model and clips (``explain.open_inputs``).
        out: Output folder (created).
        top_k: Most attended frames drawn per clip.
        batch_size: Clips per forward pass.
        progress: Called with each clip id once it is written.

    Returns:
        One :class:`ClipExplanation` per clip, in order.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    done = []
    for i, outputs in enumerate(run_model(inputs.model, inputs.batches(batch_size))):
        done.append(explain_clip(inputs, i, outputs, out, top_k=top_k))
        if progress is not None:
            progress(outputs.clip_id)
    write_text(out / "explanations.csv", tables.to_csv([d.row for d in done], tables.CLIP_COLUMNS))
    write_text(out / "index.md", index_markdown(done, inputs))
    write_text(out / "index.html", index_html(done, inputs))
    return done


def _summary(d: ClipExplanation) -> str:
    names = {1: "risky", 0: "safe", -1: "unlabelled"}
    coll = "" if d.row["collision_frame"] < 0 else f", collision at frame {d.row['collision_frame']}"
    return f"P(positive) {d.row['risk_prob']:.3f}, predicted {d.row['prediction']}, label {names.get(d.row['label'])}{coll}"


def index_markdown(done: list[ClipExplanation], inputs: ModelInputs) -> str:
    """Markdown index of the explained clips."""
    lines = [f"# Explanations: {inputs.meta.model_name} ({inputs.meta.task})", "",
             "Node colours: pooling score (YlOrRd, pale = low, red = high; grey = dropped by pooling). "
             "Columns: see docs/explain.md.", ""]
    for d in done:
        lines += [f"## {d.clip_id}", "", _summary(d), "", f"![timeline]({d.timeline})", ""]
        lines += [f"![{Path(f).stem}]({f})" for f in d.frames]
        lines += ["", f"[node scores]({d.node_scores}) · [attention]({d.attention})", ""]
    return "\n".join(lines)


def index_html(done: list[ClipExplanation], inputs: ModelInputs) -> str:
    """Self-contained HTML index (images by relative path)."""
    esc = html.escape
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>Explanations</title></head><body>"
             f"<h1>Explanations: {esc(inputs.meta.model_name)} ({esc(inputs.meta.task)})</h1>"
             "<p>Node colours: pooling score (YlOrRd, pale = low, red = high; grey = dropped by pooling).</p>"]
    for d in done:
        parts.append(f"<h2>{esc(d.clip_id)}</h2><p>{esc(_summary(d))}</p><img src='{esc(d.timeline)}' width='640'><br>")
        parts += [f"<img src='{esc(f)}' width='420'>" for f in d.frames]
        parts.append(f"<p><a href='{esc(d.node_scores)}'>node scores</a> · <a href='{esc(d.attention)}'>attention</a></p>")
    parts.append("</body></html>")
    return "\n".join(parts)
