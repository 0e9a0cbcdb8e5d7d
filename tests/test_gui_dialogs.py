"""The settings dialog and the new-project dialog (pytest-qt, offscreen)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from dgcalib_gui.gui.main_window import MainWindow
from dgcalib_gui.gui.new_project_dialog import NewProjectDialog
from dgcalib_gui.gui.settings_dialog import CUSTOM, MOUNTING_PRESETS, SettingsDialog
from dgcalib_gui.io.project import Project

SAMPLE = Path(__file__).resolve().parents[1] / "sample_projects" / "oeepe_c1_5000"
pytestmark = [pytest.mark.usefixtures("private_qsettings"),
              pytest.mark.skipif(not (SAMPLE / "project.dgcal").exists(),
                                reason="sample project not available")]


def test_settings_dialog_reads_and_writes_the_project(qtbot, project_path):
    project = Project.load(project_path)
    project.data["notes"] = "kept"
    dialog = SettingsDialog(project)
    qtbot.addWidget(dialog)
    assert dialog.k.value() == 3.0
    assert dialog.method.currentData() == "iterated"
    assert dialog.preset.currentText() == next(iter(MOUNTING_PRESETS))
    assert dialog.lever_gnss[2].value() == pytest.approx(-1.55)
    assert not dialog.matrix[0][0].isEnabled()  # presets are not edited by hand

    dialog.k.setValue(2.5)
    dialog.method.setCurrentIndex(dialog.method.findData("paper-linear"))
    drone = "Drone gimbal, nadir (image x to the right wing)"
    dialog.preset.setCurrentText(drone)
    assert dialog.matrix_value() == MOUNTING_PRESETS[drone]
    assert dialog.validate() is None
    changed = dialog.apply()
    assert {"outliers", "method", "mounting"} <= changed
    assert not changed & {"at", "navigation", "crs", "notes"}
    settings = project.settings()
    assert settings.k == 2.5 and settings.method == "paper-linear"
    np.testing.assert_array_equal(settings.mounting, MOUNTING_PRESETS[drone])
    assert project.data["notes"] == "kept"


def test_settings_dialog_refuses_a_matrix_that_is_not_a_rotation(qtbot, project_path):
    project = Project.load(project_path)
    before = json.dumps(project.data, sort_keys=True)
    dialog = SettingsDialog(project)
    qtbot.addWidget(dialog)
    dialog.preset.setCurrentText(CUSTOM)
    assert dialog.matrix[0][0].isEnabled()
    dialog.matrix[0][1].setValue(0.5)
    dialog.accept()
    assert "not a rotation" in dialog.error_label.text()
    assert dialog.result() == 0  # still open
    assert json.dumps(project.data, sort_keys=True) == before
    # ltp without an origin is explained too
    dialog.preset.setCurrentText(next(iter(MOUNTING_PRESETS)))
    dialog.frame.setCurrentIndex(dialog.frame.findData("ltp"))
    assert dialog.origin[0].isEnabled()
    dialog.origin[0].setValue(59.25)
    dialog.origin[1].setValue(10.95)
    assert dialog.validate() is None


def test_settings_change_reruns_the_calibration(qtbot, project_path, monkeypatch):
    monkeypatch.setattr(MainWindow, "ask_save_changes", classmethod(lambda cls, p: "discard"))
    window = MainWindow()
    qtbot.addWidget(window)
    with qtbot.waitSignal(window.resultApplied, timeout=15000):
        window.open_project(project_path, run_calibration=True)

    def edit(cls, parent, project):
        project.data["outliers"] = {"k": 2.0}
        return {"outliers"}

    monkeypatch.setattr(SettingsDialog, "edit", classmethod(edit))
    with qtbot.waitSignal(window.resultApplied, timeout=15000) as blocker:
        window.actions_["settings"].trigger()
    assert blocker.args[0].result.k == 2.0
    assert window.isWindowModified()
    assert "k = 2" in window.results.method_label.text()
    window.runner.abandon()


def fill(dialog: NewProjectDialog, folder: Path) -> None:
    dialog.name.setText("new block")
    dialog.at_path.setText(str(folder / "at_eo.txt"))
    dialog.nav_path.setText(str(folder / "gnss_imu.txt"))
    dialog.crs.setText("32632")


def test_new_project_dialog_preview_and_save(qtbot, project_path, monkeypatch):
    folder = project_path.parent
    dialog = NewProjectDialog()
    qtbot.addWidget(dialog)
    dialog.crs.setText("EPSG:999999")
    assert "unknown CRS" in dialog.crs_label.text()
    fill(dialog, folder)
    assert "WGS 84 / UTM zone 32N" in dialog.crs_label.text()
    assert dialog.update_preview()
    text = dialog.preview.toPlainText()
    assert "126 images" in text and "126 image ids in both files" in text
    assert "01001" in text

    target = folder / "made" / "new.dgcal"
    target.parent.mkdir()
    monkeypatch.setattr(NewProjectDialog, "ask_project_path",
                        classmethod(lambda cls, parent, suggested: str(target)))
    dialog.accept()
    assert dialog.result() == 1
    saved = json.loads(target.read_text())
    assert saved["at"]["path"] == "../at_eo.txt" and saved["crs"] == "EPSG:32632"
    assert Project.load(target).name == "new block"


def test_new_project_dialog_shows_bad_rows(qtbot, project_path):
    folder = project_path.parent
    bad = folder / "bad_at.txt"
    bad.write_text("01001 1 2 3 0 0 0\n01002 1 2 x 0 0 0\n")
    dialog = NewProjectDialog()
    qtbot.addWidget(dialog)
    fill(dialog, folder)
    dialog.at_path.setText(str(bad))
    assert not dialog.update_preview()
    assert "bad_at.txt:2" in dialog.preview.toPlainText()
    dialog.accept()
    assert dialog.result() == 0


def test_main_window_new_project(qtbot, project_path, monkeypatch):
    window = MainWindow()
    qtbot.addWidget(window)
    created = Project.load(project_path)
    monkeypatch.setattr(NewProjectDialog, "create", classmethod(lambda cls, parent: created))
    with qtbot.waitSignal(window.resultApplied, timeout=15000):
        window.actions_["new"].trigger()
    assert window.project is created
    assert window.tree_model.rowCount() == 9
    window.runner.abandon()


def test_new_project_dialog_formats_come_from_the_table(qtbot):
    from PySide6.QtCore import Qt

    from dgcalib_gui.io import formats

    dialog = NewProjectDialog()
    qtbot.addWidget(dialog)
    for box, label, names in ((dialog.at_format, dialog.at_format_text, formats.AT_FORMATS),
                              (dialog.nav_format, dialog.nav_format_text,
                               formats.NAVIGATION_FORMATS)):
        assert [box.itemText(i) for i in range(box.count())] == list(names)
        for i, name in enumerate(names):
            assert box.itemData(i, Qt.ItemDataRole.ToolTipRole) == formats.description(name)
            box.setCurrentIndex(i)
            assert label.text() == formats.description(name)
    dialog.nav_format.setCurrentText("sbet")  # radians and metres: fixed by the format
    assert not dialog.nav_unit.isEnabled() and not dialog.nav_height.isEnabled()
    assert dialog.events_path.isEnabled()
    dialog.nav_format.setCurrentText("text")
    assert dialog.nav_unit.isEnabled() and dialog.nav_height.isEnabled()


def test_new_project_dialog_height_units(qtbot, project_path):
    folder = project_path.parent
    dialog = NewProjectDialog()
    qtbot.addWidget(dialog)
    fill(dialog, folder)
    data = dialog.project_data()
    assert "height_unit" not in data["at"] and "height_unit" not in data["navigation"]
    dialog.at_height.setCurrentIndex(dialog.at_height.findData("us-ft"))
    dialog.nav_height.setCurrentIndex(dialog.nav_height.findData("m"))
    data = dialog.project_data()
    assert data["at"]["height_unit"] == "us-ft" and data["navigation"]["height_unit"] == "m"
    assert dialog.update_preview()  # the AT heights of the sample now read as feet
    z = float(dialog.preview.toPlainText().splitlines()[2].split()[3])
    assert z == pytest.approx(870.8118 * 1200 / 3937, abs=1e-3)
    dialog.nav_format.setCurrentText("sbet")
    data = dialog.project_data()
    assert "height_unit" not in data["navigation"] and "angle_unit" not in data["navigation"]


def test_new_project_dialog_preview_shows_a_header_that_contradicts(qtbot, project_path):
    folder = project_path.parent
    bad = folder / "reference.txt"
    bad.write_text("#Label X/Easting Y/Northing Z/Altitude Yaw Pitch Roll\n"
                   "01001 608218.1882 6567101.7310 870.8118 94.1 0.7 -0.4\n")
    dialog = NewProjectDialog()
    qtbot.addWidget(dialog)
    fill(dialog, folder)
    dialog.at_path.setText(str(bad))
    dialog.at_format.setCurrentText("metashape-opk")
    assert not dialog.update_preview()
    text = dialog.preview.toPlainText()
    assert text.startswith(f"error: {bad}:1: header names Yaw Pitch Roll")
    assert "Metashape reference export" in text
