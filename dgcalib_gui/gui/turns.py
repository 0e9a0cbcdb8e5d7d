"""Work in event-loop turns of its own: no turn of the window blocks for long.

Showing a result of 100,000 images, or clearing the last project's plots, is a few
steps of 5-20 ms each; done in one go they would freeze the window for 50-100 ms
(``bench/bench_gui.py`` measures the longest gap). :class:`Turns` runs one step per
turn, ``gap_ms`` apart, so that the paint a step causes and the user's input come
between two steps:

- *chores* (:meth:`Turns.chore`) always run, in order, before any step: the clearing
  of the last project's plots, the recent-files entry;
- *steps* (:meth:`Turns.show`) belong to one output: a newer output's steps replace
  them, and a step whose output is no longer the current one is dropped;
- while ``busy()`` (a plot drawing its layers a few per turn) no step runs;
- each runs in a timer pass that came on time (:class:`OnTime`): not straight
  after a paint or a view's layout, which would make one stall with it;
- :meth:`Turns.hold` keeps a step's widgets from painting until a later pass: the
  step and the paint it causes are two turns, with the user's input between.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from PySide6.QtCore import QObject, QTimer, Slot
from PySide6.QtWidgets import QWidget

#: A timer of :class:`OnTime` that comes later than this has waited for other work.
LATE_S = 0.002
#: ... but it waits so at most this long after it was first due: under work in every
#: turn (a long drag, a busy machine) it runs late rather than never.
MAX_WAIT_S = 0.1


class OnTime(QObject):
    """A single-shot timer whose slot runs only in a timer pass that came on time.

    When it fires more than ``LATE_S`` after it was due, other work ran meanwhile (a
    paint, a view's layout), and the slot would follow it without a break: the two
    would be one stall. It then waits once more with a zero interval: Qt runs the
    timers that were due meanwhile (input, animations) in this pass and the slot
    in the next; never longer than ``MAX_WAIT_S`` in all.
    """

    def __init__(self, parent: QObject, slot: Callable[[], None]) -> None:
        super().__init__(parent)
        self._slot = slot
        self._due_s = self._first_due_s = 0.0
        self._timer = QTimer(self, singleShot=True)
        self._timer.timeout.connect(self._fire)

    def start(self, ms: int) -> None:
        self._due_s = self._first_due_s = time.perf_counter() + ms / 1000
        self._timer.start(ms)

    def stop(self) -> None:
        self._timer.stop()

    def isActive(self) -> bool:  # noqa: N802 (as QTimer's)
        return self._timer.isActive()

    @Slot()
    def _fire(self) -> None:
        now = time.perf_counter()
        if now - self._due_s > LATE_S and now - self._first_due_s < MAX_WAIT_S:
            self._due_s = now  # once more, in the next pass
            self._timer.start(0)
            return
        self._slot()


class Turns(QObject):
    """A queue of callables, one per event-loop turn."""

    def __init__(self, parent: QObject, gap_ms: int, current: Callable[[], object],
                 busy: Callable[[], bool]) -> None:
        super().__init__(parent)
        self.gap_ms = gap_ms
        self._current = current  # the output now shown: a step of another is dropped
        self._busy = busy
        self._chores: list[Callable[[], None]] = []
        self._steps: list[tuple[object, Callable[[], None]]] = []
        self._timer = OnTime(self, self._next)
        self._held: list[QWidget] = []
        self._held_over: list[QWidget] = []  # held until after the next step
        self._release = OnTime(self, self._paint_held)
        self._painted = OnTime(self, lambda: None)  # active: the held paint still to come

    def chore(self, *chores: Callable[[], None]) -> None:
        """Run each of ``chores`` in a turn of its own, before any step."""
        self._chores.extend(chores)
        self._wake()

    def show(self, output: object, steps: list[Callable[[], None]]) -> None:
        """The steps that show ``output`` (those of an earlier output are dropped)."""
        self._steps = [(output, step) for step in steps]
        self._wake()

    def drop_steps(self) -> None:
        """Forget the steps still pending (another project); the chores stay."""
        self._steps = []
        if self._held_over:  # no step will release them
            self._held.extend(self._held_over)
            self._held_over = []
            self._release.start(self.gap_ms)

    def pending(self) -> bool:
        return bool(self._chores or self._steps)

    def hold_over(self, *widgets: QWidget) -> None:
        """As :meth:`hold`, and through the next step too: the tree's new rows paint
        once, with the result's numbers (and kept cells), not first without them."""
        for widget in widgets:
            if widget.updatesEnabled():
                widget.setUpdatesEnabled(False)
                self._held_over.append(widget)

    def hold(self, *widgets: QWidget) -> None:
        """No paint of ``widgets`` for ``gap_ms``: not in this turn, nor in the next
        (a view's delayed layout), and before the next step (``setUpdatesEnabled``;
        the screen keeps their last frame until then)."""
        for widget in widgets:
            if widget.updatesEnabled():
                widget.setUpdatesEnabled(False)
                self._held.append(widget)
        if self._held:
            self._release.start(self.gap_ms)

    def _paint_held(self) -> None:
        held, self._held = self._held, []
        for widget in held:
            try:
                widget.setUpdatesEnabled(True)  # (and update(): one paint)
            except RuntimeError:  # deleted meanwhile
                pass
        self._painted.start(0)  # on time again only after that paint

    def _painting(self) -> bool:
        """Held widgets not yet painted: no step before their paint."""
        return bool(self._held) or self._painted.isActive()

    def run_all(self) -> None:
        """Run what is pending now, in order (closing, tests)."""
        self._timer.stop()
        while self._chores:
            self._chores.pop(0)()
        while self._steps:
            output, step = self._steps.pop(0)
            if output is self._current():
                step()
        self._held.extend(self._held_over)
        self._held_over = []
        self._paint_held()

    def _wake(self) -> None:
        if not self._timer.isActive():
            self._timer.start(0)

    def _next(self) -> None:
        if self._busy() or self._painting():  # the layers, the held paint: not with a step
            self._timer.start(self.gap_ms)
            return
        try:
            if self._chores:
                self._chores.pop(0)()
            elif self._steps:
                over, self._held_over = self._held_over, []
                try:
                    output, step = self._steps.pop(0)
                    if output is self._current():
                        step()
                    else:  # a stale output's steps: none of them is shown
                        self._steps = []
                finally:
                    self._held.extend(over)  # (re-enabled with the step's own)
                    if self._held:
                        self._release.start(self.gap_ms)
        finally:  # (a step that raised: the error is reported, the others still run)
            if self.pending():
                self._timer.start(self.gap_ms)
