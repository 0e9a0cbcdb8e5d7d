"""Plot items that draw 100,000 points without blocking: clip to the view, one symbol per pixel.

pyqtgraph's ``ScatterPlotItem`` looks every point up in its symbol atlas with
a Python loop when its data is set (about 3 µs a point: 0.3 s for 100,000,
per panel), and a ``PlotDataItem`` costs a few ms of signals and bounds per
item however small (and redoes its clipping on every range change). These
items take whole arrays and do only numpy work in ``setData``; at paint time
they keep the points inside the view (clip to view), map them to device
pixels and draw one symbol per pixel, colour and style (peak-preserving
decimation: no drawn point is lost, only exact overdraws), with
``QPainter.drawPixmapFragments`` from one pre-rendered pixmap per style
(shared by all items).

Each item paints through a *layer*: an image of device pixels over its
ViewBox, drawn again only when its arrays, styles or the view transform
change, and otherwise copied. :meth:`_ArrayItem.prerender` draws the layer
before the view paints (the plots do it a few items per event-loop turn, see
``plot_prerender.PrerenderMixin``), so a paint of three panels of 100,000 points
only copies images. Exports (PNG, SVG) draw straight into their painter.

- :class:`StyledPoints`: points with a style index each (strip colour, or
  the faded colour of a disabled strip); with ``thin=False`` every point
  (the outlier, excluded and selection markers: flagged points are never
  thinned).
- :class:`StyledArrows`: arrow heads with a style and a direction each (the
  plan view's flight directions).
- :class:`StyledLines`: polylines through points in order, NaN-separated,
  with a style per point (the plan view's flight lines), decimated per pixel.
- :class:`StyledSegments`: straight segments ``(x0, y0)-(x1, y1)`` with a
  style each (strip means and sigmas, drift lines).

Each has ``getData(style=None)`` for tests.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from pyqtgraph.graphicsItems.ScatterPlotItem import drawSymbol, renderSymbol
from pyqtgraph.Qt import internals
from PySide6.QtCore import QLineF, QPoint, QRectF, QSize, Qt
from PySide6.QtGui import QColor, QImage, QPainter, QPen, QPixmap, QTransform
from PySide6.QtWidgets import QGraphicsView

#: More points than this in view are thinned on a 2-pixel grid, not a 1-pixel one.
DENSE_POINTS = 20_000
#: More segments than this are drawn solid and without antialiasing.
MANY_SEGMENTS = 600


#: Largest layer (device pixels, 4 bytes each) an item keeps; a larger view is drawn straight.
MAX_LAYER_PIXELS = 16_000_000
#: Largest (style, cell) grid :func:`thin_to_cells` marks in (int32, 4 bytes a cell).
MAX_GRID_CELLS = 4_000_000


def thin_to_cells(ix: np.ndarray, iy: np.ndarray, style: np.ndarray, n_styles: int) -> np.ndarray:
    """One point per (style, cell): indices, grouped by style in increasing order.

    ``ix``, ``iy`` (N,) int are the cells of the points, ``style`` (N,) their
    style in ``0 .. n_styles - 1``. The first point of each (style, cell) is
    kept, in the order of ``np.unique`` over ``(style, iy, ix)`` keys (style,
    then cell row, then column). Many points on a small grid (a dense view)
    mark a grid instead of sorting: 100,000 points in about 2 ms where
    ``np.unique`` takes 10 to 12 ms; few points on a large grid are sorted.
    """
    n = ix.size
    if n == 0:
        return np.zeros(0, np.intp)
    x0, y0 = ix.min(), iy.min()
    w, h = int(ix.max() - x0) + 1, int(iy.max() - y0) + 1
    present = np.bincount(style, minlength=n_styles) > 0
    m = int(present.sum())
    cells = m * w * h
    if cells > min(MAX_GRID_CELLS, 16 * n):
        key = (style.astype(np.int64) * h + (iy - y0)) * w + (ix - x0)
        return np.unique(key, return_index=True)[1]
    rank = np.cumsum(present) - 1  # the styles present, numbered 0 .. m-1 in order
    lin = (rank[style] * h + (iy - y0)) * w + (ix - x0)
    mark = np.zeros(cells, bool)
    mark[lin] = True
    owner = np.empty(cells, np.int32)
    # the first point of a cell wins: assigned last, in reverse order
    owner[lin[::-1]] = np.arange(n - 1, -1, -1, dtype=np.int32)
    return owner[np.flatnonzero(mark)].astype(np.intp)


def _bounds(v: np.ndarray) -> tuple[float, float] | None:
    f = v[np.isfinite(v)]
    return (float(f.min()), float(f.max())) if f.size else None


class _ArrayItem(pg.GraphicsObject):
    """Bounds and view-transform bookkeeping shared by the items below."""

    pad_px = 4.0

    def __init__(self) -> None:
        super().__init__()
        self._x = np.zeros(0)
        self._y = np.zeros(0)
        self._style = np.zeros(0, np.intp)
        self._xb: tuple[float, float] | None = None
        self._yb: tuple[float, float] | None = None
        self._version = 0  # counts changes of what is drawn (arrays, styles)
        self._layer: QImage | None = None
        self._layer_key: tuple | None = None
        self._layer_pos = QPoint()

    def _set_arrays(self, x, y, style) -> None:
        self._x = np.asarray(x, dtype=float)
        self._y = np.asarray(y, dtype=float)
        self._style = (np.zeros(self._x.size, np.intp) if style is None
                       else np.asarray(style, dtype=np.intp))
        self._xb, self._yb = _bounds(self._x), _bounds(self._y)
        self._version += 1
        self.prepareGeometryChange()
        self.informViewBoundsChanged()
        self.update()

    def set_styles(self, style: np.ndarray) -> None:
        """New styles for the same points (a strip switched on or off): repaint only."""
        self._style = np.asarray(style, dtype=np.intp)
        self._version += 1
        self.update()

    def getData(self, style: int | None = None) -> tuple[np.ndarray, np.ndarray]:  # noqa: N802
        if style is None:
            return self._x, self._y
        m = self._style == style
        return self._x[m], self._y[m]

    def styles(self) -> np.ndarray:
        return self._style

    def dataBounds(self, ax: int, frac: float = 1.0, orthoRange=None):  # noqa: N802
        b = self._xb if ax == 0 else self._yb
        return (None, None) if b is None else b

    def pixelPadding(self) -> float:  # noqa: N802
        return self.pad_px

    def boundingRect(self) -> QRectF:  # noqa: N802
        if self._xb is None or self._yb is None:
            return QRectF()
        pw, ph = self.pixelWidth() or 0.0, self.pixelHeight() or 0.0
        px, py = self.pad_px * pw, self.pad_px * ph
        return QRectF(self._xb[0] - px, self._yb[0] - py, self._xb[1] - self._xb[0] + 2 * px,
                      self._yb[1] - self._yb[0] + 2 * py)

    def viewTransformChanged(self) -> None:  # noqa: N802
        self.prepareGeometryChange()

    # ---- painting: through a layer of device pixels, kept while nothing changes ----
    def paint(self, p: QPainter, option, widget=None) -> None:
        if widget is None:  # an export (PNG, SVG): drawn straight into its painter
            self._export(p)
            return
        dpr = widget.devicePixelRatioF()
        ready = self._layer_for(p.transform(), dpr, self._view_of(widget))
        if ready is None:  # no layer (a view too large for one): drawn straight
            self._draw(p, dpr)
        elif ready:
            p.save()
            p.resetTransform()
            p.drawImage(self._layer_pos, self._layer)
            p.restore()

    def prerender(self, view) -> None:
        """Draw the layer now for ``view`` (a QGraphicsView), so its next paint only copies it.

        The transform is the one the view's paint will use (item to viewport);
        when it has changed by then, the paint draws the layer again.
        """
        self._layer_for(self.deviceTransform(view.viewportTransform()),
                        view.viewport().devicePixelRatioF(), view)

    @staticmethod
    def _view_of(widget):
        parent = widget.parentWidget()
        return parent if isinstance(parent, QGraphicsView) else None

    def _layer_for(self, t: QTransform, dpr: float, view) -> bool | None:
        """Bring the layer up to date for transform ``t`` (item to device pixels).

        True: the layer is ready; False: nothing to draw; None: no layer (draw straight).

        The layer covers the ViewBox (which clips its items); it is drawn again only
        when the arrays, the styles, the transform, the view's size or hints change.
        Source-over compositing is associative, so drawing the layer over the
        items below looks the same as drawing the items themselves.
        """
        vr = self._view_range()
        if self._x.size == 0:
            self._layer = self._layer_key = None  # no data: no image kept
            return False
        if vr is None:
            return False
        rect = t.mapRect(vr).toAlignedRect().adjusted(-1, -1, 1, 1)
        if rect.isEmpty():
            return False
        if rect.width() * rect.height() * dpr * dpr > MAX_LAYER_PIXELS:
            return None
        hints = view.renderHints() if view is not None else QPainter.RenderHint.Antialiasing
        key = (self._version, rect.x(), rect.y(), rect.width(), rect.height(), dpr,
               hints.value,
               tuple(f"{v:.12g}" for v in (t.m11(), t.m12(), t.m21(), t.m22(), t.dx(), t.dy())))
        if key == self._layer_key:
            return True
        size = QSize(int(np.ceil(rect.width() * dpr)), int(np.ceil(rect.height() * dpr)))
        if self._layer is None or self._layer.size() != size:
            self._layer = QImage(size, QImage.Format.Format_ARGB32_Premultiplied)
        self._layer.setDevicePixelRatio(dpr)
        self._layer.fill(Qt.GlobalColor.transparent)
        lp = QPainter(self._layer)
        lp.setRenderHints(hints)
        lp.setTransform(t * QTransform.fromTranslate(-rect.x(), -rect.y()))
        self._draw(lp, dpr)
        lp.end()
        self._layer_pos = rect.topLeft()
        self._layer_key = key
        return True

    def _draw(self, p: QPainter, dpr: float) -> None:
        """Draw the item with painter ``p`` (item coordinates), ``dpr`` device pixels a pixel."""
        raise NotImplementedError

    def _export(self, p: QPainter) -> None:
        """Draw the item into an exporter's painter (PNG, SVG)."""
        self._draw(p, 1.0)

    @staticmethod
    def _device(p: QPainter, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        t = p.transform()
        return (t.m11() * x + t.m21() * y + t.dx(), t.m12() * x + t.m22() * y + t.dy())

    def _view_range(self) -> QRectF | None:
        """The view's range in data coordinates (the ViewBox's own state: up to date at
        paint time, unlike ``GraphicsItem.viewRect`` which can still be stale)."""
        vb = self.getViewBox()
        if vb is None or not hasattr(vb, "viewRect"):
            return self.viewRect()
        return vb.viewRect()

    def _in_view(self, margin_px: float) -> np.ndarray:
        vr = self._view_range()
        if vr is None:
            return np.zeros(0, np.intp)
        mx = margin_px * (self.pixelWidth() or 0.0)
        my = margin_px * (self.pixelHeight() or 0.0)
        x, y = self._x, self._y
        return np.flatnonzero((x >= vr.left() - mx) & (x <= vr.right() + mx)
                              & (y >= vr.top() - my) & (y <= vr.bottom() + my))


_PIXMAPS: dict[tuple, QPixmap] = {}


def _symbol_pixmap(symbol, key, size: float, pen: QPen, brush, dpr: float) -> QPixmap:
    """A symbol rendered once per look and device pixel ratio (shared by every item)."""
    brush_key = None if brush.style() == Qt.BrushStyle.NoBrush else brush.color().rgba()
    k = (key, size, pen.color().rgba(), pen.widthF(), brush_key, dpr)
    pm = _PIXMAPS.get(k)
    if pm is None:
        pm = _PIXMAPS[k] = QPixmap.fromImage(renderSymbol(symbol, size, pen, brush, dpr=dpr))
    return pm


class StyledPoints(_ArrayItem):
    """Symbols (circles by default) in a few styles, one pixmap per style.

    Parameters
    ----------
    styles : list of (QColor fill or None, QColor outline)
        Style ``k`` is drawn with ``styles[k]``; points of a higher style are
        drawn over those of a lower one.
    size : float
        Symbol size in pixels.
    symbol : str
        A pyqtgraph symbol name (``"o"``, ``"x"``, ...).
    thin : bool
        Draw one symbol per device pixel (a 2-pixel cell for many points) and
        style; False draws every point (the markers of outliers and excluded
        images: never thinned).
    """

    def __init__(self, styles: list[tuple[QColor | None, QColor]], size: float = 6.0,
                 symbol: str = "o", pen_width: float = 0.8, thin: bool = True) -> None:
        super().__init__()
        self.symbol_size = size
        self.symbol = symbol
        self.thin = thin
        self.pad_px = size
        self.specs = [(symbol, size, pg.mkPen(line, width=pen_width), pg.mkBrush(fill))
                      for fill, line in styles]
        self._frags = internals.PrimitiveArray(QPainter.PixmapFragment, 10)

    def setData(self, x, y, style=None) -> None:  # noqa: N802
        """``x``, ``y`` (N,) and the style index of each point (N,) int."""
        self._set_arrays(x, y, style)

    def _pixmaps_for(self, dpr: float) -> list[QPixmap]:
        return [_symbol_pixmap(sym, sym, size, pen, brush, dpr)
                for sym, size, pen, brush in self.specs]

    def _visible_points(self, p: QPainter, n_styles: int):
        """Device x, y, style and index of the points in view with a valid style."""
        idx = self._in_view(self.symbol_size)
        dx, dy = self._device(p, self._x[idx], self._y[idx])
        st = self._style[idx]
        ok = np.isfinite(dx) & np.isfinite(dy) & (st >= 0) & (st < n_styles)
        return dx[ok], dy[ok], st[ok], idx[ok]

    def _draw(self, p: QPainter, dpr: float) -> None:
        pixmaps = self._pixmaps_for(dpr)
        dx, dy, st, _ = self._visible_points(p, len(pixmaps))
        if dx.size == 0:
            return
        if self.thin:
            # one symbol per device pixel and style (a 2-pixel cell when the view holds
            # many points): the decimation loses no visible point, only overdraws
            cell = 2.0 if dx.size > DENSE_POINTS else 1.0
            keep = thin_to_cells(np.round(dx / cell).astype(np.int64),
                                 np.round(dy / cell).astype(np.int64), st, len(pixmaps))
        else:
            keep = np.argsort(st, kind="stable")  # grouped by style, in order within one
        dx, dy, st = dx[keep], dy[keep], st[keep]
        self._draw_groups(p, dx, dy, st, pixmaps, dpr)

    def _export(self, p: QPainter) -> None:
        """Markers (``thin=False``) as vector symbols, as a ``ScatterPlotItem`` exports them
        (the size times the exporter's ``resolutionScale``, the pen as it is)."""
        if self.thin:
            self._draw(p, 1.0)
            return
        opts = self._exportOpts if isinstance(self._exportOpts, dict) else {}
        scale = float(opts.get("resolutionScale", 1.0))
        dx, dy, st, idx = self._visible_points(p, len(self.specs))
        p.save()
        p.setRenderHint(QPainter.RenderHint.Antialiasing, bool(opts.get("antialias", True)))
        for i in self._export_order(st):
            symbol, size, pen, brush = self._export_spec(int(st[i]), int(idx[i]))
            p.resetTransform()
            p.translate(float(dx[i]), float(dy[i]))
            drawSymbol(p, symbol, size * scale, pen, brush)
        p.restore()

    def _export_order(self, st: np.ndarray) -> np.ndarray:
        return np.argsort(st, kind="stable")  # as drawn: by style, in order within one

    def _export_spec(self, style: int, i: int):
        return self.specs[style]

    def _draw_groups(self, p: QPainter, dx, dy, group, pixmaps, dpr: float) -> None:
        """Fragments of ``pixmaps[g]`` at device ``dx, dy``, sorted by ``group`` g."""
        bounds = np.flatnonzero(np.r_[True, group[1:] != group[:-1], True])
        p.save()
        p.resetTransform()
        for a, b in zip(bounds[:-1], bounds[1:]):  # groups in order: higher ones on top
            pm = pixmaps[int(group[a])]
            self._frags.resize(int(b - a))
            f = self._frags.ndarray()
            f[:, 0] = dx[a:b]
            f[:, 1] = dy[a:b]
            f[:, 2:6] = (0.0, 0.0, pm.width(), pm.height())
            f[:, 6:10] = (1.0 / dpr, 1.0 / dpr, 0.0, 1.0)
            p.drawPixmapFragments(*self._frags.drawargs(), pm)
        p.restore()


class StyledArrows(StyledPoints):
    """Arrow heads (the plan view's flight directions): a style and a direction each.

    ``symbol_for(angle_key)`` gives the arrow path of a direction (10° steps);
    each (style, direction) is rendered once into an atlas, like the symbols
    of a ``ScatterPlotItem``, and every arrow is drawn (no thinning) in the
    order of the data (where arrows overlap, the later one is on top).
    """

    def __init__(self, styles: list[tuple[QColor, QColor]], symbol_for, size: float = 16.0,
                 pen_width: float = 0.8) -> None:
        super().__init__(styles, size=size, pen_width=pen_width, thin=False)
        self._symbol_for = symbol_for
        self._angle_key = np.zeros(0, np.intp)
        self._atlas: tuple[tuple, QPixmap, int] | None = None

    def setData(self, x, y, style=None, angle_key=None) -> None:  # noqa: N802
        """``angle_key`` (N,) int: the direction of each arrow, in 10° steps (0..35)."""
        self._angle_key = (np.zeros(np.size(x), np.intp) if angle_key is None
                           else np.asarray(angle_key, np.intp))
        self._set_arrays(x, y, style)

    def angle_keys(self) -> np.ndarray:
        return self._angle_key

    def _export_order(self, st: np.ndarray) -> np.ndarray:
        return np.arange(st.size)  # as drawn: in the order of the data

    def _export_spec(self, style: int, i: int):
        _, size, pen, brush = self.specs[style]
        return self._symbol_for(int(self._angle_key[i]) % 36), size, pen, brush

    def _atlas_for(self, keys: np.ndarray, dpr: float) -> tuple[QPixmap, int]:
        """One pixmap holding the symbol of each (style, direction) key, side by side."""
        tag = (tuple(int(k) for k in keys), dpr)
        if self._atlas is not None and self._atlas[0] == tag:
            return self._atlas[1], self._atlas[2]
        tiles = []
        for g in keys:
            _, size, pen, brush = self.specs[int(g) // 36]
            a = int(g) % 36
            tiles.append(_symbol_pixmap(self._symbol_for(a), ("arrow", a), size, pen, brush, dpr))
        side = max(t.width() for t in tiles)
        atlas = QPixmap(side * len(tiles), side)
        atlas.fill(Qt.GlobalColor.transparent)
        painter = QPainter(atlas)
        for k, tile in enumerate(tiles):  # in device pixels, as the fragments read them
            tile = QPixmap(tile)
            tile.setDevicePixelRatio(1.0)
            painter.drawPixmap(k * side, 0, tile)
        painter.end()
        self._atlas = (tag, atlas, side)
        return atlas, side

    def _draw(self, p: QPainter, dpr: float) -> None:
        dx, dy, st, idx = self._visible_points(p, len(self.specs))
        if dx.size == 0:
            return
        keys, tile = np.unique(st * 36 + self._angle_key[idx] % 36, return_inverse=True)
        atlas, side = self._atlas_for(keys, dpr)
        p.save()
        p.resetTransform()
        self._frags.resize(dx.size)
        f = self._frags.ndarray()
        f[:, 0] = dx
        f[:, 1] = dy
        f[:, 2] = tile * side
        f[:, 3:6] = (0.0, side, side)
        f[:, 6:10] = (1.0 / dpr, 1.0 / dpr, 0.0, 1.0)
        p.drawPixmapFragments(*self._frags.drawargs(), atlas)
        p.restore()


def _path(x: np.ndarray, y: np.ndarray):
    return pg.arrayToQPath(x, y, connect="finite")


class StyledLines(_ArrayItem):
    """Polylines through the points in their order, a pen per style; NaN breaks a line.

    A line is drawn in the style of its points (a polyline changes style only
    across a NaN break). Decimated at paint time: consecutive points on the
    same device pixel are drawn once.
    """

    pad_px = 2.0

    def __init__(self, pens: list[QPen]) -> None:
        super().__init__()
        self._pens = pens

    def setData(self, x, y, style=None) -> None:  # noqa: N802
        self._set_arrays(x, y, style)

    def _draw(self, p: QPainter, dpr: float) -> None:
        if self._x.size == 0 or self._view_range() is None:
            return
        dx, dy = self._device(p, self._x, self._y)
        ix, iy = np.round(dx), np.round(dy)
        finite = np.isfinite(ix) & np.isfinite(iy)
        same = np.r_[False, (ix[1:] == ix[:-1]) & (iy[1:] == iy[:-1])]
        nxt_break = np.r_[~finite[1:], True]
        keep = ~finite | ~same | nxt_break
        dx, dy, st = dx[keep], dy[keep], self._style[keep]
        p.save()
        p.resetTransform()
        finite = np.isfinite(dx) & np.isfinite(dy)
        for k in np.unique(st[finite]):
            # this style's points only, with a break wherever they are not consecutive
            idx = np.flatnonzero((st == k) & finite)
            cut = np.flatnonzero(np.diff(idx) != 1) + 1
            xs = np.insert(dx[idx], cut, np.nan)
            ys = np.insert(dy[idx], cut, np.nan)
            p.setPen(self._pens[int(k)])
            p.drawPath(_path(xs, ys))
        p.restore()


class StyledSegments(_ArrayItem):
    """Straight segments ``(x0, y0)-(x1, y1)``, a pen per style."""

    pad_px = 2.0

    def __init__(self, pens: list[QPen]) -> None:
        super().__init__()
        self._pens = pens
        self._seg = np.zeros((0, 4))
        self._lines = internals.PrimitiveArray(QLineF, 4)

    def setData(self, x0, y0, x1, y1, style=None) -> None:  # noqa: N802
        seg = np.column_stack([np.asarray(a, float).ravel() for a in (x0, y0, x1, y1)]) \
            if np.size(x0) else np.zeros((0, 4))
        self._seg = seg
        n = seg.shape[0]
        x = np.column_stack([seg[:, 0], seg[:, 2], np.full(n, np.nan)]).ravel()
        y = np.column_stack([seg[:, 1], seg[:, 3], np.full(n, np.nan)]).ravel()
        st = np.repeat(np.zeros(n, np.intp) if style is None else np.asarray(style, np.intp), 3)
        self._set_arrays(x, y, st)

    def set_styles(self, style: np.ndarray) -> None:
        super().set_styles(np.repeat(np.asarray(style, np.intp), 3))

    def segments(self, style: int | None = None) -> np.ndarray:
        """(M, 4) x0, y0, x1, y1 (of one style)."""
        if style is None:
            return self._seg
        return self._seg[self._style[::3] == style]

    def _draw(self, p: QPainter, dpr: float) -> None:
        seg = self._seg
        if seg.shape[0] == 0:
            return
        many = seg.shape[0] > MANY_SEGMENTS
        if many:  # hundreds of short segments: plain strokes (dashes and AA cost 30 ms)
            p.setRenderHint(QPainter.RenderHint.Antialiasing, False)
        # device coordinates, one drawLines call per style (no QPainterPath to stroke)
        x0, y0 = self._device(p, seg[:, 0], seg[:, 1])
        x1, y1 = self._device(p, seg[:, 2], seg[:, 3])
        style = self._style[::3]
        ok = np.isfinite(x0) & np.isfinite(y0) & np.isfinite(x1) & np.isfinite(y1)
        p.save()
        p.resetTransform()
        for k in np.unique(style[ok]):
            if k < 0 or k >= len(self._pens):
                continue
            sel = ok & (style == k)
            n = int(sel.sum())
            self._lines.resize(n)
            a = self._lines.ndarray()
            a[:, 0], a[:, 1], a[:, 2], a[:, 3] = x0[sel], y0[sel], x1[sel], y1[sel]
            pen = self._pens[int(k)]
            if many and pen.style() != Qt.PenStyle.SolidLine:
                pen = QPen(pen)
                pen.setStyle(Qt.PenStyle.SolidLine)
            p.setPen(pen)
            p.drawLines(*self._lines.drawargs())
        p.restore()
