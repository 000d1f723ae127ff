"""The shared matplotlib helpers of viz/: Agg figures, cropped bytes, closed afterwards."""

from __future__ import annotations

import matplotlib.pyplot as plt

from roadscene2vec.viz.figure import figure_bytes, new_figure, save_png

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def test_new_figure_has_the_asked_size_in_pixels():
    fig, ax = new_figure(2.0, 1.5, dpi=50)
    assert tuple(fig.get_size_inches()) == (2.0, 1.5) and fig.dpi == 50 and ax in fig.axes
    plt.close(fig)


def test_figure_bytes_closes_the_figure():
    fig, ax = new_figure(2.0, 1.5)
    ax.plot([0, 1], [0, 1])
    assert figure_bytes(fig).startswith(PNG_MAGIC)
    assert not plt.fignum_exists(fig.number)
    fig, _ = new_figure(2.0, 1.5)
    assert figure_bytes(fig, "svg").lstrip().startswith(b"<?xml")


def test_save_png_writes_the_file(tmp_path):
    fig, ax = new_figure(2.0, 1.5)
    ax.plot([0, 1], [1, 0])
    out = save_png(fig, tmp_path / "plot.png")
    assert out == tmp_path / "plot.png" and out.read_bytes().startswith(PNG_MAGIC)
    assert [p.name for p in tmp_path.iterdir()] == ["plot.png"]  # no temporary file left behind
