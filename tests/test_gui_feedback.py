"""What the window tells the user (issue 18): the message bar after exports and runs, the
last folder per kind of export, the settings refusals, the progress text, the drift text
and the comparison's names.

One window for the file (module fixture), on a simulated project with a reversed strip
(a diagnostic: tests/test_diagnostics_front_ends.py); the preferences in the module's
own folder; ``QDesktopServices.openUrl`` recorded, never called.
"""

from __future__ import annotations

import copy
import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from PySide6.QtCore import QSettings
from PySide6.QtGui import QColor, QDesktopServices, QPalette
from pytestqt.qtbot import QtBot
from test_diagnostics_front_ends import write_project

from dgcalib_gui.gui import feedback
from dgcalib_gui.gui import message_bar as mb
from dgcalib_gui.gui.compare_view import display_names
from dgcalib_gui.gui.main_window import MainWindow
from dgcalib_gui.gui.range_spin import schema_number
from dgcalib_gui.gui.settings_dialog import SettingsDialog
from dgcalib_gui.gui.system_view import system_html

TIMEOUT = 30000
PLOTS = ("angles", "residuals", "plan")


@pytest.fixture(scope="module")
def env(request, tmp_path_factory, qapp):
    root = tmp_path_factory.mktemp("feedback")
    settings_dir = root / "qsettings"
    settings_dir.mkdir()
    mp = pytest.MonkeyPatch()
    mp.setenv("DGCALIB_SETTINGS_DIR", str(settings_dir))
    QSettings.setPath(QSettings.Format.IniFormat, QSettings.Scope.UserScope, str(settings_dir))
    errors: list = []
    mp.setattr(MainWindow, "show_error", classmethod(
        lambda cls, parent, title, text, details="": errors.append((title, text))))
    mp.setattr(MainWindow, "ask_save_changes", classmethod(lambda cls, parent: "discard"))
    opened: list = []
    mp.setattr(QDesktopServices, "openUrl", staticmethod(lambda url: opened.append(url) or True))
    asked: list = []  # (title, suggested) of each save dialog
    answer: dict = {"path": ""}

    def ask_save_path(cls, parent, title, suggested, filters):
        asked.append((title, suggested))
        return str(answer["path"])

    mp.setattr(MainWindow, "ask_save_path", classmethod(ask_save_path))
    (root / "project").mkdir()
    project_path = write_project(root / "project", reverse_strip=3)
    bot = QtBot(request)
    w = MainWindow(remember_layout=False)
    w.resize(1400, 900)
    w.show()
    with bot.waitSignal(w.resultApplied, timeout=TIMEOUT):
        assert w.open_project(project_path, run_calibration=True)
    yield SimpleNamespace(w=w, root=root, project_path=project_path, errors=errors,
                          opened=opened, asked=asked, answer=answer, settings_dir=settings_dir,
                          bot=bot)
    w.runner.abandon()
    w.setWindowModified(False)
    w.close()
    w.deleteLater()
    mp.undo()


def _bar_files(msg: mb.Message) -> list[str]:
    """The file names a "files written" message lists (after its last ': ')."""
    names = msg.text.split(" (")[0].rsplit(": ", 1)[1]
    return names.split(", ")


def _listing(folder: Path) -> set[str]:
    return {p.name for p in folder.iterdir()}


def test_run_warning_in_the_bar_and_gone_after_a_clean_run(env):
    w = env.w
    res = w.output.result  # the engine's warnings (tests/test_gui_diagnostics.py checks them)
    assert [d.code for d in res.diagnostics] == ["strip-gross"] and len(res.warnings) == 1
    msg = w.message_bar.find("Calibration")
    assert msg is not None and msg.level == mb.WARNING and msg is w.message_bar.current()
    assert msg.text.startswith("1 warning: strip 3 is 180.0 deg off the others")
    assert "…" in msg.text and not msg.text.endswith(" …")  # cut, and no "more" for one
    assert msg.detail == f"• {res.warnings[0]}"  # the whole warning in the tooltip
    assert w.message_bar.links() == ["Show all"]
    w.log_dock.hide()
    w.message_bar.activate("Show all")
    assert w.log_dock.isVisible() and w.results_dock.isVisible()
    assert not w.results.diagnostics_box.isHidden()
    # a rerun without the warning (strip 3 off) takes the message away, not a stale one
    s3 = w.tree_model.strip_ids.index("3")
    assert w.tree_model.set_strip_enabled(s3, False)  # as the tree's checkbox does
    with env.bot.waitSignal(w.resultApplied, timeout=TIMEOUT):
        w.run_calibration()
    assert w.output.result.warnings == []
    assert w.message_bar.find("Calibration") is None
    w.rerun_timer.stop()


def test_export_lists_exactly_the_files_written_and_opens_their_folder(env):
    w = env.w
    folder = env.root / "exports" / "calibration"
    folder.mkdir(parents=True)
    env.answer["path"] = folder / "out.calibration.json"
    env.asked.clear()
    w.actions_["export"].trigger()
    title, suggested = env.asked[-1]
    assert "summary.txt" in title and "NAME_plan.png" in title  # the dialog says what else
    # the first export of its kind starts in the project folder
    assert Path(suggested).parent == env.project_path.parent
    want = {"out.calibration.json", "out.summary.txt"} | {f"out_{n}.png" for n in PLOTS}
    assert _listing(folder) == want  # nothing else written (no temporary left)
    msg = w.message_bar.find("Calibration exported")
    assert msg.level == mb.SUCCESS and msg in w.message_bar.shown()
    assert sorted(_bar_files(msg)) == sorted(want)
    assert f"5 files written in {folder}" in msg.text
    assert msg.detail.splitlines() == [str(folder / n) for n in _bar_files(msg)]
    log = w.log.toPlainText()
    assert all(f"written: {folder / n}" in log for n in want)
    env.opened.clear()
    w.message_bar.activate("Open folder", msg)
    assert len(env.opened) == 1 and env.opened[0].isLocalFile()
    assert Path(env.opened[0].toLocalFile()) == folder
    assert "Open file" not in [label for label, _ in msg.links]  # five files: the folder
    timer = w.message_bar.timer_for(msg)
    assert timer is not None and timer.isActive()  # a success goes by itself
    assert feedback.last_folder("calibration") == folder

    # again into the same folder: the JSON, the summary and the plots exist, asked before
    # replacing (by the window, after the output policy: the file dialog does not ask)
    before = {n: (folder / n).stat().st_mtime_ns for n in want}
    asked = []
    orig = feedback.ask_replace
    feedback.ask_replace = lambda parent, paths: asked.append(paths) or False
    try:
        w.actions_["export"].trigger()
    finally:
        feedback.ask_replace = orig
    assert [sorted(p.name for p in a) for a in asked] == [sorted(want)]
    assert {n: (folder / n).stat().st_mtime_ns for n in want} == before  # nothing rewritten
    # and the dialog started in the folder of the last calibration export
    assert Path(env.asked[-1][1]).parent == folder


def test_plots_export_lists_its_three_files_and_not_the_name_chosen(env):
    w = env.w
    folder = env.root / "exports" / "plots"
    folder.mkdir(parents=True)
    env.answer["path"] = folder / "fig.svg"
    w.actions_["export_plots"].trigger()
    want = {f"fig_{n}.svg" for n in PLOTS}
    assert _listing(folder) == want
    msg = w.message_bar.find("Plots exported")
    assert set(_bar_files(msg)) == want
    assert feedback.last_folder("plots") == folder


def test_last_folder_is_remembered_per_kind(env):
    w = env.w
    report_dir = env.root / "exports" / "report"
    report_dir.mkdir(parents=True)
    env.answer["path"] = report_dir / "r.report.html"
    env.asked.clear()
    w.actions_["export_report"].trigger()
    # the report's first dialog: not the calibration's folder (another kind)
    assert Path(env.asked[-1][1]).parent == env.project_path.parent
    assert _listing(report_dir) == {"r.report.html"}
    msg = w.message_bar.find("Report exported")
    assert _bar_files(msg) == ["r.report.html"]
    env.opened.clear()
    w.message_bar.activate("Open file", msg)
    assert Path(env.opened[-1].toLocalFile()) == report_dir / "r.report.html"
    # each kind its own key, in the test's own preferences file
    assert feedback.last_folder("report") == report_dir
    assert feedback.last_folder("calibration") == env.root / "exports" / "calibration"
    ini = QSettings(str(env.settings_dir / "dgcalib-gui.ini"), QSettings.Format.IniFormat)
    assert Path(ini.value("last_folder/report")) == report_dir
    env.answer["path"] = ""  # cancelled: nothing written, nothing remembered
    w.actions_["export_report"].trigger()
    assert Path(env.asked[-1][1]) == report_dir / f"{env.project_path.stem}.report.html"
    assert feedback.last_folder("report") == report_dir
    # a folder that is gone is not suggested; an unknown kind is an error
    gone = env.root / "gone"
    gone.mkdir()
    feedback.remember_folder("eo", gone / "x.txt")
    assert feedback.last_folder("eo") == gone
    gone.rmdir()
    assert feedback.last_folder("eo") is None
    with pytest.raises(ValueError, match="folder kind 'plot'"):
        feedback.last_folder("plot")


def test_export_error_goes_to_the_bar_not_a_dialog(env):
    w = env.w
    env.answer["path"] = env.project_path.with_name("at.txt")  # an input of the run
    before = env.answer["path"].read_bytes()
    w.actions_["export"].trigger()
    msg = w.message_bar.current()
    assert msg.level == mb.CRITICAL and msg.title == "Cannot export the calibration"
    assert "is an input of this run" in msg.text and env.errors == []
    assert env.answer["path"].read_bytes() == before
    w.log_dock.hide()
    w.message_bar.activate("Show log")
    assert w.log_dock.isVisible()
    w.message_bar.dismiss(msg)


def test_reload_says_so_in_the_bar(env, monkeypatch):
    w, safety = env.w, env.w.safety
    at = str(env.project_path.with_name("at.txt"))
    monkeypatch.setattr(type(safety), "ask_reload", classmethod(lambda cls, *a: False))
    safety._on_changed_on_disk([at])
    msg = w.message_bar.find("Changed on disk")
    assert msg.level == mb.WARNING and "at.txt changed; not reloaded" in msg.text
    monkeypatch.setattr(type(safety), "ask_reload", classmethod(lambda cls, *a: True))
    with env.bot.waitSignal(w.resultApplied, timeout=TIMEOUT):
        safety._on_changed_on_disk([at])
    msgs = [m for m in w.message_bar.messages() if m.title == "Changed on disk"]
    assert len(msgs) == 1 and msgs[0].level == mb.INFO and msgs[0].text == "reloaded at.txt"


def test_settings_refusal_keeps_the_value_red_with_the_range(env, qtbot):
    for typed in ("-5", "99999", "0"):  # what Qt's spin box made 5, 9 and 30 again
        _refused(env, qtbot, typed)


def _refused(env, qtbot, typed: str) -> None:
    project = env.w.project
    before = copy.deepcopy(project.data)
    dialog = SettingsDialog(project)
    qtbot.addWidget(dialog)
    box = dialog.max_turn
    node = schema_number("strips.max_turn_deg")  # the range is the schema's
    assert (box.lo, box.hi, box.lo_exclusive) == (node.minimum, node.maximum,
                                                  node.exclusive_minimum) == (0.0, 180.0, True)
    assert dialog.ok_button.isEnabled() and not any(b.refused_shown() for b in dialog.numbers)
    box.lineEdit().selectAll()
    qtbot.keyClicks(box.lineEdit(), typed)
    assert box.lineEdit().text().startswith(typed)  # every key taken: no 5, no 9
    box.interpretText()  # leaving the field: not reverted, not clamped
    assert box.value() == float(typed)
    assert box.lineEdit().text() == f"{float(typed):.1f} °"
    assert box.palette().color(QPalette.ColorRole.Text) == QColor("#C00000")
    assert [b.what for b in dialog.numbers if b.refused_shown()] == [box.what]  # only it
    assert "allowed: > 0.0 and <= 180.0 °" in box.toolTip()
    assert f"New strip after a turn of: {float(typed):.1f} is refused" in dialog.error_label.text()
    assert not dialog.ok_button.isEnabled()
    dialog.accept()  # Enter, or a script: refused with the reason, the project unchanged
    assert dialog.result() != dialog.DialogCode.Accepted
    assert project.data == before
    box.lineEdit().selectAll()
    qtbot.keyClicks(box.lineEdit(), "45")
    assert dialog.ok_button.isEnabled() and not box.refused_shown() and \
        dialog.error_label.text() == ""
    assert box.palette().color(QPalette.ColorRole.Text) == \
        dialog.palette().color(QPalette.ColorRole.Text)  # its colours back
    assert dialog.new_data()["strips"]["max_turn_deg"] == 45.0


def test_settings_ranges_of_other_fields_are_the_schemas(env, qtbot):
    dialog = SettingsDialog(env.w.project)
    qtbot.addWidget(dialog)

    def typed(box, text):
        box.lineEdit().selectAll()
        qtbot.keyClicks(box.lineEdit(), text)
        box.interpretText()
        return box.problem()

    assert typed(dialog.k, "99999") is None  # any positive k is a valid project
    assert "allowed: > 0.00" in typed(dialog.k, "0")
    assert typed(dialog.k, "2.5") is None
    terrain = dialog.terrain[0]
    assert typed(terrain, "-20000") and "-11000.0 to 10000.0 m" in terrain.problem()
    assert typed(terrain, "-10500") is None  # below the old widget's -10000, in the schema
    assert terrain.number() == -10500.0
    terrain.lineEdit().clear()
    terrain.interpretText()
    assert terrain.problem() is None and terrain.number() is None  # empty: not set
    assert terrain.text() == "not set"
    assert "c: 0.000 is refused" in typed(dialog.focal, "0")
    dialog.origin[0].setEnabled(True)
    assert "latitude_deg" in typed(dialog.origin[0], "91") and \
        "-90.00000000 to 90.00000000" in dialog.origin[0].problem()
    dialog.origin[0].setEnabled(False)  # a field that does not apply does not block OK
    assert dialog.problems() == [dialog.focal.problem()]


def test_progress_text_one_line_elided_full_text_in_tooltip(env):
    w = env.w
    p = w.progress
    w._on_progress(0.76, "block and strip estimates")
    assert p.bar.text() == "76%" and p.label.full_text() == "block and strip estimates"
    assert p.label.toolTip() == "block and strip estimates"
    assert not p.label.wordWrap()
    long = "reading the navigation file " + "x" * 200
    w._on_progress(0.1, long)
    shown = p.label.text()
    assert shown.endswith("…") and len(shown) < len(long)
    assert p.label.fontMetrics().horizontalAdvance(shown) <= p.label.width()
    assert p.label.toolTip() == long and long in p.bar.toolTip()
    assert p.label.sizeHint().height() < 2 * p.label.fontMetrics().height()


def test_drift_text_is_value_plus_minus_sigma_per_angle(env):
    result = env.w.output.result
    drifts = result.system.boresight_drift
    assert drifts
    html_text = system_html(result)
    rows = re.findall(r"<tr>(.*?)</tr>", html_text.split("Boresight drift")[1])
    cells = [[re.sub(r"<[^>]+>|&nbsp;", "", c).strip()
              for c in re.findall(r"<td[^>]*>(.*?)</td>", row)] for row in rows]
    cells = [c for c in cells if c]
    k = 0
    for d in drifts:
        assert cells[k][0] == f"block {d.block}, over {d.duration_h:.2f} h"
        for j, name in enumerate(("ex", "ey", "ez")):
            v, s = d.value_deg_per_h[j], d.sigma_deg_per_h[j]
            assert s > 0
            assert cells[k + 1 + j] == [name, f"{v:+.4f}", f"± {s:.4f}", "°/h",
                                        "*" if d.significant[j] else ""]
        k += 4
    assert "± -" not in html_text and "± +" not in html_text


def test_compare_names_a_and_b_by_their_files(env):
    w = env.w
    a = Path("/x/c1/project.calibration.json")
    assert display_names(a, Path("/x/c1/other.json")) == ("project.calibration.json",
                                                          "other.json")
    assert display_names(a, Path("/x/c2/project.calibration.json")) == (
        "c1/project.calibration.json", "c2/project.calibration.json")
    assert display_names(Path("/a/s/p.json"), Path("/b/s/p.json")) == ("a/s/p.json",
                                                                      "b/s/p.json")
    assert display_names(None, a) == ("current result", "project.calibration.json")
    # in the window: the current result (A) against the exported file (B)
    other = env.root / "exports" / "calibration" / "out.calibration.json"
    assert other.exists()
    orig = MainWindow.ask_calibration_path
    MainWindow.ask_calibration_path = classmethod(lambda cls, parent, folder: str(other))
    try:
        w.actions_["compare"].trigger()
    finally:
        MainWindow.ask_calibration_path = orig
    dialog = w.compare_dialog
    assert dialog is not None and dialog.isVisible() and not dialog.isModal()
    a_name, b_name = dialog.names
    assert (a_name, b_name) == (env.project_path.name, "out.calibration.json")
    heads = [dialog.table.horizontalHeaderItem(c).text()
             for c in range(dialog.table.columnCount())]
    assert heads[2] == f"A: {a_name}" and heads[4] == f"B: {b_name}"
    assert f"A: {a_name}" in dialog.lines()[0] and f"B: {b_name}" in dialog.lines()[1]
    assert not dialog.table.wordWrap()
    rows = dialog.row_texts()
    assert rows and all(len(t) <= 40 for r in rows for t in r)
    first = dialog.comparison.rows[0]
    assert rows[0][0] == first.name and float(rows[0][2]) == pytest.approx(first.a, abs=1e-6)
    for r in range(dialog.table.rowCount()):  # a cut cell says it all in its tooltip
        item = dialog.table.item(r, 9)
        assert item.toolTip().startswith(item.text().rstrip("…"))
    # the same result exported: no significant difference
    assert np.all([not d.significant for d in dialog.comparison.rows])
    dialog.close()


def test_eo_export_and_the_project_dialogs_folders(env, monkeypatch):
    w = env.w
    eo_dir = env.root / "exports" / "eo"
    eo_dir.mkdir(parents=True)
    monkeypatch.setattr(MainWindow, "ask_eo_options", classmethod(
        lambda cls, parent, has_shifts, unavailable=None:
        {"format": "csv", "frame": "grid", "apply_shifts": False}))
    env.answer["path"] = eo_dir / "eo.csv"
    w.actions_["export_eo"].trigger()
    assert _listing(eo_dir) == {"eo.csv"}
    msg = w.message_bar.find("Exterior orientation exported")
    n_images = len(w.output.data.obs.image_id)
    assert _bar_files(msg) == ["eo.csv"] and f"(csv, grid frame, {n_images} images)" in msg.text
    assert feedback.last_folder("eo") == eo_dir
    # the project's own dialogs start where the last project was opened or saved
    assert feedback.last_folder("project") == env.project_path.parent
    folders = []
    monkeypatch.setattr(MainWindow, "ask_open_path",
                        classmethod(lambda cls, parent, folder: folders.append(folder) or ""))
    elsewhere = env.root / "elsewhere"
    elsewhere.mkdir()
    feedback.remember_folder("project", elsewhere / "x.dgcal")
    w.open_dialog()
    assert folders == [str(elsewhere)]
