"""Issue 18 review in a real window: small bugs found there, each pinned by a test.

One window for the file (module fixture), offscreen.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import copy_sample
from PySide6.QtCore import QEventLoop, QTimer
from PySide6.QtWidgets import QApplication

from dgcalib_gui.gui.main_window import MainWindow


def wait_for(signal, action, timeout_ms: int = 15000) -> None:
    """Do ``action`` and wait for ``signal``."""
    got: list = []
    loop = QEventLoop()
    signal.connect(lambda *a: (got.append(a), loop.quit()))
    action()
    if not got:
        QTimer.singleShot(timeout_ms, loop.quit)
        loop.exec()
    assert got, "timed out"


@pytest.fixture(scope="module")
def window(qapp):
    w = MainWindow(remember_layout=False)
    w.show()
    QApplication.processEvents()
    w.rerun_timer.setInterval(0)
    yield w
    w.runner.abandon()
    w.setWindowModified(False)
    w.close()
    w.deleteLater()
    QApplication.processEvents()


def test_window_fits_a_laptop_screen_with_a_usable_tree(window):
    """The Cameras tab's heading and Fig. 6's options row made the window at least
    1534 px wide: on a 1600 px screen the project tree got 70 px ("Pr...")."""
    assert window.minimumSizeHint().width() <= 1100
    assert window.results_dock.minimumSizeHint().width() <= 450
    assert window.centralWidget().minimumSizeHint().width() <= 600
    window.resize(1400, 900)
    window._default_docks()
    QApplication.processEvents()
    assert window.width() == 1400
    assert window.tree_dock.width() >= 250


def test_a_refused_field_names_its_range_once(qapp):
    """The tooltip of a refused value said "(allowed: > 0.00 σ)" and again, on its own
    line, "allowed: > 0.00 σ"."""
    from dgcalib_gui.gui.range_spin import RangeSpinBox

    box = RangeSpinBox(2, 0.5, " σ", "Outlier threshold k", key="outliers.k")
    box.setToolTip("The rule's k")
    box.lineEdit().setText("-5")
    tip = box.toolTip()
    assert tip.startswith("Outlier threshold k: -5.00 is refused (allowed: > 0.00 σ)")
    assert tip.count("allowed") == 1 and "The rule's k" in tip
    box.lineEdit().setText("2.5")
    assert box.toolTip() == "The rule's k\nallowed: > 0.00 σ"  # valid: the range shown
    box.deleteLater()


def test_open_folder_that_nothing_opens_says_so(window, tmp_path, monkeypatch):
    """"Open folder" after an export, on a desktop without a file manager: the click
    did nothing on screen (Qt's "Unable to detect a launcher" went to stderr only)."""
    from PySide6.QtGui import QDesktopServices

    from dgcalib_gui.gui import feedback
    from dgcalib_gui.gui.message_bar import WARNING

    opened: list = []
    monkeypatch.setattr(QDesktopServices, "openUrl",
                        staticmethod(lambda url: opened.append(url.toLocalFile()) or False))
    bar = window.message_bar
    bar.clear()
    files = [tmp_path / "cal.json", tmp_path / "cal.summary.txt"]
    msg = feedback.show_written(window, "Calibration exported", files, "calibration")
    (label, open_folder), = msg.links
    assert label == "Open folder"
    open_folder()
    assert opened == [str(tmp_path)]
    warning = bar._messages[-1]
    assert warning.level == WARNING and str(tmp_path) in warning.text
    bar.clear()


@pytest.fixture(scope="module")
def calibrated(window, tmp_path_factory):
    """The window with a copy of the two-heights sample, calibrated."""
    path = copy_sample(tmp_path_factory.mktemp("rev18"), "oeepe_c1_two_heights")
    wait_for(window.resultApplied, lambda: window.open_project(path, run_calibration=True))
    return window


def test_a_successful_export_replaces_its_failure_in_the_bar(calibrated, tmp_path,
                                                             monkeypatch):
    """EO export onto an input (refused, red), then to a good file: the red "Cannot
    export the exterior orientation" stayed above "Exterior orientation exported"."""
    from dgcalib_gui.gui import use_calibration
    from dgcalib_gui.gui.message_bar import CRITICAL, SUCCESS

    w = calibrated
    bar = w.message_bar
    bar.clear()
    target = [str(w.project.input_files()[0])]
    monkeypatch.setattr(MainWindow, "ask_save_path",
                        classmethod(lambda cls, *a: target[0]))
    monkeypatch.setattr(MainWindow, "ask_eo_options", classmethod(
        lambda cls, *a, **k: {"format": "opk", "frame": "grid", "apply_shifts": False}))
    assert use_calibration.export_eo_interactive(w) is None  # an input: refused
    assert [(m.level, m.title) for m in bar.messages()] == [
        (CRITICAL, "Cannot export the exterior orientation")]
    target[0] = str(tmp_path / "eo.opk.txt")
    assert use_calibration.export_eo_interactive(w) is not None
    assert [(m.level, m.title) for m in bar.messages()] == [
        (SUCCESS, "Exterior orientation exported")]
    assert (tmp_path / "eo.opk.txt").stat().st_size > 0
    bar.clear()


def test_opening_a_project_without_a_run_forgets_the_zoom(calibrated, tmp_path):
    """File > Open Sample (no run) after zooming: the empty plots kept the last
    project's zoomed ranges until Run."""
    w = calibrated
    boxes = [p.getViewBox() for p in w.angle_plot.panels] + [w.plan_view.plot_item.getViewBox()]
    for vb in boxes:  # a wheel zoom, as the user's
        vb.scaleBy((0.2, 0.2))
        vb.sigRangeChangedManually.emit(vb.state["mouseEnabled"])
    zoomed = [vb.viewRange() for vb in boxes]
    other = copy_sample(tmp_path, "oeepe_c1_5000")
    wait_for(w.resultApplied, lambda: w.open_project(other))
    QApplication.processEvents()
    assert w.output is None or w.output.result is None  # not calibrated
    for vb, old in zip(boxes, zoomed):
        assert vb.viewRange() != old
    for p in w.angle_plot.panels + w.residual_plot.panels + [w.plan_view.plot_item]:
        assert all(p.getViewBox().autoRangeEnabled())  # (x linked: none switched off)
    # then run, Fig. 6 not shown meanwhile: shown, it spans its images (not 0..1)
    w.tabs.setCurrentIndex(0)
    wait_for(w.resultApplied, w.run_calibration)
    w.tabs.setCurrentIndex(1)
    QApplication.processEvents()
    x = w.residual_plot.data.x
    for p in w.residual_plot.panels:
        lo, hi = p.getViewBox().viewRange()[0]
        assert lo <= x.min() and hi >= x.max() and hi - lo < 2 * np.ptp(x)
    w.tabs.setCurrentIndex(0)


def test_the_bar_cuts_a_long_warning_between_words(qapp):
    """late_events.dgcal: the bar showed "dt = +31.6 +- 0.… …" (cut inside 0.9)."""
    from types import SimpleNamespace

    from dgcalib_gui.gui import feedback
    from dgcalib_gui.gui.message_bar import MessageBar

    head = "the strips' mean projection-centre residuals reverse: an event delay, dt = "
    warning = head + "x" * (feedback.FIRST_WARNING_CHARS - 13 - len(head)) + " +31.6 +- 0.9 ms"
    assert warning.index("0.9") < feedback.FIRST_WARNING_CHARS - 1 < len(warning)
    result = SimpleNamespace(diagnostics=[], warnings=[warning, "image 99001 left out"])
    out = SimpleNamespace(result=result, warnings=[],
                          data=SimpleNamespace(report=SimpleNamespace(warnings=[])))
    bar = MessageBar()
    text = feedback.show_run_warnings(SimpleNamespace(message_bar=bar), out).text
    assert text.endswith(" +31.6 +-… …"), text  # the number whole, or not at all
    assert "0." not in text
    bar.deleteLater()


def test_a_rig_result_leaves_the_plots_their_width(window):
    """The five-head rig: the block box's note ("camera N (the reference head; every
    head in Cameras), method ...") did not wrap: the Results dock took ~700 px and the
    plots ~370 ("Angular differences per image (pape")."""
    from conftest import sample_project

    wait_for(window.resultApplied,
             lambda: window.open_project(sample_project("oeepe_rig_5heads"), True))
    assert window.results.method_label.text().startswith("camera N (the reference head")
    assert window.results_dock.minimumSizeHint().width() <= 450
    window.resize(1400, 900)
    window._default_docks()
    QApplication.processEvents()
    assert window.centralWidget().width() >= 550


def test_a_rigs_legend_fits_its_plot(window):
    """Nine legend entries (four markers, five cameras) in pyqtgraph's fixed six columns:
    at a plot ~500 px wide "camera F" was cut at the edge."""
    from conftest import sample_project

    if window.project is None or window.project.path != sample_project("oeepe_rig_5heads"):
        wait_for(window.resultApplied,
                 lambda: window.open_project(sample_project("oeepe_rig_5heads"), True))
    plot = window.angle_plot
    window.tabs.setCurrentIndex(0)
    assert len(plot.legend.items) == 9
    for width in (1000, 1600):
        window.resize(width, 900)
        window._default_docks()
        QApplication.processEvents()
        assert plot.legend.sceneBoundingRect().right() <= plot.width()
    assert plot.legend.columnCount >= 5  # wide: not one entry a row
