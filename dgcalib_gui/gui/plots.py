"""The plots (pyqtgraph): the paper's Fig. 5 and Fig. 6, and a plan view.

The plots take ready arrays (:mod:`.plot_data`, built in the worker thread)
and have a fixed, small set of items, whatever the number of strips or
images: per panel one :class:`~.plot_items.StyledPoints` for all strip points
(style = strip colour, faded when the strip is off), one
:class:`~.plot_items.StyledSegments` each for the strip means, their sigmas
and the drift lines, and :class:`~.plot_items.StyledPoints` markers for
outliers, excluded images and the selection (every flagged point drawn).
The point items clip to the view and draw one symbol per pixel into a layer
of device pixels; after new data or styles a plot draws its layers a few
per event-loop turn and then paints once (:class:`PrerenderMixin`), so no
turn draws 3 x 100,000 points. Switching a strip on or off restyles the
points (no new arrays). Picking (hover tooltip, click, double-click) is a
nearest-point search in pixels over the plot's arrays.
"""

from __future__ import annotations

import os

os.environ.setdefault("PYQTGRAPH_QT_LIB", "PySide6")

import numpy as np  # noqa: E402
import pyqtgraph as pg  # noqa: E402
from PySide6.QtCore import QPointF, Qt, Signal  # noqa: E402
from PySide6.QtGui import QColor, QCursor, QPainter  # noqa: E402
from PySide6.QtWidgets import QToolTip, QWidget  # noqa: E402

from .colors import (  # noqa: E402
    BLOCK_COLOR,
    n_colors,
    strip_color,
)
from .plot_data import PlanData, SeriesData, point_styles, strip_styles  # noqa: E402
from .plot_items import StyledArrows, StyledLines, StyledPoints, StyledSegments  # noqa: E402
from .plot_layers import (  # noqa: E402
    MarkerSample,
    PlainAxis,
    _arrow,
    fit_legend_columns,
    marker_items,
    marker_styles,
    side_legend,
)
from .plot_prerender import PRERENDER_TURN_S, PrerenderMixin  # noqa: E402, F401
from .plot_series_view import SeriesViewMixin, _set_markers, blank_range  # noqa: E402

PICK_RADIUS_PX = 8.0
_FADED_ALPHA = 50
#: The other calibration's block lines (Calibration > Compare).
COMPARE_COLOR = "#7B2CBF"

pg.setConfigOptions(antialias=True, background="w", foreground="k")


def _empty() -> tuple[np.ndarray, np.ndarray]:
    return np.zeros(0), np.zeros(0)


def _faded(color: QColor, enabled: bool) -> QColor:
    c = QColor(color)
    if not enabled:
        c.setAlpha(_FADED_ALPHA)
    return c


class _PickMixin:
    """Nearest-point picking in pixels over (x, y) arrays, one pair per panel.

    The concrete classes declare ``imageClicked(int)`` and ``imageActivated(int)``
    (double click); PySide6 only registers signals declared on QObject classes.
    """

    def _init_pick(self) -> None:
        self._pick_xy: list[tuple[np.ndarray, np.ndarray]] = []
        self.describe = lambda i: str(i)
        self.scene().sigMouseMoved.connect(self._on_mouse_moved)
        self.scene().sigMouseClicked.connect(self._on_mouse_clicked)

    def _pick_panels(self) -> list[pg.PlotItem]:
        raise NotImplementedError

    def forget_picks(self) -> None:
        """No point answers a hover or a click any more (another project opens: its
        images' numbers are not these, and the drawing is cleared a turn later)."""
        self._pick_xy = []

    def image_at(self, scene_pos: QPointF) -> int | None:
        """The image drawn nearest to a scene position, within the pick radius."""
        for panel, (x, y) in zip(self._pick_panels(), self._pick_xy):
            vb = panel.getViewBox()
            if x.size == 0 or not vb.sceneBoundingRect().contains(scene_pos):
                continue
            p = vb.mapSceneToView(scene_pos)
            pw, ph = vb.viewPixelSize()
            d2 = ((x - p.x()) / pw) ** 2 + ((y - p.y()) / ph) ** 2
            d2 = np.where(np.isfinite(d2), d2, np.inf)
            i = int(np.argmin(d2))
            if d2[i] <= PICK_RADIUS_PX**2:
                return i
        return None

    def scene_pos_of(self, i: int, panel: int = 0) -> QPointF:
        """Where image ``i`` is drawn in panel ``panel`` (scene coordinates)."""
        x, y = self._pick_xy[panel]
        vb = self._pick_panels()[panel].getViewBox()
        return vb.mapViewToScene(QPointF(float(x[i]), float(y[i])))

    def _on_mouse_moved(self, scene_pos: QPointF) -> None:
        i = self.image_at(scene_pos)
        if i is None:
            QToolTip.hideText()
        else:
            QToolTip.showText(QCursor.pos(), self.describe(i), self)

    def _on_mouse_clicked(self, ev) -> None:
        if ev.button() != Qt.MouseButton.LeftButton:
            return
        i = self.image_at(ev.scenePos())
        if i is None:
            return
        ev.accept()
        if ev.double():
            self.imageActivated.emit(i)
        else:
            self.imageClicked.emit(i)

    def export(self, path: str | os.PathLike, width: int = 1600) -> None:
        """Write the plot as PNG or SVG (by the suffix), with pyqtgraph's exporters."""
        import pyqtgraph.exporters as pge

        path = os.fspath(path)
        if path.lower().endswith(".svg"):
            try:
                pge.SVGExporter(self.scene()).export(path)
            except ValueError:
                # pyqtgraph 0.14's SVG post-processing fails on some of Qt 6.12's
                # path output; the scene rendered by Qt's own SVG generator is fine.
                self._export_svg_qt(path)
        else:
            exporter = pge.ImageExporter(self.scene())
            exporter.parameters()["width"] = width
            exporter.export(path)


    def _export_svg_qt(self, path: str) -> None:
        from PySide6.QtCore import QRectF
        from PySide6.QtSvg import QSvgGenerator

        rect = self.scene().sceneRect()
        gen = QSvgGenerator()
        gen.setFileName(path)
        gen.setSize(rect.size().toSize())
        gen.setViewBox(QRectF(0, 0, rect.width(), rect.height()))
        gen.setTitle("dgcalib plot")
        painter = QPainter(gen)
        self.scene().render(painter, QRectF(0, 0, rect.width(), rect.height()), rect)
        painter.end()


def _point_styles(size: float = 6.0) -> list[tuple[QColor, QColor]]:
    """Faded strip colours (styles 0..n-1), then the full ones (n..2n-1)."""
    full = [strip_color(c) for c in range(n_colors())]
    faded = [(_faded(c, False), _faded(c.darker(130), False)) for c in full]
    return faded + [(c, c.darker(130)) for c in full]


def _strip_pens(width: float, style=Qt.PenStyle.SolidLine) -> list:
    return [pg.mkPen(strip_color(c), width=width, style=style) for c in range(n_colors())]


class StripSeriesPlot(SeriesViewMixin, PrerenderMixin, _PickMixin, pg.GraphicsLayoutWidget):
    """Per-image values along the strips, one stacked panel per component.

    Used for the paper's Fig. 5 (ex, ey, ez in degrees, with the block
    estimate and, against time, the drift line per block) and Fig. 6 (dE, dN,
    dU in metres, with the strip means s_x, s_y, s_z). Per panel: one
    :class:`StyledPoints` for every strip point (style = strip colour, faded
    when the strip is off), one :class:`StyledSegments` each for the strip
    means and their sigmas, and the marker items; above a few thousand images
    the strips' box plots instead of the points (:mod:`.plot_series_view`).
    """

    imageClicked = Signal(int)
    imageActivated = Signal(int)

    def __init__(self, names: tuple[str, str, str], unit: str, title: str,
                 show_block: bool, digits: int, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.names, self.unit, self.digits = names, unit, digits
        self.show_block = show_block
        self.ci.setContentsMargins(4, 4, 4, 4)
        self.addLabel(title, row=0, col=0, size="11pt", bold=True)
        self._init_views(legend_row=1)  # the legend: a row above the panels
        self.panels: list[pg.PlotItem] = []
        self.points: list[StyledPoints] = []
        self.means: list[StyledSegments] = []
        self.sigmas: list[StyledSegments] = []
        self.lines: list[StyledSegments] = []
        self.outlier_items, self.excluded_items, self.selected_items = [], [], []
        self.block_lines: list[pg.InfiniteLine] = []
        #: Another calibration's block value per panel (Calibration > Compare), dashed.
        self.compare_lines: list[pg.PlotDataItem] = []
        self._compare: tuple[float, ...] | None = None
        self.data: SeriesData | None = None
        self._strip_index = np.zeros(0, np.intp)
        styles = _point_styles()
        for k, name in enumerate(names):
            p = self.addPlot(row=k + 2, col=0)
            p.showGrid(x=True, y=True, alpha=0.25)
            p.setLabel("left", f"{name} [{unit}]")
            p.getAxis("left").enableAutoSIPrefix(False)
            p.getAxis("left").setWidth(72)
            if self.panels:
                p.setXLink(self.panels[0])
            sigma = StyledSegments(_strip_pens(1, Qt.PenStyle.DashLine))
            mean = StyledSegments(_strip_pens(2.5))
            points = StyledPoints(styles)
            line = StyledSegments([pg.mkPen(BLOCK_COLOR, width=2.0)])
            for z, item in enumerate((sigma, mean, points, line)):
                item.setZValue(z + 1)
                p.addItem(item)
            o, e, s = self._add_panel_views(p, k)
            self.outlier_items.append(o)
            self.excluded_items.append(e)
            self.selected_items.append(s)
            block = pg.InfiniteLine(angle=0, pen=pg.mkPen(BLOCK_COLOR, width=1.5,
                                                          style=Qt.PenStyle.DashDotLine))
            block.setVisible(False)
            block.setZValue(5)
            p.addItem(block)
            self.block_lines.append(block)
            other = pg.PlotDataItem(pen=pg.mkPen(COMPARE_COLOR, width=1.5,
                                                 style=Qt.PenStyle.DashLine))
            other.setZValue(5)
            other.setVisible(False)
            p.addItem(other)
            self.compare_lines.append(other)
            self.points.append(points)
            self.means.append(mean)
            self.sigmas.append(sigma)
            self.lines.append(line)
            self.panels.append(p)
        self._shown_names = tuple(names)
        self._legend_items: list = []
        self._legend_entries: list[tuple[int, str]] = []
        self.set_x_label("image (in flight order)")
        self._init_pick()
        self._init_legend()
        self._init_prerender()

    def _layered_items(self) -> list[list]:
        return [[self.sigmas[k], self.means[k], self.boxes[k], self.points[k], self.lines[k],
                 self.excluded_items[k], self.forced_items[k], self.outlier_items[k],
                 self.edge_items[k], self.edge_marker_items[k]]
                for k in range(len(self.panels))]

    def _pick_panels(self) -> list[pg.PlotItem]:
        return self.panels

    def set_x_label(self, text: str) -> None:
        self.panels[-1].setLabel("bottom", text)

    def panel_names(self) -> tuple[str, ...]:
        """The components shown (``dE, dN, dU``, or ``along-track, across-track, dU``)."""
        return self._shown_names

    def _set_names(self, names: tuple[str, ...]) -> None:
        if names == self._shown_names:
            return
        self._shown_names = tuple(names)
        for p, name in zip(self.panels, names):
            p.setLabel("left", f"{name} [{self.unit}]")

    def _set_colour_legend(self, entries: list[tuple[int, str]]) -> None:
        """The legend's colour entries (the flight directions), when the points have them."""
        if list(entries) == self._legend_entries:
            return
        legend = self.panels[0].legend
        for item in self._legend_items:
            legend.removeItem(item)
        self._legend_items = []
        for colour, text in entries:
            c = strip_color(colour)
            item = StyledPoints([(c, c.darker(130))], size=8)  # the swatch only, not plotted
            legend.addItem(MarkerSample(item), text)
            self._legend_items.append(item)
        self._legend_entries = list(entries)
        fit_legend_columns(legend, self.width())

    def resizeEvent(self, event) -> None:  # noqa: N802 - the legend's columns follow
        super().resizeEvent(event)
        if hasattr(self, "legend") and not self.closed:  # (made in __init__; gone at close)
            fit_legend_columns(self.legend, self.width())

    def legend_texts(self) -> list[str]:
        """The colour entries of the legend (tests)."""
        return [text for _, text in self._legend_entries]

    def strip_points(self, panel: int, color: int, faded: bool = False):
        """(x, y) of the points of strip colour ``color`` (tests)."""
        return self.points[panel].getData(color + (0 if faded else n_colors()))

    def clear_data(self) -> None:
        for k in range(len(self.panels)):
            self.points[k].setData([], [], [])
            self.boxes[k].setData([], [], [], [], [], [], [], [])
            for item in (self.means[k], self.sigmas[k], self.lines[k]):
                item.setData([], [], [], [])
            for item in (self.outlier_items[k], self.excluded_items[k], self.selected_items[k],
                         self.forced_items[k], self.edge_items[k], self.edge_marker_items[k]):
                item.setData(*_empty())
            self.block_lines[k].setVisible(False)
            self._set_block_label(k, None)
        self._set_colour_legend([])
        self._set_box_entry(False)
        self.data = None
        self._pick_xy = []
        self.reset_views()  # another project: its own default ranges

    def set_series(self, data: SeriesData, strip_index: np.ndarray,
                   strip_enabled: np.ndarray) -> None:
        """Show ready arrays (built in the worker, :mod:`.plot_data`)."""
        self.data = data
        self._strip_index = strip_index
        x = data.x
        seg_style = strip_styles(data.strip_mean.shape[0], strip_enabled, data.strip_colour)
        self._set_names(data.names or self.names)
        self._set_colour_legend(data.legend)
        lo, hi = data.strip_lo - 0.4 * (data.x_label.startswith("image")), data.strip_hi
        if data.x_label.startswith("image"):
            hi = hi + 0.4
        self._select_xy = [(x, data.values[:, k]) for k in range(len(self.panels))]
        self.set_x_label(data.x_label)
        self.distribution = data.boxes is not None
        self._set_box_entry(self.distribution)
        for k in range(len(self.panels)):
            self._show_panel(k, data, strip_index, strip_enabled, lo, hi)
            m, sg = data.strip_mean[:, k], data.strip_sigma[:, k]
            ok = np.isfinite(m) & np.isfinite(lo)
            self.means[k].setData(np.where(ok, lo, np.nan), m, hi, m, seg_style)
            self.sigmas[k].setData(np.r_[lo, lo], np.r_[m - sg, m + sg], np.r_[hi, hi],
                                   np.r_[m - sg, m + sg], np.r_[seg_style, seg_style])
            self.sigmas[k].setVisible(not self.distribution)  # the box shows the spread
            ln = data.lines[k]
            self.lines[k].setData(ln[:, 0], ln[:, 1], ln[:, 2], ln[:, 3])
            line = self.block_lines[k]
            block = data.block
            if self.show_block and block is not None and np.isfinite(block[k]):
                line.setVisible(True)
                line.setValue(float(block[k]))
                self._set_block_label(k, f"block {self.names[k]} = "
                                         f"{block[k]:.{self.digits}f}{self.unit}")
            else:
                line.setVisible(False)
                self._set_block_label(k, None)
        self._update_pick()
        self._span_compare()
        self._prerender_soon()

    def set_compare(self, values, name: str = "") -> None:
        """Draw another calibration's block values (one per panel) as dashed lines."""
        self._compare = tuple(float(v) for v in values)
        self._compare_name = name
        self._span_compare()
        if name and self.panels:
            legend = self.panels[0].legend
            if legend is not None:
                legend.removeItem(self.compare_lines[0])
                legend.addItem(self.compare_lines[0], name)

    def clear_compare(self) -> None:
        """Remove the other calibration's lines."""
        self._compare = None
        for item in self.compare_lines:
            item.setData([], [])
            item.setVisible(False)
        if self.panels and self.panels[0].legend is not None:
            self.panels[0].legend.removeItem(self.compare_lines[0])

    def _span_compare(self) -> None:
        """Lay the compare lines across the data's x range (or 0..1 without data)."""
        if self._compare is None:
            return
        x = self.data.x if self.data is not None and len(self.data.x) else np.zeros(0)
        x = x[np.isfinite(x)] if len(x) else x
        x0, x1 = (float(x.min()), float(x.max())) if len(x) else (0.0, 1.0)
        for k, item in enumerate(self.compare_lines):
            v = self._compare[k] if k < len(self._compare) else np.nan
            if np.isfinite(v):
                item.setData([x0, x1], [v, v])
                item.setVisible(True)
            else:
                item.setData([], [])
                item.setVisible(False)

    def set_strip_enabled(self, strip_enabled: np.ndarray) -> None:
        """A strip was switched on or off: restyle (faded points, no mean), no new arrays."""
        if self.data is None:
            return
        seg_style = strip_styles(self.data.strip_mean.shape[0], strip_enabled,
                                 self.data.strip_colour)
        self._restyle_views(np.asarray(strip_enabled, bool))
        for k in range(len(self.panels)):
            self.means[k].set_styles(seg_style)
            self.sigmas[k].set_styles(np.r_[seg_style, seg_style])
        self._prerender_soon()

    def select_image(self, i: int | None) -> None:
        for k, item in enumerate(self.selected_items):
            if i is None or not self._pick_xy:
                item.setData(*_empty())
            else:
                x, y = self._select_xy[k]  # (drawn or not: a box holds it)
                item.setData([x[i]], [y[i]])


class PlanView(PrerenderMixin, _PickMixin, pg.PlotWidget):
    """Projection centres coloured by strip, with arrows for the flight direction."""

    imageClicked = Signal(int)
    imageActivated = Signal(int)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent, axisItems={"left": PlainAxis("left"),
                                            "bottom": PlainAxis("bottom")})
        self.plot_item = self.getPlotItem()
        self.plot_item.setTitle("Plan view: projection centres (AT)", size="11pt", bold=True)
        self.plot_item.showGrid(x=True, y=True, alpha=0.25)
        self.plot_item.setAspectLocked(True)
        for side in ("left", "bottom"):
            self.plot_item.getAxis(side).enableAutoSIPrefix(False)
        self.set_axis_names("Easting [m]", "Northing [m]")
        full = [strip_color(c) for c in range(n_colors())]
        self.lines = StyledLines([pg.mkPen(_faded(c, False), width=1.2) for c in full]
                                 + [pg.mkPen(c, width=1.2) for c in full])
        self.points = StyledPoints(_point_styles())
        self.data: PlanData | None = None
        for z, item in enumerate((self.lines, self.points)):
            item.setZValue(z + 1)
            self.plot_item.addItem(item)
        self.arrows = StyledArrows([(fill, QColor("#303030")) for fill, _ in _point_styles()],
                                   lambda key: _arrow(10.0 * key), size=16, pen_width=0.8)
        self.arrows.setZValue(4)
        self.plot_item.addItem(self.arrows)
        self.outlier_item, self.forced_item, self.excluded_item, self.selected_item = \
            marker_items(self.plot_item)
        self.legend = side_legend(self.plot_item)  # beside the data, never over it
        for item, text in ((self.outlier_item, "outlier"),
                           (self.forced_item, "outlier, forced in"),
                           (self.excluded_item, "excluded")):
            self.legend.addItem(MarkerSample(item), text)
        self._init_pick()
        self._init_prerender()

    def _layered_items(self) -> list[list]:
        return [[self.lines, self.points, self.arrows, self.excluded_item, self.forced_item,
                 self.outlier_item]]

    def _pick_panels(self) -> list[pg.PlotItem]:
        return [self.plot_item]

    def set_axis_names(self, x: str, y: str) -> None:
        self.plot_item.setLabel("bottom", x)
        self.plot_item.setLabel("left", y)

    def strip_points(self, color: int, faded: bool = False):
        return self.points.getData(color + (0 if faded else n_colors()))

    def clear_data(self) -> None:
        self.points.setData([], [], [])
        self.lines.setData([], [], [])
        self.arrows.setData([], [], [])
        for item in (self.outlier_item, self.forced_item, self.excluded_item,
                     self.selected_item):
            item.setData(*_empty())
        self.data = None
        self._pick_xy = []
        blank_range(self.plot_item.getViewBox())  # another project: its own extent

    def set_plan(self, data: PlanData, strip_index: np.ndarray,
                 strip_enabled: np.ndarray) -> None:
        """Show ready arrays (built in the worker, :mod:`.plot_data`)."""
        self.data = data
        self._strip_index = strip_index
        x, y = data.x, data.y
        self._pick_xy = [(x, y)]
        drawn = np.flatnonzero(strip_index >= 0)
        self._drawn = drawn
        self.points.setData(x[drawn], y[drawn], point_styles(strip_index[drawn], strip_enabled))
        o = data.line_order
        gap = o < 0
        oi = np.where(gap, 0, o)
        self.lines.setData(np.where(gap, np.nan, x[oi]), np.where(gap, np.nan, y[oi]),
                           np.where(gap, 0, point_styles(strip_index[oi], strip_enabled)))
        self._set_arrows(strip_enabled)
        for item, idx in self._marker_sets():
            _set_markers(item, x[idx], y[idx], marker_styles(idx, strip_index, strip_enabled))
        self._prerender_soon()

    def _marker_sets(self) -> list:
        d = self.data
        return [(self.outlier_item, d.outlier), (self.forced_item, d.forced),
                (self.excluded_item, d.excluded)]

    def _set_arrows(self, strip_enabled: np.ndarray) -> None:
        d = self.data
        key = np.round(np.asarray(d.arrow_angle_deg, float) / 10.0).astype(np.intp) % 36
        self.arrows.setData(d.arrow_xy[:, 0], d.arrow_xy[:, 1],
                            point_styles(d.arrow_strip, strip_enabled), key)

    def set_strip_enabled(self, strip_enabled: np.ndarray) -> None:
        if self.data is None:
            return
        si = self._strip_index
        self.points.set_styles(point_styles(si[self._drawn], strip_enabled))
        o = self.data.line_order
        oi = np.where(o < 0, 0, o)
        self.lines.set_styles(np.where(o < 0, 0, point_styles(si[oi], strip_enabled)))
        if len(self.data.arrow_strip):
            self.arrows.set_styles(point_styles(self.data.arrow_strip, strip_enabled))
        for item, idx in self._marker_sets():  # faded in a strip that is off
            item.set_styles(marker_styles(idx, si, strip_enabled))
        self._prerender_soon()

    def select_image(self, i: int | None) -> None:
        if i is None or not self._pick_xy:
            self.selected_item.setData(*_empty())
        else:
            x, y = self._pick_xy[0]
            self.selected_item.setData([x[i]], [y[i]])
