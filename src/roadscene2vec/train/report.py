"""Reports: ``metrics.json``, ``roc.png``, ``pr.png``, ``confusion.png``, ``predictions.csv`` and
a short ``report.md``, written atomically into one folder (with the resolved config beside them).

Figures use matplotlib's object API on the Agg canvas (no pyplot state, no display needed).
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from roadscene2vec.train.metrics import pr_points, roc_points
from roadscene2vec.train.predictions import Predictions
from roadscene2vec.util.atomic import atomic_path, write_json, write_text

#: Rows of the Markdown metrics table, in order.
TABLE_METRICS = ("roc_auc", "average_precision", "accuracy", "balanced_accuracy", "mcc", "f1",
                 "precision", "recall", "fpr", "fnr", "loss")


def _fmt(value: Any) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "n/a"
    if isinstance(value, float):
        return f"{value:.4f}"
    return str(value)


def _figure(width_in: float = 4.5, height_in: float = 4.0):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in), dpi=110)
    FigureCanvasAgg(fig)
    return fig, fig.add_subplot(1, 1, 1)


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    return path


def plot_roc(prob: np.ndarray, labels: np.ndarray, path: Path, *, title: str = "ROC curve") -> Path:
    """ROC curve PNG (a note instead of a curve when only one class is present)."""
    fig, ax = _figure()
    roc = roc_points(prob, labels)
    if roc is None:
        ax.text(0.5, 0.5, "ROC undefined:\nonly one class present", ha="center", va="center")
    else:
        from sklearn.metrics import auc

        ax.plot(roc["fpr"], roc["tpr"], lw=2, label=f"AUC = {auc(roc['fpr'], roc['tpr']):.3f}")
        ax.legend(loc="lower right")
    ax.plot([0, 1], [0, 1], ls="--", color="grey", lw=1)
    ax.set(xlim=(0, 1), ylim=(0, 1.02), xlabel="false positive rate", ylabel="true positive rate", title=title)
    return _save(fig, path)


def plot_pr(prob: np.ndarray, labels: np.ndarray, path: Path, *, title: str = "Precision-recall curve") -> Path:
    """Precision-recall curve PNG, with the positive share as the chance level."""
    fig, ax = _figure()
    pr = pr_points(prob, labels)
    if pr is None:
        ax.text(0.5, 0.5, "PR curve undefined:\nno positive labels", ha="center", va="center")
    else:
        ax.step(pr["recall"], pr["precision"], where="post", lw=2)
        ax.axhline(float(np.mean(labels)), ls="--", color="grey", lw=1, label="chance")
        ax.legend(loc="lower left")
    ax.set(xlim=(0, 1), ylim=(0, 1.02), xlabel="recall", ylabel="precision", title=title)
    return _save(fig, path)


def plot_confusion(confusion: Sequence[Sequence[int]], path: Path, *, class_names: Sequence[str] = ("safe", "risky"),
                   title: str = "Confusion matrix") -> Path:
    """Confusion-matrix PNG (rows true class, columns predicted), counts and row shares."""
    matrix = np.asarray(confusion, dtype=np.int64)
    fig, ax = _figure(4.2, 3.8)
    rows = matrix.sum(axis=1, keepdims=True)
    share = np.divide(matrix, rows, out=np.zeros(matrix.shape), where=rows > 0)
    ax.imshow(share, cmap="Blues", vmin=0, vmax=1)
    for (i, j), count in np.ndenumerate(matrix):
        ax.text(j, i, f"{count}\n({share[i, j]:.0%})", ha="center", va="center",
                color="white" if share[i, j] > 0.5 else "black")
    ax.set(xticks=[0, 1], yticks=[0, 1], xticklabels=class_names, yticklabels=class_names,
           xlabel="predicted", ylabel="true", title=title)
    return _save(fig, path)


def _predictions_csv(pred: Predictions) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    if pred.per_frame:
        writer.writerow(["clip_id", "frame_index", "prob", "label"])
        for g in range(len(pred.prob)):
            writer.writerow([pred.clip_ids[pred.frame_clip[g]], int(pred.frame_index[g]),
                             f"{pred.prob[g]:.6f}", int(pred.target[g])])
    else:
        writer.writerow(["clip_id", "prob", "label"])
        for c, clip_id in enumerate(pred.clip_ids):
            writer.writerow([clip_id, f"{pred.prob[c]:.6f}", int(pred.target[c])])
    return buffer.getvalue()


def metrics_table(sections: Mapping[str, Mapping[str, Any]], names: Sequence[str] = TABLE_METRICS) -> str:
    """Markdown table with one column per section (``validation``, ``test``, ...)."""
    heads = list(sections)
    lines = ["| metric | " + " | ".join(heads) + " |", "|---" * (len(heads) + 1) + "|"]
    for name in names:
        if any(name in sections[h] for h in heads):
            lines.append(f"| {name} | " + " | ".join(_fmt(sections[h].get(name)) for h in heads) + " |")
    lead = {h: sections[h]["lead_time"] for h in heads if sections[h].get("lead_time")}
    for key in ("mean_lead_time_s", "median_lead_time_s", "alarm_rate", "false_alarm_rate"):
        if lead:
            lines.append(f"| {key} | " + " | ".join(_fmt(lead.get(h, {}).get(key)) for h in heads) + " |")
    lines.append("| n (items) | " + " | ".join(_fmt(sections[h].get("n")) for h in heads) + " |")
    return "\n".join(lines)


def write_report(out_dir: str | Path, *, sections: Mapping[str, Mapping[str, Any]], predictions: Predictions | None = None,
                 title: str = "roadscene2vec report", config_yaml: str | None = None,
                 transfer: Sequence[Mapping[str, Any]] | None = None, folds: Sequence[Mapping[str, Any]] | None = None,
                 notes: Sequence[str] = (), extra: Mapping[str, Any] | None = None) -> dict[str, Path]:
    """Write a report folder.

    Args:
        out_dir: Folder (created).
        sections: Metrics dicts (``score_predictions`` output) by name; the last one is drawn.
        predictions: Predictions behind the last section (curves, confusion, ``predictions.csv``).
        title: Heading of ``report.md``.
        config_yaml: Resolved config text, saved as ``config.yaml``.
        transfer: Rows of ``evaluate.transfer_table`` (original vs transfer metrics).
        folds: Per-fold metrics (cross-validation).
        notes: Lines for a "Notes" section.
        extra: More JSON for ``metrics.json``.

    Returns:
        Name -> path of every file written.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files: dict[str, Path] = {}
    last = list(sections)[-1]
    payload: dict[str, Any] = {"title": title, "metrics": dict(sections), **dict(extra or {})}
    if predictions is not None:
        payload["curves"] = {"roc": roc_points(predictions.prob, predictions.target),
                             "pr": pr_points(predictions.prob, predictions.target)}
        files["roc"] = plot_roc(predictions.prob, predictions.target, out / "roc.png", title=f"ROC ({last})")
        files["pr"] = plot_pr(predictions.prob, predictions.target, out / "pr.png", title=f"Precision-recall ({last})")
        write_text(out / "predictions.csv", _predictions_csv(predictions))
        files["predictions"] = out / "predictions.csv"
    confusion = sections[last].get("confusion")
    if confusion is not None:
        names = ("no alarm", "alarm") if sections[last].get("level") == "frame" else ("safe", "risky")
        files["confusion"] = plot_confusion(confusion, out / "confusion.png", class_names=names,
                                            title=f"Confusion matrix ({last})")
    if transfer is not None:
        payload["transfer"] = list(transfer)
    if folds is not None:
        payload["folds"] = list(folds)
    write_json(out / "metrics.json", json_safe(payload))
    files["metrics"] = out / "metrics.json"
    if config_yaml is not None:
        write_text(out / "config.yaml", config_yaml)
        files["config"] = out / "config.yaml"
    write_text(out / "report.md", _markdown(title, sections, files, transfer, folds, notes))
    files["report"] = out / "report.md"
    return files


def _markdown(title, sections, files, transfer, folds, notes) -> str:
    parts = [f"# {title}", "", "## Metrics", "", metrics_table(sections), ""]
    undefined = {k: v for s in sections.values() for k, v in (s.get("undefined") or {}).items()}
    if undefined:
        parts += ["Undefined metrics (n/a): " + "; ".join(f"{k}: {v}" for k, v in sorted(undefined.items())), ""]
    if transfer:
        parts += ["## Transfer (no adaptation)", "", "| metric | original | transfer | change |", "|---|---|---|---|"]
        parts += [f"| {r['metric']} | {_fmt(r['original'])} | {_fmt(r['transfer'])} | {_fmt(r['change'])} |" for r in transfer]
        parts.append("")
    if folds:
        names = [n for n in ("roc_auc", "accuracy", "balanced_accuracy", "mcc", "f1") if n in folds[0]]
        parts += ["## Folds", "", "| fold | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
        parts += [f"| {i + 1} | " + " | ".join(_fmt(f.get(n)) for n in names) + " |" for i, f in enumerate(folds)]
        parts.append("")
    figures = [f"![{k}]({p.name})" for k, p in files.items() if p.suffix == ".png"]
    if figures:
        parts += ["## Figures", "", *figures, ""]
    if notes:
        parts += ["## Notes", "", *[f"- {n}" for n in notes], ""]
    return "\n".join(parts)


def json_safe(value: Any) -> Any:
    """NaN/inf -> None, numpy scalars -> Python, recursively (JSON without NaN)."""
    if isinstance(value, float):
        return None if math.isnan(value) or math.isinf(value) else value
    if isinstance(value, Mapping):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if isinstance(value, np.generic):
        return json_safe(value.item())
    return value
