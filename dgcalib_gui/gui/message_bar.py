"""An inline message bar over the plots, as QGIS's ``QgsMessageBar``.

Four levels (:data:`INFO`, :data:`SUCCESS`, :data:`WARNING`, :data:`CRITICAL`),
each with the Qt style's icon and a tint; a text with optional links (each a
label and a callable: "Open folder", "Show all", ...), a close button. Several
messages are kept and up to :data:`MAX_SHOWN` stacked, the most severe on top (the
newest among equals), the rest counted in a "+n more" line whose tooltip lists
them; closing one shows the next. Info and success messages go away by themselves
:data:`AUTO_DISMISS_MS` after they are first shown (a :class:`QTimer` each; tests
call :meth:`MessageBar.expire` instead of waiting). A message pushed with a ``key``
replaces the earlier one of that key (the calibration's warnings of the previous run,
for instance).
"""

from __future__ import annotations

import html
import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from PySide6.QtCore import QSize, Qt, QTimer, Signal, Slot
from PySide6.QtWidgets import (
    QFrame,
    QHBoxLayout,
    QLabel,
    QStyle,
    QToolButton,
    QVBoxLayout,
    QWidget,
)

INFO, SUCCESS, WARNING, CRITICAL = 0, 1, 2, 3
LEVEL_NAMES = {INFO: "info", SUCCESS: "success", WARNING: "warning", CRITICAL: "critical"}
#: Info and success messages close themselves after this long.
AUTO_DISMISS_MS = 8000
#: At most this many messages are shown at once (stacked, the most severe on top).
MAX_SHOWN = 3
#: Background and border tint per level (dark text on a light tint: readable in dark
#: themes too).
TINTS = {INFO: ("#E4EEF9", "#7DA7D9"), SUCCESS: ("#E3F4E1", "#7CB872"),
         WARNING: ("#FFF2D6", "#E0A030"), CRITICAL: ("#FBE1E1", "#D05050")}
_ICONS = {INFO: QStyle.StandardPixmap.SP_MessageBoxInformation,
          SUCCESS: QStyle.StandardPixmap.SP_DialogApplyButton,
          WARNING: QStyle.StandardPixmap.SP_MessageBoxWarning,
          CRITICAL: QStyle.StandardPixmap.SP_MessageBoxCritical}
_LINK_PREFIX = "dgcalib-bar:"
_ids = itertools.count(1)


@dataclass
class Message:
    """One message of the bar.

    Attributes
    ----------
    level : int
        :data:`INFO`, :data:`SUCCESS`, :data:`WARNING` or :data:`CRITICAL`.
    text : str
        Plain text (escaped when shown).
    title : str
        Shown in bold before the text (may be empty).
    links : list of (str, callable)
        Link labels after the text and what each does when clicked.
    key : str or None
        A newer message of the same key replaces this one.
    detail : str
        The tooltip (the full text of a long message).
    """

    level: int
    text: str
    title: str = ""
    links: list[tuple[str, Callable[[], object]]] = field(default_factory=list)
    key: str | None = None
    detail: str = ""
    serial: int = field(default_factory=lambda: next(_ids))

    @property
    def auto_dismiss(self) -> bool:
        return self.level in (INFO, SUCCESS)

    def plain(self) -> str:
        """Title, text and link labels as one line of plain text."""
        parts = [p for p in (self.title, self.text) if p]
        return ": ".join(parts) + "".join(f" [{label}]" for label, _ in self.links)


class MessageRow(QFrame):
    """One shown message: icon, text with links, close button, in the level's tint."""

    def __init__(self, bar: MessageBar, msg: Message) -> None:
        super().__init__(bar)
        self.message = msg
        self.setObjectName("message_row")
        back, border = TINTS[msg.level]
        self.setStyleSheet(f"QFrame#message_row {{ background: {back}; border: 1px solid "
                           f"{border}; border-radius: 3px; }} "
                           "QFrame#message_row QLabel { color: #202020; }")
        self.icon = QLabel()
        size = self.style().pixelMetric(QStyle.PixelMetric.PM_SmallIconSize)
        self.icon.setPixmap(self.style().standardIcon(_ICONS[msg.level]).pixmap(
            QSize(size, size)))
        self.icon.setToolTip(LEVEL_NAMES[msg.level])
        self.label = QLabel()
        self.label.setTextFormat(Qt.TextFormat.RichText)
        self.label.setTextInteractionFlags(Qt.TextInteractionFlag.LinksAccessibleByMouse
                                           | Qt.TextInteractionFlag.TextSelectableByMouse)
        self.label.setWordWrap(True)
        body = html.escape(msg.text)
        if msg.title:
            body = f"<b>{html.escape(msg.title)}</b>: {body}"
        links = "".join(f" &nbsp;<a href='{_LINK_PREFIX}{msg.serial}:{i}'>"
                        f"{html.escape(label)}</a>" for i, (label, _) in enumerate(msg.links))
        self.label.setText(body + links)
        self.label.setToolTip(msg.detail or msg.plain())
        self.label.linkActivated.connect(bar._on_link)
        self.close_button = QToolButton()
        self.close_button.setAutoRaise(True)
        self.close_button.setIcon(self.style().standardIcon(
            QStyle.StandardPixmap.SP_TitleBarCloseButton))
        self.close_button.setToolTip("Close this message")
        self.close_button.clicked.connect(lambda: bar.dismiss(msg))
        row = QHBoxLayout(self)
        row.setContentsMargins(6, 2, 2, 2)
        row.addWidget(self.icon, 0, Qt.AlignmentFlag.AlignTop)
        row.addWidget(self.label, 1)
        row.addWidget(self.close_button, 0, Qt.AlignmentFlag.AlignTop)


class MessageBar(QWidget):
    """The inline bar: up to :data:`MAX_SHOWN` messages stacked, the most severe on top
    (the newest among equals), the others counted in a "+n more" line; hidden while it
    has no message.

    Signals
    -------
    changed()
        The messages shown changed (or the bar emptied).
    """

    changed = Signal()

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("message_bar")
        self._messages: list[Message] = []
        self._timers: dict[int, QTimer] = {}
        self.rows: list[MessageRow] = []
        self.more = QLabel()
        self.more.setVisible(False)
        self._layout = QVBoxLayout(self)
        self._layout.setContentsMargins(0, 0, 0, 0)
        self._layout.setSpacing(2)
        self._layout.addWidget(self.more)
        self.setVisible(False)

    # ---- pushing and dismissing -------------------------------------------------
    def push(self, level: int, text: str, title: str = "",
             links: Sequence[tuple[str, Callable[[], object]]] = (), key: str | None = None,
             detail: str = "") -> Message:
        """Add a message (replacing the one of the same ``key``); the message."""
        if level not in LEVEL_NAMES:
            raise ValueError(f"message level {level!r}: use INFO, SUCCESS, WARNING or CRITICAL")
        if key is not None:
            self._messages = [m for m in self._messages if m.key != key]
        msg = Message(level, text, title, list(links), key, detail)
        self._messages.append(msg)
        self._refresh()
        return msg

    def info(self, text: str, **kw) -> Message:
        return self.push(INFO, text, **kw)

    def success(self, text: str, **kw) -> Message:
        return self.push(SUCCESS, text, **kw)

    def warning(self, text: str, **kw) -> Message:
        return self.push(WARNING, text, **kw)

    def critical(self, text: str, **kw) -> Message:
        return self.push(CRITICAL, text, **kw)

    def remove_key(self, key: str) -> None:
        """Drop the message of ``key`` (if any)."""
        self._messages = [m for m in self._messages if m.key != key]
        self._refresh()

    def dismiss(self, msg: Message | None = None) -> None:
        """Close ``msg`` (default: the top one)."""
        msg = msg or self.current()
        if msg is not None and msg in self._messages:
            self._messages.remove(msg)
        self._refresh()

    def clear(self) -> None:
        self._messages = []
        self._refresh()

    @Slot()
    def expire(self) -> None:
        """What the timers do (tests call it): close every shown info or success message."""
        for msg in self.shown():
            if msg.auto_dismiss:
                self._messages.remove(msg)
        self._refresh()

    def timer_for(self, msg: Message) -> QTimer | None:
        """The running auto-dismiss timer of a shown message (None: it stays)."""
        return self._timers.get(msg.serial)

    # ---- what is shown -----------------------------------------------------------
    def messages(self) -> list[Message]:
        """Every message kept, most severe first (newest first among equals)."""
        return sorted(self._messages, key=lambda m: (-m.level, -m.serial))

    def shown(self) -> list[Message]:
        """The messages shown, top first."""
        return self.messages()[:MAX_SHOWN]

    def current(self) -> Message | None:
        """The top message: the most severe, the newest among equals."""
        ordered = self.messages()
        return ordered[0] if ordered else None

    def find(self, title: str) -> Message | None:
        """The newest kept message of this title (None: none)."""
        found = [m for m in self._messages if m.title == title]
        return max(found, key=lambda m: m.serial) if found else None

    def text(self) -> str:
        """The top message as plain text ('' when none)."""
        msg = self.current()
        return msg.plain() if msg is not None else ""

    def texts(self) -> list[str]:
        """Every shown message as plain text, top first."""
        return [m.plain() for m in self.shown()]

    def links(self) -> list[str]:
        """The link labels of the top message."""
        msg = self.current()
        return [label for label, _ in msg.links] if msg is not None else []

    def activate(self, label: str, msg: Message | None = None) -> object:
        """Click the link ``label`` of ``msg`` (default: the top message); its result."""
        msg = msg or self.current()
        for i, (name, _) in enumerate(msg.links if msg is not None else []):
            if name == label:
                return self._on_link(f"{_LINK_PREFIX}{msg.serial}:{i}")
        raise KeyError(f"no link {label!r} in the message {msg.plain() if msg else None!r}")

    def _refresh(self) -> None:
        shown = self.shown()
        for row in self.rows:
            row.hide()
            row.deleteLater()
        self.rows = [MessageRow(self, msg) for msg in shown]
        for i, row in enumerate(self.rows):
            self._layout.insertWidget(i, row)
        ids = {m.serial for m in shown if m.auto_dismiss}
        for serial in list(self._timers):
            if serial not in ids:
                self._timers.pop(serial).stop()
        for msg in shown:
            if msg.auto_dismiss and msg.serial not in self._timers:
                timer = QTimer(self, singleShot=True, interval=AUTO_DISMISS_MS)
                timer.timeout.connect(lambda m=msg: self.dismiss(m))
                timer.start()
                self._timers[msg.serial] = timer
        others = self.messages()[MAX_SHOWN:]
        self.more.setVisible(bool(others))
        self.more.setText(f"+{len(others)} more (close one to see the next)")
        self.more.setToolTip("\n".join(f"{LEVEL_NAMES[m.level]}: {m.plain()}" for m in others))
        self.setVisible(bool(shown))
        self.changed.emit()

    @Slot(str)
    def _on_link(self, href: str) -> object:
        if not href.startswith(_LINK_PREFIX):
            return None
        serial, _, index = href[len(_LINK_PREFIX):].partition(":")
        for msg in self._messages:
            if str(msg.serial) == serial:
                return msg.links[int(index)][1]()
        return None


def above(bar: MessageBar, widget: QWidget) -> QWidget:
    """A widget with ``bar`` across its top (the window's central widget)."""
    page = QWidget()
    layout = QVBoxLayout(page)
    layout.setContentsMargins(0, 0, 0, 0)
    layout.setSpacing(2)
    layout.addWidget(bar)
    layout.addWidget(widget, 1)
    return page
