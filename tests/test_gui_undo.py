"""Undo and redo of every kind of edit (gui/undo.py): the exact result comes back.

One window for the file (a copy of a sample project, opened once); each test
leaves the stack where it found it, at the project as opened. "Exact" is bit for
bit: every result array compared as bytes. The engine is the independent
reference for what an edit gives (the project file with the edit written in by
the test, calibrated without the window).
"""

from __future__ import annotations

import copy
import gc
import json
import shutil

import numpy as np
import pytest
from conftest import copy_sample
from pyqtgraph import Point
from PySide6.QtCore import QEventLoop, QModelIndex, QPointF, Qt, QTimer
from PySide6.QtGui import QKeySequence
from PySide6.QtWidgets import QApplication, QMenu, QToolTip

from dgcalib_gui.core.calibration import calibrate
from dgcalib_gui.gui import plot_select
from dgcalib_gui.gui.context_menus import (
    find_action,
    image_menu,
    strip_menu,
    strip_table_menu,
    tree_menu,
)
from dgcalib_gui.gui.data_safety import DataSafety
from dgcalib_gui.gui.file_watch import RelocateDialog
from dgcalib_gui.gui.main_window import MainWindow
from dgcalib_gui.gui.settings_dialog import SettingsDialog
from dgcalib_gui.gui.undo import set_image_overrides
from dgcalib_gui.io.loader import load_project_data
from dgcalib_gui.io.project import Project

CHECK = Qt.ItemDataRole.CheckStateRole
TIMEOUT = 15000


def fingerprint(result) -> list[bytes]:
    """Every number of a result, as bytes (a difference in the last bit shows)."""
    arrays = [result.block_angles_rad, result.block_sigma_rad, result.angles_rad,
              result.pc_residual_m, result.outlier, result.excluded, result.included,
              result.used, result.used_in_strip, result.normalised, result.outlier_scale,
              np.array([result.block_n_used, result.iterations, result.outlier_threshold])]
    for st in result.strips:
        arrays += [st.angles_rad, st.sigma_rad, st.pc_mean_m, st.pc_std_m,
                   np.array([st.n_used, st.enabled, st.gross])]
    return [np.ascontiguousarray(a).tobytes() for a in arrays]


def wait_for(signal, action=None, timeout_ms: int = TIMEOUT) -> list:
    """Do ``action`` and wait for ``signal``; its arguments.

    (Not qtbot: a test with qtbot ends with a full garbage collection, some 0.2 s
    here; the module collects once, at its end.)
    """
    got: list = []
    loop = QEventLoop()

    def done(*args):
        got.append(args)
        loop.quit()

    signal.connect(done)
    try:
        if action is not None:
            action()
        if not got:
            QTimer.singleShot(timeout_ms, loop.quit)
            loop.exec()
    finally:
        signal.disconnect(done)
    assert got, "timed out"
    return list(got[0])


def wait_until(condition, timeout_ms: int = TIMEOUT) -> None:
    loop = QEventLoop()
    poll = QTimer(interval=2)
    poll.timeout.connect(lambda: condition() and loop.quit())
    poll.start()
    QTimer.singleShot(timeout_ms, loop.quit)
    if not condition():
        loop.exec()
    poll.stop()
    assert condition(), "timed out"


def make_window() -> MainWindow:
    """A shown window whose plots are hidden (not drawn on each re-run) until a test
    shows them (:func:`show_tab`)."""
    w = MainWindow(remember_layout=False)
    w.rerun_timer.setInterval(0)  # re-run at once (the delay is for clicking, not tests)
    w.resize(900, 640)
    w.tabs.hide()
    w.show()
    return w


def close_window(w: MainWindow) -> None:
    w.runner.abandon()
    w.setWindowModified(False)
    w.close()
    w.deleteLater()
    QApplication.processEvents()


@pytest.fixture(scope="module")
def env(qapp, tmp_path_factory):
    """The window with the project opened and calibrated; the engine's inputs."""
    path = copy_sample(tmp_path_factory.mktemp("undo"))
    errors: list = []
    gc.disable()  # (as for a qtbot test: collected in the main thread, at the end)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(MainWindow, "show_error",
                   classmethod(lambda cls, parent, title, text, details="":
                               errors.append((title, text))))
        mp.setattr(MainWindow, "ask_save_changes", classmethod(lambda cls, parent: "discard"))
        mp.setattr(DataSafety, "ask_reload", classmethod(lambda cls, *a: False))
        w = make_window()
        wait_for(w.resultApplied, lambda: w.open_project(path, run_calibration=True))
        project = Project.load(path)
        env = {"window": w, "path": path, "obs": load_project_data(project).obs,
               "data": copy.deepcopy(project.data), "errors": errors}
        env["r0"] = w.output.result
        yield env
        close_window(w)
    gc.collect()
    gc.enable()


@pytest.fixture
def win(env):
    w = env["window"]
    assert w.undo.stack.index() == 0 and w.project.data == env["data"]
    yield w
    assert not env["errors"]


def engine(env, edit):
    """The engine's result for the project file with ``edit(data)`` applied."""
    data = copy.deepcopy(env["data"])
    edit(data)
    return calibrate(env["obs"], Project(data, env["path"]).settings())


def rerun(w, action):
    """Do ``action``; the result of the re-run it starts (once the tree shows it)."""
    out = wait_for(w.runner.resultReady, action)[0]
    wait_until(lambda: w.tree_model.result is out.result)
    return out.result


def show_tab(w, tab: int) -> None:
    """Show a plot tab and wait for its layers (its geometry set)."""
    w.tabs.show()
    w.tabs.setCurrentIndex(tab)
    QApplication.processEvents()
    wait_until(lambda: not any(p.prerender_pending() for p in w.plots.values()))


def image_row(w, i):
    return w.tree_model.index_of_image(i)


def an_image(result, outlier: bool, strip: int = 1) -> int:
    ok = (result.strip_index == strip) & (result.outlier == outlier)
    return int(np.flatnonzero(ok)[len(np.flatnonzero(ok)) // 2])


def trigger(menu, name: str) -> None:
    """Trigger an action of a menu (held until then: a menu without parent is collected)."""
    find_action(menu, name).trigger()


def assert_same(a, b) -> None:
    assert fingerprint(a) == fingerprint(b)


def close_to(a, b) -> bool:
    return np.allclose(a.block_angles_rad, b.block_angles_rad, rtol=0, atol=1e-12)


def test_image_edits_undo_redo_each_a_step(env, win):
    w, r0 = win, env["r0"]
    stack, model = w.undo.stack, w.tree_model
    i = an_image(r0, outlier=False)
    j = an_image(r0, outlier=False, strip=2)
    iid, jid = str(r0.image_id[i]), str(r0.image_id[j])
    # a checkbox in the tree
    r1 = rerun(w, lambda: model.setData(image_row(w, i), Qt.CheckState.Unchecked, CHECK))
    ref = engine(env, lambda d: d["images"].update(exclude=[iid]))
    assert close_to(r1, ref) and not close_to(r1, r0)
    assert stack.count() == 1 and stack.text(0) == f"Exclude image {iid}"
    assert w.undo.actions["undo"].text() == f"&Undo Exclude image {iid}"
    assert w.isWindowModified()
    # the double-click path: a second, separate step
    r2 = rerun(w, lambda: w.toggle_image(j))
    assert stack.count() == 2 and stack.text(1) == f"Exclude image {jid}"
    assert close_to(r2, engine(env, lambda d: d["images"].update(exclude=[iid, jid])))
    # undo: one step at a time, each the exact result before it
    assert_same(rerun(w, stack.undo), r1)
    assert w.project.images["exclude"] == [iid]
    assert model.index_of_image(j).data(CHECK) == Qt.CheckState.Checked
    assert_same(rerun(w, stack.undo), r0)
    assert w.project.data == env["data"] and not w.isWindowModified()
    assert model.index_of_image(i).data(CHECK) == Qt.CheckState.Checked
    assert_same(rerun(w, stack.redo), r1)
    assert model.index_of_image(i).data(CHECK) == Qt.CheckState.Unchecked
    assert w.isWindowModified() and stack.canRedo()
    # a new edit after an undo drops the redo of the old one
    r3 = rerun(w, lambda: model.setData(model.index(2, 0), Qt.CheckState.Unchecked, CHECK))
    sid = model.strip_ids[2]
    assert stack.count() == 2 and not stack.canRedo()
    assert stack.text(1) == f"Disable strip {sid}"
    assert close_to(r3, engine(env, lambda d: d.update(
        strips={**d["strips"], "disabled": [sid]}, images={**d["images"], "exclude": [iid]})))
    assert_same(rerun(w, lambda: stack.setIndex(0)), r0)


def test_outlier_overrides_from_the_point_menu(env, win):
    w, r0 = win, env["r0"]
    stack = w.undo.stack
    o = an_image(r0, outlier=True, strip=int(r0.strip_index[np.flatnonzero(r0.outlier)[0]]))
    oid = str(r0.image_id[o])
    menu = image_menu(w, o)
    assert [a.objectName() for a in menu.actions() if a.objectName()] == [
        "image_exclude", "image_force_in", "image_reset", "image_show_in_tree",
        "image_copy_id"]
    assert find_action(menu, "Reset to rule").isEnabled() is False
    r1 = rerun(w, find_action(menu, "Force in").trigger)
    assert r1.included[o] and r1.used_in_strip[o] and not r0.used_in_strip[o]
    assert close_to(r1, engine(env, lambda d: d["images"].update(include=[oid])))
    assert stack.text(0) == f"Force in image {oid}"
    menu = image_menu(w, o)
    assert not find_action(menu, "image_force_in").isEnabled()
    assert find_action(menu, "image_reset").isEnabled()
    r2 = rerun(w, find_action(menu, "image_reset").trigger)  # back to the rule
    assert stack.text(1) == f"Reset image {oid} to the rule"
    assert_same(r2, r0)
    assert_same(rerun(w, stack.undo), r1)  # forced in again
    assert_same(rerun(w, stack.undo), r0)
    # Copy id and Show in tree: no edits
    trigger(image_menu(w, o), "image_copy_id")
    assert QApplication.clipboard().text() == oid
    trigger(image_menu(w, o), "image_show_in_tree")
    assert w.tree_model.image_of(w.tree.currentIndex()) == o
    assert stack.index() == 0 and stack.count() == 2


def test_strip_menu_actions_one_command_each(env, win):
    w, r0 = win, env["r0"]
    stack, model = w.undo.stack, w.tree_model
    s = int(r0.strip_index[np.flatnonzero(r0.outlier)[0]])  # a strip with outliers
    sid, ids = model.strip_ids[s], list(model.strip_ids)
    # (Disable strip: the strip table's test) only this strip: every other strip off
    r2 = rerun(w, lambda: trigger(strip_menu(w, s), "strip_only"))
    others = [t for t in ids if t != sid]
    assert sorted(w.project.strips["disabled"]) == sorted(others)
    assert stack.count() == 1 and stack.text(0) == f"Only strip {sid}"
    assert close_to(r2, engine(env, lambda d: d["strips"].update(disabled=others)))
    assert not find_action(strip_menu(w, s), "strip_only").isEnabled()
    # exclude the strip's outliers: exactly the rule's, one step
    flagged = np.flatnonzero(r2.outlier & (r2.strip_index == s))
    assert flagged.size >= 1
    menu = strip_menu(w, s)
    action = find_action(menu, "strip_exclude_outliers")
    assert action.text() == f"Exclude outliers of this strip ({flagged.size})"
    r3 = rerun(w, action.trigger)
    assert sorted(w.project.images["exclude"]) == sorted(r2.image_id[flagged].astype(str))
    assert stack.count() == 2
    assert stack.text(1) == (f"Exclude 1 outlier of strip {sid}" if flagged.size == 1 else
                             f"Exclude {flagged.size} outliers of strip {sid}")
    assert np.array_equal(r3.excluded, np.isin(np.arange(r0.outlier.size), flagged))
    assert not find_action(strip_menu(w, s), "strip_exclude_outliers").isEnabled()
    # two steps back at once (the history view does this): the result as opened
    assert_same(rerun(w, lambda: stack.setIndex(0)), r0)
    # expand / collapse: no edit
    index = model.strip_index_of(s)
    w.tree.collapse(index)
    trigger(strip_menu(w, s), "Expand")
    assert w.tree.isExpanded(index)
    trigger(strip_menu(w, s), "Collapse")
    assert not w.tree.isExpanded(index) and stack.index() == 0


def test_strip_table_menu(env, win):
    w, r0 = win, env["r0"]
    table_model = w.results.strip_model
    row = 3
    sid = table_model.strips[row].id
    menu = strip_table_menu(w, table_model.index(row, 0))
    r1 = rerun(w, find_action(menu, "Disable strip").trigger)
    assert w.project.strips["disabled"] == [sid]
    assert w.undo.stack.text(0) == f"Disable strip {sid}"
    assert close_to(r1, engine(env, lambda d: d["strips"].update(disabled=[sid])))
    assert find_action(menu, "strip_toggle").text() == "Disable strip"
    again = strip_table_menu(w, table_model.index(row, 0))
    assert find_action(again, "strip_toggle").text() == "Enable strip"
    trigger(strip_table_menu(w, table_model.index(row, 0)), "Show in tree")
    assert w.tree_model.strip_of(w.tree.currentIndex()) == w.tree_model.strip_ids.index(sid)
    w.results.table.clearSelection()
    trigger(strip_table_menu(w, table_model.index(row, 0)), "table_copy")
    assert QApplication.clipboard().text().startswith("Strip")
    # a click on one cell selects its row (a strip): Copy copies the whole row
    table = w.results.table
    table.setCurrentIndex(table.model().index(row, 2))
    trigger(strip_table_menu(w, table_model.index(row, 2)), "table_copy")
    header, line = QApplication.clipboard().text().split("\n")
    n_columns = table.model().columnCount()
    assert len(header.split("\t")) == len(line.split("\t")) == n_columns
    assert line.split("\t")[0] == str(table.model().index(row, 0).data())
    assert_same(rerun(w, w.undo.stack.undo), r0)


def test_tree_menu_of_each_row(env, win):
    w, r0 = win, env["r0"]
    model = w.tree_model
    i = an_image(r0, outlier=False)
    image = tree_menu(w, model.index_of_image(i, 3))  # any column of the row
    assert [a.objectName() for a in image.actions() if a.objectName()] == [
        "image_exclude", "image_force_in", "image_reset", "image_copy_id"]
    assert image.actions()[0].text() == f"Image {r0.image_id[i]}"  # its section title
    strip = tree_menu(w, model.index(4, 0))
    assert [a.text() for a in strip.actions() if a.objectName()][:2] == [
        "Disable strip", "Only this strip"]
    assert tree_menu(w, QModelIndex()) is None  # below the rows
    # Exclude image from an image row; undone before the re-run (one re-run, the last)
    iid = str(r0.image_id[i])
    trigger(image, "image_exclude")
    assert w.project.images["exclude"] == [iid]
    assert w.undo.stack.text(0) == f"Exclude image {iid}"
    assert_same(rerun(w, w.undo.stack.undo), r0)
    assert w.tree.contextMenuPolicy() == Qt.ContextMenuPolicy.CustomContextMenu
    assert w.results.table.contextMenuPolicy() == Qt.ContextMenuPolicy.CustomContextMenu


def test_settings_change_undo_reruns_with_the_restored_settings(env, win, monkeypatch):
    w, r0 = win, env["r0"]
    stack = w.undo.stack

    def dialog(change):
        def edit(cls, parent, project):  # what the dialog's apply() does
            new = copy.deepcopy(project.data)
            change(new)
            changed = {k for k in {*new, *project.data} if new.get(k) != project.data.get(k)}
            project.data.clear()
            project.data.update(new)
            return changed
        monkeypatch.setattr(SettingsDialog, "edit", classmethod(edit))

    dialog(lambda d: d["outliers"].update(k=2.0))
    r1 = rerun(w, w.edit_settings)
    assert r1.k == 2.0 and r1.n_outliers > r0.n_outliers
    assert close_to(r1, engine(env, lambda d: d["outliers"].update(k=2.0)))
    assert stack.text(0) == "Change settings: outliers"
    # undo: k = 3 again, and the re-run uses it (not the settings of the edit)
    r = rerun(w, stack.undo)
    assert w.project.data == env["data"] and r.k == 3.0
    assert_same(r, r0)
    assert_same(rerun(w, stack.redo), r1)
    # an image, then a change of an input section (the files read again)
    i = an_image(r0, outlier=False)
    r2 = rerun(w, lambda: w.toggle_image(i))
    dialog(lambda d: d["at"].update(ltp_origin=None))
    out = wait_for(w.runner.resultReady, w.edit_settings)[0]
    assert out.loaded and stack.count() == 3 and stack.text(2) == "Change settings: at"
    assert_same(out.result, r2)  # (the same values, read again)
    dialog(lambda d: None)
    w.edit_settings()  # nothing changed (or cancelled): no step
    assert stack.count() == 3 and stack.index() == 3
    # all three undone at once: the read the first undo starts has k = 2 and the
    # image out; it must give way to one with the project as restored (a result it
    # had sent before it was cancelled may show first: the last one counts)
    stack.setIndex(0)
    wait_until(lambda: not (w.runner.running or w._rerun_pending or w.rerun_timer.isActive())
               and w.output is not None and w.tree_model.result is w.output.result)
    assert w.project.data == env["data"] and w.output.loaded
    assert_same(w.output.result, r0)


class FakeDrag:
    """What the ViewBox gets from pyqtgraph for a left-button drag (positions in the
    ViewBox's coordinates)."""

    def __init__(self, start, pos, mods, start_event: bool, finish: bool) -> None:
        self.start, self.position, self.mods = Point(start), Point(pos), mods
        self.first, self.last, self.accepted = start_event, finish, False

    def isStart(self):  # noqa: N802 (pyqtgraph's names)
        return self.first

    def isFinish(self):  # noqa: N802
        return self.last

    def button(self):
        return Qt.MouseButton.LeftButton

    def modifiers(self):
        return self.mods

    def buttonDownPos(self, button=None):  # noqa: N802
        return self.start

    def pos(self):
        return self.position

    def lastPos(self):  # noqa: N802
        return self.start

    def accept(self):
        self.accepted = True


def drag(vb, view_a: QPointF, view_b: QPointF, mods) -> None:
    a, b = vb.childGroup.mapToParent(view_a), vb.childGroup.mapToParent(view_b)
    vb.mouseDragEvent(FakeDrag(a, (a + b) / 2, mods, True, False))
    vb.mouseDragEvent(FakeDrag(a, b, mods, False, True))


def test_rectangle_excludes_exactly_the_images_inside(env, win):
    w, r0 = win, env["r0"]
    stack, plot = w.undo.stack, w.angle_plot
    show_tab(w, 0)
    x, y = plot._pick_xy[0]
    ex = np.degrees(r0.angles_rad[:, 0])
    assert np.array_equal(y, ex, equal_nan=True)  # the panel draws ex in degrees
    # a box over the upper half of strip 2's points (its x range, y above their median)
    s2 = r0.strip_index == 1
    x0, x1 = x[s2].min() - 0.5, x[s2].max() + 0.5
    y0, y1 = float(np.median(ex[s2])), float(np.nanmax(ex)) + 1.0
    inside = np.flatnonzero(s2 & (ex >= y0))
    assert 2 <= inside.size < s2.sum()
    vb = plot.panels[0].getViewBox()
    shift = Qt.KeyboardModifier.ShiftModifier
    r1 = rerun(w, lambda: drag(vb, QPointF(x0, y1), QPointF(x1, y0), shift))
    ids = r0.image_id[inside].astype(str).tolist()
    assert sorted(w.project.images["exclude"]) == sorted(ids)
    assert np.array_equal(np.flatnonzero(r1.excluded), inside)
    assert stack.count() == 1 and stack.text(0) == f"Exclude {inside.size} images"
    assert close_to(r1, engine(env, lambda d: d["images"].update(exclude=ids)))
    assert "Ctrl+Z" in w.statusBar().currentMessage()
    # Ctrl+Shift: include the box (the excluded back; an outlier in it forced in)
    o = int(np.flatnonzero(r1.outlier & ~r1.excluded)[0])
    box = (QPointF(x[o] - 0.5, ex[o] + 1e-9), QPointF(x[o] + 0.5, ex[o] - 1e-9))
    both = shift | Qt.KeyboardModifier.ControlModifier
    wait_until(lambda: w.tree_model.result is w.output.result)
    r2 = rerun(w, lambda: drag(vb, *box, both))
    assert w.project.images["include"] == [str(r0.image_id[o])] and r2.included[o]
    assert stack.count() == 2 and stack.text(1) == f"Include image {r0.image_id[o]}"
    assert_same(rerun(w, stack.undo), r1)
    assert_same(rerun(w, stack.undo), r0)
    # a box in the ey panel selects by ey (not by the ex of the first panel)
    ey = np.degrees(r0.angles_rad[:, 1])
    q = int(np.nanargmin(ey))  # the lowest ey: alone at its height in that panel
    box = (QPointF(x[q] - 0.5, ey[q] + 1e-9), QPointF(x[q] + 0.5, ey[q] - 1e-9))
    assert not (ex[q] - 1e-9 <= ey[q] <= ex[q] + 1e-9)
    drag(plot.panels[1].getViewBox(), *box, shift)
    assert w.project.images["exclude"] == [str(r0.image_id[q])]
    assert_same(rerun(w, stack.undo), r0)
    # an empty box: nothing to do, and said so
    drag(vb, QPointF(x0, 1e6), QPointF(x1, 1e6 + 1), shift)
    assert stack.canRedo() and stack.index() == 0
    assert w.statusBar().currentMessage() == "No image in the rectangle"
    # a plain drag pans as before: no edit
    before = vb.viewRange()[0]
    drag(vb, QPointF(x0, y0), QPointF(x1, y0), Qt.KeyboardModifier.NoModifier)
    assert vb.viewRange()[0] != before and stack.index() == 0
    vb.enableAutoRange()
    w.tabs.hide()


def test_point_menu_and_hints_in_the_plots(env, win, monkeypatch):
    w, r0 = win, env["r0"]
    plot = w.angle_plot
    show_tab(w, 0)
    i = an_image(r0, outlier=False)
    assert "Double-click" in plot.statusTip() and "Shift+drag" in plot.statusTip()
    assert "double-click" in plot.describe(i)
    pos = plot.scene_pos_of(i)
    monkeypatch.setattr(QToolTip, "showText", lambda *args: None)  # (offscreen: no raise())
    plot.scene().sigMouseMoved.emit(pos)
    assert w.statusBar().currentMessage() == plot_select.PLOT_HINT

    class Click:
        def scenePos(self):
            return pos

        def screenPos(self):
            return QPointF(10, 10)

    popped: list = []
    monkeypatch.setattr(QMenu, "popup", lambda self, pos, at=None: popped.append(self))
    plot.panels[0].getViewBox().raiseContextMenu(Click())  # on the point: its menu
    assert len(popped) == 1 and find_action(popped[0], "image_exclude").isEnabled()
    assert popped[0].parent() is plot
    assert w.tree_model.image_of(w.tree.currentIndex()) == i
    popped[0].deleteLater()
    w.tabs.hide()


def test_save_marks_the_stack_clean(env, win):
    w, r0 = win, env["r0"]
    stack = w.undo.stack
    i = an_image(r0, outlier=False)
    # (no waiting for the re-runs: they give way to the next, one runs at the end)
    w.toggle_image(i)
    assert w.isWindowModified() and not stack.isClean()
    assert w.save()
    assert stack.isClean() and not w.isWindowModified()
    saved = json.loads(env["path"].read_text())
    assert saved["images"]["exclude"] == [str(r0.image_id[i])]
    stack.undo()
    assert w.isWindowModified()  # the file has the exclusion, the window not
    stack.redo()
    assert not w.isWindowModified()
    stack.undo()
    assert w.save() and stack.isClean() and stack.index() == 0  # (the file as it was)
    assert json.loads(env["path"].read_text()) == env["data"]
    assert_same(rerun(w, lambda: None), r0)


def test_shortcuts_menu_and_history(env, win):
    w = win
    undo, redo = w.undo.actions["undo"], w.undo.actions["redo"]
    assert QKeySequence("Ctrl+Z") in undo.shortcuts()
    assert redo.shortcuts()[0] == QKeySequence("Ctrl+Shift+Z")  # the one the menu shows
    assert w.actions_["undo"] is undo and w.actions_["redo"] is redo
    assert not undo.icon().isNull() and not redo.icon().isNull()  # resources/icons
    menus = {a.text(): a.menu() for a in w.menuBar().actions() if a.menu()}
    titles = list(menus)
    assert titles.index("&Edit") == titles.index("&File") + 1
    assert undo in menus["&Edit"].actions() and redo in menus["&Edit"].actions()
    history = w.undo.actions["history"]
    assert history in menus["&View"].actions()
    history.trigger()
    assert w.undo.history_dock.isVisible()
    view = w.undo.history_dock.widget()
    assert view.stack() is w.undo.stack
    history.trigger()
    assert not w.undo.history_dock.isVisible()


def test_many_overrides_as_one_by_one():
    """set_image_overrides gives the lists that set_image_override does, one at a time."""
    rng = np.random.default_rng(5)
    for _ in range(40):
        base = {"images": {"include": ["a", "c"], "exclude": ["b", "d"]}}
        ids = [str(v) for v in rng.choice(list("abcdefg"), size=rng.integers(1, 6),
                                          replace=False)]
        want = [rng.choice(["include", "exclude", None]) for _ in ids]
        one, many = Project(copy.deepcopy(base)), Project(copy.deepcopy(base))
        changed = [one.set_image_override(i, v) for i, v in zip(ids, want)]
        assert set_image_overrides(many, ids, want) == any(changed)
        assert many.data == one.data


# ---- relocation, recovery, another project (last: it opens other projects) ----------
def test_relocation_recovery_and_another_project(env, win, tmp_path, monkeypatch):
    from dgcalib_gui.gui.recovery import RecoveryFile

    w = win
    stack = w.undo.stack
    path = copy_sample(tmp_path)
    moved = path.parent / "at_moved.txt"
    shutil.move(path.parent / "at_eo.txt", moved)
    asked: list = []
    monkeypatch.setattr(RelocateDialog, "relocate", classmethod(
        lambda cls, parent, missing: asked.append([m.key for m in missing])
        or {"at.path": str(moved)}))
    w.tree_model.setData(w.tree_model.index(0, 0), Qt.CheckState.Unchecked, CHECK)
    assert stack.count() == 1
    wait_for(w.resultApplied, lambda: w.open_project(path, run_calibration=True))
    # opening another project: a new stack; the relocation is its first step
    assert asked == [["at.path"]] and stack.count() == 1
    assert stack.text(0) == "Relocate at.path" and w.isWindowModified()
    r1 = w.output.result
    assert_same(r1, env["r0"])  # (the same data in another file)
    stack.undo()  # the old path again: missing; nothing read, no dialog
    assert w.project.data["at"]["path"] == "at_eo.txt" and asked == [["at.path"]]
    assert w.output is None and [m.key for m in w.safety.missing] == ["at.path"]
    assert w.safety.relocate_button.isVisibleTo(w) and not w.isWindowModified()
    wait_for(w.resultApplied, stack.redo)  # read and calibrated again
    assert w.project.data["at"]["path"] == "at_moved.txt" and not w.safety.missing
    assert_same(w.output.result, r1)
    assert asked == [["at.path"]] and w.isWindowModified()
    # a project restored from its recovery copy has no clean state (two blocks: the
    # block rows' menu)
    other = copy_sample(tmp_path, "oeepe_c1_two_heights")
    edited = Project.load(other)
    edited.set_strip_enabled("1:5000/2", False)
    assert RecoveryFile(w).update(edited)
    monkeypatch.setattr(RecoveryFile, "ask_restore", classmethod(lambda cls, p, pp, s: True))
    wait_for(w.resultApplied, lambda: w.open_project(other))  # read, not calibrated
    assert stack.count() == 0 and not w.undo.actions["undo"].isEnabled()
    assert w.project.strips["disabled"] == ["1:5000/2"] and w.isWindowModified()
    model = w.tree_model
    assert model.block_ids == ["1:5000", "1:10000"]
    menu = tree_menu(w, model.index(1, 0))
    assert [a.text() for a in menu.actions() if a.objectName()] == [
        "Disable block", "Only this block", "Collapse"]  # (blocks open at first)
    trigger(menu, "block_toggle")
    second = [model.strip_ids[s] for s in model.block_strips[1]]
    assert stack.text(0) == "Disable block 1:10000"
    assert w.project.strips["disabled"] == ["1:5000/2", *second]
    stack.undo()
    assert w.isWindowModified()  # back at the restored edits, not at the file
    assert w.project.strips["disabled"] == ["1:5000/2"]
    trigger(tree_menu(w, model.index(1, 0)), "block_only")
    first = [model.strip_ids[s] for s in model.block_strips[0]]
    assert sorted(w.project.strips["disabled"]) == sorted(first)
    assert stack.count() == 1 and stack.text(0) == "Only block 1:10000"
    assert w.save() and not w.isWindowModified() and stack.isClean()
    # the window as the module found it: the project opened again, the same result
    wait_for(w.resultApplied, lambda: w.open_project(env["path"], run_calibration=True))
    assert stack.count() == 0 and not w.isWindowModified()
    assert_same(w.output.result, env["r0"])
    env["r0"] = w.output.result
