"""The results dock (block estimate, counts; tabs of strips, blocks, system) and the log.

The strip table is a lazy model over the result (a 1000-strip block shows at
once); the system tab is rich text made by :mod:`.system_view`, with "not
determinable: <reason>" where the flight cannot separate a parameter.
"""

from __future__ import annotations

import functools
import math
import re
from html import escape

import numpy as np
from PySide6.QtCore import QAbstractTableModel, QModelIndex, Qt
from PySide6.QtGui import (
    QColor,
    QCursor,
    QFont,
    QFontDatabase,
    QKeySequence,
    QShortcut,
    QStandardItem,
    QStandardItemModel,
)
from PySide6.QtWidgets import (
    QAbstractItemView,
    QApplication,
    QGridLayout,
    QGroupBox,
    QHeaderView,
    QLabel,
    QPlainTextEdit,
    QTableView,
    QTabWidget,
    QTextBrowser,
    QToolTip,
    QVBoxLayout,
    QWidget,
)

from ..core.along_track import along_track_components
from ..core.calibration import CalibrationResult
from ..core.strips import compass, flight_direction_deg
from .counts import counts_html, counts_tooltip, image_counts
from .system_view import system_html, tooltip_for

STRIP_COLUMNS = ("Strip", "On", "Dir", "n", "Used", "ex [°]", "ey [°]", "ez [°]",
                 "σex [°]", "σey [°]", "σez [°]", "sx [m]", "sy [m]", "sz [m]",
                 "along [m]", "−along/v [ms]")
#: The header tooltips of the along-track columns.
STRIP_TOOLTIPS = {
    14: "Mean residual along the strip's direction of flight (positive forward)",
    15: "The time delay dt the along-track mean implies alone (-along / speed; positive: "
        "the exposure after the logged time): the same in every strip points to a timing "
        "error, opposite signs in opposite directions to a GNSS shift or a lever arm",
}
BLOCK_COLUMNS = ("Block", "n", "Used", "ex [°]", "ey [°]", "ez [°]", "σex [°]", "σey [°]",
                 "σez [°]", "terrain [m]", "H above ground [m]")
SORT_ROLE = Qt.ItemDataRole.UserRole + 1
#: Text of the strip table's "On" column and its sort order.
STATE_ORDER = {"no": 0, "gross": 1, "forced": 2, "yes": 3}
GROSS_COLOR = QColor("#B00020")
WARNING_COLOR = "#B35900"


#: The "On" column's text for each :attr:`StripResult.state`.
STATE_TEXT = {"on": "yes", "disabled": "no", "gross": "gross", "forced": "forced"}


def strip_state(st) -> str:
    """``yes``, ``no`` (disabled), ``gross`` (far off the others: left out), ``forced``."""
    return STATE_TEXT[st.state]


def diagnostics_html(diagnostics: list) -> str:
    """The diagnostics as rich text: each finding, then what to check."""
    items = []
    for d in diagnostics:
        color = "#C00000" if d.severity == "error" else WARNING_COLOR
        items.append(f"<li><span style='color:{color}'><b>{escape(d.code)}</b>: "
                     f"{escape(d.message)}</span><br><i>check:</i> {escape(d.check)}</li>")
    return "<ul style='margin-left: 0px; -qt-list-indent: 1;'>" + "".join(items) + "</ul>"


def fmt(x: float, digits: int = 6) -> str:
    return f"{x:.{digits}f}" if math.isfinite(x) else "–"


def _cell(text: str, sort_value, align_right: bool = True) -> QStandardItem:
    item = QStandardItem(text)
    item.setEditable(False)
    item.setData(sort_value, SORT_ROLE)
    if align_right:
        item.setTextAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
    return item


class StripTableModel(QAbstractTableModel):
    """The per-strip table over a result's strips: cells are formatted when shown.

    Sorts itself (one key list per column, Python's sort) instead of through a
    proxy, which would call ``data`` twice per comparison: 0.3 s for 1000 strips.
    """

    def __init__(self, parent=None) -> None:
        super().__init__(parent)
        self.strips: list = []
        self._sort: tuple[int, Qt.SortOrder] | None = None

    def set_strips(self, strips: list) -> None:
        self.beginResetModel()
        self.strips = list(strips)
        self._apply_sort()
        self.endResetModel()

    def _apply_sort(self) -> None:
        if self._sort is None or not self.strips:
            return
        column, order = self._sort
        keys = [self._value(st, column)[1] for st in self.strips]
        rank = sorted(range(len(keys)), key=keys.__getitem__,
                      reverse=order == Qt.SortOrder.DescendingOrder)
        self.strips = [self.strips[i] for i in rank]

    def sort(self, column: int, order: Qt.SortOrder = Qt.SortOrder.AscendingOrder) -> None:
        self._sort = (column, order)
        self.layoutAboutToBeChanged.emit()
        self._apply_sort()
        self.layoutChanged.emit()

    def rowCount(self, parent: QModelIndex = QModelIndex()) -> int:  # noqa: N802, B008
        return 0 if parent.isValid() else len(self.strips)

    def columnCount(self, parent: QModelIndex = QModelIndex()) -> int:  # noqa: N802, B008
        return 0 if parent.isValid() else len(STRIP_COLUMNS)

    def headerData(self, section: int, orientation, role=Qt.ItemDataRole.DisplayRole):  # noqa: N802
        if orientation == Qt.Orientation.Horizontal and role == Qt.ItemDataRole.DisplayRole:
            return STRIP_COLUMNS[section]
        if orientation == Qt.Orientation.Horizontal and role == Qt.ItemDataRole.ToolTipRole:
            return STRIP_TOOLTIPS.get(section)
        return None

    def _value(self, st, col: int):
        """(text, sort value) of a cell."""
        if col == 0:
            return st.id, natural_key(st.id)
        if col == 1:
            state = strip_state(st)
            return state, STATE_ORDER[state]
        if col == 2:
            d = flight_direction_deg(st.track_rad, st.heading_deg)  # track, else heading
            return compass(d), d
        if col == 3:
            return str(st.n_images), st.n_images
        if col == 4:
            return str(st.n_used), st.n_used
        if col <= 7:
            v = math.degrees(st.angles_rad[col - 5])
        elif col <= 10:
            v = math.degrees(st.sigma_rad[col - 8])
        elif col <= 13:
            v = float(st.pc_mean_m[col - 11])
            return fmt(v, 3), _sortable(v)
        else:
            along = float(along_track_components(np.asarray(st.pc_mean_m, float)[None], [0],
                                                 [st.track_rad])[0, 0])
            if col == 14:
                return fmt(along, 3), _sortable(along)
            speed = float(st.speed_m_s)
            v = -along / speed * 1e3 if speed > 0 else math.nan
            return fmt(v, 1), _sortable(v)
        return fmt(v), _sortable(v)

    def data(self, index: QModelIndex, role=Qt.ItemDataRole.DisplayRole):
        if not index.isValid():
            return None
        st = self.strips[index.row()]
        col = index.column()
        if role == Qt.ItemDataRole.DisplayRole:
            return self._value(st, col)[0]
        if role == SORT_ROLE:
            return self._value(st, col)[1]
        if role == Qt.ItemDataRole.TextAlignmentRole and col >= 3:
            return int(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
        if role == Qt.ItemDataRole.ForegroundRole:
            if not st.enabled:
                return Qt.GlobalColor.gray
            if getattr(st, "gross", False):
                return GROSS_COLOR
        if role == Qt.ItemDataRole.ToolTipRole and getattr(st, "gross", False):
            return (f"strip {st.id} is {st.off_deg:.1f}° off the other strips: "
                    + ("forced into the block estimate (strips.include)" if st.forced
                       else "left out of the block estimate and the system calibration"))
        return None


class CopyableTableView(QTableView):
    """A sortable table of records (a row each); Ctrl+C copies the selected rows as
    tab-separated text."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setSortingEnabled(True)
        self.setAlternatingRowColors(True)
        self.setSelectionMode(QAbstractItemView.SelectionMode.ExtendedSelection)
        self.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)  # a row:
        self.verticalHeader().setVisible(False)  # a strip; Copy copies whole rows
        self.verticalHeader().setDefaultSectionSize(22)
        # sized once per fill from the first rows (ResizeToContents would measure
        # every row on each change: slow for a 1000-strip table)
        self.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeMode.Interactive)
        self.horizontalHeader().setResizeContentsPrecision(30)
        QShortcut(QKeySequence.StandardKey.Copy, self, self.copy_selection,
                  context=Qt.ShortcutContext.WidgetShortcut)

    def selection_text(self) -> str:
        """The selected cells (all cells when none is selected) with a header row."""
        model = self.model()
        indexes = self.selectionModel().selectedIndexes() if self.selectionModel() else []
        if not indexes:
            rows, cols = range(model.rowCount()), range(model.columnCount())
        else:
            rows = sorted({i.row() for i in indexes})
            cols = sorted({i.column() for i in indexes})
        header = [str(model.headerData(c, Qt.Orientation.Horizontal)) for c in cols]
        lines = ["\t".join(header)]
        for r in rows:
            lines.append("\t".join(str(model.index(r, c).data() or "") for c in cols))
        return "\n".join(lines)

    def copy_selection(self) -> None:
        QApplication.clipboard().setText(self.selection_text())


class ResultsPanel(QWidget):
    """Block ex, ey, ez with sigma, the per-strip table and the image counts."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        mono = QFontDatabase.systemFont(QFontDatabase.SystemFont.FixedFont)
        box = QGroupBox("Boresight, block estimate")
        grid = QGridLayout(box)
        grid.setHorizontalSpacing(14)
        for c, text in enumerate(("", "ex", "ey", "ez")):
            label = QLabel(f"<b>{text}</b>")
            label.setAlignment(Qt.AlignmentFlag.AlignRight)
            grid.addWidget(label, 0, c)
        grid.addWidget(QLabel("value [°]"), 1, 0)
        grid.addWidget(QLabel("σ [°]"), 2, 0)
        self.block_labels: list[QLabel] = []
        self.sigma_labels: list[QLabel] = []
        for k in range(3):
            for row, store in ((1, self.block_labels), (2, self.sigma_labels)):
                label = QLabel("–")
                label.setFont(mono)
                label.setAlignment(Qt.AlignmentFlag.AlignRight)
                label.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
                grid.addWidget(label, row, k + 1)
                store.append(label)
        bold = QFont(mono)
        bold.setBold(True)
        for label in self.block_labels:
            label.setFont(bold)
        self.method_label = QLabel("")
        self.method_label.setStyleSheet("color: #555;")
        self.method_label.setWordWrap(True)  # a rig's note: else the dock is ~700 px wide
        grid.addWidget(self.method_label, 3, 0, 1, 4)
        self.counts_label = QLabel("No calibration yet: Calibration > Run (F5).")
        self.counts_label.setWordWrap(True)
        self.counts_label.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        # the plausibility diagnostics of the result (hidden when there are none)
        self.diagnostics_box = QGroupBox("Diagnostics")
        self.diagnostics_box.setStyleSheet(f"QGroupBox {{ color: {WARNING_COLOR}; }}")
        self.diagnostics_text = QTextBrowser()
        self.diagnostics_text.setOpenLinks(False)
        self.diagnostics_text.setMaximumHeight(140)
        box_layout = QVBoxLayout(self.diagnostics_box)
        box_layout.setContentsMargins(4, 4, 4, 4)
        box_layout.addWidget(self.diagnostics_text)
        self.diagnostics_box.setVisible(False)
        self.diagnostics: list = []

        self.strip_model = StripTableModel(self)
        self.table = CopyableTableView()
        self.table.setModel(self.strip_model)
        self.table.setFont(mono)
        self.table.sortByColumn(0, Qt.SortOrder.AscendingOrder)

        self.block_model = QStandardItemModel(0, len(BLOCK_COLUMNS), self)
        self.block_model.setHorizontalHeaderLabels(list(BLOCK_COLUMNS))
        self.block_table = CopyableTableView()
        self.block_table.setModel(self.block_model)
        self.block_table.setFont(mono)
        self.system_text = QTextBrowser()
        self.system_text.setOpenLinks(False)
        self.system_text.setPlaceholderText("System calibration: run the calibration.")
        self.system_text.highlighted.connect(self._system_hover)

        self.tabs = QTabWidget()
        self.tabs.addTab(self.table, "Strips")
        self.tabs.addTab(self.block_table, "Blocks")
        self.tabs.addTab(self.system_text, "System")
        self.tabs.setTabToolTip(0, "Per-strip estimates (sortable; Ctrl+C copies)")
        self.tabs.setTabToolTip(1, "Boresight per block (sortable; Ctrl+C copies)")
        self.tabs.setTabToolTip(2, "Lever arm, camera constant, time delay, GNSS shifts, "
                                   "boresight drift, strip consistency")

        layout = QVBoxLayout(self)
        layout.setContentsMargins(4, 4, 4, 4)
        layout.addWidget(box)
        layout.addWidget(self.counts_label)
        layout.addWidget(self.diagnostics_box)
        layout.addWidget(self.tabs, 1)

    def clear(self) -> None:
        for label in self.block_labels + self.sigma_labels:
            label.setText("–")
        self.method_label.setText("")
        self.counts_label.setText("No calibration yet: Calibration > Run (F5).")
        self.counts_label.setToolTip("")
        self.tabs.setTabText(1, "Blocks")  # (not the previous project's count)
        self.set_diagnostics([])
        self.strip_model.set_strips([])
        self.block_model.setRowCount(0)
        self.system_text.clear()

    def set_result(self, result: CalibrationResult, unmatched: tuple[list, list]) -> None:
        b = np.degrees(result.block_angles_rad)
        s = np.degrees(result.block_sigma_rad)
        for k in range(3):
            self.block_labels[k].setText(fmt(b[k]))
            self.sigma_labels[k].setText(fmt(s[k]))
        self.method_label.setText(f"method {result.method}, frame {result.frame}, "
                                  f"{result.block_n_used} images, outlier k = {result.k:g}")
        counts = image_counts(result)  # strips off counted as such (counts.py)
        self.counts_label.setText(counts_html(counts, unmatched))
        self.counts_label.setToolTip(counts_tooltip(counts))
        self.set_diagnostics(getattr(result, "diagnostics", None) or [])
        self._fill_strips(result)
        self._fill_blocks(result)
        self.set_system(result)
        self.tabs.setTabText(1, f"Blocks ({len(result.blocks)})")

    def set_diagnostics(self, diagnostics: list) -> None:
        """Show the result's diagnostics (the box is hidden when there are none)."""
        self.diagnostics = list(diagnostics)
        self.diagnostics_box.setTitle(f"Diagnostics ({len(self.diagnostics)})")
        self.diagnostics_text.setHtml(diagnostics_html(self.diagnostics))
        self.diagnostics_box.setVisible(bool(self.diagnostics))

    def _fill_strips(self, result: CalibrationResult) -> None:
        first = self.strip_model.rowCount() == 0
        self.strip_model.set_strips(result.strips)  # keeps its sort order
        if first:  # widths once: reruns keep them
            fit_columns(self.table, ["1:10000/100", "forced", "NNW", "00000", "00000"]
                        + ["-000.000000"] * 6 + ["-000.000"] * 4 + ["-00000.0"])

    def _fill_blocks(self, result: CalibrationResult) -> None:
        self.block_model.setRowCount(0)
        for b in result.blocks:
            a, sg = np.degrees(b.angles_rad), np.degrees(b.sigma_rad)
            th = b.terrain_height_m
            h = b.mean_height_above_ground_m
            row = [_cell(b.id, b.id, False), _cell(str(b.n_images), b.n_images),
                   _cell(str(b.n_used), b.n_used)]
            row += [_cell(fmt(v), _sortable(v)) for v in (*a, *sg)]
            row += [_cell("–" if th is None else f"{th:.1f}", -math.inf if th is None else th),
                    _cell("–" if h is None else f"{h:.1f}", -math.inf if h is None else h)]
            self.block_model.appendRow(row)
        self.block_table.resizeColumnsToContents()

    def _system_hover(self, url) -> None:
        """A row's tooltip (dt's sign convention) while the mouse is over its name."""
        text = tooltip_for(url.toString()) if url is not None else ""
        if text:
            QToolTip.showText(QCursor.pos(), text, self.system_text)
        else:
            QToolTip.hideText()

    def set_system(self, result: CalibrationResult) -> None:
        self.system_text.setHtml(system_html(result))

    def strip_row_texts(self) -> list[list[str]]:
        """The table as shown (tests, copy)."""
        m = self.strip_model
        return [[m.index(r, c).data() for c in range(m.columnCount())]
                for r in range(m.rowCount())]


def fit_columns(table: QTableView, samples: list[str]) -> None:
    """Column widths from sample texts and the headers (measuring no row: quick)."""
    fm = table.fontMetrics()
    header = table.horizontalHeader()
    hfm = header.fontMetrics()
    model = table.model()
    for c, text in enumerate(samples[:model.columnCount()]):
        title = str(model.headerData(c, Qt.Orientation.Horizontal) or "")
        table.setColumnWidth(c, max(fm.horizontalAdvance(text), hfm.horizontalAdvance(title)
                                    + 18) + 12)


@functools.lru_cache(maxsize=1 << 16)  # strip ids come back with every rerun
def natural_key(text: str) -> str:
    """Sort key that puts "1:5000/10" after "1:5000/9" (numbers zero-padded)."""
    return re.sub(r"\d+", lambda m: m.group().zfill(12), text)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _sortable(v: float) -> float:
    return float(v) if math.isfinite(v) else -math.inf


class LogPanel(QPlainTextEdit):
    """Read-only log: what was read, warnings, errors."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setReadOnly(True)
        self.setMaximumBlockCount(5000)
        self.setFont(QFontDatabase.systemFont(QFontDatabase.SystemFont.FixedFont))
        self.setPlaceholderText("Log: files read, warnings and errors appear here.")

    def log(self, text: str, level: str = "info") -> None:
        color = {"warning": "#B35900", "error": "#C00000"}.get(level)
        prefix = {"warning": "warning: ", "error": "error: "}.get(level, "")
        for line in str(text).splitlines() or [""]:
            escaped = (prefix + line).replace("&", "&amp;").replace("<", "&lt;")
            if color:
                self.appendHtml(f"<span style='color:{color}'>{escaped}</span>")
            else:
                self.appendHtml(f"<span>{escaped}</span>")
        self.verticalScrollBar().setValue(self.verticalScrollBar().maximum())
