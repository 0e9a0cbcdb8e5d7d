"""Strip colours and the little status icons, shared by the tree and the plots."""

from __future__ import annotations

from functools import lru_cache

from PySide6.QtCore import QPointF, Qt
from PySide6.QtGui import QBrush, QColor, QIcon, QPainter, QPen, QPixmap

#: Colour-blind friendly, high-contrast strip colours (Okabe-Ito, then Tableau).
_PALETTE = (
    "#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9", "#D55E00", "#8C564B",
    "#F0C000", "#7F7F7F", "#1F3A93", "#17BECF", "#9467BD", "#2CA02C", "#BCBD22",
)
OUTLIER_COLOR = "#E41A1C"
EXCLUDED_COLOR = "#9E9E9E"
#: Outliers forced into their strip's estimate (``images.include``): an open green diamond.
FORCED_COLOR = "#1B9E3A"
BLOCK_COLOR = "#202020"
SELECTED_COLOR = "#FF00FF"


def n_colors() -> int:
    """How many distinct strip colours there are (strip i has colour i % n_colors())."""
    return len(_PALETTE)


def strip_color(i: int) -> QColor:
    """The colour of the i-th strip (cycles through the palette)."""
    return QColor(_PALETTE[i % len(_PALETTE)])


def _icon(size: int, draw) -> QIcon:
    """An icon of ``size`` px drawn by ``draw(painter)`` on a transparent pixmap
    (antialiased)."""
    pm = QPixmap(size, size)
    pm.fill(Qt.GlobalColor.transparent)
    p = QPainter(pm)
    p.setRenderHint(QPainter.RenderHint.Antialiasing)
    draw(p)
    p.end()
    return QIcon(pm)


@lru_cache(maxsize=64)
def _swatch(rgb: str) -> QIcon:
    def draw(p: QPainter) -> None:
        p.setPen(QPen(QColor("#404040"), 1))
        p.setBrush(QBrush(QColor(rgb)))
        p.drawRoundedRect(1, 1, 10, 10, 2, 2)
    return _icon(12, draw)


def strip_icon(i: int) -> QIcon:
    return _swatch(strip_color(i).name())


@lru_cache(maxsize=1)
def forced_icon() -> QIcon:
    """An open green diamond: an outlier forced in (the plots' marker)."""
    def draw(p: QPainter) -> None:
        p.setPen(QPen(QColor(FORCED_COLOR), 2))
        p.setBrush(Qt.BrushStyle.NoBrush)
        p.drawPolygon([QPointF(7, 1.5), QPointF(12.5, 7), QPointF(7, 12.5), QPointF(1.5, 7)])
    return _icon(14, draw)


@lru_cache(maxsize=1)
def outlier_icon() -> QIcon:
    """A red disc with a white exclamation mark."""
    def draw(p: QPainter) -> None:
        p.setPen(Qt.PenStyle.NoPen)
        p.setBrush(QColor(OUTLIER_COLOR))
        p.drawEllipse(QPointF(7, 7), 6, 6)
        p.setPen(QPen(QColor("white"), 2))
        p.drawLine(7, 3, 7, 8)
        p.drawPoint(7, 11)
    return _icon(14, draw)


@lru_cache(maxsize=1)
def excluded_icon() -> QIcon:
    """A grey cross."""
    def draw(p: QPainter) -> None:
        p.setPen(QPen(QColor(EXCLUDED_COLOR), 2.5))
        p.drawLine(3, 3, 11, 11)
        p.drawLine(11, 3, 3, 11)
    return _icon(14, draw)
