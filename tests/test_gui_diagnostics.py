"""The diagnostics in the GUI: the results dock shows them and marks a gross strip."""

import pytest
from PySide6.QtCore import Qt
from test_diagnostics_front_ends import write_project

from dgcalib_gui.core.calibration import calibrate
from dgcalib_gui.gui.results_panel import GROSS_COLOR, ResultsPanel
from dgcalib_gui.io.loader import load_project_data
from dgcalib_gui.io.project import Project

pytestmark = pytest.mark.usefixtures("private_qsettings")
TIMEOUT = 30000


def test_results_panel_shows_diagnostics_and_the_gross_strip(qtbot, tmp_path):
    project = Project.load(write_project(tmp_path, reverse_strip=3))
    res = calibrate(load_project_data(project).obs, project.settings())
    panel = ResultsPanel()
    qtbot.addWidget(panel)
    assert panel.diagnostics_box.isHidden()
    panel.set_result(res, ([], []))
    assert not panel.diagnostics_box.isHidden()
    assert panel.diagnostics_box.title() == "Diagnostics (1)"
    text = panel.diagnostics_text.toPlainText()
    assert "strip-gross: strip 3 is 180.0 deg off the others" in text
    assert "check: strip 3's navigation headings" in text
    rows = panel.strip_row_texts()
    assert [r[1] for r in rows if r[0] == "3"] == ["gross"]
    assert {r[1] for r in rows if r[0] != "3"} == {"yes"}
    m = panel.strip_model
    row = next(i for i in range(m.rowCount()) if m.index(i, 0).data() == "3")
    assert m.index(row, 5).data(Qt.ItemDataRole.ForegroundRole) == GROSS_COLOR
    tip = m.index(row, 1).data(Qt.ItemDataRole.ToolTipRole)
    assert "180.0° off the other strips: left out of the block estimate" in tip
    panel.clear()
    assert panel.diagnostics_box.isHidden() and panel.diagnostics == []


def test_main_window_shows_the_warning_and_the_error(qtbot, window, errors, tmp_path):
    (tmp_path / "rev").mkdir()
    good = write_project(tmp_path / "rev", reverse_strip=3)
    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT):
        assert window.open_project(good, run_calibration=True)
    assert not window.results.diagnostics_box.isHidden()
    assert "strip 3 is 180.0 deg off the others" in window.results.diagnostics_text.toPlainText()
    assert "warning: strip 3 is 180.0 deg off the others" in window.log.toPlainText()
    (tmp_path / "swap").mkdir()
    bad = write_project(tmp_path / "swap", nav_crs="EPSG:4979", swap_latlon=True)
    with qtbot.waitSignal(window.runner.errorOccurred, timeout=TIMEOUT):
        window.open_project(bad, run_calibration=True)
    assert len(errors) == 1
    assert errors[0][0] == "The inputs do not describe one flight"
    assert "latitude and longitude swapped" in errors[0][1]
    assert "latitude and longitude swapped" in window.log.toPlainText()
