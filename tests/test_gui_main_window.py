"""GUI tests of the main window (pytest-qt, offscreen): run, edit, cancel, errors, save.

Each test works on a copy of a sample project in ``tmp_path``; QSettings go to a
temporary folder so the developer's preferences are untouched.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import slow_calibrate
from PySide6.QtCore import QEvent, QPointF, Qt
from PySide6.QtGui import QMouseEvent
from PySide6.QtWidgets import QApplication

from dgcalib_gui.core.calibration import calibrate
from dgcalib_gui.gui import worker
from dgcalib_gui.gui.about import about_text
from dgcalib_gui.gui.main_window import MainWindow
from dgcalib_gui.gui.preferences import app_settings, sample_projects
from dgcalib_gui.io.loader import load_project_data
from dgcalib_gui.io.project import Project

SAMPLE = Path(__file__).resolve().parents[1] / "sample_projects" / "oeepe_c1_5000"
CHECK = Qt.ItemDataRole.CheckStateRole
TIMEOUT = 15000
pytestmark = pytest.mark.usefixtures("private_qsettings")


def engine(path: Path, **changes):
    """The engine's result for the project file, with settings changes applied."""
    project = Project.load(path)
    settings = project.settings()
    for key, value in changes.items():
        if key == "disabled":
            settings.strips.disabled = value
        else:
            setattr(settings, key, value)
    return calibrate(load_project_data(project).obs, settings)


def n_finite(values) -> int:
    return 0 if values is None else int(np.isfinite(np.asarray(values, float)).sum())


def open_and_run(qtbot, window: MainWindow, path: Path):
    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT) as blocker:
        assert window.open_project(path, run_calibration=True)
    return blocker.args[0]


def edit_and_wait(qtbot, window: MainWindow, index, state):
    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT) as blocker:
        assert window.tree_model.setData(index, state, CHECK)
    return blocker.args[0].result


def test_run_shows_the_engine_numbers(qtbot, window, project_path):
    out = open_and_run(qtbot, window, project_path)
    ref = engine(project_path)
    np.testing.assert_allclose(out.result.block_angles_rad, ref.block_angles_rad, atol=1e-12)
    b, s = np.degrees(ref.block_angles_rad), np.degrees(ref.block_sigma_rad)
    assert [label.text() for label in window.results.block_labels] == [f"{v:.6f}" for v in b]
    assert [label.text() for label in window.results.sigma_labels] == [f"{v:.6f}" for v in s]
    rows = window.results.strip_row_texts()
    assert len(rows) == len(ref.strips)
    by_id = {r[0]: r for r in rows}
    for st in ref.strips:
        assert by_id[st.id][5] == f"{np.degrees(st.angles_rad[0]):.6f}"
        assert by_id[st.id][4] == str(st.n_used)
    counts = window.results.counts_label.text()
    assert f"<b>{int(ref.used.sum())}</b> used" in counts
    assert f"{ref.n_outliers}</b> outliers" in counts
    # tree: one row per strip with its estimate
    model = window.tree_model
    assert model.rowCount() == len(ref.strips)
    assert model.index(0, 3).data() == f"{np.degrees(ref.strips[0].angles_rad[0]):.6f}"
    # plots: the block line and the outliers are the engine's
    line = window.angle_plot.block_lines[0]
    assert line.value() == pytest.approx(b[0])
    x_out, _ = window.angle_plot.outlier_items[0].getData()
    assert len(x_out) == int((ref.outlier & ~ref.excluded).sum())
    assert "calibrated" in window.log.toPlainText()
    assert window.actions_["run"].isEnabled() and window.actions_["export"].isEnabled()


def test_uncheck_strip_and_check_again(qtbot, window, project_path):
    open_and_run(qtbot, window, project_path)
    model = window.tree_model
    plot = window.angle_plot
    points_item, block_line = plot.points[0], plot.block_lines[0]
    before = window.output.result
    n_points = n_finite(plot.strip_points(0, 0)[0])  # panel ex, colour of strip 1
    assert n_points > 0
    assert len(plot.means[0].segments(0)) == 1 and n_finite(plot.strip_points(0, 0, True)[0]) == 0

    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT) as blocker:
        assert model.setData(model.index(0, 0), Qt.CheckState.Unchecked, CHECK)
        # the plots restyle at once, before the rerun's result
        assert n_finite(plot.strip_points(0, 0)[0]) == 0
        assert n_finite(plot.strip_points(0, 0, True)[0]) == n_points
    result = blocker.args[0].result
    assert window.project.strips["disabled"] == ["1"]
    assert window.isWindowModified()
    assert model.index(0, 0).data(CHECK) == Qt.CheckState.Unchecked
    ref = engine(project_path, disabled=["1"])
    np.testing.assert_allclose(result.block_angles_rad, ref.block_angles_rad, atol=1e-12)
    assert not np.allclose(result.block_angles_rad, before.block_angles_rad)
    assert window.results.block_labels[0].text() == f"{np.degrees(ref.block_angles_rad[0]):.6f}"
    # the plots changed in place: same items, new data
    assert plot.points[0] is points_item and plot.block_lines[0] is block_line
    assert block_line.value() == pytest.approx(np.degrees(ref.block_angles_rad[0]))
    assert len(plot.means[0].segments(0)) == 0  # no strip mean when it is off
    assert n_finite(plot.strip_points(0, 0)[0]) == 0  # its points are drawn faded
    assert n_finite(plot.strip_points(0, 0, True)[0]) == n_points
    plan = window.plan_view
    assert n_finite(plan.strip_points(0)[0]) == 0 and n_finite(plan.strip_points(0, True)[0]) == 14
    assert "no" in [r[1] for r in window.results.strip_row_texts()]

    result = edit_and_wait(qtbot, window, model.index(0, 0), Qt.CheckState.Checked)
    assert window.project.strips["disabled"] == []
    np.testing.assert_allclose(result.block_angles_rad, before.block_angles_rad, atol=1e-12)
    assert block_line.value() == pytest.approx(np.degrees(before.block_angles_rad[0]))
    assert len(plot.means[0].segments(0)) == 1
    assert n_finite(plot.strip_points(0, 0)[0]) == n_points


def test_toggle_image_from_tree(qtbot, window, project_path):
    open_and_run(qtbot, window, project_path)
    model = window.tree_model
    strip = model.index(0, 0)
    window.tree.expand(strip)
    qtbot.waitUntil(lambda: model.rowCount(strip) > 0)
    index = model.index(0, 0, strip)
    i = model.image_of(index)
    image_id = str(window.output.data.obs.image_id[i])
    assert model.data(index, CHECK) == Qt.CheckState.Checked

    result = edit_and_wait(qtbot, window, index, Qt.CheckState.Unchecked)
    assert window.project.image_override(image_id) == "exclude"
    assert result.excluded[i] and not result.used[i]
    assert model.data(model.index_of_image(i), CHECK) == Qt.CheckState.Unchecked
    x_excl, _ = window.angle_plot.excluded_items[0].getData()
    assert len(x_excl) == 1

    result = edit_and_wait(qtbot, window, model.index_of_image(i), Qt.CheckState.Checked)
    assert window.project.image_override(image_id) is None
    assert result.used[i]


def double_click(qtbot, widget, pos) -> None:
    """What a user's double click sends: press, release, double-click, release.

    (``QTest.mouseDClick`` sends a second press before the double-click event,
    which pyqtgraph's scene reports as a single click.)
    """
    qtbot.mouseClick(widget, Qt.MouseButton.LeftButton, pos=pos)
    left = Qt.MouseButton.LeftButton
    for kind, buttons in ((QEvent.Type.MouseButtonDblClick, left),
                          (QEvent.Type.MouseButtonRelease, Qt.MouseButton.NoButton)):
        event = QMouseEvent(kind, QPointF(pos), QPointF(widget.mapToGlobal(pos)), left, buttons,
                            Qt.KeyboardModifier.NoModifier)
        QApplication.sendEvent(widget, event)


def test_toggle_image_from_plot(qtbot, window, project_path):
    out = open_and_run(qtbot, window, project_path)
    i = int(np.flatnonzero(out.result.outlier)[0])
    image_id = str(out.result.image_id[i])
    plot = window.angle_plot
    # the view ranges settle when the plot is painted
    qtbot.waitUntil(lambda: plot.image_at(plot.scene_pos_of(i, 0)) == i)
    view_pos = plot.mapFromScene(plot.scene_pos_of(i, panel=0))

    qtbot.mouseClick(plot.viewport(), Qt.MouseButton.LeftButton, pos=view_pos)
    qtbot.waitUntil(lambda: window.tree_model.image_of(window.tree.currentIndex()) == i)
    x_sel, _ = plot.selected_items[0].getData()
    assert len(x_sel) == 1
    # the reverse: selecting in the tree marks the point in every plot
    other = int(np.flatnonzero(~out.result.outlier)[3])
    window.tree.setCurrentIndex(window.tree_model.index_of_image(other))
    assert window.plan_view.selected_item.getData()[0][0] == pytest.approx(
        out.data.obs.at_xyz_m[other, 0])

    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT) as blocker:
        double_click(qtbot, plot.viewport(), view_pos)
    assert window.project.image_override(image_id) == "include"
    assert blocker.args[0].result.used[i]
    assert window.tree_model.data(window.tree_model.index_of_image(i), CHECK) == \
        Qt.CheckState.Checked


def test_cancel_a_running_calibration(qtbot, window, project_path, monkeypatch):
    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT):
        window.open_project(project_path)  # load only
    assert window.output.result is None
    monkeypatch.setattr(worker, "calibrate", slow_calibrate)
    with qtbot.waitSignal(window.runner.progressChanged, timeout=TIMEOUT):
        window.actions_["run"].trigger()
    assert not window.actions_["run"].isEnabled()
    assert window.actions_["cancel"].isEnabled()
    assert window.progress.isVisible()
    with qtbot.waitSignal(window.runner.cancelled, timeout=TIMEOUT):
        window.actions_["cancel"].trigger()
    assert window.actions_["run"].isEnabled()
    assert not window.actions_["cancel"].isEnabled()
    assert window.output.result is None
    assert "cancelled" in window.log.toPlainText()


def test_bad_input_file_gives_the_error_dialog(qtbot, window, project_path, errors):
    at = project_path.with_name("at_eo.txt")
    lines = at.read_text().splitlines()
    lines[3] = lines[3].split()[0] + " 608678.97 not-a-number 869.18 0.48 -0.26 -2.87"
    at.write_text("\n".join(lines) + "\n")
    with qtbot.waitSignal(window.runner.errorOccurred, timeout=TIMEOUT):
        window.open_project(project_path, run_calibration=True)
    assert len(errors) == 1
    title, text = errors[0]
    assert "input file" in title
    assert "at_eo.txt" in text and "Line:</b> 4" in text
    assert "at_eo.txt:4" in window.log.toPlainText()
    assert window.actions_["run"].isEnabled()

    broken = project_path.with_name("broken.dgcal")
    broken.write_text('{"dgcalib_project": 1,\n  "crs": }\n')
    assert not window.open_project(broken)
    assert "broken.dgcal" in errors[-1][1] and "Line:</b> 2" in errors[-1][1]


def test_unsaved_changes_title_and_close(qtbot, window, project_path, monkeypatch):
    open_and_run(qtbot, window, project_path)
    assert "[*]" in window.windowTitle() and not window.isWindowModified()
    edit_and_wait(qtbot, window, window.tree_model.index(1, 0), Qt.CheckState.Unchecked)
    assert window.isWindowModified()

    monkeypatch.setattr(MainWindow, "ask_save_changes", classmethod(lambda cls, p: "cancel"))
    assert not window.close()
    assert window.isVisible()

    monkeypatch.setattr(MainWindow, "ask_save_changes", classmethod(lambda cls, p: "save"))
    assert window.close()
    saved = json.loads(project_path.read_text())
    assert saved["strips"]["disabled"] == ["2"]
    assert saved["name"].startswith("Fredrikstad")  # the rest of the file survives
    assert not window.isWindowModified()
    assert app_settings().value("main_window/geometry") is not None


def test_export_calibration_summary_and_plots(qtbot, window, project_path, monkeypatch):
    from xml.etree import ElementTree

    from PySide6.QtGui import QImage

    from dgcalib_gui.io.calibration_file import calibration_to_dict, read_calibration
    from dgcalib_gui.io.summary import summary_lines

    open_and_run(qtbot, window, project_path)
    res = window.output.result
    target = project_path.with_name("out.calibration.json")
    monkeypatch.setattr(MainWindow, "ask_save_path",
                        classmethod(lambda cls, parent, title, suggested, filters: str(target)))
    window.actions_["export"].trigger()
    # the file is the engine's result, key for key (the time written aside), and valid
    data = read_calibration(target)
    report = window.output.data.report
    want = calibration_to_dict(res, window.project.settings(), window.project.name,
                               (report.at_only, report.navigation_only))
    want["images"] = want["images"].to_list()
    assert data.pop("created") and want.pop("created")
    assert data == json.loads(json.dumps(want))
    assert data["boresight"]["ex_deg"] == pytest.approx(np.degrees(res.block_angles_rad[0]),
                                                        abs=1e-9)
    np.testing.assert_allclose([im["angles_deg"] for im in data["images"]],
                               np.degrees(res.angles_rad), atol=1e-9)
    # the summary is the engine's, its block line the estimate to 6 decimals
    summary = target.with_name("out.summary.txt").read_text()
    assert summary == "\n".join(summary_lines(res, (report.at_only, report.navigation_only))) + "\n"
    block = summary.splitlines()[2].split()
    assert block[0] == "block" and f"({res.block_n_used}" in summary.splitlines()[2]
    np.testing.assert_allclose([float(v) for v in block[1:4]], np.degrees(res.block_angles_rad),
                               atol=5.01e-7)
    # the plots: images of the exported width, drawn (many colours), each its own
    pixels = {}
    for name in ("angles", "residuals", "plan"):
        img = QImage(str(target.with_name(f"out_{name}.png")))
        assert not img.isNull() and img.width() == 1600 and img.height() > 300, name
        small = img.scaled(200, 100)
        pixels[name] = {small.pixel(x, y) for x in range(200) for y in range(100)}
        assert len(pixels[name]) > 20, name
    assert pixels["angles"] != pixels["plan"]
    monkeypatch.setattr(MainWindow, "ask_save_path",
                        classmethod(lambda cls, *a: str(project_path.with_name("fig.svg"))))
    window.actions_["export_plots"].trigger()
    texts = {}
    for name in ("angles", "residuals", "plan"):   # well-formed SVG drawings
        root = ElementTree.parse(project_path.with_name(f"fig_{name}.svg")).getroot()
        assert root.tag.endswith("svg") and len(list(root.iter())) > 50, name
        texts[name] = " ".join("".join(e.itertext()) for e in root.iter() if e.tag.endswith("text"))
    # the angle plot labels the block estimate with the engine's values
    for a, v in zip(("ex", "ey", "ez"), np.degrees(res.block_angles_rad)):
        assert f"{a} = {v:.6f}" in texts["angles"], a
    assert "dE [m]" in texts["residuals"]


def test_recent_files_samples_and_about(qtbot, window, project_path, monkeypatch):
    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT):
        window.open_project(project_path)
    assert window.recent_files()[0] == str(project_path.resolve())
    assert any(p.parent.name == "oeepe_c1_5000" for p in sample_projects())
    sample_menu = window.actions_["sample_menu"].menu()
    assert "oeepe_c1_5000" in [a.text() for a in sample_menu.actions()]
    text = about_text()
    assert "0." in text and "OEEPE" in text and "Integrated Sensor Orientation" in text
    shown = []
    monkeypatch.setattr(MainWindow, "show_about", classmethod(lambda cls, p: shown.append(1)))
    window.actions_["about"].trigger()
    assert shown == [1]


def test_hover_text_and_excepthook(qtbot, window, project_path, errors):
    out = open_and_run(qtbot, window, project_path)
    i = int(np.flatnonzero(out.result.outlier)[0])
    text = window.angle_plot.describe(i)
    assert str(out.result.image_id[i]) in text and "outlier" in text and "ex, ey, ez" in text
    try:
        raise RuntimeError("boom")
    except RuntimeError as exc:
        window.handle_exception(type(exc), exc, exc.__traceback__)
    assert errors[-1] == ("Unexpected error", "RuntimeError: boom")
    assert "RuntimeError: boom" in window.log.toPlainText()


def _angle_lines(estimate) -> list[str]:
    """The tooltip lines of an estimate, written here from its numbers (degrees, 6 digits)."""
    a, s = np.degrees(estimate.angles_rad), np.degrees(estimate.sigma_rad)
    return [f"{name} = {a[k]:.6f} ± {s[k]:.6f}°" for k, name in enumerate(("ex", "ey", "ez"))]


def test_a_strip_tooltip_gives_its_angles_with_their_sigmas(qtbot, window, project_path):
    out = open_and_run(qtbot, window, project_path)
    model = window.tree_model
    for s in (0, len(out.result.strips) - 1):
        tip = model.strip_index_of(s).data(Qt.ItemDataRole.ToolTipRole).splitlines()
        want = _angle_lines(out.result.strips[s])
        assert [line for line in tip if line[:5] in ("ex = ", "ey = ", "ez = ")] == want
