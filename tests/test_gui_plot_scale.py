"""The strip plots at any size (issue 18): box plots per strip above a threshold, the
outlier layer, a robust default y range with edge arrows, the legend and block labels
outside the data, views reset when another project opens.

One window for the file; the threshold is lowered with monkeypatch so that the
126-image sample is drawn as a large block would be.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import copy_sample, module_window
from PySide6.QtCore import QPointF, Qt

from dgcalib_gui.gui import plot_stats
from dgcalib_gui.gui.plot_layers import MarkerSample

TIMEOUT = 15000


@pytest.fixture(scope="module")
def window(qapp):
    yield from module_window()


def open_and_run(qtbot, window, path):
    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT) as blocker:
        assert window.open_project(path, run_calibration=True)
    qtbot.waitUntil(lambda: not window.angle_plot.prerender_pending(), timeout=TIMEOUT)
    assert window.errors == []
    return blocker.args[0].result


@pytest.fixture(scope="module")
def sample(tmp_path_factory):
    return copy_sample(tmp_path_factory.mktemp("sample"))


def shown(qtbot, window, path):
    """The result of ``path`` in the window, opened only when another project is shown."""
    out = window.output
    if window.project is None or window.project.path != path or out is None \
            or out.result is None or window.angle_plot.distribution:
        return open_and_run(qtbot, window, path)
    return out.result


def flight_rank(time_s: np.ndarray) -> np.ndarray:
    order = np.lexsort((np.arange(time_s.size), time_s))
    rank = np.empty(time_s.size)
    rank[order] = np.arange(time_s.size)
    return rank


def tukey(v: np.ndarray):
    """Quartiles, median and Tukey whiskers (1.5 IQR) of one strip's values: a reference."""
    q1, med, q3 = np.quantile(v, [0.25, 0.5, 0.75])
    iqr = q3 - q1
    inside = v[(v >= q1 - 1.5 * iqr) & (v <= q3 + 1.5 * iqr)]
    return q1, med, q3, inside.min(), inside.max()


@pytest.fixture(scope="module")
def gross_project(tmp_path_factory):
    """The sample with one image's omega 1.5° off: a gross outlier."""
    path = copy_sample(tmp_path_factory.mktemp("gross"))
    at = path.with_name("at_eo.txt")
    lines = at.read_text().splitlines()
    k = next(i for i, line in enumerate(lines) if line.startswith("02007 "))
    parts = lines[k].split()
    parts[4] = f"{float(parts[4]) + 1.5:.6f}"
    lines[k] = " ".join(parts)
    at.write_text("\n".join(lines) + "\n")
    return path


def test_below_the_threshold_every_image_is_a_point(qtbot, window, sample):
    res = shown(qtbot, window, sample)
    plot = window.angle_plot
    assert res.image_id.size < plot_stats.DISTRIBUTION_MIN_IMAGES
    assert not plot.distribution and plot.boxes[0].boxes().shape[0] == 0
    points = np.flatnonzero(res.used_in_strip & ~res.outlier)
    for k in range(3):
        np.testing.assert_array_equal(plot.drawn_images(k), points)
        assert plot.points[k].getData()[0].size == points.size


def test_the_outlier_layer_hides_and_shows(qtbot, window, sample):
    res = shown(qtbot, window, sample)
    plot = window.angle_plot
    outliers = np.flatnonzero(res.outlier & ~res.excluded)
    assert outliers.size == 3
    i = int(outliers[0])
    assert plot.outlier_items[0].getData()[0].size == 3
    pos = plot.scene_pos_of(i, 0)
    assert plot.image_at(pos) == i
    sample = next(s for s, _ in plot.legend.items if isinstance(s, MarkerSample)
                  and s.item is plot.outlier_layer)

    class Click:
        def button(self):
            return Qt.MouseButton.LeftButton

        def accept(self):
            pass

    sample.mouseClickEvent(Click())  # the legend entry, as a click on it
    assert not plot.outlier_layer.isVisible()
    assert not any(item.isVisible() for item in plot.outlier_items)
    assert plot.image_at(pos) != i  # a hidden marker cannot be picked
    for item in plot.edge_marker_items:  # nor drawn as an arrow at the edge
        above, below, _ = item.edge_points()
        assert not np.any(item._kind[np.r_[above, below]] == 0)
    sample.mouseClickEvent(Click())
    assert plot.outlier_layer.isVisible() and all(i.isVisible() for i in plot.outlier_items)
    assert plot.image_at(pos) == i


def test_legend_and_block_labels_are_outside_the_data(qtbot, window, sample):
    res = shown(qtbot, window, sample)
    b = np.degrees(res.block_angles_rad)
    for plot in (window.angle_plot, window.residual_plot):
        legend = plot.legend.sceneBoundingRect()
        assert legend.height() > 5 and legend.width() > 50
        for p in plot.panels:
            assert not legend.intersects(p.getViewBox().sceneBoundingRect())
    plot = window.angle_plot
    for k, name in enumerate(("ex", "ey", "ez")):
        assert plot.block_label(k) == f"block {name} = {b[k]:.6f}°"
        label = plot.panels[k].titleLabel.sceneBoundingRect()
        assert label.height() > 5
        for p in plot.panels:
            assert not label.intersects(p.getViewBox().sceneBoundingRect())
    assert window.residual_plot.block_label(0) is None
    texts = [label.text for _, label in plot.legend.items]
    assert texts[:3] == ["outlier", "forced in", "excluded"]


def test_above_the_threshold_each_strip_is_a_box(qtbot, window, sample, monkeypatch):
    monkeypatch.setattr(plot_stats, "DISTRIBUTION_MIN_IMAGES", 50)
    res = open_and_run(qtbot, window, sample)
    plot = window.angle_plot
    assert plot.distribution
    si = res.strip_index
    rank = flight_rank(res.time_s)
    deg = np.degrees(res.angles_rad)
    for k in range(3):
        rows = plot.boxes[k].boxes()
        assert rows.shape == (len(res.strips), 7)
        fliers = []
        for s in range(len(res.strips)):
            member = res.used_in_strip & (si == s)
            v = deg[member, k]
            np.testing.assert_allclose(rows[s, 2:], tukey(v), rtol=0, atol=1e-12)
            # the box is drawn over its own strip's images (centred on their x extent)
            x = rank[si == s]
            assert 0.5 * (rows[s, 0] + rows[s, 1]) == pytest.approx(0.5 * (x.min() + x.max()))
            assert x.min() - 0.5 < rows[s, 0] < rows[s, 1] < x.max() + 0.5
            q1, _, q3, lo, hi = tukey(v)
            out = np.flatnonzero(member)[(v < lo) | (v > hi)]
            fliers += list(out[~res.included[out]])
        # the points drawn are the values beyond the whiskers, nothing else
        assert sorted(plot.drawn_images(k).tolist()) == sorted(fliers)
        assert plot.points[k].getData()[0].size == len(fliers)
        assert len(fliers) < 0.2 * res.image_id.size
    # the strips' boxes differ between the panels: not one component drawn three times
    assert not np.allclose(plot.boxes[0].boxes()[:, 3], plot.boxes[1].boxes()[:, 3])
    # a strip switched off: its box is faded (style = colour), the others full
    enabled = np.ones(len(res.strips), bool)
    enabled[2] = False
    plot.set_strip_enabled(enabled)
    styles = plot.boxes[0]._box_style
    assert styles[2] == 2 and all(styles[s] == 14 + s for s in (0, 1, 3))
    plot.set_strip_enabled(np.ones(len(res.strips), bool))


def test_a_gross_outlier_is_an_arrow_at_the_edge(qtbot, window, gross_project):
    res = open_and_run(qtbot, window, gross_project)
    plot = window.angle_plot
    g = int(np.flatnonzero(res.image_id == "02007")[0])
    deg = np.degrees(res.angles_rad[g])
    assert res.outlier[g]
    k = int(np.argmax(np.abs(deg - np.degrees(res.block_angles_rad))))  # the panel it is off in
    used = np.degrees(res.angles_rad[res.used, k])
    y0, y1 = plot.panels[k].getViewBox().viewRange()[1]
    # the range: the used images' 0.5 .. 99.5 % (and the block value), 15 % wider each side
    lo, hi = np.quantile(used, [0.005, 0.995])
    blk = np.degrees(res.block_angles_rad[k])
    lo, hi = min(lo, blk), max(hi, blk)
    np.testing.assert_allclose([y0, y1], [lo - 0.15 * (hi - lo), hi + 0.15 * (hi - lo)],
                               rtol=0, atol=1e-12)
    assert y1 - y0 < 0.5 * abs(deg[k] - np.median(used))
    assert not y0 <= deg[k] <= y1
    item = plot.edge_marker_items[k]
    above, below, _ = item.edge_points()
    x_edge = item.getData()[0][above if deg[k] > y1 else below]
    rank = flight_rank(res.time_s)
    assert rank[g] in x_edge  # an arrow at its x, at the edge it is beyond
    # auto range (the view's "A" button) shows it as itself: the arrow goes
    plot.panels[k].getViewBox().autoRange()
    y0, y1 = plot.panels[k].getViewBox().viewRange()[1]
    assert y0 <= deg[k] <= y1
    above, below, _ = item.edge_points()
    assert rank[g] not in item.getData()[0][np.r_[above, below]]


def _ranges(window) -> list:
    out = [p.getViewBox().viewRange() for p in window.angle_plot.panels]
    return out + [window.plan_view.plot_item.getViewBox().viewRange()]


def _zoom(vb) -> None:
    """What a wheel zoom does: a new range, announced as the user's."""
    vb.scaleBy((0.3, 0.3), center=QPointF(*[np.mean(r) for r in vb.viewRange()]))
    vb.sigRangeChangedManually.emit(vb.state["mouseEnabled"])


def test_views_reset_when_another_project_opens(qtbot, window, tmp_path):
    b = copy_sample(tmp_path, "oeepe_c1_10000")
    a = copy_sample(tmp_path, "oeepe_c1_two_heights")
    window.tabs.setCurrentIndex(2)  # the plan view shown: its range is worked out
    open_and_run(qtbot, window, b)
    window.tabs.setCurrentIndex(0)
    qtbot.waitUntil(lambda: not window.angle_plot.prerender_pending())
    fresh = _ranges(window)
    open_and_run(qtbot, window, a)
    assert window.results.tabs.tabText(1) == "Blocks (2)"
    for p in window.angle_plot.panels + [window.plan_view.plot_item]:
        _zoom(p.getViewBox())
    zoomed = _ranges(window)
    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT):
        assert window.open_project(b, run_calibration=True)
        assert window.results.tabs.tabText(1) == "Blocks"  # not the last project's count
    window.tabs.setCurrentIndex(2)
    qtbot.waitUntil(lambda: not window.plan_view.prerender_pending())
    plan = window.plan_view  # its legend beside the data too
    assert not plan.legend.sceneBoundingRect().intersects(
        plan.plot_item.getViewBox().sceneBoundingRect())
    assert plan.legend.sceneBoundingRect().width() > 50
    window.tabs.setCurrentIndex(0)
    qtbot.waitUntil(lambda: not window.angle_plot.prerender_pending())
    got = _ranges(window)
    for g, want, old in zip(got[:3], fresh[:3], zoomed[:3]):  # the angle panels: exactly
        np.testing.assert_allclose(g, want, rtol=1e-9, atol=1e-12)
        assert not np.allclose(g, old)
    # the plan view (aspect locked: its range also follows when the widget got its size)
    span = np.ptp(np.asarray(fresh[3]), axis=1)[:, None]
    assert np.all(np.abs(np.asarray(got[3]) - fresh[3]) < 0.01 * span)
    assert np.all(np.abs(np.asarray(zoomed[3]) - fresh[3]) > 0.2 * span)
