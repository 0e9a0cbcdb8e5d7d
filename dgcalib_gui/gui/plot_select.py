"""Editing in the plots: a point's context menu, boxes of images, the hints.

:class:`PlotEditing` hooks into each panel's pyqtgraph ``ViewBox`` of a plot
(no change to the plot classes):

- right-click on a point: the image's menu (:func:`.context_menus.image_menu`);
  elsewhere pyqtgraph's own view menu;
- **Shift+drag**: a rectangle; the images inside it are excluded, with
  **Ctrl+Shift+drag** included (as ticking their boxes: outliers forced in), as
  one undoable command (:func:`box_edit`); a plain drag pans as before;
- the point tooltip and the status bar say so, and that a double-click
  excludes or includes the image.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from PySide6.QtCore import QObject, QPointF, QRectF, Qt

if TYPE_CHECKING:
    from .main_window import MainWindow

#: The hint of the plots (status tip, and shown when the pointer is on a point).
PLOT_HINT = ("Double-click a point: exclude it (again: include) · right-click: its menu · "
             "Shift+drag: exclude the images in a rectangle, Ctrl+Shift+drag: include them")
POINT_HINT = "double-click: exclude / include · right-click: menu"
HINT_MS = 6000


def images_in_rect(window: MainWindow, plot, panel: int, rect: QRectF) -> np.ndarray:
    """The images drawn inside ``rect`` (view coordinates) of a plot's panel, in order."""
    if panel >= len(plot._pick_xy):
        return np.zeros(0, np.intp)
    x, y = plot._pick_xy[panel]
    r = rect.normalized()
    with np.errstate(invalid="ignore"):
        inside = (x >= r.left()) & (x <= r.right()) & (y >= r.top()) & (y <= r.bottom())
    strip_index = window.tree_model.strip_index
    if strip_index.size == inside.size:
        inside &= strip_index >= 0  # (images in no strip have no row to edit)
    return np.flatnonzero(inside)


def box_edit(window: MainWindow, plot, panel: int, rect: QRectF, include: bool) -> int:
    """Exclude (``include`` False) or include the images in ``rect``: one command.

    Returns the number of images inside the rectangle.
    """
    images = images_in_rect(window, plot, panel, rect)
    bar = window.statusBar()
    if images.size == 0:
        bar.showMessage("No image in the rectangle", HINT_MS)
        return 0
    mode = "check" if include else "exclude"
    verb = "Include" if include else "Exclude"
    text = (f"{verb} image {window.tree_model.image_id[images[0]]}" if images.size == 1
            else f"{verb} {images.size} images")
    if window.undo.set_images(images, mode, text):
        bar.showMessage(f"{text} (Ctrl+Z undoes)", HINT_MS)
    else:
        bar.showMessage(f"{images.size} images in the rectangle: nothing to change", HINT_MS)
    return int(images.size)


class PlotEditing(QObject):
    """The context menu and the box selection of one plot (all its panels)."""

    def __init__(self, window: MainWindow, plot, image_menu: Callable) -> None:
        super().__init__(plot)
        self.window, self.plot, self.image_menu = window, plot, image_menu
        self._mode: dict[int, bool | None] = {}  # panel -> include (a box being drawn)
        for panel, item in enumerate(plot._pick_panels()):
            vb = item.getViewBox()
            vb.raiseContextMenu = self._context_menu(vb, vb.raiseContextMenu)
            vb.mouseDragEvent = self._drag(vb, panel, vb.mouseDragEvent)
        describe = plot.describe
        plot.describe = lambda i: "\n".join(t for t in (describe(i), f"({POINT_HINT})") if t)
        plot.setStatusTip(PLOT_HINT)
        plot.scene().sigMouseMoved.connect(self._hint)

    def _hint(self, scene_pos: QPointF) -> None:
        bar = self.window.statusBar()  # (shown: no second search per move)
        if bar.currentMessage() != PLOT_HINT and self.plot.image_at(scene_pos) is not None:
            bar.showMessage(PLOT_HINT, HINT_MS)

    def _context_menu(self, vb, default: Callable) -> Callable:
        def raise_menu(ev) -> None:
            i = self.plot.image_at(ev.scenePos())
            if i is None or self.window.project is None:
                default(ev)
                return
            self.window.select_image(i)
            self.image_menu(self.window, i, self.plot).popup(ev.screenPos().toPoint())
        return raise_menu

    def _drag(self, vb, panel: int, default: Callable) -> Callable:
        def drag(ev, axis=None) -> None:
            if ev.isStart():
                mods = ev.modifiers()
                boxing = (axis is None and ev.button() == Qt.MouseButton.LeftButton
                          and bool(mods & Qt.KeyboardModifier.ShiftModifier))
                self._mode[panel] = (bool(mods & Qt.KeyboardModifier.ControlModifier)
                                     if boxing else None)
            include = self._mode.get(panel)
            if include is None:
                default(ev, axis)
                return
            ev.accept()
            start = QPointF(ev.buttonDownPos(Qt.MouseButton.LeftButton))
            if not ev.isFinish():
                vb.updateScaleBox(start, QPointF(ev.pos()))
                return
            vb.rbScaleBox.hide()
            self._mode[panel] = None
            rect = vb.childGroup.mapRectFromParent(QRectF(start, QPointF(ev.pos())))
            box_edit(self.window, self.plot, panel, rect, include)
        return drag
