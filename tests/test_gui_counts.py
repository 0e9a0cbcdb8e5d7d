"""Honest counts and states (issue 18): a strip switched off, its outlier faded and not
counted, a forced-in outlier with its own marker, status words that fit their column.

One window for the file, on a copy of the 126-image sample (9 strips of 14).
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from conftest import copy_sample, module_window
from PySide6.QtCore import Qt

from dgcalib_gui.gui.plot_layers import MarkerSample
from dgcalib_gui.gui.project_tree import STATUS_TIPS

TIMEOUT = 15000
CHECK = Qt.ItemDataRole.CheckStateRole


@pytest.fixture(scope="module")
def window(qapp, tmp_path_factory):
    for w in module_window():
        w.project_path = copy_sample(tmp_path_factory.mktemp("counts"))
        yield w


def wait_result(qtbot, window, edit):
    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT) as blocker:
        assert edit()
    assert window.errors == []
    return blocker.args[0].result


def counts_of(window) -> dict:
    """The numbers of the results dock's counts line, by their words."""
    text = re.sub(r"<[^>]+>", "", window.results.counts_label.text())
    found = {"matched": r"(\d+) images matched", "used": r"(\d+) used",
             "outliers": r"(\d+) outliers", "excluded": r"(\d+) excluded",
             "off": r"(\d+) off with their (\d+) strips? off", "forced": r"\((\d+) forced in\)"}
    out = {}
    for key, pattern in found.items():
        m = re.search(pattern, text)
        out[key] = None if m is None else tuple(int(g) for g in m.groups())
    return out


def flight_rank(time_s: np.ndarray) -> np.ndarray:
    order = np.lexsort((np.arange(time_s.size), time_s))
    rank = np.empty(time_s.size)
    rank[order] = np.arange(time_s.size)
    return rank


def test_a_strip_off_is_counted_and_its_outlier_faded(qtbot, window):
    res = wait_result(qtbot, window, lambda: window.open_project(window.project_path, True))
    c = counts_of(window)
    assert c["matched"] == (126,) and c["off"] is None and c["outliers"] == (3,)
    # a strip with an outlier, switched off from the tree
    sid = str(res.strip[np.flatnonzero(res.outlier)[0]])
    s = [st.id for st in res.strips].index(sid)
    res = wait_result(qtbot, window, lambda: window.tree_model.setData(
        window.tree_model.strip_index_of(s), Qt.CheckState.Unchecked, CHECK))
    in_strip = res.strip == sid
    assert in_strip.sum() == 14 and res.outlier[in_strip].any()  # still flagged in it
    others = np.count_nonzero(res.outlier & ~in_strip)
    c = counts_of(window)
    assert c["off"] == (14, 1)
    assert c["outliers"] == (others,) and others < res.n_outliers
    assert c["used"] == (int(res.used.sum()),) == (126 - 14 - others,)  # the partition
    assert c["excluded"] == (0,)
    assert f"{others} outliers)" in window.log.toPlainText().splitlines()[-1]
    # the plots: its outlier drawn faded (style 0), the others full (style 1)
    data = window.output.plots.angles
    faded = in_strip[data.outlier]
    assert faded.any() and not faded.all()
    for k in range(3):
        np.testing.assert_array_equal(window.angle_plot.outlier_items[k].styles(), ~faded)
    plan = window.plan_view
    np.testing.assert_array_equal(plan.outlier_item.styles(), ~in_strip[plan.data.outlier])
    # the tree: the strip's images say so, in a word and in full
    model = window.tree_model
    i = int(np.flatnonzero(in_strip)[0])
    index = model.index_of_image(i, 1)
    assert index.data() == "strip off"
    assert "its strip is off" in index.data(Qt.ItemDataRole.ToolTipRole)
    strip_row = model.strip_index_of(s, 1)
    assert strip_row.data() == "14 off"  # not "14/14": none is in the block estimate
    assert "none in the block estimate" in strip_row.data(Qt.ItemDataRole.ToolTipRole)
    assert model.strip_index_of((s + 1) % 9, 1).data().endswith("/14")
    # on again: counted as before
    wait_result(qtbot, window, lambda: model.setData(model.strip_index_of(s),
                                                     Qt.CheckState.Checked, CHECK))
    assert counts_of(window)["off"] is None and counts_of(window)["outliers"] == (3,)
    assert window.angle_plot.outlier_items[0].styles().tolist() == [1, 1, 1]


def test_a_forced_in_outlier_has_its_own_marker(qtbot, window):
    if window.output is None or window.output.result is None:
        wait_result(qtbot, window, lambda: window.open_project(window.project_path, True))
    res = window.output.result
    i = int(np.flatnonzero(res.outlier)[1])
    image_id = str(res.image_id[i])
    model = window.tree_model
    res = wait_result(qtbot, window, lambda: model.set_image_checked(i, True))
    assert window.project.image_override(image_id) == "include"
    assert res.outlier[i] and res.included[i] and res.used[i]
    plot = window.angle_plot
    rank = flight_rank(res.time_s)
    deg = np.degrees(res.angles_rad[i])
    for k in range(3):
        x, y = plot.forced_items[k].getData()
        np.testing.assert_allclose(np.c_[x, y], [[rank[i], deg[k]]], rtol=0, atol=1e-12)
        xo, yo = plot.outlier_items[k].getData()
        assert xo.size == 2 and rank[i] not in xo  # no longer a rejected cross
    assert plot.forced_items[0].specs[-1][0] == "d" and plot.outlier_items[0].specs[-1][0] == "x"
    entry = [label.text for sample, label in plot.legend.items
             if isinstance(sample, MarkerSample) and sample.item is plot.forced_layer]
    assert entry == ["forced in"]
    at = window.output.data.obs.at_xyz_m[i]
    np.testing.assert_array_equal(np.c_[window.plan_view.forced_item.getData()],
                                  [[at[0], at[1]]])
    c = counts_of(window)
    assert c["outliers"] == (3,) and c["forced"] == (1,) and c["used"] == (124,)
    index = model.index_of_image(i, 1)
    assert index.data() == "forced in"
    # the tree's icon: the plots' open green diamond, not the outlier's red disc
    from dgcalib_gui.gui.colors import forced_icon, outlier_icon

    deco = Qt.ItemDataRole.DecorationRole
    assert model.index_of_image(i, 0).data(deco).cacheKey() == forced_icon().cacheKey()
    other = int(np.flatnonzero(res.outlier & ~res.included)[0])
    assert model.index_of_image(other, 0).data(deco).cacheKey() == outlier_icon().cacheKey()
    assert forced_icon().cacheKey() != outlier_icon().cacheKey()
    assert "forced in (images.include): used" in index.data(Qt.ItemDataRole.ToolTipRole)
    # every status word fits its column (no "outlier, forc...")
    fm = window.tree.fontMetrics()
    width = window.tree.columnWidth(1)
    for word in STATUS_TIPS:
        assert fm.horizontalAdvance(word) + 12 <= width, word
