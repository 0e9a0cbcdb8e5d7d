"""The project tree's view: defaults for the lazy model of :mod:`.project_tree`, column
widths from the texts they hold, and the visible rows' cells asked before a paint."""

from __future__ import annotations

from PySide6.QtCore import QPoint, Qt
from PySide6.QtWidgets import QAbstractItemView, QHeaderView, QTreeView, QWidget

from .project_tree import PAINT_ROLES


class ProjectTreeView(QTreeView):
    """The tree view with sensible defaults for :class:`~.project_tree.ProjectTreeModel`."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setUniformRowHeights(True)
        self.setAlternatingRowColors(True)
        self.setSelectionMode(QAbstractItemView.SelectionMode.SingleSelection)
        self.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.setAllColumnsShowFocus(True)
        self.header().setStretchLastSection(False)
        # not ResizeToContents: that measures every strip row on each dataChanged
        # (0.5 s for 1000 strips); fit_columns measures the first rows once
        self.header().setSectionResizeMode(QHeaderView.ResizeMode.Interactive)
        self.header().setResizeContentsPrecision(40)

    def prefetch_visible(self) -> None:
        """Ask the model now for the values its visible rows paint (it keeps them), so
        that the paint after a new result is not also the model's work (40 rows: 4 ms)."""
        model = self.model()
        if model is None:
            return
        width, height = self.viewport().width(), self.viewport().height()
        header = self.header()
        columns = [c for c in range(header.count()) if not header.isSectionHidden(c)
                   and header.sectionViewportPosition(c) < width
                   and header.sectionViewportPosition(c) + header.sectionSize(c) > 0]
        index = self.indexAt(QPoint(0, 0))
        while index.isValid() and self.visualRect(index).top() < height:
            for c in columns:
                cell = index.siblingAtColumn(c)
                for role in PAINT_ROLES:
                    model.data(cell, role)
            index = self.indexBelow(index)

    def fit_columns(self) -> None:
        """Column widths from the widest texts the columns can hold (no row is measured)."""
        model = self.model()
        if model is None:
            return
        fm = self.fontMetrics()
        labels = [str(model.index(r, 0).data() or "") for r in range(min(model.rowCount(), 50))]
        first = max([fm.horizontalAdvance(t) for t in labels] + [120])
        widths = [first + self.indentation() * 2 + 44,
                  fm.horizontalAdvance("00000/00000") + 12,
                  fm.horizontalAdvance("NNW") + 16] + [fm.horizontalAdvance("-000.000000") + 16] * 3
        for c, w in enumerate(widths[:self.header().count()]):
            self.setColumnWidth(c, max(w, fm.horizontalAdvance(str(
                model.headerData(c, Qt.Orientation.Horizontal) or "")) + 20))
