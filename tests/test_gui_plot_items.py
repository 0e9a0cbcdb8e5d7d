"""The plot items: thinning points to one per (style, cell), layers drawn before the paint."""

from __future__ import annotations

import numpy as np
import pytest

from dgcalib_gui.gui.plot_items import thin_to_cells


def _reference(ix, iy, st):
    key = (st.astype(np.int64) << 42) + ((iy - iy.min()) << 21) + (ix - ix.min())
    return np.unique(key, return_index=True)[1]


@pytest.mark.parametrize("n, w, h, n_styles", [(100_000, 300, 100, 14), (100_000, 300, 100, 28),
                                               (1_000, 600, 200, 28), (20_000, 600, 200, 28),
                                               (50, 5, 5, 3), (5_000, 1, 1, 2), (1, 1, 1, 1)])
def test_thin_to_cells_is_the_first_point_of_each_style_and_cell(n, w, h, n_styles):
    rng = np.random.default_rng(n + w)
    ix = rng.integers(-w // 2, w - w // 2, n)
    iy = rng.integers(0, h, n)
    st = rng.integers(0, n_styles, n)
    st[st == n_styles // 2] = 0  # a style left out
    got = thin_to_cells(ix, iy, st, n_styles)
    assert np.array_equal(got, _reference(ix, iy, st))


def test_thin_to_cells_empty():
    empty = np.zeros(0, np.int64)
    assert thin_to_cells(empty, empty, empty.astype(np.intp), 4).size == 0


# ---- layers: drawn once, copied by the paints; the same pixels as drawing straight ----
def _series_plot(qtbot, n=20_000, seed=3):
    from dgcalib_gui.gui.plot_data import SeriesData
    from dgcalib_gui.gui.plots import StripSeriesPlot

    plot = StripSeriesPlot(("ex", "ey", "ez"), "°", "test", show_block=True, digits=6)
    qtbot.addWidget(plot)
    plot.resize(600, 640)
    plot.show()
    qtbot.waitExposed(plot)
    rng = np.random.default_rng(seed)
    strip = np.repeat(np.arange(n // 100), 100)
    values = rng.normal(0.0, 1.0, (n, 3)) + strip[:, None] % 7
    outlier = np.arange(0, n, 997)
    points = np.setdiff1d(np.arange(n), outlier)
    s = strip.max() + 1
    lo = np.arange(s) * 100.0
    mean = np.stack([np.bincount(strip, values[:, k]) / 100 for k in range(3)], axis=1)
    data = SeriesData(np.arange(n, dtype=float), values, points, outlier, np.zeros(0, int),
                      lo, lo + 99, mean, np.full((s, 3), 0.5), np.zeros(3),
                      [np.zeros((0, 4))] * 3, "image (in flight order)")
    plot.set_series(data, strip, np.ones(s, bool))
    return plot, strip


def test_a_plot_draws_its_layers_a_panel_per_turn_then_paints_once(qtbot):
    from dgcalib_gui.gui import plot_items

    plot, strip = _series_plot(qtbot)
    assert plot.prerender_pending() and not plot.updatesEnabled()  # the paint is held
    qtbot.waitUntil(lambda: not plot.prerender_pending())
    assert plot.updatesEnabled()
    drawn = []
    original = plot_items.StyledPoints._draw
    try:
        plot_items.StyledPoints._draw = lambda self, *a: drawn.append(self) or original(self, *a)
        plot.repaint()  # the layers are up to date: the paint only copies them
    finally:
        plot_items.StyledPoints._draw = original
    assert drawn == []
    # switching a strip off holds the paint again and draws the layers anew
    enabled = np.ones(strip.max() + 1, bool)
    enabled[0] = False
    plot.set_strip_enabled(enabled)
    assert plot.prerender_pending() and not plot.updatesEnabled()
    qtbot.waitUntil(lambda: not plot.prerender_pending())
    assert plot.updatesEnabled()


def test_a_layer_looks_like_drawing_straight(qtbot):
    from PySide6.QtGui import QImage, QPainter

    plot, _ = _series_plot(qtbot)
    qtbot.waitUntil(lambda: not plot.prerender_pending())
    for item in (plot.points[1], plot.means[1], plot.outlier_items[1]):
        t = item.deviceTransform(plot.viewportTransform())
        size = plot.viewport().size()
        layered = QImage(size, QImage.Format.Format_ARGB32_Premultiplied)
        straight = QImage(size, QImage.Format.Format_ARGB32_Premultiplied)
        for img in (layered, straight):
            img.fill(0xFFFFFFFF)
        assert item._layer_for(t, 1.0, plot)
        p = QPainter(layered)
        p.drawImage(item._layer_pos, item._layer)
        p.end()
        p = QPainter(straight)
        p.setRenderHints(plot.renderHints())
        p.setTransform(t)
        item._draw(p, 1.0)
        p.end()
        a = np.frombuffer(layered.constBits(), np.uint8).reshape(size.height(), -1)
        b = np.frombuffer(straight.constBits(), np.uint8).reshape(size.height(), -1)
        assert (a != 255).sum() > 100  # something was drawn
        d = np.abs(a.astype(int) - b.astype(int))
        assert d.max() <= 4 and (d > 1).mean() < 1e-3  # rounding of the compositing


def test_markers_draw_every_flagged_point(qtbot):
    from PySide6.QtGui import QColor

    from dgcalib_gui.gui.plot_items import StyledPoints

    marker = StyledPoints([(QColor("red"), QColor("red"))], size=11, symbol="x", thin=False)
    x = np.zeros(5000)  # all on one pixel: a thinned item would keep one
    marker.setData(x, x)
    assert marker.getData()[0].size == 5000 and not marker.thin


def test_an_svg_export_draws_the_markers_as_vector_symbols(qtbot, tmp_path):
    plot, _ = _series_plot(qtbot)
    qtbot.waitUntil(lambda: not plot.prerender_pending())
    n_markers = sum(item.getData()[0].size for item in plot.outlier_items)
    path = tmp_path / "angles.svg"
    plot.export(path)
    text = path.read_text()
    assert n_markers > 30
    assert text.count("<path") >= n_markers  # one symbol each, not one image
