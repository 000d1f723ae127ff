"""2-D projection plot of embeddings, coloured by a label or a category."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from roadscene2vec.util import atomic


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
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 5.2), dpi=110)
    cats = [str(v) for v in values]
    palette = plt.get_cmap("tab10")
    for i, cat in enumerate(sorted(set(cats))):
        mask = np.array([c == cat for c in cats])
        ax.scatter(xy[mask, 0], xy[mask, 1], s=18, color=palette(i % 10), label=f"{cat} ({int(mask.sum())})",
                   alpha=0.8, edgecolors="none")
    ax.legend(title=color_by, fontsize=8, loc="best")
    ax.set_title(title)
    ax.set_xticks([])
    ax.set_yticks([])
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", bbox_inches="tight")
    plt.close(fig)
    atomic.write_bytes(out, buffer.getvalue())
    return Path(out)
