"""sweep-report figures: a box-plot title that fits, heat-map labels readable on every cell."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("matplotlib")

from auvguide.sweep.report import _box_plot, _heatmap  # noqa: E402


def _luminance(rgb):
    lin = [c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4 for c in rgb[:3]]
    return 0.2126 * lin[0] + 0.7152 * lin[1] + 0.0722 * lin[2]


def _contrast(a, b):
    la, lb = sorted((_luminance(a), _luminance(b)), reverse=True)
    return (la + 0.05) / (lb + 0.05)


@pytest.mark.parametrize("laws", [["afxtlos"], ["alos", "afxtlos"], ["los", "ilos", "alos", "afxtlos", "tvld-afxtlos"]])
def test_box_plot_title_lies_inside_the_figure(tmp_path, laws):
    rng = np.random.default_rng(3)
    runs = pd.DataFrame({"law": np.repeat(laws, 20), "rmse_cross_track_m": rng.random(20 * len(laws))})
    fig = _box_plot(runs, "rmse_cross_track_m", laws, tmp_path / "box.png")
    assert (tmp_path / "box.png").stat().st_size > 0
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()  # the same constrained layout as the saved file
    r = canvas.get_renderer()
    fb = fig.bbox
    tb = fig.axes[0].title.get_window_extent(r)
    assert fb.x0 - 0.5 <= tb.x0 and tb.x1 <= fb.x1 + 0.5 and tb.y1 <= fb.y1 + 0.5, (tb, fb)
    assert "n = " in fig.axes[0].get_title()


def test_heatmap_labels_have_contrast_on_every_cell(tmp_path):
    xs, ys = [0.5, 1.0, 2.0, 4.0], [10.0, 20.0, 40.0]
    rows = [{"law": "afxtlos", "k1": x, "Delta": y, "rmse_cross_track_m": x * y} for x in xs for y in ys]
    df = pd.DataFrame(rows)
    fig = _heatmap(df, "rmse_cross_track_m", ["afxtlos"], ("k1", "Delta"), df, tmp_path / "heat.png")
    ax = fig.axes[0]
    im = ax.images[0]
    texts = [t for t in ax.texts if t.get_text() != "n/a"]
    assert len(texts) == len(xs) * len(ys)
    grid = im.get_array()
    worst = min(_contrast(im.cmap(im.norm(grid[int(t.get_position()[1]), int(t.get_position()[0])])),
                          __import__("matplotlib").colors.to_rgba(t.get_color())) for t in texts)
    # every label at least WCAG's 3:1 for large/bold text against its own cell (white on yellow was ~1.1:1)
    assert worst >= 3.0, worst
    colours = {t.get_color() for t in texts}
    assert colours == {"black", "white"}  # the scale spans bright and dark cells here
