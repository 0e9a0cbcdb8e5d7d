"""Issue 8, GUI side: no user work is lost (pytest-qt, offscreen, dialogs patched).

- the recovery sidecar follows every change, is removed on save or discard, and a
  crash (window gone without closing) makes the next open offer it;
- killing the worker mid-run leaves the window usable and the project unchanged;
- files changed on disk are reported and can be reloaded; the window's own saves
  are not reported;
- missing input files: the project opens with them marked and relocatable;
- a failing save keeps the old file, says so, and keeps the recovery copy;
- notes survive a GUI round trip; a project with an unknown key is refused, naming it.
"""

from __future__ import annotations

import copy
import errno
import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from conftest import new_window, slow_calibrate
from PySide6.QtCore import QEvent, Qt
from PySide6.QtWidgets import QApplication

from dgcalib_gui.errors import InputError
from dgcalib_gui.gui import worker
from dgcalib_gui.gui.data_safety import DataSafety
from dgcalib_gui.gui.file_watch import RelocateDialog, missing_inputs
from dgcalib_gui.gui.main_window import MainWindow
from dgcalib_gui.gui.recovery import RecoveryFile, read_recovery, recovery_path
from dgcalib_gui.io import atomic
from dgcalib_gui.io.project import Project

SAMPLE = Path(__file__).resolve().parents[1] / "sample_projects" / "oeepe_c1_5000"
CHECK = Qt.ItemDataRole.CheckStateRole
TIMEOUT = 15000
pytestmark = pytest.mark.usefixtures("private_qsettings")


@pytest.fixture
def dialogs(monkeypatch) -> dict:
    """Every dialog patched; calls recorded; answers set per test."""
    calls: dict = {"errors": [], "restore": [], "reload": [], "relocate": []}
    answers = {"save": "discard", "restore": True, "reload": False, "relocate": {}}

    def show_error(cls, parent, title, text, details=""):
        calls["errors"].append((title, text))

    def ask_restore(cls, parent, project_path, side):
        calls["restore"].append((project_path, side))
        return answers["restore"]

    def ask_reload(cls, parent, paths, unsaved):
        calls["reload"].append((list(paths), unsaved))
        return answers["reload"]

    def relocate(cls, parent, missing):
        calls["relocate"].append([m.key for m in missing])
        return dict(answers["relocate"])

    monkeypatch.setattr(MainWindow, "show_error", classmethod(show_error))
    monkeypatch.setattr(MainWindow, "ask_save_changes",
                        classmethod(lambda cls, parent: answers["save"]))
    monkeypatch.setattr(RecoveryFile, "ask_restore", classmethod(ask_restore))
    monkeypatch.setattr(DataSafety, "ask_reload", classmethod(ask_reload))
    monkeypatch.setattr(RelocateDialog, "relocate", classmethod(relocate))
    calls["answers"] = answers
    return calls


@pytest.fixture
def window(qtbot, dialogs) -> MainWindow:
    w = new_window(qtbot)
    yield w
    w.runner.abandon()


def open_and_run(qtbot, window: MainWindow, path: Path):
    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT) as blocker:
        assert window.open_project(path, run_calibration=True)
    return blocker.args[0]


def uncheck_strip(qtbot, window: MainWindow, row: int = 0):
    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT) as blocker:
        assert window.tree_model.setData(window.tree_model.index(row, 0),
                                         Qt.CheckState.Unchecked, CHECK)
    return blocker.args[0]


# --------------------------------------------------------------------- recovery copy


def test_recovery_copy_follows_each_change_and_goes_on_save(qtbot, window, project_path):
    open_and_run(qtbot, window, project_path)
    side = recovery_path(project_path)
    assert not side.exists()
    uncheck_strip(qtbot, window, 0)
    assert read_recovery(project_path).strips["disabled"] == ["1"]
    uncheck_strip(qtbot, window, 1)
    assert read_recovery(project_path).strips["disabled"] == ["1", "2"]
    assert json.loads(project_path.read_text())["strips"]["disabled"] == []  # not saved yet
    assert window.save()
    assert not side.exists()
    assert json.loads(project_path.read_text())["strips"]["disabled"] == ["1", "2"]


def test_discard_removes_the_recovery_copy(qtbot, window, dialogs, project_path):
    open_and_run(qtbot, window, project_path)
    uncheck_strip(qtbot, window)
    assert recovery_path(project_path).exists()
    dialogs["answers"]["save"] = "discard"
    assert window.close()
    assert not recovery_path(project_path).exists()
    assert json.loads(project_path.read_text())["strips"]["disabled"] == []


def test_crash_then_the_next_open_offers_the_recovery_copy(qtbot, dialogs, project_path):
    before = project_path.read_bytes()
    crashed = new_window(qtbot, register=False)
    open_and_run(qtbot, crashed, project_path)
    uncheck_strip(qtbot, crashed, 2)
    side = recovery_path(project_path)
    assert side.exists()
    # the crash: the window goes without closeEvent (no save, no discard)
    crashed.runner.abandon()
    crashed.deleteLater()
    QApplication.sendPostedEvents(None, QEvent.Type.DeferredDelete)  # gone, as in a crash
    assert side.exists() and project_path.read_bytes() == before

    window = new_window(qtbot)
    out = open_and_run(qtbot, window, project_path)
    assert dialogs["restore"] == [(project_path, side)]
    assert window.project.strips["disabled"] == ["3"]
    assert window.isWindowModified()
    strip = next(s for s in out.result.strips if s.id == "3")
    assert not strip.enabled
    assert window.tree_model.index(2, 0).data(CHECK) == Qt.CheckState.Unchecked
    assert "restored unsaved changes" in window.log.toPlainText()
    assert window.save()
    assert not side.exists()
    assert json.loads(project_path.read_text())["strips"]["disabled"] == ["3"]
    window.runner.abandon()


def test_declined_recovery_opens_the_file_and_drops_the_copy(qtbot, window, dialogs,
                                                             project_path):
    project = Project.load(project_path)
    project.set_strip_enabled("4", False)
    assert RecoveryFile(window).update(project)
    dialogs["answers"]["restore"] = False
    open_and_run(qtbot, window, project_path)
    assert len(dialogs["restore"]) == 1
    assert window.project.strips["disabled"] == [] and not window.isWindowModified()
    assert not recovery_path(project_path).exists()


def test_broken_recovery_file_is_ignored_with_a_message(qtbot, window, dialogs, project_path):
    recovery_path(project_path).write_text("{not json")
    open_and_run(qtbot, window, project_path)
    assert dialogs["restore"] == []
    assert "recovery file ignored" in window.log.toPlainText()
    with pytest.raises(InputError) as err:
        read_recovery(project_path)
    assert err.value.path == str(recovery_path(project_path)) and err.value.line == 1


def test_failing_save_keeps_the_old_file_and_the_recovery_copy(qtbot, window, dialogs,
                                                               project_path, monkeypatch):
    open_and_run(qtbot, window, project_path)
    uncheck_strip(qtbot, window)
    before = project_path.read_bytes()

    def full_disk(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(atomic.os, "replace", full_disk)
    assert not window.save()
    title, text = dialogs["errors"][-1]
    assert title == "Cannot save" and "the old file is unchanged" in text
    assert "No space left on device" in text
    assert project_path.read_bytes() == before
    assert window.isWindowModified()
    monkeypatch.undo()
    assert read_recovery(project_path).strips["disabled"] == ["1"]
    # the dialogs were undone too: answer the close question again
    monkeypatch.setattr(MainWindow, "ask_save_changes", classmethod(lambda cls, p: "discard"))


# ---------------------------------------------------------------------- the worker


def test_killing_the_worker_mid_run_leaves_window_and_project_intact(
        qtbot, window, dialogs, project_path, monkeypatch):
    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT):
        window.open_project(project_path)  # load only
    data_before = copy.deepcopy(window.project.data)
    file_before = project_path.read_bytes()
    monkeypatch.setattr(worker, "calibrate", slow_calibrate)
    for stop in ("cancel", "abandon"):
        with qtbot.waitSignal(window.runner.progressChanged, timeout=TIMEOUT):
            window.actions_["run"].trigger()
        assert window.runner.running and not window.actions_["run"].isEnabled()
        if stop == "cancel":
            with qtbot.waitSignal(window.runner.cancelled, timeout=TIMEOUT):
                window.actions_["cancel"].trigger()
        else:  # what closing or opening another project does: stop and wait for the thread
            with qtbot.waitSignal(window.runner.finished, timeout=TIMEOUT):
                window.runner.abandon()
        assert not window.runner.running
        assert window.actions_["run"].isEnabled() and not window.actions_["cancel"].isEnabled()
        assert window.project.data == data_before and not window.isWindowModified()
        assert project_path.read_bytes() == file_before
        assert window.output is not None and window.output.result is None

    def crashing_calibrate(obs, settings, progress=None, is_cancelled=None, geometry=None):
        progress(0.5, "half way")
        raise RuntimeError("worker died")

    monkeypatch.setattr(worker, "calibrate", crashing_calibrate)
    with qtbot.waitSignal(window.runner.errorOccurred, timeout=TIMEOUT):
        window.actions_["run"].trigger()
    assert dialogs["errors"][-1] == ("Unexpected error", "RuntimeError: worker died")
    assert window.project.data == data_before
    monkeypatch.undo()
    monkeypatch.setattr(MainWindow, "ask_save_changes", classmethod(lambda cls, p: "discard"))
    monkeypatch.setattr(MainWindow, "show_error", classmethod(lambda cls, *a, **k: None))
    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT) as blocker:
        window.actions_["run"].trigger()  # the window still works
    assert blocker.args[0].result is not None


# -------------------------------------------------------------- files changed on disk


def test_project_file_changed_on_disk_offers_reload(qtbot, window, dialogs, project_path):
    open_and_run(qtbot, window, project_path)
    d = json.loads(project_path.read_text())
    d["strips"]["disabled"] = ["5"]
    project_path.write_text(json.dumps(d, indent=2))  # another program saves it
    qtbot.waitUntil(lambda: bool(dialogs["reload"]), timeout=TIMEOUT)
    assert dialogs["reload"][0] == ([str(project_path.absolute())], False)
    assert "changed on disk" in window.log.toPlainText()
    assert window.project.strips["disabled"] == []  # declined: nothing changed

    dialogs["answers"]["reload"] = True
    d["strips"]["disabled"] = ["6"]
    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT):
        project_path.write_text(json.dumps(d, indent=2) + "\n")
    assert window.project.strips["disabled"] == ["6"]
    assert not window.isWindowModified()


def test_input_file_changed_on_disk_offers_reload(qtbot, window, dialogs, project_path):
    open_and_run(qtbot, window, project_path)
    uncheck_strip(qtbot, window)  # an unsaved edit, kept over the reload
    dialogs["answers"]["reload"] = True
    at = project_path.with_name("at_eo.txt")
    lines = at.read_text().splitlines()
    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT) as blocker:
        at.write_text("\n".join(lines[:-1]) + "\n")  # one image fewer
    assert dialogs["reload"][-1] == ([str(at)], False)
    assert blocker.args[0].data.report.n_at == len(lines) - 2
    assert window.project.strips["disabled"] == ["1"] and window.isWindowModified()


def _compare_with_a_file(window: MainWindow, monkeypatch, path: Path) -> list:
    """Calibration > Compare with ``path`` (the current result, ex moved by 0.01 deg);
    the tables shown recorded as (the window's output then, the comparison)."""
    from dgcalib_gui.io.calibration_file import calibration_to_dict, write_calibration

    out = window.output
    calib = calibration_to_dict(out.result, window.project.settings(), "other",
                                (out.data.report.at_only, out.data.report.navigation_only))
    calib["boresight"]["ex_deg"] += 0.01
    write_calibration(path, calib)
    monkeypatch.setattr(MainWindow, "ask_calibration_path",
                        classmethod(lambda cls, parent, folder: str(path)))
    shown: list = []
    monkeypatch.setattr(MainWindow, "show_comparison", classmethod(
        lambda cls, parent, title, cmp, paths: shown.append((parent.output, cmp))))
    window.actions_["compare"].trigger()
    assert len(shown) == 1 and window.angle_plot.compare_lines[0].isVisible()
    return shown


def _reload_at_file(qtbot, window, dialogs, project_path):
    dialogs["answers"]["reload"] = True
    at = project_path.with_name("at_eo.txt")
    lines = at.read_text().splitlines()
    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT) as blocker:
        at.write_text("\n".join(lines[:-1]) + "\n")  # one image fewer
    assert blocker.args[0].data.report.n_at == len(lines) - 2
    return blocker.args[0]


@pytest.mark.parametrize("which", ["input file", "project file"])
def test_a_comparison_is_kept_over_a_reload(qtbot, window, dialogs, project_path, monkeypatch,
                                            which):
    open_and_run(qtbot, window, project_path)
    other = project_path.with_name("other.calibration.json")
    shown = _compare_with_a_file(window, monkeypatch, other)
    if which == "input file":
        new = _reload_at_file(qtbot, window, dialogs, project_path)
    else:
        dialogs["answers"]["reload"] = True
        d = json.loads(project_path.read_text())
        d["strips"]["disabled"] = ["6"]
        with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT) as blocker:
            project_path.write_text(json.dumps(d, indent=2) + "\n")
        new = blocker.args[0]
    # compared again, against the new result: the table, the overlay, Clear Compare
    assert len(shown) == 2 and shown[1][0] is new and new is window.output
    assert window.angle_plot.compare_lines[0].isVisible()
    assert window.actions_["clear_compare"].isEnabled() and window.compare_path == other
    assert f"{other} compared again with the reloaded result" in window.log.toPlainText()
    assert not any("comparison with" in t for t in window.message_bar.texts())
    window.actions_["clear_compare"].trigger()  # and it still clears
    assert window.compare_path is None
    assert not any(item.isVisible() for item in window.angle_plot.compare_lines)


def test_a_comparison_whose_file_is_gone_is_closed_with_a_message(qtbot, window, dialogs,
                                                                  project_path, monkeypatch):
    open_and_run(qtbot, window, project_path)
    other = project_path.with_name("other.calibration.json")
    shown = _compare_with_a_file(window, monkeypatch, other)
    other.unlink()
    _reload_at_file(qtbot, window, dialogs, project_path)
    assert len(shown) == 1  # not compared again
    said = [t for t in window.message_bar.texts() if "comparison with" in t]
    assert len(said) == 1 and said[0].startswith(
        f"Compare: the comparison with {other} was closed: cannot read it after the reload")
    assert "\n" not in said[0]
    assert not any(item.isVisible() for item in window.angle_plot.compare_lines)
    assert not window.actions_["clear_compare"].isEnabled()


def test_own_save_is_not_reported_as_a_change(qtbot, window, dialogs, project_path):
    open_and_run(qtbot, window, project_path)
    uncheck_strip(qtbot, window)
    assert window.save()
    watcher = window.safety.watcher
    watcher._on_file_changed(str(project_path))  # as the file system watcher would say
    qtbot.waitUntil(lambda: not watcher._timer.isActive(), timeout=TIMEOUT)
    assert dialogs["reload"] == []
    assert str(project_path.absolute()) in watcher.files()


# ------------------------------------------------------------------ missing inputs


def test_missing_input_opens_marked_and_can_be_relocated(qtbot, window, dialogs, project_path,
                                                          tmp_path):
    elsewhere = tmp_path / "moved"
    elsewhere.mkdir()
    nav = project_path.with_name("gnss_imu.txt")
    moved = elsewhere / nav.name
    shutil.move(nav, moved)
    assert window.open_project(project_path, run_calibration=True)
    assert dialogs["relocate"] == [["navigation.path"]]
    assert dialogs["errors"] == []  # no error dialog: the file is marked missing
    assert not window.runner.running and window.output is None
    assert "missing input file: navigation.path" in window.log.toPlainText()
    assert window.safety.relocate_button.isVisibleTo(window)
    assert [m.key for m in missing_inputs(window.project)] == ["navigation.path"]

    dialogs["answers"]["relocate"] = {"navigation.path": str(moved)}
    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT):
        window.safety.relocate_button.click()
    assert window.project.navigation_path.resolve() == moved.resolve()
    assert window.isWindowModified()
    assert not window.safety.relocate_button.isVisibleTo(window)
    assert window.save()
    assert Project.load(project_path).navigation_path.resolve() == moved.resolve()


def test_missing_input_relocated_at_open(qtbot, window, dialogs, project_path):
    at = project_path.with_name("at_eo.txt")
    renamed = at.with_name("at_renamed.txt")
    at.rename(renamed)
    dialogs["answers"]["relocate"] = {"at.path": str(renamed)}
    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT):
        window.open_project(project_path)
    assert window.project.data["at"]["path"] == "at_renamed.txt"  # relative in the folder
    assert window.isWindowModified()


def test_relocate_dialog_lists_the_files_and_picks(qtbot, project_path, monkeypatch):
    project_path.with_name("gnss_imu.txt").unlink()
    project_path.with_name("at_eo.txt").unlink()
    missing = missing_inputs(Project.load(project_path))
    dialog = RelocateDialog(missing)
    qtbot.addWidget(dialog)
    assert dialog.table.rowCount() == 2
    assert [dialog.table.item(r, 0).text() for r in range(2)] == ["at.path", "navigation.path"]
    monkeypatch.setattr(RelocateDialog, "ask_file", classmethod(lambda cls, p, k, f: "/x/at.txt"))
    dialog.table.cellWidget(0, 2).click()
    assert dialog.chosen == {"at.path": "/x/at.txt"}
    assert dialog.table.item(0, 1).text() == "/x/at.txt"


# ----------------------------------------------------------------- project file safety


def test_gui_round_trip_keeps_notes(qtbot, window, project_path):
    d = json.loads(project_path.read_text())
    d["notes"] = "flown 2001-05-04; see the log book"
    project_path.write_text(json.dumps(d, indent=2))
    open_and_run(qtbot, window, project_path)
    uncheck_strip(qtbot, window)
    assert read_recovery(project_path).data["notes"] == d["notes"]
    assert window.save()
    saved = json.loads(project_path.read_text())
    assert saved["notes"] == d["notes"]
    assert saved["strips"]["disabled"] == ["1"]


def test_gui_refuses_an_unknown_key_naming_it(qtbot, window, dialogs, project_path):
    d = json.loads(project_path.read_text())
    d["lever_arm"] = {"camera": [0.1, 0.0, 0.2]}
    project_path.write_text(json.dumps(d, indent=2))
    assert not window.open_project(project_path)
    assert "lever_arm.camera: unknown key; did you mean camera_m?" in dialogs["errors"][-1][1]


def test_project_files_are_json_only(qtbot, window, dialogs, tmp_path):
    marker = tmp_path / "executed"
    code = f"__import__('pathlib').Path({str(marker)!r}).touch()"
    p = tmp_path / "evil.dgcal"
    p.write_text("{'dgcalib_project': 1, 'crs': " + code + "}")  # a Python literal, not JSON
    assert not window.open_project(p)
    assert "not valid JSON" in dialogs["errors"][-1][1]
    p.write_text(json.dumps({"dgcalib_project": 1, "crs": code, "name": code}))
    assert not window.open_project(p)
    assert "unknown CRS" in dialogs["errors"][-1][1]
    assert not marker.exists()


# ------------------------------------------------------------------------- exports


@pytest.mark.parametrize("which", ["calibration", "plot"])
def test_failing_export_keeps_the_old_files(qtbot, window, project_path, monkeypatch, which):
    from dgcalib_gui.gui import export as export_mod

    out = open_and_run(qtbot, window, project_path)
    base = project_path.with_name("x")
    json_path = base.with_name("x.calibration.json")
    written = export_mod.export_calibration(json_path, out.result, window.project.settings(),
                                            "p", ([], []), window.plots)
    before = {p: p.read_bytes() for p in written}
    assert len(written) == 2 + len(window.plots)
    real = os.replace

    def fail(src, dst):
        if which == "plot" and not str(dst).endswith(".png"):
            return real(src, dst)
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(InputError, match="No space left on device; the old file is unchanged"):
        export_mod.export_calibration(json_path, out.result, window.project.settings(), "p",
                                      ([], []), window.plots)
    monkeypatch.undo()
    monkeypatch.setattr(MainWindow, "ask_save_changes", classmethod(lambda cls, p: "discard"))
    for p, data in before.items():
        if which == "calibration" or p.suffix == ".png":
            assert p.read_bytes() == data, p
    assert not [p.name for p in project_path.parent.iterdir() if ".tmp" in p.name]


def test_an_edit_compares_the_new_result_with_the_open_comparison(qtbot, window, dialogs,
                                                                   project_path, monkeypatch):
    """The table's A is the result shown: after an edit re-ran, the new one (it showed
    the result from before the edit)."""
    open_and_run(qtbot, window, project_path)
    other = project_path.with_name("other.calibration.json")
    shown = _compare_with_a_file(window, monkeypatch, other)
    window.compare_dialog = object()  # the table is open (show_comparison is recorded)
    new = uncheck_strip(qtbot, window)
    assert len(shown) == 2 and shown[1][0] is new
    a_block = np.degrees(new.result.block_angles_rad[0])
    row = next(r for r in shown[1][1].rows if r.name == "boresight ex")
    assert row.a == pytest.approx(a_block, abs=1e-9)
    assert shown[0][1].rows[0].a != row.a  # (the strip off changed the block's ex)
    assert f"{other} compared again with the new result" in window.log.toPlainText()
    # the table closed by the user: the overlay follows the result, no table pops up
    window.compare_dialog = None
    uncheck_strip(qtbot, window, row=1)
    assert len(shown) == 2 and window.angle_plot.compare_lines[0].isVisible()
    # the compare file gone: closed, and said so
    other.unlink()
    uncheck_strip(qtbot, window, row=2)
    said = [t for t in window.message_bar.texts() if "comparison with" in t]
    assert len(said) == 1 and "cannot read it for the new result" in said[0]
    assert not any(item.isVisible() for item in window.angle_plot.compare_lines)
    assert window.compare_path is None and not window.actions_["clear_compare"].isEnabled()
