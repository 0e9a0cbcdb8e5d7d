"""The settings dialog writes only what the strict project schema accepts."""

import json

import pytest
from conftest import SAMPLES

from dgcalib_gui.gui.settings_dialog import SettingsDialog
from dgcalib_gui.io.project import Project

SBET = SAMPLES / "oeepe_sbet" / "project.dgcal"
pytestmark = [pytest.mark.usefixtures("private_qsettings"),
              pytest.mark.skipif(not SBET.exists(), reason="sample project not available")]


def test_settings_dialog_on_an_sbet_project_writes_no_angle_unit(qtbot):
    project = Project.load(SBET)
    dialog = SettingsDialog(project)
    qtbot.addWidget(dialog)
    assert not dialog.nav_unit.isEnabled()  # SBET angles are radians
    dialog.k.setValue(4.0)
    assert dialog.validate() is None
    data = dialog.new_data()
    assert "angle_unit" not in data["navigation"] and data["outliers"]["k"] == 4.0
    Project(json.loads(json.dumps(data)), SBET).validate()
