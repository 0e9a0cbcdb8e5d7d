"""What :class:`~.plots.StripSeriesPlot` shows of a series: points or box plots, markers,
the default y range, the legend above the panels and the block labels beside them.

- Below :data:`~.plot_stats.DISTRIBUTION_MIN_IMAGES` images each panel draws a
  point per image (the strip points); above, the strips' box plots
  (:class:`~.plot_layers.StripBoxes`) and only the points beyond the whiskers.
- The markers (outliers, forced-in outliers, excluded images) are drawn over
  either, full when their strip is on and faded when it is off; each kind is
  one legend entry that shows or hides it in all panels (:class:`MarkerLayer`).
- The default y range of a panel is the series' robust range
  (:func:`~.plot_stats.default_range`); values outside it are arrows at the
  edge (:class:`~.plot_layers.EdgeMarkers`). A panel the user zoomed or panned
  keeps its range over new results until another project opens
  (:meth:`SeriesViewMixin.reset_views`).
- The legend is a row of its own above the panels and the block values are the
  panels' titles: neither is ever drawn over data.
"""

from __future__ import annotations

import numpy as np

from .colors import BLOCK_COLOR, EXCLUDED_COLOR, OUTLIER_COLOR
from .plot_data import point_styles
from .plot_layers import (
    FORCED_COLOR,
    BoxSample,
    EdgeMarkers,
    EdgeSample,
    MarkerLayer,
    MarkerSample,
    StripBoxes,
    header_legend,
    marker_items,
    marker_styles,
)

#: Height of a panel's title row (its block value), pixels.
TITLE_ROW_PX = 17
#: Each side of a strip's box is inset by this fraction of the strip's x extent.
BOX_INSET = 0.08
#: Symbol sizes of the strip points and, in the distribution view, of the fliers.
POINT_SIZE_PX = 6.0
FLIER_SIZE_PX = 4.0
#: Sizes of the outlier, forced-in and excluded markers, and their scale over boxes.
MARKER_SIZES_PX = (11.0, 11.0, 8.0)
DENSE_MARKER_SCALE = 0.7
#: Colour of the edge arrows of strip points.
EDGE_POINT_COLOR = "#8A8A8A"


class SeriesViewMixin:
    """Mixed into :class:`~.plots.StripSeriesPlot` (which has ``panels``, ``points``)."""

    def _init_views(self, legend_row: int) -> None:
        self.legend = header_legend(self.ci, legend_row)
        self.boxes: list[StripBoxes] = []
        self.forced_items: list = []
        self.edge_items: list[EdgeMarkers] = []      # strip points off the scale
        self.edge_marker_items: list[EdgeMarkers] = []  # markers off the scale
        self._user_range: list[bool] = []
        self._drawn: list[np.ndarray] = []
        self._edge_index: list[np.ndarray] = []
        self._block_text: list[str | None] = []
        self.distribution = False

    def _add_panel_views(self, p, k: int):
        """The panel's box, marker and edge items; its outlier, excluded, selection items."""
        boxes = StripBoxes()
        boxes.setZValue(2.5)
        p.addItem(boxes)
        o, f, e, s = marker_items(p)
        edge = EdgeMarkers([EDGE_POINT_COLOR], [None], size=7)
        edge_m = EdgeMarkers([OUTLIER_COLOR, FORCED_COLOR, EXCLUDED_COLOR], [o, f, e])
        for item in (edge, edge_m):
            item.setZValue(11)
            p.addItem(item)
        self.boxes.append(boxes)
        self.forced_items.append(f)
        self.edge_items.append(edge)
        self.edge_marker_items.append(edge_m)
        self._user_range.append(False)
        self._drawn.append(np.zeros(0, np.intp))
        self._edge_index.append(np.zeros(0, np.intp))
        p.getViewBox().sigRangeChangedManually.connect(lambda *_, k=k: self._zoomed(k))
        if k == 0:
            p.legend = self.legend  # (the colour and compare entries go there too)
        self._block_text.append(None)
        self._new_panel = p
        self._set_block_label(k, None)
        return o, e, s

    def _init_legend(self) -> None:
        """The legend's marker entries: a click shows or hides that kind in every panel."""
        edges = self.edge_marker_items
        self.outlier_layer = MarkerLayer(self.outlier_items, edges, self._update_pick)
        self.forced_layer = MarkerLayer(self.forced_items, edges, self._update_pick)
        self.excluded_layer = MarkerLayer(self.excluded_items, edges, self._update_pick)
        self._box_sample = BoxSample(self.boxes[0])
        self._box_entry = False
        for layer, text in ((self.outlier_layer, "outlier"),
                            (self.forced_layer, "forced in"),
                            (self.excluded_layer, "excluded")):
            self.legend.addItem(MarkerSample(layer), text)
        self.legend.addItem(EdgeSample(self.edge_items[0]), "off the scale")

    def _zoomed(self, k: int) -> None:
        self._user_range[k] = True

    def reset_views(self) -> None:
        """Forget the user's zoom: the next data shows its default ranges (another project)."""
        for k in range(len(self.panels)):
            self._user_range[k] = False
        blank_range(*(p.getViewBox() for p in self.panels))

    def _set_box_entry(self, shown: bool) -> None:
        if shown == self._box_entry:
            return
        if shown:
            self.legend.addItem(self._box_sample, "strip box: quartiles, median, 1.5 IQR")
        else:
            self.legend.removeItem(self.boxes[0])
        self._box_entry = shown

    def _show_panel(self, k: int, data, strip_index: np.ndarray, enabled: np.ndarray,
                    lo: np.ndarray, hi: np.ndarray) -> None:
        """Points or boxes, markers, edge arrows and the default y range of panel ``k``."""
        x, v = data.x, data.values[:, k]
        boxes = data.boxes
        if boxes is None:
            drawn = data.points
            self.boxes[k].setData([], [], [], [], [], [], [], [])
        else:
            drawn = boxes.fliers[k]
            if data.forced.size:
                drawn = drawn[~np.isin(drawn, data.forced)]
            w = np.where(np.isfinite(hi - lo), hi - lo, 0.0)
            self.boxes[k].setData(lo + BOX_INSET * w, hi - BOX_INSET * w, boxes.q1[:, k],
                                  boxes.median[:, k], boxes.q3[:, k], boxes.whisker_lo[:, k],
                                  boxes.whisker_hi[:, k], self._box_styles(data, enabled))
        self._drawn[k] = drawn
        _set_symbol_size(self.points[k], FLIER_SIZE_PX if boxes is not None else POINT_SIZE_PX)
        self.points[k].setData(x[drawn], v[drawn],
                               point_styles(strip_index[drawn], enabled, data.strip_colour))
        kinds = ((self.outlier_items, data.outlier), (self.forced_items, data.forced),
                 (self.excluded_items, data.excluded))
        for (items, idx), size in zip(kinds, MARKER_SIZES_PX):
            # smaller over the boxes of a large block: hundreds of markers
            _set_symbol_size(items[k], size * (DENSE_MARKER_SCALE if boxes is not None else 1))
            _set_markers(items[k], x[idx], v[idx], marker_styles(idx, strip_index, enabled))
        self._set_edges(k, data)
        self._apply_default_range(k, data)

    @staticmethod
    def _box_styles(data, enabled: np.ndarray) -> np.ndarray:
        n = data.strip_mean.shape[0]
        return point_styles(np.arange(n), enabled, data.strip_colour)

    def _set_edges(self, k: int, data) -> None:
        """The values outside the default range: arrows when they are outside the view."""
        x, v = data.x, data.values[:, k]
        r = None if data.y_range is None else data.y_range[k]
        if r is None or not np.all(np.isfinite(r)):
            for item in (self.edge_items[k], self.edge_marker_items[k]):
                item.setData([], [])
            self._edge_index[k] = np.zeros(0, np.intp)
            return
        out = (v < r[0]) | (v > r[1])
        d = self._drawn[k][out[self._drawn[k]]]
        self.edge_items[k].setData(x[d], v[d])
        idx = [data.outlier, data.forced, data.excluded]
        sel = [i[out[i]] for i in idx]
        kind = np.concatenate([np.full(s.size, j, np.intp) for j, s in enumerate(sel)])
        every = np.concatenate(sel)
        self.edge_marker_items[k].setData(x[every], v[every], kind)
        self._edge_index[k] = np.r_[d, every].astype(np.intp)

    def _apply_default_range(self, k: int, data) -> None:
        vb = self.panels[k].getViewBox()
        if self._user_range[k]:
            return
        r = None if data.y_range is None else data.y_range[k]
        if r is None or not np.all(np.isfinite(r)):
            vb.enableAutoRange(axis=vb.YAxis)
        else:
            vb.setYRange(float(r[0]), float(r[1]), padding=0.0)

    def _restyle_views(self, enabled: np.ndarray) -> None:
        """A strip on or off: points, boxes and markers restyled (faded when off)."""
        data, si = self.data, self._strip_index
        for k in range(len(self.panels)):
            self.points[k].set_styles(point_styles(si[self._drawn[k]], enabled,
                                                   data.strip_colour))
            if data.boxes is not None:
                self.boxes[k].set_styles(self._box_styles(data, enabled))
            for items, idx in ((self.outlier_items, data.outlier),
                               (self.forced_items, data.forced),
                               (self.excluded_items, data.excluded)):
                items[k].set_styles(marker_styles(idx, si, enabled))

    def _set_block_label(self, k: int, text: str | None) -> None:
        """The block value as the panel's title: above its data, never over it.

        The row is there from the start, empty without a value: showing a value
        changes no panel's geometry (the layers drawn ahead stay valid)."""
        if not self.show_block:
            return
        p = self.panels[k] if k < len(self.panels) else self._new_panel
        if self._block_text[k] == text and k < len(self.panels):
            return  # (setHtml costs 2 ms a label)
        self._block_text[k] = text
        p.setTitle(text or "", size="8pt", color=BLOCK_COLOR, justify="right")
        p.layout.setRowFixedHeight(0, TITLE_ROW_PX)
        p.titleLabel.setMaximumHeight(TITLE_ROW_PX)

    def block_label(self, k: int) -> str | None:
        """The block label of panel ``k`` as shown (None when there is none; tests)."""
        return self._block_text[k] if self.show_block else None

    def _update_pick(self) -> None:
        """Only what is drawn can be picked: points (or fliers), the markers shown."""
        if self.data is None:
            self._pick_xy = []
            return
        x, values = self.data.x, self.data.values
        shown = [self.data.outlier if self.outlier_layer.isVisible() else None,
                 self.data.forced if self.forced_layer.isVisible() else None,
                 self.data.excluded if self.excluded_layer.isVisible() else None]
        pick = []
        for k in range(len(self.panels)):
            y = np.full(x.size, np.nan)
            for idx in [self._drawn[k]] + [i for i in shown if i is not None]:
                y[idx] = values[idx, k]
            pick.append((x, y))
        self._pick_xy = pick

    def drawn_images(self, k: int) -> np.ndarray:
        """The images drawn as points in panel ``k`` (all strip points, or the fliers)."""
        return self._drawn[k]


def _set_symbol_size(item, size: float) -> None:
    """Points of another size (the fliers of the distribution view are smaller)."""
    if item.symbol_size == size:
        return
    item.specs = [(symbol, size, pen, brush) for symbol, _, pen, brush in item.specs]
    item.symbol_size = item.pad_px = size
    item.set_styles(item.styles())  # drawn again


def _set_markers(item, x: np.ndarray, y: np.ndarray, style: np.ndarray) -> None:
    """``setData`` unless the item shows these values already (a toggle keeps most)."""
    ox, oy = item.getData()
    if ox is not None and np.array_equal(ox, x, equal_nan=True) and \
            np.array_equal(oy, y, equal_nan=True):
        if not np.array_equal(item.styles(), style):
            item.set_styles(style)
        return
    item.setData(x, y, style)


def blank_range(*boxes) -> None:
    """Auto range on, and 0..1 until data comes: an empty plot must not keep the last
    project's range (auto range alone leaves it, having nothing to fit). Every range
    first, then auto range: a linked view's range switches its partner's auto range off."""
    for vb in boxes:
        vb.setRange(xRange=(0.0, 1.0), yRange=(0.0, 1.0), padding=0.0, disableAutoRange=False)
    for vb in boxes:
        vb.enableAutoRange()
