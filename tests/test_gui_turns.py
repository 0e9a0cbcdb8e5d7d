"""Work in event-loop turns (gui/turns.py) and the tree's kept cells: the order of the
turns, held paints, late timers; what the window defers when it opens a project."""

from __future__ import annotations

import os
import sys
import threading
import time

import pytest

pytest.importorskip("pytestqt")

TIMEOUT = 15000


def _busy(ms: float) -> None:
    end = time.perf_counter() + ms / 1000
    while time.perf_counter() < end:
        pass


@pytest.fixture
def owner(qtbot):
    from PySide6.QtWidgets import QWidget

    w = QWidget()
    qtbot.addWidget(w)
    return w


def test_chores_first_each_in_a_turn_and_a_newer_output_replaces_the_steps(qtbot, owner):
    from PySide6.QtCore import QTimer

    from dgcalib_gui.gui.turns import Turns

    current = {"out": "a"}
    done: list[str] = []
    turns = Turns(owner, 1, lambda: current["out"], lambda: False)
    turns.show("a", [lambda: done.append("a1")])

    def first_chore():
        done.append("c1")
        QTimer.singleShot(0, lambda: done.append("between"))  # the loop turns in between

    turns.chore(first_chore, lambda: done.append("c2"))
    current["out"] = "b"
    turns.show("b", [lambda: done.append("b1"), lambda: done.append("b2")])
    qtbot.waitUntil(lambda: not turns.pending(), timeout=TIMEOUT)
    assert done == ["c1", "between", "c2", "b1", "b2"]


def test_the_steps_of_an_output_no_longer_shown_are_dropped(qtbot, owner):
    from dgcalib_gui.gui.turns import Turns

    current = {"out": "a"}
    done: list[str] = []
    turns = Turns(owner, 1, lambda: current["out"], lambda: False)

    def first():
        done.append("a1")
        current["out"] = None  # another project opened meanwhile

    turns.show("a", [first, lambda: done.append("a2"), lambda: done.append("a3")])
    qtbot.waitUntil(lambda: not turns.pending(), timeout=TIMEOUT)
    qtbot.wait(20)
    assert done == ["a1"]


def test_no_step_while_busy(qtbot, owner):
    from dgcalib_gui.gui.turns import Turns

    busy = {"on": True}
    done: list[str] = []
    turns = Turns(owner, 1, lambda: "a", lambda: busy["on"])
    turns.show("a", [lambda: done.append("a1")])
    qtbot.wait(30)
    assert done == []  # a plot still drawing its layers
    busy["on"] = False
    qtbot.waitUntil(lambda: done == ["a1"], timeout=TIMEOUT)


def test_a_held_widget_paints_between_its_step_and_the_next(qtbot):
    from PySide6.QtWidgets import QWidget

    from dgcalib_gui.gui.turns import Turns

    events: list[str] = []

    class Painted(QWidget):
        def paintEvent(self, event):  # noqa: N802
            events.append("paint")

    w = Painted()
    qtbot.addWidget(w)
    w.resize(100, 100)
    w.show()
    qtbot.waitExposed(w)
    qtbot.wait(30)
    events.clear()

    def step():
        turns.hold(w)
        w.update()
        events.append("step 1" if not w.updatesEnabled() else "step 1, not held")
        _busy(5)

    # gap 0: without the wait for the held paint the next step would come first
    turns = Turns(w, 0, lambda: "a", lambda: False)
    turns.show("a", [step, lambda: events.append("step 2")])
    qtbot.waitUntil(lambda: "step 2" in events, timeout=TIMEOUT)
    assert events[:3] == ["step 1", "paint", "step 2"]
    assert w.updatesEnabled()


def test_an_on_time_timer_that_comes_late_lets_the_others_run_first(qtbot, owner):
    from PySide6.QtCore import QTimer

    from dgcalib_gui.gui.turns import OnTime

    order: list[str] = []
    timer = OnTime(owner, lambda: order.append("slot"))
    other = QTimer(owner, singleShot=True)  # (a timer: QTimer.singleShot(0) is a posted call)
    other.timeout.connect(lambda: order.append("other"))
    timer.start(0)
    other.start(0)  # due just after it
    _busy(10)  # a paint, a layout: the timer comes late
    qtbot.waitUntil(lambda: "slot" in order, timeout=TIMEOUT)
    assert order == ["other", "slot"]
    # on time, it runs first
    order.clear()
    timer.start(0)
    other.start(0)
    qtbot.waitUntil(lambda: len(order) == 2, timeout=TIMEOUT)
    assert order == ["slot", "other"]


# ---- the window ------------------------------------------------------------------------
def _opened(qtbot, window, path):
    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT):
        window.open_project(path, run_calibration=True)
    return window.tree_model


def test_the_recent_files_entry_is_written_even_when_the_window_closes_at_once(
        qtbot, window, project_path):
    from dgcalib_gui.gui.preferences import recent_files

    assert window.open_project(project_path)
    assert window.turns.pending()  # (the entry is a chore of a later turn)
    window.close()
    assert recent_files()[0] == str(project_path.resolve())


def test_the_plots_of_the_last_project_are_cleared_before_the_new_result(
        qtbot, window, project_path):
    _opened(qtbot, window, project_path)
    assert window.angle_plot.data is not None
    cleared = []
    for plot in window.plots.values():
        original = plot.clear_data
        plot.clear_data = lambda original=original: cleared.append(1) or original()
    applied = []
    window.resultApplied.connect(lambda out: applied.append(len(cleared)))
    plot = window.angle_plot
    point = plot.scene_pos_of(0, 0)  # the first image, where it is drawn
    assert plot.image_at(point) == 0
    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT):
        window.open_project(project_path, run_calibration=True)
        assert plot.image_at(point) is None  # at once: the old points answer no click
    assert applied == [len(window.plots)]  # all three cleared, then the result shown


def test_the_tree_keeps_its_cells_until_a_signalled_change(qtbot, window, project_path):
    from PySide6.QtCore import QPoint, Qt

    from dgcalib_gui.gui.project_tree import PAINT_ROLES

    asked = []
    window.tree.prefetch_visible = lambda original=window.tree.prefetch_visible: (
        asked.append(1), original())
    model = _opened(qtbot, window, project_path)
    assert asked  # the step that showed the result asked for the visible rows
    assert len(model._cells) > 4 * 3 * 5
    window.tree.expandAll()  # the images fill the view
    qtbot.waitUntil(lambda: model.rowCount(model.strip_index_of(0)) > 0, timeout=TIMEOUT)
    model.refresh()  # a signalled change forgets them all (the view asks again at once
    assert len(model._cells) < 4 * 3 * 5  # for a row's size hint)
    window.tree.prefetch_visible()
    tree = window.tree
    rows = tree.viewport().height() // tree.visualRect(model.index(0, 0)).height()
    visible = {(i.internalId(), i.row()) for i in (
        tree.indexAt(tree.visualRect(model.index(0, 0)).center() + QPoint(0, h * k))
        for k in range(rows) for h in (tree.visualRect(model.index(0, 0)).height(),))
        if i.isValid()}
    assert len(visible) == rows  # (the view is full)
    header = tree.header()
    columns = [c for c in range(header.count())
               if header.sectionViewportPosition(c) < tree.viewport().width()]
    assert 2 <= len(columns) < header.count()  # (the angles are scrolled off here)
    wanted = {(iid, row, c, role) for iid, row in visible for c in columns
              for role in PAINT_ROLES}
    assert wanted <= set(model._cells)
    for (iid, row, column, role), value in model._cells.items():
        assert value == model._cell(model.createIndex(row, column, iid), role)
    computed = []
    model._cell = lambda index, role, cell=model._cell: computed.append(1) or cell(index, role)
    key = next(iter(wanted))
    model.data(model.createIndex(key[1], key[2], key[0]), key[3])
    assert computed == []  # kept, not computed again
    del model._cell
    count = model.strip_index_of(0, 1)
    n = model.members[0].size
    shown = model.data(count, Qt.ItemDataRole.DisplayRole)
    assert shown != f"{n} off"
    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT):  # (its re-run)
        model.setData(model.strip_index_of(0, 0), Qt.CheckState.Unchecked,
                      Qt.ItemDataRole.CheckStateRole)
        assert model.data(count, Qt.ItemDataRole.DisplayRole) == f"{n} off"
    assert model.data(count, Qt.ItemDataRole.DisplayRole) == f"{n} off"
    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT):
        window.undo.stack.undo()
    assert model.data(count, Qt.ItemDataRole.DisplayRole) == shown


def test_a_new_result_signals_strip_rows_from_column_1_and_image_rows_from_0(
        qtbot, window, project_path):
    model = _opened(qtbot, window, project_path)
    strip = model.strip_index_of(0)
    window.tree.expand(strip)  # its images fetched
    qtbot.waitUntil(lambda: model.rowCount(strip) > 0, timeout=TIMEOUT)
    ranges = []
    model.dataChanged.connect(lambda a, b, roles=(): ranges.append(
        (a.parent() == strip, a.column(), b.column())))
    model.set_result(window.output.result)
    assert (True, 0, 5) in ranges  # the images: their outlier icon in column 0
    assert all(first == 1 for in_strip, first, _ in ranges if not in_strip)


# ---- the background work yields the core to the GUI thread ------------------------------
@pytest.mark.skipif(not hasattr(os, "setpriority") or not sys.platform.startswith("linux"),
                    reason="a thread's own niceness: Linux")
def test_the_worker_thread_and_the_reading_process_run_at_a_lower_priority(qtbot):
    from dgcalib_gui.gui import worker

    def niceness(state=None):
        return os.getpriority(os.PRIO_PROCESS, threading.get_native_id())

    gui = os.getpriority(os.PRIO_PROCESS, os.getpid())  # the main thread's
    assert niceness() == gui
    runner = worker.TaskRunner()
    got = []
    runner.resultReady.connect(got.append)
    runner.start(niceness)
    qtbot.waitUntil(lambda: bool(got), timeout=TIMEOUT)
    assert got == [min(gui + worker.BACKGROUND_NICENESS, 19)]
    assert niceness() == gui  # the GUI thread's own is unchanged
    helper = worker._read_pool().submit(os.getpriority, os.PRIO_PROCESS, 0).result(60)
    assert helper == min(gui + worker.BACKGROUND_NICENESS, 19)
    # a second task's thread: the same, not lowered twice (nor a helper process
    # started from a worker thread)
    got.clear()
    runner.start(niceness)
    qtbot.waitUntil(lambda: bool(got), timeout=TIMEOUT)
    assert got == [min(gui + worker.BACKGROUND_NICENESS, 19)]
    worker._drop_pool(wait=True)
    from multiprocessing import forkserver

    if hasattr(forkserver._forkserver, "_stop"):  # the fork server too: started anew
        forkserver._forkserver._stop()  # below, from a worker thread
    started = []
    runner.resultReady.connect(started.append)
    runner.start(lambda state: worker._read_pool().submit(
        os.getpriority, os.PRIO_PROCESS, 0).result(60))
    qtbot.waitUntil(lambda: bool(started), timeout=60000)
    assert started[-1] == min(gui + worker.BACKGROUND_NICENESS, 19)


def test_a_step_that_raises_does_not_stop_the_others(qtbot, owner, monkeypatch):
    import sys as _sys

    from dgcalib_gui.gui.turns import Turns

    done: list[str] = []
    reported = []
    monkeypatch.setattr(_sys, "excepthook", lambda *exc: reported.append(exc[0]))

    def broken():
        done.append("broken")
        raise RuntimeError("a bug in a step")

    turns = Turns(owner, 1, lambda: "a", lambda: False)
    turns.show("a", [broken, lambda: done.append("next")])
    qtbot.waitUntil(lambda: not turns.pending(), timeout=TIMEOUT)
    assert done == ["broken", "next"] and reported == [RuntimeError]


def test_an_on_time_timer_runs_under_work_in_every_turn(qtbot, owner):
    """Late in every pass (a long drag, a busy machine): it runs after MAX_WAIT_S at
    the latest, not never (a held plot stayed frozen under such a load)."""
    from PySide6.QtCore import QTimer

    from dgcalib_gui.gui import turns

    load = QTimer(owner, interval=0)
    load.timeout.connect(lambda: _busy(3))  # 3 ms of work in every pass
    ran = []
    timer = turns.OnTime(owner, lambda: ran.append(time.perf_counter()))
    load.start()
    try:
        timer.start(0)
        qtbot.waitUntil(lambda: bool(ran), timeout=3000)  # (without the cap: never)
    finally:
        load.stop()


def test_a_widget_held_over_paints_after_the_next_step_or_when_the_steps_go(qtbot, owner):
    from PySide6.QtWidgets import QWidget

    from dgcalib_gui.gui.turns import Turns

    w = QWidget(owner)
    turns = Turns(owner, 1, lambda: "a", lambda: False)
    seen = []
    turns.show("a", [lambda: turns.hold_over(w),
                     lambda: seen.append(w.updatesEnabled()),  # still held here
                     lambda: seen.append(w.updatesEnabled())])  # painted before this one
    qtbot.waitUntil(lambda: not turns.pending(), timeout=TIMEOUT)
    assert seen == [False, True]
    # another project before the next step: no step will come, it is released all the same
    turns.show("a", [lambda: turns.hold_over(w)])
    qtbot.waitUntil(lambda: not turns.pending(), timeout=TIMEOUT)
    qtbot.wait(20)
    assert not w.updatesEnabled()  # (held until a next step)
    turns.drop_steps()
    qtbot.waitUntil(lambda: w.updatesEnabled(), timeout=TIMEOUT)


def test_no_widget_is_left_held_after_a_result_or_a_quick_second_open(qtbot, window,
                                                                      project_path):
    from PySide6.QtWidgets import QWidget

    def held():
        return [type(x).__name__ for x in window.findChildren(QWidget)
                if x.isVisible() and not x.updatesEnabled()]

    _opened(qtbot, window, project_path)
    qtbot.waitUntil(lambda: not window.turns.pending() and not held(), timeout=TIMEOUT)
    # the second open while the first's steps hold the tree (after its layout step)
    window.turns.show(window.output, [window._apply_tree_layout, lambda: None])
    qtbot.waitUntil(lambda: not window.tree.updatesEnabled(), timeout=TIMEOUT)
    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT):
        window.open_project(project_path, run_calibration=True)
    qtbot.waitUntil(lambda: not window.turns.pending() and not held(), timeout=TIMEOUT)
