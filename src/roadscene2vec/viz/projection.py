"""2-D projection plot of embeddings, coloured by a label or a category."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from roadscene2vec.viz.figure import new_figure, save_png


def plot_projection(xy: np.ndarray, values: Sequence, out: str | Path, *, color_by: str,
                    title: str = "") -> Path:
    """Scatter ``xy`` ``[M, 2]`` coloured by ``values`` ``[M]`` (categories, one legend entry each).

    Args:
        xy: Projected points ``[M, 2]`` (unitless).
        values: Category of each point (label, scenario, collision ...).
        out: PNG file.
        color_by: Name of the colouring, in the legend title.
        title: Figure title.
    """
    from matplotlib import colormaps

    fig, ax = new_figure(6.4, 5.2)
    cats = [str(v) for v in values]
    palette = colormaps["tab10"]
    for i, cat in enumerate(sorted(set(cats))):
        mask = np.array([c == cat for c in cats])
        ax.scatter(xy[mask, 0], xy[mask, 1], s=18, color=palette(i % 10), label=f"{cat} ({int(mask.sum())})",
                   alpha=0.8, edgecolors="none")
    ax.legend(title=color_by, fontsize=8, loc="best")
    ax.set_title(title)
    ax.set_xticks([])
    ax.set_yticks([])
    return save_png(fig, out)
