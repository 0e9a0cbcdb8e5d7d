"""Recovery after a crash, when the file changed since, in a copied folder, and with two
windows: the prompt says what is true and never reverts a newer file silently."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import new_window
from PySide6.QtCore import QEvent, Qt
from PySide6.QtWidgets import QApplication

from dgcalib_gui.gui.main_window import MainWindow
from dgcalib_gui.gui.recovery import RecoveryFile, diff_lines, read_recovery_file, recovery_path
from dgcalib_gui.io.project import Project

TIMEOUT = 15000
CHECK = Qt.ItemDataRole.CheckStateRole
pytestmark = pytest.mark.usefixtures("private_qsettings")


@pytest.fixture
def prompts(monkeypatch) -> dict:
    calls: dict = {"restore": [], "conflict": [], "elsewhere": [], "errors": []}
    answers = {"restore": True, "conflict": "keep"}

    def ask_restore(cls, parent, project_path, side):
        calls["restore"].append(project_path)
        return answers["restore"]

    def ask_conflict(cls, parent, project_path, side, differences):
        calls["conflict"].append(list(differences))
        return answers["conflict"]

    def notify(cls, parent, project_path, where):
        calls["elsewhere"].append(where)

    monkeypatch.setattr(RecoveryFile, "ask_restore", classmethod(ask_restore))
    monkeypatch.setattr(RecoveryFile, "ask_conflict", classmethod(ask_conflict))
    monkeypatch.setattr(RecoveryFile, "notify_open_elsewhere", classmethod(notify))
    monkeypatch.setattr(MainWindow, "show_error",
                        classmethod(lambda cls, p, t, text, d="": calls["errors"].append(text)))
    monkeypatch.setattr(MainWindow, "ask_save_changes", classmethod(lambda cls, p: "discard"))
    calls["answers"] = answers
    return calls


def _open(qtbot, w, path):
    with qtbot.waitSignal(w.resultApplied, timeout=TIMEOUT):
        assert w.open_project(path, run_calibration=True)


def _uncheck(qtbot, w, row):
    with qtbot.waitSignal(w.resultApplied, timeout=TIMEOUT):
        assert w.tree_model.setData(w.tree_model.index(row, 0), Qt.CheckState.Unchecked, CHECK)


def _crash_with_edits(qtbot, path: Path) -> None:
    """A window edits the project and goes without closing (no save, no discard)."""
    w = new_window(qtbot, register=False)
    _open(qtbot, w, path)
    _uncheck(qtbot, w, 1)
    assert recovery_path(path).exists()
    w.runner.abandon()
    w.deleteLater()
    QApplication.sendPostedEvents(None, QEvent.Type.DeferredDelete)


def _edit_file(path: Path, **changes) -> None:
    d = json.loads(path.read_text())
    d.update(changes)
    path.write_text(json.dumps(d, indent=2))


def test_a_file_changed_since_the_crash_is_a_conflict_kept_by_default(qtbot, prompts,
                                                                     project_path):
    _crash_with_edits(qtbot, project_path)
    _edit_file(project_path, outliers={"k": 4.5}, name="renamed on disk")
    w = new_window(qtbot)
    _open(qtbot, w, project_path)
    assert prompts["restore"] == [] and len(prompts["conflict"]) == 1
    diff = "\n".join(prompts["conflict"][0])
    assert "outliers.k: in the file 4.5, in the recovered edits 3.0" in diff
    assert 'name: in the file "renamed on disk"' in diff
    assert 'strips.disabled: in the file [], in the recovered edits ["2"]' in diff
    # kept: the newer file is what the window holds, and Save does not revert it
    assert w.project.settings().k == 4.5 and not w.isWindowModified()
    assert not recovery_path(project_path).exists()
    assert w.save()
    saved = json.loads(project_path.read_text())
    assert saved["outliers"]["k"] == 4.5 and saved["name"] == "renamed on disk"
    w.runner.abandon()


def test_a_conflict_restored_on_request(qtbot, prompts, project_path):
    _crash_with_edits(qtbot, project_path)
    _edit_file(project_path, outliers={"k": 4.5})
    prompts["answers"]["conflict"] = "restore"
    w = new_window(qtbot)
    _open(qtbot, w, project_path)
    assert len(prompts["conflict"]) == 1
    assert w.project.strips["disabled"] == ["2"] and w.isWindowModified()
    w.runner.abandon()


def test_an_unchanged_file_gets_the_plain_restore_prompt(qtbot, prompts, project_path):
    _crash_with_edits(qtbot, project_path)
    w = new_window(qtbot)
    _open(qtbot, w, project_path)
    assert prompts["restore"] == [project_path] and prompts["conflict"] == []
    assert w.project.strips["disabled"] == ["2"]
    w.runner.abandon()


def test_a_copied_folder_does_not_offer_the_originals_changes(qtbot, prompts, project_path,
                                                              tmp_path):
    _crash_with_edits(qtbot, project_path)
    copy = tmp_path / "copy"
    shutil.copytree(project_path.parent, copy)
    w = new_window(qtbot)
    _open(qtbot, w, copy / project_path.name)
    assert prompts["restore"] == [] and prompts["conflict"] == [] and prompts["elsewhere"] == []
    log = w.log.toPlainText()
    assert f"holds unsaved changes of {project_path}, not of this file" in log
    assert recovery_path(copy / project_path.name).exists()  # left as it is
    assert w.project.strips["disabled"] == []
    w.runner.abandon()


def test_a_second_window_is_told_the_project_is_open_elsewhere(qtbot, prompts, project_path):
    first = new_window(qtbot)
    _open(qtbot, first, project_path)
    _uncheck(qtbot, first, 1)
    side = recovery_path(project_path)
    before = side.read_bytes()
    second = new_window(qtbot)
    _open(qtbot, second, project_path)
    assert prompts["elsewhere"] == ["another window of this session"]
    assert prompts["restore"] == [] and prompts["conflict"] == []
    assert side.read_bytes() == before  # the first window's copy is untouched
    assert second.project.strips["disabled"] == []
    first.runner.abandon()
    second.runner.abandon()


def _sidecar_held_by(project_path: Path, pid: int, started) -> None:
    project = Project.load(project_path)
    project.set_strip_enabled("3", False)
    keeper = RecoveryFile(None)
    assert keeper.update(project)
    side = recovery_path(project_path)
    content = json.loads(side.read_text())
    content["holder"].update(pid=pid, started=started, window="elsewhere")
    side.write_text(json.dumps(content))


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_another_live_process_holding_the_project_is_named(qtbot, prompts, project_path):
    from dgcalib_gui.gui.recovery import _process_start

    parent = os.getppid()
    _sidecar_held_by(project_path, parent, _process_start(parent))
    w = new_window(qtbot)
    _open(qtbot, w, project_path)
    assert prompts["elsewhere"] == [f"another dgcalib window (process {parent})"]
    assert recovery_path(project_path).exists()
    w.runner.abandon()


def test_a_dead_or_reused_pid_is_a_crash(qtbot, prompts, project_path):
    dead = int(subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                              capture_output=True, text=True).stdout)
    _sidecar_held_by(project_path, dead, "1")
    w = new_window(qtbot)
    _open(qtbot, w, project_path)
    assert prompts["elsewhere"] == [] and prompts["restore"] == [project_path]
    w.runner.abandon()
    w.close()
    _sidecar_held_by(project_path, os.getppid(), "not its start time")  # a reused pid
    w2 = new_window(qtbot)
    _open(qtbot, w2, project_path)
    assert prompts["elsewhere"] == [] and len(prompts["restore"]) == 2
    w2.runner.abandon()


def test_the_sidecar_records_what_the_edits_were_made_on(project_path):
    project = Project.load(project_path)
    assert project.source_sha256 is not None
    project.set_strip_enabled("3", False)
    assert RecoveryFile(None).update(project)
    _, meta = read_recovery_file(project_path)
    assert meta["source_sha256"] == project.source_sha256
    assert meta["holder"]["pid"] == os.getpid() and meta["project_path"] == str(project_path)


def test_diff_lines_names_nested_and_absent_keys():
    a = {"outliers": {"k": 4.5}, "name": "x", "strips": {"disabled": []}}
    b = {"outliers": {"k": 3.0}, "strips": {"disabled": ["2"]}, "notes": "n"}
    assert diff_lines(a, b) == [
        "outliers.k: in the file 4.5, in the recovered edits 3.0",
        'name: in the file "x", in the recovered edits (absent)',
        'strips.disabled: in the file [], in the recovered edits ["2"]',
        'notes: in the file (absent), in the recovered edits "n"',
    ]


def test_a_recovery_file_is_read_as_strictly_as_a_project(project_path):
    from dgcalib_gui.errors import InputError

    side = recovery_path(project_path)
    side.write_text('{"dgcalib_recovery": 1, "dgcalib_recovery": 1, "project": {}}')
    with pytest.raises(InputError, match="given twice"):
        read_recovery_file(project_path)
    side.unlink()
    os.mkfifo(side)  # never opened: it would block
    with pytest.raises(InputError, match="is a FIFO"):
        read_recovery_file(project_path)
