"""Experiment figures (matplotlib object API on the Agg canvas, written atomically).

* ``plots/bars-<task>.png``: one panel per metric; per dataset a group of bars (one per model
  column) at the mean test value over the splits, error bars ± one sample standard deviation.
* ``plots/roc/<cell id with "__">.png``: the test ROC curve of every split of a cell (thin) and
  their mean on a common false-positive-rate grid (thick).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from roadscene2vec.util.atomic import atomic_path


def _figure(width_in: float, height_in: float):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in), dpi=100)
    FigureCanvasAgg(fig)
    return fig


def _save(fig, path: Path) -> Path:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", bbox_inches="tight")
    return path


def bar_chart(path: Path, task: str, table: dict[str, Any]) -> Path:
    """Grouped bars with error bars for every metric of one task table (see ``results.task_tables``)."""
    metrics = [m for m in table["metrics"] if table["rows"].get(m)]
    columns = table["columns"]
    fig = _figure(max(4.0, 3.2 * len(metrics)), 3.4)
    width = 0.8 / max(1, len(columns))
    for k, key in enumerate(metrics):
        ax = fig.add_subplot(1, len(metrics), k + 1)
        datasets = list(table["rows"][key])
        x = np.arange(len(datasets))
        for j, column in enumerate(columns):
            stats = [table["rows"][key][d].get(column, {}) for d in datasets]
            mean = np.array([s.get("mean") if s.get("mean") is not None else np.nan for s in stats])
            std = np.array([s.get("std") if s.get("std") is not None else 0.0 for s in stats])
            ax.bar(x + (j - (len(columns) - 1) / 2) * width, mean, width, yerr=std, capsize=3, label=column)
        ax.set_xticks(x, datasets, rotation=20, fontsize=8)
        ax.set_title(table["labels"].get(key, key), fontsize=9)
        if key in ("roc_auc", "accuracy", "f1", "average_precision"):
            ax.set_ylim(0.0, 1.0)
        elif key == "mcc":
            ax.set_ylim(-1.0, 1.0)
        ax.grid(axis="y", alpha=0.3)
    if metrics:
        fig.axes[0].legend(fontsize=7, loc="lower left")
    fig.suptitle(f"{task}: test metrics, mean ± std over splits", fontsize=10)
    return _save(fig, path)


def roc_overlay(path: Path, title: str, curves: list[dict[str, list[float]]], aucs: list[float]) -> Path | None:
    """Overlaid ROC curves of a cell's splits and their mean; ``None`` without any curve."""
    curves = [c for c in curves if c]
    if not curves:
        return None
    fig = _figure(4.2, 4.0)
    ax = fig.add_subplot(1, 1, 1)
    for i, curve in enumerate(curves):
        ax.plot(curve["fpr"], curve["tpr"], lw=0.8, alpha=0.5, label=f"split {i}" if len(curves) <= 10 else None)
    grid = np.asarray(curves[0]["fpr"])
    mean = np.mean([np.interp(grid, c["fpr"], c["tpr"]) for c in curves], axis=0)
    finite = [a for a in aucs if a is not None and np.isfinite(a)]
    label = f"mean (AUC {np.mean(finite):.3f} ± {np.std(finite, ddof=1) if len(finite) > 1 else 0.0:.3f})" \
        if finite else "mean"
    ax.plot(grid, mean, lw=2.2, color="black", label=label)
    ax.plot([0, 1], [0, 1], ls="--", lw=0.8, color="grey")
    ax.set_xlabel("false positive rate")
    ax.set_ylabel("true positive rate")
    ax.set_title(title, fontsize=8)
    ax.legend(fontsize=7, loc="lower right")
    return _save(fig, path)


def cell_roc(out: Path, cell_id: str, results: list[dict[str, Any]], curve_key: str = "test_roc",
             metrics_key: str = "test") -> Path | None:
    """The ROC overlay of one cell's finished runs (``plots/roc/<cell id>.png``)."""
    runs = sorted(results, key=lambda r: r["split"])
    curves = [(r.get("curves") or {}).get(curve_key) for r in runs]
    aucs = [((r.get("metrics") or {}).get(metrics_key) or {}).get("roc_auc") for r in runs]
    name = cell_id.replace("/", "__").replace("@", "_")
    return roc_overlay(out / "plots" / "roc" / f"{name}.png", cell_id, curves, aucs)
