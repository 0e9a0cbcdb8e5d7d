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


# ---- the refusal comes before any question (an input is never offered to replace) ----
EO_OPTIONS = {"format": "opk", "frame": "grid", "apply_shifts": False}


@pytest.fixture
def asked(monkeypatch) -> list:
    """``feedback.ask_replace`` recorded; the user would say yes."""
    from dgcalib_gui.gui import feedback

    calls: list = []
    monkeypatch.setattr(feedback, "ask_replace",
                        lambda parent, paths: calls.append(list(paths)) or True)
    return calls


def _choose(monkeypatch, path: Path) -> None:
    monkeypatch.setattr(MainWindow, "ask_save_path",
                        classmethod(lambda cls, parent, title, suggested, filters: str(path)))
    monkeypatch.setattr(MainWindow, "ask_eo_options",
                        classmethod(lambda cls, parent, has_shifts, unavailable=None:
                                    dict(EO_OPTIONS)))


def _inputs_bytes(project_path: Path) -> dict:
    return {p.name: p.read_bytes() for p in project_path.parent.iterdir() if p.is_file()
            and not p.is_symlink() and p.name in ("at_eo.txt", "gnss_imu.txt",
                                                  "project.dgcal")}


@pytest.mark.parametrize("action", ["export", "export_eo", "export_report", "export_plots"])
@pytest.mark.parametrize("how", ["same path", "symlink"])
def test_an_input_is_refused_before_anything_is_asked(qtbot, window, project_path, monkeypatch,
                                                      errors, asked, action, how):
    _open_and_run(qtbot, window, project_path)
    at = project_path.with_name("at_eo.txt")
    before = _inputs_bytes(project_path)
    folder = project_path.parent
    if action == "export_plots":  # the input is one of the files written beside the name
        chosen, named = folder / "fig.png", folder / "fig_angles.png"
        (folder / "fig_residuals.png").write_bytes(b"old")  # exists: would be asked about
    else:
        chosen = named = at
    if how == "symlink" or action == "export_plots":
        named = folder / ("link_" + named.name if action != "export_plots" else named.name)
        named.symlink_to(at.name)
        chosen = named if action != "export_plots" else chosen
    _choose(monkeypatch, chosen)
    window.actions_[action].trigger()
    assert asked == []  # no "replace?" about an input, nor about anything else
    text = window.message_bar.text()
    assert f"{named}: is an input of this run" in text and "\n" not in text
    assert errors == []  # the bar, not a dialog
    assert _inputs_bytes(project_path) == before
    assert not any(".tmp" in p.name for p in folder.iterdir())


def test_a_summary_beside_the_json_that_is_an_input_is_refused_first(
        qtbot, window, project_path, monkeypatch, errors, asked):
    """x.calibration.json is new, x.summary.txt links to the navigation file: nothing
    asked, nothing written (before: asked about x.summary.txt, then the JSON written and
    the summary refused)."""
    _open_and_run(qtbot, window, project_path)
    folder = project_path.parent
    nav = folder / "gnss_imu.txt"
    before = nav.read_bytes()
    (folder / "x.summary.txt").symlink_to(nav.name)
    _choose(monkeypatch, folder / "x.calibration.json")
    window.actions_["export"].trigger()
    assert asked == []
    assert f"{folder / 'x.summary.txt'}: is an input of this run" in window.message_bar.text()
    assert nav.read_bytes() == before and not (folder / "x.calibration.json").exists()


@pytest.mark.parametrize("action", ["export_eo", "export_report"])
def test_an_existing_output_is_asked_about_by_the_window(qtbot, window, project_path,
                                                         monkeypatch, errors, asked, action):
    """The file dialog does not ask (its question would come before the refusal); the
    window asks, after the policy, and a "no" writes nothing."""
    _open_and_run(qtbot, window, project_path)
    target = project_path.with_name("old.txt")
    target.write_text("old\n")
    _choose(monkeypatch, target)
    from dgcalib_gui.gui import feedback

    monkeypatch.setattr(feedback, "ask_replace",
                        lambda parent, paths: asked.append(list(paths)) and False)
    window.actions_[action].trigger()
    assert asked == [[target]] and target.read_text() == "old\n"


def test_the_file_dialog_leaves_the_replace_question_to_the_window(monkeypatch, qapp):
    from PySide6.QtWidgets import QFileDialog

    got = {}

    def fake(*args, **kwargs):
        got.update(kwargs)
        return "/tmp/x.json", ""

    monkeypatch.setattr(QFileDialog, "getSaveFileName", staticmethod(fake))
    assert MainWindow.ask_save_path(None, "t", "s", "f") == "/tmp/x.json"
    assert got["options"] & QFileDialog.Option.DontConfirmOverwrite


def test_save_as_onto_another_project_asks_and_no_keeps_it(qtbot, window, project_path,
                                                          monkeypatch, errors, asked):
    _open_and_run(qtbot, window, project_path)
    other = project_path.with_name("other.dgcal")
    other.write_text("{}\n")
    monkeypatch.setattr(MainWindow, "ask_save_path",
                        classmethod(lambda cls, parent, title, suggested, filters: str(other)))
    from dgcalib_gui.gui import feedback

    monkeypatch.setattr(feedback, "ask_replace",
                        lambda parent, paths: asked.append(list(paths)) and False)
    assert not window.save_as()
    assert asked == [[other]] and other.read_text() == "{}\n"
