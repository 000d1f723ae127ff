"""The matplotlib set-up and output that every renderer of :mod:`roadscene2vec.viz` shares.

Renderers draw through pyplot on the Agg backend, so they work without a display; matplotlib is
imported only when a figure is made.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

from roadscene2vec.util import atomic


def new_figure(width_in: float, height_in: float, *, dpi: int = 110) -> tuple[Any, Any]:
    """A pyplot figure and its axes, ``width_in`` x ``height_in`` [inch] at ``dpi`` [pixel/inch]."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt.subplots(figsize=(width_in, height_in), dpi=dpi)


def figure_bytes(fig: Any, fmt: str = "png") -> bytes:
    """The figure as ``fmt`` (``png``, ``svg``, ``pdf``), cropped to its content, then closed.

    Closing matters: pyplot keeps every figure it made alive until it is closed.
    """
    import matplotlib.pyplot as plt

    buffer = io.BytesIO()
    fig.savefig(buffer, format=fmt, bbox_inches="tight")
    plt.close(fig)
    return buffer.getvalue()


def save_png(fig: Any, out: str | Path) -> Path:
    """Write the figure to the PNG file ``out`` atomically (see :func:`figure_bytes`); return its path."""
    atomic.write_bytes(out, figure_bytes(fig, "png"))
    return Path(out)
