"""The status bar's progress: one elided line of text beside a bar with the percentage.

The worker's step text ("block and strip estimates") goes into a label of fixed
width, elided when longer, the full text in its tooltip; the bar shows only the
percentage, so neither wraps nor is clipped.
"""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QHBoxLayout, QLabel, QProgressBar, QSizePolicy, QWidget

#: Width of the step text, in average characters.
TEXT_CHARS = 30


class ElidedLabel(QLabel):
    """A one-line label that elides its text on the right; the full text is the tooltip."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self._full = ""
        self.setWordWrap(False)
        self.setSizePolicy(QSizePolicy.Policy.Fixed, QSizePolicy.Policy.Preferred)

    def set_full_text(self, text: str) -> None:
        self._full = text
        self.setToolTip(text)
        self._elide()

    def full_text(self) -> str:
        return self._full

    def resizeEvent(self, event) -> None:  # noqa: N802
        super().resizeEvent(event)
        self._elide()

    def _elide(self) -> None:
        shown = self.fontMetrics().elidedText(self._full, Qt.TextElideMode.ElideRight,
                                              max(self.width(), 1))
        if shown != self.text():
            self.setText(shown)


class StatusProgress(QWidget):
    """The step text and the percentage bar of a running task (hidden when idle)."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.label = ElidedLabel()
        self.label.setFixedWidth(self.fontMetrics().averageCharWidth() * TEXT_CHARS)
        self.bar = QProgressBar()
        self.bar.setRange(0, 100)
        self.bar.setFormat("%p%")
        self.bar.setMaximumWidth(140)
        row = QHBoxLayout(self)
        row.setContentsMargins(0, 0, 0, 0)
        row.addWidget(self.label)
        row.addWidget(self.bar)

    def setValue(self, value: int) -> None:  # noqa: N802 - the QProgressBar call
        self.bar.setValue(value)
        if value == 0:
            self.label.set_full_text("")

    def value(self) -> int:
        return self.bar.value()

    def set_progress(self, fraction: float, text: str) -> None:
        """Show ``fraction`` (0 to 1) and the step ``text``."""
        self.bar.setValue(int(round(100 * fraction)))
        self.label.set_full_text(text)
        self.bar.setToolTip(f"{text} {self.bar.text()}".strip())
