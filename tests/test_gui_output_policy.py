"""The GUI under the output policy: exports never replace the open project's inputs,
and the test suite keeps to its own preferences."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from dgcalib_gui.gui.main_window import MainWindow

TIMEOUT = 15000
pytestmark = pytest.mark.usefixtures("private_qsettings")


def _open_and_run(qtbot, window, path: Path):
    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT):
        assert window.open_project(path, run_calibration=True)


@pytest.mark.parametrize("name", ["at_eo.txt", "project.dgcal", "gnss_imu.txt"])
def test_export_refuses_an_input_of_the_open_project(qtbot, window, project_path, monkeypatch,
                                                     errors, name):
    _open_and_run(qtbot, window, project_path)
    target = project_path.with_name(name)
    before = target.read_bytes()
    monkeypatch.setattr(MainWindow, "ask_save_path",
                        classmethod(lambda cls, parent, title, suggested, filters: str(target)))
    window.actions_["export"].trigger()
    assert "is an input of this run" in window.message_bar.text()  # the bar, not a dialog
    assert target.read_bytes() == before
    assert [p.name for p in project_path.parent.iterdir() if ".tmp" in p.name] == []


def test_save_as_onto_the_at_file_is_refused(qtbot, window, project_path, monkeypatch, errors):
    _open_and_run(qtbot, window, project_path)
    at = project_path.with_name("at_eo.txt")
    before = at.read_bytes()
    monkeypatch.setattr(MainWindow, "ask_save_path",
                        classmethod(lambda cls, parent, title, suggested, filters: str(at)))
    monkeypatch.setattr("dgcalib_gui.gui.main_window.PROJECT_SUFFIX", "")  # keep the name
    assert not window.save_as()
    assert at.read_bytes() == before and "is an input of this run" in errors[-1][1]
    assert window.save()  # its own file it may replace


def test_a_test_run_keeps_to_its_own_preferences(qtbot, project_path):
    from dgcalib_gui.gui.preferences import app_settings, recent_files

    folder = os.environ["DGCALIB_SETTINGS_DIR"]
    assert Path(app_settings().fileName()).parent == Path(folder)
    w = MainWindow()
    qtbot.addWidget(w)
    w.add_recent(project_path)
    assert recent_files()[0] == str(project_path.resolve())
    assert str(Path.home()) not in app_settings().fileName()
