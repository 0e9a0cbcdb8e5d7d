"""The strip plots' distribution view and marker layers (Qt items, a few per panel).

- :class:`StripBoxes`: one box plot per strip (:mod:`.plot_stats`), all strips
  in one item: filled boxes with one ``drawRects``, medians, whiskers and caps
  with one ``drawLines`` per style (strip colour, faded when the strip is off).
- :class:`EdgeMarkers`: values outside the panel's y range drawn as arrow heads
  at its top or bottom edge (at their x), worked out at paint time for the
  current view; a zoom that brings a value into view shows it as itself.
- :class:`MarkerLayer`: one legend entry that shows or hides a kind of marker
  (outliers, forced-in outliers, excluded images) in every panel of a plot.
- :func:`marker_items`: the marker items of a panel, each with a full style
  (strip on) and a faded one (strip off).
- The legends beside or above the data (:func:`header_legend`, :func:`side_legend`);
  the plan view's arrow heads (:func:`_arrow`) and plain-number axes (:class:`PlainAxis`).
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from pyqtgraph.graphicsItems.LegendItem import invisibleEye
from pyqtgraph.graphicsItems.ScatterPlotItem import drawSymbol
from pyqtgraph.Qt import internals
from PySide6.QtCore import QLineF, QPoint, QPointF, QRectF, Qt
from PySide6.QtGui import QColor, QPainter
from PySide6.QtWidgets import QSizePolicy

from .colors import (
    EXCLUDED_COLOR,
    FORCED_COLOR,
    OUTLIER_COLOR,
    SELECTED_COLOR,
    n_colors,
    strip_color,
)
from .plot_items import StyledPoints, _ArrayItem

#: Alpha of a marker or box of a strip that is off.
FADED_ALPHA = 50
#: Alpha of a box's fill.
BOX_FILL_ALPHA = 90
#: Distance of an edge arrow's centre from the edge of the panel, pixels.
EDGE_INSET_PX = 7.0
#: Boxes narrower than this (pixels, typically: hundreds of strips) are drawn in one
#: neutral colour without outlines: a band of quartiles, whiskers and medians.
NARROW_BOX_PX = 4.0
#: The narrow boxes' fill, whisker and median colours.
BAND_COLORS = ("#7C9CC0", "#A9BED6", "#16324F")


def _faded(color: QColor, alpha: int = FADED_ALPHA) -> QColor:
    c = QColor(color)
    c.setAlpha(alpha)
    return c


class StripBoxes(_ArrayItem):
    """Box plots of the strips: box q1..q3 over ``x0..x1``, median, whiskers with caps.

    Styles are those of the strip points (:func:`~.plot_data.point_styles`):
    ``colour`` faded (strip off), ``n_colors() + colour`` full.
    """

    pad_px = 2.0

    def __init__(self) -> None:
        super().__init__()
        full = [strip_color(c) for c in range(n_colors())]
        looks = [(c, True) for c in full] + [(c, False) for c in full]
        self._pens, self._brushes, self._median_pens = [], [], []
        for c, faded in looks:
            line = _faded(c) if faded else QColor(c)
            self._pens.append(pg.mkPen(line, width=1.2))
            self._brushes.append(pg.mkBrush(_faded(c, 25 if faded else BOX_FILL_ALPHA)))
            self._median_pens.append(pg.mkPen(_faded(c.darker(160)) if faded else c.darker(160),
                                              width=2.2))
        fill, whisker, median = (QColor(c) for c in BAND_COLORS)
        self._band = [(pg.mkBrush(_faded(fill, 40)), pg.mkPen(_faded(whisker, 40), width=1),
                       pg.mkPen(_faded(median, 60), width=1.5)),
                      (pg.mkBrush(fill), pg.mkPen(whisker, width=1), pg.mkPen(median, width=1.5))]
        self._box = np.zeros((0, 7))
        self._box_style = np.zeros(0, np.intp)
        self._rects = internals.PrimitiveArray(QRectF, 4)
        self._lines = internals.PrimitiveArray(QLineF, 4)

    def setData(self, x0, x1, q1, median, q3, lo, hi, style) -> None:  # noqa: N802
        """(S,) each: the strips' x extent, quartiles, median and whisker ends; style."""
        box = np.column_stack([np.asarray(a, float).ravel()
                               for a in (x0, x1, q1, median, q3, lo, hi)]) \
            if np.size(x0) else np.zeros((0, 7))
        self._box = box
        self._box_style = np.asarray(style, np.intp).ravel()
        self._set_arrays(np.r_[box[:, 0], box[:, 1]], np.r_[box[:, 5], box[:, 6]],
                         np.r_[self._box_style, self._box_style])

    def set_styles(self, style: np.ndarray) -> None:
        self._box_style = np.asarray(style, np.intp).ravel()
        super().set_styles(np.r_[self._box_style, self._box_style])

    def boxes(self, style: int | None = None) -> np.ndarray:
        """(B, 7) x0, x1, q1, median, q3, whisker low, whisker high (of one style; tests)."""
        if style is None:
            return self._box
        return self._box[self._box_style == style]

    def _draw_band(self, p, ok, x0, x1, xc, y1, y3, ym, ylo, yhi) -> None:
        """Boxes of a few pixels or less: whiskers, boxes and medians in one colour
        (faded for strips off): the quartiles and medians read as a band along x."""
        on = self._box_style >= n_colors()
        for full in (False, True):
            sel = np.flatnonzero(ok & (on == full))
            if sel.size == 0:
                continue
            brush, whisker, median = self._band[int(full)]
            self._lines.resize(sel.size)
            self._lines.ndarray()[:] = np.column_stack([xc[sel], ylo[sel], xc[sel], yhi[sel]])
            p.setPen(whisker)
            p.drawLines(*self._lines.drawargs())
            self._rects.resize(sel.size)
            r = self._rects.ndarray()
            r[:, 0] = np.minimum(x0[sel], x1[sel])
            r[:, 1] = np.minimum(y1[sel], y3[sel])
            r[:, 2] = np.maximum(np.abs(x1[sel] - x0[sel]), 1.0)
            r[:, 3] = np.maximum(np.abs(y3[sel] - y1[sel]), 1.0)
            p.setPen(Qt.PenStyle.NoPen)
            p.setBrush(brush)
            p.drawRects(*self._rects.drawargs())
            self._lines.ndarray()[:] = np.column_stack([x0[sel], ym[sel], x1[sel], ym[sel]])
            p.setPen(median)
            p.drawLines(*self._lines.drawargs())

    def _draw(self, p: QPainter, dpr: float) -> None:
        box = self._box
        if box.shape[0] == 0:
            return
        ok = np.all(np.isfinite(box), axis=1) & (self._box_style >= 0)
        x0, y1 = self._device(p, box[:, 0], box[:, 2])
        x1, y3 = self._device(p, box[:, 1], box[:, 4])
        _, ym = self._device(p, box[:, 0], box[:, 3])
        _, ylo = self._device(p, box[:, 0], box[:, 5])
        _, yhi = self._device(p, box[:, 0], box[:, 6])
        xc = 0.5 * (x0 + x1)
        cap = 0.25 * np.abs(x1 - x0)
        widths = np.abs(x1 - x0)[ok]
        narrow = widths.size > 0 and float(np.median(widths)) < NARROW_BOX_PX
        p.save()
        p.resetTransform()
        if narrow:
            self._draw_band(p, ok, x0, x1, xc, y1, y3, ym, ylo, yhi)
            p.restore()
            return
        for k in np.unique(self._box_style[ok]):
            sel = np.flatnonzero(ok & (self._box_style == k))
            n = sel.size
            self._rects.resize(n)
            r = self._rects.ndarray()
            r[:, 0] = np.minimum(x0[sel], x1[sel])
            r[:, 1] = np.minimum(y1[sel], y3[sel])
            r[:, 2] = np.maximum(np.abs(x1[sel] - x0[sel]), 1.0)
            r[:, 3] = np.maximum(np.abs(y3[sel] - y1[sel]), 1.0)
            p.setPen(self._pens[int(k)])
            p.setBrush(self._brushes[int(k)])
            p.drawRects(*self._rects.drawargs())
            # whiskers (box to end) and their caps
            c, w = xc[sel], cap[sel]
            seg = np.concatenate([
                np.column_stack([c, y3[sel], c, yhi[sel]]),
                np.column_stack([c, y1[sel], c, ylo[sel]]),
                np.column_stack([c - w, yhi[sel], c + w, yhi[sel]]),
                np.column_stack([c - w, ylo[sel], c + w, ylo[sel]])])
            self._lines.resize(seg.shape[0])
            self._lines.ndarray()[:] = seg
            p.drawLines(*self._lines.drawargs())
            self._lines.resize(n)
            self._lines.ndarray()[:] = np.column_stack([x0[sel], ym[sel], x1[sel], ym[sel]])
            p.setPen(self._median_pens[int(k)])
            p.drawLines(*self._lines.drawargs())
        p.restore()


class EdgeMarkers(StyledPoints):
    """Values beyond the view's top or bottom, drawn as arrow heads at that edge.

    ``setData(x, y, kind)``: the values that may fall outside the view and the
    kind of each (an index into ``sources``, the items that draw them in view:
    a hidden source hides its arrows). Styles: ``2 * kind`` up, ``2 * kind + 1``
    down, in the colour of ``colours[kind]``.
    """

    def __init__(self, colours: list[str], sources: list, size: float = 10.0) -> None:
        styles = []
        for c in colours:
            styles += [(QColor(c), QColor(c).darker(150))] * 2
        super().__init__(styles, size=size, symbol="t1", pen_width=1.0, thin=False)
        self.specs = [(("t1", "t")[k % 2], size, pen, brush)
                      for k, (_, size, pen, brush) in enumerate(self.specs)]
        self.sources = list(sources)
        self._kind = np.zeros(0, np.intp)

    def setData(self, x, y, kind=None) -> None:  # noqa: N802
        self._kind = (np.zeros(np.size(x), np.intp) if kind is None
                      else np.asarray(kind, np.intp))
        self._set_arrays(x, y, 2 * self._kind)

    def refresh(self) -> None:
        """A source was shown or hidden: draw again."""
        self._version += 1
        self.update()

    def dataBounds(self, ax: int, frac: float = 1.0, orthoRange=None):  # noqa: N802
        return (None, None)  # their own items give the data range

    def boundingRect(self) -> QRectF:  # noqa: N802
        vr = self._view_range()  # drawn along the view's edges
        return QRectF() if vr is None or self._x.size == 0 else QRectF(vr)

    def edge_points(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Indices (into ``setData``'s arrays) of the values above and below the
        view, and their direction (+1 above, -1 below): what is drawn (tests)."""
        vr = self._view_range()
        if vr is None or self._x.size == 0:
            return np.zeros(0, np.intp), np.zeros(0, np.intp), np.zeros(0, np.intp)
        shown = np.array([s is None or s.isVisible() for s in self.sources] or [True])
        x, y = self._x, self._y
        inx = (x >= vr.left()) & (x <= vr.right()) & shown[np.minimum(self._kind, shown.size - 1)]
        above = np.flatnonzero(inx & (y > vr.bottom()))
        below = np.flatnonzero(inx & (y < vr.top()))
        return above, below, np.r_[np.ones(above.size, np.intp), -np.ones(below.size, np.intp)]

    def _visible_points(self, p: QPainter, n_styles: int):
        above, below, _ = self.edge_points()
        vr = self._view_range()
        idx = np.r_[above, below]
        if idx.size == 0:
            z = np.zeros(0)
            return z, z, np.zeros(0, np.intp), np.zeros(0, np.intp)
        dx, _ = self._device(p, self._x[idx], self._y[idx])
        _, top = self._device(p, np.zeros(1), np.array([vr.bottom()]))
        _, bottom = self._device(p, np.zeros(1), np.array([vr.top()]))
        dy = np.r_[np.full(above.size, top[0] + EDGE_INSET_PX),
                   np.full(below.size, bottom[0] - EDGE_INSET_PX)]
        st = 2 * self._kind[idx] + np.r_[np.zeros(above.size, np.intp),
                                         np.ones(below.size, np.intp)]
        return dx, dy, st, idx

    def _in_view(self, margin_px: float) -> np.ndarray:
        return np.arange(self._x.size)


class MarkerLayer:
    """A kind of marker in every panel, shown or hidden together (a legend entry).

    It looks like a graphics item to pyqtgraph's legend sample (``isVisible``,
    ``setVisible``, ``specs`` of the first item).
    """

    def __init__(self, items: list, edges: list | None = None, on_change=None) -> None:
        self.items = list(items)
        self.edges = list(edges or [])
        self.on_change = on_change
        self._visible = True

    @property
    def specs(self):
        return self.items[0].specs

    def isVisible(self) -> bool:  # noqa: N802 (as a QGraphicsItem)
        return self._visible

    def setVisible(self, visible: bool) -> None:  # noqa: N802
        self._visible = bool(visible)
        for item in self.items:
            item.setVisible(self._visible)
        for edge in self.edges:
            edge.refresh()
        if self.on_change is not None:
            self.on_change()


class MarkerSample(pg.ItemSample):
    """The legend's swatch of a marker item or layer: its symbol; a click hides or shows it."""

    def paint(self, p, *args) -> None:
        if not self.item.isVisible():
            p.drawPixmap(QPoint(1, 1), invisibleEye.qicon.pixmap(18, 18))
            return
        symbol, size, pen, brush = self.item.specs[-1]  # the full style (a marker's last)
        p.setRenderHint(QPainter.RenderHint.Antialiasing)
        p.translate(10, 10)
        drawSymbol(p, symbol, 10, pen, brush)  # (one size in the legend)


class BoxSample(pg.ItemSample):
    """The legend's swatch of the box plots (not clickable)."""

    def paint(self, p, *args) -> None:
        c = strip_color(0)
        p.setRenderHint(QPainter.RenderHint.Antialiasing)
        p.setPen(pg.mkPen(c, width=1.2))
        p.drawLine(10, 1, 10, 19)
        p.setBrush(pg.mkBrush(_faded(c, BOX_FILL_ALPHA)))
        p.drawRect(QRectF(4, 5, 12, 10))
        p.setPen(pg.mkPen(c.darker(160), width=2.2))
        p.drawLine(4, 10, 16, 10)

    def mouseClickEvent(self, event) -> None:  # noqa: N802
        event.accept()


def _marker(color: str, symbol: str, size: float, width: float, fill: bool) -> StyledPoints:
    c = QColor(color)
    styles = [(_faded(c) if fill else None, _faded(c)), (c if fill else None, c)]
    return StyledPoints(styles, size=size, symbol=symbol, pen_width=width, thin=False)


def marker_items(panel: pg.PlotItem) -> tuple[StyledPoints, ...]:
    """Outlier crosses, forced-in diamonds, excluded circles and the selection ring.

    Every flagged point is drawn (no thinning); style 1 full, 0 faded (its strip off).
    """
    outliers = _marker(OUTLIER_COLOR, "x", 11, 2.2, True)
    forced = _marker(FORCED_COLOR, "d", 11, 2.0, False)
    excluded = _marker(EXCLUDED_COLOR, "o", 8, 1.5, False)
    selected = StyledPoints([(None, QColor(SELECTED_COLOR))], size=16, symbol="o",
                            pen_width=2.5, thin=False)
    for item in (excluded, forced, outliers, selected):
        item.setZValue(10)
        panel.addItem(item)
    return outliers, forced, excluded, selected


def marker_styles(index: np.ndarray, strip_index: np.ndarray,
                  strip_enabled: np.ndarray) -> np.ndarray:
    """Style of markers at images ``index``: 1 when their strip is on, else 0 (faded)."""
    si = strip_index[index]
    on = np.asarray(strip_enabled, bool)
    if on.size == 0:
        return np.zeros(si.size, np.intp)
    return ((si >= 0) & on[np.clip(si, 0, on.size - 1)]).astype(np.intp)


def header_legend(layout: pg.GraphicsLayout, row: int, columns: int = 4) -> pg.LegendItem:
    """A legend in its own row of ``layout``, above the panels: never over data."""
    legend = pg.LegendItem(offset=None, labelTextSize="8pt", colCount=columns,
                           horSpacing=8, pen=None, brush=None)
    legend.setSizePolicy(QSizePolicy.Policy.Fixed, QSizePolicy.Policy.Fixed)
    layout.addItem(legend, row=row, col=0)
    layout.layout.setRowStretchFactor(row, 0)
    layout.layout.setAlignment(legend, Qt.AlignmentFlag.AlignLeft)
    return legend


def fit_legend_columns(legend: pg.LegendItem, width_px: float, most: int = 6) -> None:
    """As many columns as entries of the widest kind fit in ``width_px`` (at most ``most``):
    a header legend wider than its plot is cut at the edge (a rig's cameras)."""
    if not legend.items:
        return
    gap = 2 * legend.layout.horizontalSpacing()
    widths = [s.boundingRect().width() + lab.boundingRect().width() + gap
              for s, lab in legend.items]
    n = min(most, len(widths))  # row by row, a column as wide as its widest entry
    while n > 1 and sum(max(widths[c::n]) for c in range(n)) > width_px - 10:
        n -= 1
    if n != legend.columnCount:
        legend.setColumnCount(n)


def side_legend(plot: pg.PlotItem) -> pg.LegendItem:
    """A legend in a column of its own right of ``plot``'s view box: never over data."""
    legend = pg.LegendItem(offset=None, labelTextSize="8pt", colCount=1, pen=None, brush=None)
    legend.setSizePolicy(QSizePolicy.Policy.Fixed, QSizePolicy.Policy.Fixed)
    plot.layout.addItem(legend, 2, 3)
    plot.layout.setColumnSpacing(2, 6)  # (apart from the view box, not half a pixel over it)
    plot.layout.setAlignment(legend, Qt.AlignmentFlag.AlignTop)
    return legend


class EdgeSample(pg.ItemSample):
    """The legend's swatch of the edge arrows (not clickable): up and down."""

    def __init__(self, item) -> None:
        super().__init__(item)

    def paint(self, p, *args) -> None:
        p.setRenderHint(QPainter.RenderHint.Antialiasing)
        pen, brush = pg.mkPen("#303030", width=1.0), pg.mkBrush("#505050")
        for symbol, x in (("t1", 6), ("t", 15)):
            p.save()
            p.translate(x, 10)
            drawSymbol(p, symbol, 9, pen, brush)
            p.restore()

    def mouseClickEvent(self, event) -> None:  # noqa: N802
        event.accept()


_ARROWS: dict[int, object] = {}


def _arrow(angle_deg: float):
    """An arrow-head symbol pointing at ``angle_deg`` (counter-clockwise from +x), 10° steps."""
    from PySide6.QtGui import QPainterPath, QPolygonF, QTransform

    key = int(round(angle_deg / 10.0)) % 36
    if key not in _ARROWS:
        path = QPainterPath()
        path.addPolygon(QPolygonF([QPointF(0.5, 0), QPointF(-0.5, 0.32), QPointF(-0.25, 0),
                                   QPointF(-0.5, -0.32), QPointF(0.5, 0)]))
        # symbols are drawn with y down: turn clockwise by -angle to point up-screen
        _ARROWS[key] = QTransform().rotate(-10.0 * key).map(path)
    return _ARROWS[key]


class PlainAxis(pg.AxisItem):
    """Tick labels as plain numbers (608000, 6567000), never 6.567e+06."""

    def tickStrings(self, values, scale, spacing):  # noqa: N802 (pyqtgraph override)
        digits = max(0, int(np.ceil(-np.log10(spacing * scale)))) if spacing > 0 else 0
        return [f"{v * scale:.{digits}f}" for v in values]
