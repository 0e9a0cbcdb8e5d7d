"""The comparison of the current result (A) with a calibration file (B), as a table.

A and B are named by their files (:func:`display_names`: the file names, with as
many parent folders as it takes to tell them apart). The table has one row per
quantity, one line each (no wrapping): a long note or result is cut in its cell
and whole in the tooltip. The window keeps it open beside the angle plot (where
B's boresight is drawn), not modal.
"""

from __future__ import annotations

import html
from pathlib import Path

from PySide6.QtCore import Qt
from PySide6.QtGui import QGuiApplication
from PySide6.QtWidgets import (
    QAbstractItemView,
    QDialog,
    QDialogButtonBox,
    QLabel,
    QPushButton,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from ..io.compare import Comparison, Difference

#: Result cells longer than this are cut (the whole text in the tooltip).
MAX_CELL_CHARS = 40


def display_names(a: str | Path | None, b: str | Path | None,
                  a_default: str = "current result") -> tuple[str, str]:
    """Names of two files that differ: their file names, with parent folders added
    (``c1/project.calibration.json``) until they differ (or the paths run out)."""
    pa = Path(a).absolute() if a is not None else None
    pb = Path(b).absolute() if b is not None else None
    if pa is None or pb is None:
        return (pa.name if pa else a_default), (pb.name if pb else "other")
    depth = 1
    while True:
        na, nb = ("/".join(p.parts[-depth:]) for p in (pa, pb))
        if na != nb or depth >= max(len(pa.parts), len(pb.parts)):
            return na, nb
        depth += 1


def _fmt(v: float | None, digits: int, sign: bool = True) -> str:
    if v is None:
        return "–"
    return f"{v:+.{digits}f}" if sign else f"{v:.{digits}f}"


def _cut(text: str) -> str:
    return text if len(text) <= MAX_CELL_CHARS else text[:MAX_CELL_CHARS - 1].rstrip() + "…"


def row_texts(r: Difference) -> list[str]:
    """The cells of one quantity: name, unit, A, σA, B, σB, B−A, σ, |d|/σ, result."""
    d = 6 if r.unit == "deg" else 4
    result = (("SIGNIFICANT" if r.significant else "ok") if r.significant is not None
              else "not tested" + (f" ({r.note})" if r.note else ""))
    ratio = f"{r.ratio:.2f}" if r.ratio is not None else "–"
    return [r.name, r.unit, _fmt(r.a, d), _fmt(r.sigma_a, d, False), _fmt(r.b, d),
            _fmt(r.sigma_b, d, False), _fmt(r.diff, d), _fmt(r.sigma, d, False), ratio, result]


class CompareDialog(QDialog):
    """The table of a :class:`~dgcalib_gui.io.compare.Comparison` (A, B named)."""

    def __init__(self, cmp: Comparison, names: tuple[str, str], paths: tuple[str, str],
                 title: str, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle(title)
        self.comparison = cmp
        self.names = names
        a, b = names
        self.header = QLabel(f"<b>A</b>: {html.escape(a)} &nbsp; <b>B</b>: {html.escape(b)}"
                             " &nbsp; (differences B − A)")
        self.header.setToolTip(f"A: {paths[0]}\nB: {paths[1]}")
        self.test_label = QLabel(f"test: {cmp.test}")
        self.test_label.setToolTip(cmp.test)
        heads = ["quantity", "unit", f"A: {a}", "σ A", f"B: {b}", "σ B", "B − A", "σ",
                 "|d|/σ", "result"]
        self.table = QTableWidget(len(cmp.rows), len(heads))
        self.table.setHorizontalHeaderLabels(heads)
        for col, (head, tip) in enumerate(zip(heads, (
                "", "", f"A: {paths[0]}", "", f"B: {paths[1]}", "", "", "combined sigma "
                "sqrt(σA² + σB²)", "", ""))):
            self.table.horizontalHeaderItem(col).setToolTip(tip or head)
        self.table.setWordWrap(False)
        self.table.setTextElideMode(Qt.TextElideMode.ElideRight)
        self.table.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.table.verticalHeader().setVisible(False)
        right = Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter
        for row, r in enumerate(cmp.rows):
            full = row_texts(r)
            for col, text in enumerate(full):
                item = QTableWidgetItem(_cut(text) if col == len(full) - 1 else text)
                item.setToolTip(text)
                if 2 <= col <= 8:
                    item.setTextAlignment(right)
                if col == len(full) - 1 and r.significant:
                    item.setForeground(Qt.GlobalColor.red)
                self.table.setItem(row, col, item)
        self.table.resizeColumnsToContents()
        self.table.resizeRowsToContents()
        n = len(cmp.significant)
        summary = f"{n} significant difference(s)" + (
            ": " + ", ".join(r.name for r in cmp.significant) if n else "")
        self.summary = QLabel(summary)
        self.notes = QLabel("\n".join(f"note: {_cut(x) if len(x) > 120 else x}"
                                      for x in cmp.notes))
        self.notes.setToolTip("\n".join(cmp.notes))
        self.notes.setVisible(bool(cmp.notes))
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Close)
        copy = QPushButton("Copy as Text")
        copy.setToolTip("The table as the command line prints it (dgcalib compare)")
        copy.clicked.connect(self.copy_text)
        buttons.addButton(copy, QDialogButtonBox.ButtonRole.ActionRole)
        buttons.rejected.connect(self.close)
        layout = QVBoxLayout(self)
        for w in (self.header, self.test_label, self.table, self.summary, self.notes, buttons):
            layout.addWidget(w)
        width = sum(self.table.columnWidth(c) for c in range(self.table.columnCount()))
        self.resize(min(width + 40, 1200), min(120 + 26 * (len(cmp.rows) + 4), 700))

    def lines(self) -> list[str]:
        return self.comparison.lines()

    def copy_text(self) -> None:
        QGuiApplication.clipboard().setText("\n".join(self.lines()))

    def row_texts(self) -> list[list[str]]:
        """The table's cells as shown (tests)."""
        t = self.table
        return [[t.item(r, c).text() for c in range(t.columnCount())] for r in range(t.rowCount())]
