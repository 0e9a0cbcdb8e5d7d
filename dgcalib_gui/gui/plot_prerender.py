"""Plots hold their paint while their layers are drawn, a few per event-loop turn.

(:class:`PrerenderMixin`, mixed into the plots of :mod:`.plots`.)
"""

from __future__ import annotations

import time

from PySide6.QtCore import QTimer, Slot

#: A turn of drawing layers goes on to the next item while it has taken less than this.
PRERENDER_TURN_S = 0.006


class PrerenderMixin:
    """New arrays or styles: the array items' layers drawn a few per event-loop turn.

    Painting 100,000 points in each of three panels at once blocked the event
    loop for 80 to 130 ms. After :meth:`_prerender_soon` (new data, new styles,
    the view shown) the view holds its painting (``setUpdatesEnabled(False)``:
    the screen keeps the last frame), each turn prepares the ranges as a paint
    would (``prepareForPaint``) and draws layers
    (:meth:`~.plot_items._ArrayItem.prerender`) while the turn has taken less
    than ``PRERENDER_TURN_S`` (the 100,000 points of a panel are one item,
    about 10 ms); after the last the view paints once, copying the layers.
    A hidden view is left alone until shown. A zoom,
    pan or resize paints at once (the layers for the new transform drawn in
    that paint).
    """

    def _init_prerender(self) -> None:
        from .turns import OnTime

        self._prerender_queue: list = []
        self._prerender_timer = QTimer(self, singleShot=True, interval=0)
        self._prerender_timer.timeout.connect(self._prerender_next)
        # the one paint after the last layer: in a pass of its own (not after the last
        # layers' turn), and until it is done the view still counts as pending
        self._prerender_release = OnTime(self, self._prerender_paint)
        self._prerender_painted = OnTime(self, lambda: None)

    def _layered_items(self) -> list[list]:
        """Per panel, the items drawn through layers."""
        raise NotImplementedError

    def _prerender_soon(self) -> None:
        if not self.isVisible():
            return
        if not self._prerender_queue:
            self.setUpdatesEnabled(False)
        self._prerender_queue = [item for panel in self._layered_items() for item in panel]
        self._prerender_timer.start()

    def showEvent(self, event) -> None:  # noqa: N802 (Qt override)
        """Shown (a tab switched to it): its layers drawn in turns, then one paint."""
        super().showEvent(event)
        self._prerender_soon()

    def prerender_pending(self) -> bool:
        """Layers still to draw, or the paint after them still to come."""
        return (bool(self._prerender_queue) or self._prerender_release.isActive()
                or self._prerender_painted.isActive())

    @Slot()
    def _prerender_next(self) -> None:
        if self._prerender_queue:
            t0 = time.perf_counter()
            self.scene().prepareForPaint()  # auto range, view matrices: as the paint does
            # items in turn until the turn has taken PRERENDER_TURN_S (one at least)
            while self._prerender_queue:
                self._prerender_queue.pop(0).prerender(self)
                if time.perf_counter() - t0 > PRERENDER_TURN_S:
                    break
        if self._prerender_queue:
            self._prerender_timer.start()
        else:
            self._prerender_release.start(0)

    def _prerender_paint(self) -> None:
        if self._prerender_queue:  # new data came meanwhile: its layers first
            return
        self.setUpdatesEnabled(True)  # one paint of the whole view
        self._prerender_painted.start(0)  # (on time again only after that paint)
