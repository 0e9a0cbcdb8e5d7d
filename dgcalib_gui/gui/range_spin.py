"""A number field that keeps a refused value as typed and says why it is refused.

Qt's :class:`QDoubleSpinBox` enforces its range by changing what is typed: ``-5``
becomes ``5`` (the minus refused), ``99999`` stops at ``9`` (the next digit
refused), ``0`` reverts on leaving the field. :class:`RangeSpinBox` takes any
number and checks it against its allowed range (from the project schema,
:func:`schema_number`, where the schema has one): a value outside is kept, drawn
red, the range in its tooltip, and :meth:`RangeSpinBox.problem` says what is
wrong (the settings dialog disables OK until every field is valid).

A field that may be "not set" (``nullable``) shows "not set" when empty; clearing
it unsets the value.
"""

from __future__ import annotations

import math

from PySide6.QtCore import QSize, Signal
from PySide6.QtGui import QColor, QPalette, QValidator
from PySide6.QtWidgets import QAbstractSpinBox, QDoubleSpinBox, QWidget

from ..io.schema import project_schema
from ..io.schema_nodes import ListOf, Nullable, Number, Section

#: Qt's own range of every field: wide, so that Qt never changes a typed number.
BIG = 1e12
NOT_SET = "not set"
#: The value of a "not set" field (Qt's minimum, shown as :data:`NOT_SET`).
NOT_SET_VALUE = -BIG
#: Text and background of a refused value (a palette, not a style sheet: Qt leaves a
#: style sheet's colours on the inner line edit after the sheet is removed).
REFUSED_TEXT, REFUSED_BASE = QColor("#C00000"), QColor("#FFE6E6")


def schema_number(path: str) -> Number:
    """The :class:`Number` of a project key (``"strips.max_turn_deg"``; a list of
    numbers gives its item's; ``Nullable`` unwrapped)."""
    node = project_schema()
    for part in path.split("."):
        if not isinstance(node, Section) or part not in node.keys:
            raise KeyError(f"{path}: not a key of the project schema")
        node = node.keys[part].node
        while isinstance(node, Nullable):
            node = node.node
    if isinstance(node, ListOf):
        node = node.item
    if not isinstance(node, Number):
        raise KeyError(f"{path}: not a number in the project schema")
    return node


class RangeSpinBox(QDoubleSpinBox):
    """A :class:`QDoubleSpinBox` that refuses a value visibly instead of changing it.

    Parameters
    ----------
    decimals, step, suffix
        As a spin box's.
    what
        The field's name in messages ("Outlier threshold k").
    key
        A project key whose schema gives the range (:func:`schema_number`).
    lo, hi
        The range when no key gives it (``None``: open); a key's range wins.
    lo_exclusive
        ``lo`` itself is refused.
    nullable
        The field may be empty: "not set" (:meth:`number` is then ``None``).
    start
        Where the arrows start from a "not set" field.

    Signals
    -------
    checked(bool)
        The typed text was checked: allowed (True) or refused (False); on every change.
    """

    checked = Signal(bool)

    def __init__(self, decimals: int, step: float, suffix: str = "", what: str = "",
                 key: str | None = None, lo: float | None = None, hi: float | None = None,
                 lo_exclusive: bool = False, nullable: bool = False, start: float = 0.0,
                 parent: QWidget | None = None) -> None:
        super().__init__(parent)
        if key is not None:
            node = schema_number(key)
            lo, hi, lo_exclusive = node.minimum, node.maximum, node.exclusive_minimum
        self.lo, self.hi, self.lo_exclusive = lo, hi, lo_exclusive
        self.what = what or key or "value"
        self.key = key
        self.nullable = nullable
        self.start = start
        self.setDecimals(decimals)
        self.setSingleStep(step)
        if suffix:
            self.setSuffix(suffix)
        self.setRange(-BIG, BIG)
        if nullable:
            self.setSpecialValueText(NOT_SET)
        self.setCorrectionMode(QAbstractSpinBox.CorrectionMode.CorrectToPreviousValue)
        self._tip = ""
        self.lineEdit().textChanged.connect(self._update_state)
        self.valueChanged.connect(self._update_state)  # (Qt sets some texts silently)
        self._update_state()

    # ---- the range ------------------------------------------------------------------
    def allowed_text(self) -> str:
        """The allowed values in words: ``> 0 and <= 180 °``, ``any number``, ..."""
        unit = self.suffix().strip()
        f = self.textFromValue
        lo, hi = self.lo, self.hi
        if lo is not None and hi is not None and not self.lo_exclusive:
            text = f"{f(lo)} to {f(hi)}"
        else:
            parts = ([f"{'>' if self.lo_exclusive else '>='} {f(lo)}"] if lo is not None
                     else []) + ([f"<= {f(hi)}"] if hi is not None else [])
            text = " and ".join(parts) or "any number"
        text += f" {unit}" if unit and (lo is not None or hi is not None) else ""
        return text + (f"; empty: {NOT_SET}" if self.nullable else "")

    def _typed(self, text: str | None = None) -> str:
        """``text`` (default: the field's) without the unit suffix and outer blanks."""
        text = self.lineEdit().text() if text is None else text
        for suffix in (self.suffix(), self.suffix().strip()):
            if suffix and text.endswith(suffix):
                text = text[: -len(suffix)]
                break
        return text.strip()

    def _parse(self, text: str) -> float | None:
        value, ok = self.locale().toDouble(text)
        return value if ok and math.isfinite(value) else None

    def problem(self) -> str | None:
        """None when the typed value is allowed, else why not (with the range)."""
        text = self._typed()
        if self.nullable and text in ("", NOT_SET):
            return None
        value = self._parse(text)
        if value is None:
            return f"{self.what}: {text!r} is not a number (allowed: {self.allowed_text()})"
        lo, hi = self.lo, self.hi
        if (lo is not None and (value <= lo if self.lo_exclusive else value < lo)) or (
                hi is not None and value > hi):
            return (f"{self.what}: {self.textFromValue(value)} is refused (allowed: "
                    f"{self.allowed_text()})")
        return None

    def number(self) -> float | None:
        """The value (``None``: not set)."""
        if self.nullable and self.value() <= NOT_SET_VALUE:
            return None
        return self.value()

    def set_number(self, value: float | None) -> None:
        self.setValue(NOT_SET_VALUE if value is None else float(value))

    def setToolTip(self, text: str) -> None:  # noqa: N802 - the base tooltip, kept
        self._tip = text
        self._show_tip()

    def _show_tip(self) -> None:
        problem = self.problem()  # a refusal names the allowed values itself
        allowed = "" if problem else f"allowed: {self.allowed_text()}"
        text = "\n".join(t for t in (problem or "", self._tip, allowed) if t)
        super().setToolTip(text)

    def refused_shown(self) -> bool:
        """The field is drawn as refused (red)."""
        return self.palette().color(QPalette.ColorRole.Text) == REFUSED_TEXT

    def _update_state(self, *_) -> None:
        valid = self.problem() is None
        if self.refused_shown() == valid:  # drawn otherwise than it is
            palette = QPalette()  # valid: the parent's colours again
            if not valid:
                palette = QPalette(self.palette())
                for role, color in ((QPalette.ColorRole.Text, REFUSED_TEXT),
                                    (QPalette.ColorRole.Base, REFUSED_BASE)):
                    palette.setColor(role, color)
            self.setPalette(palette)
        self._show_tip()
        self.checked.emit(valid)

    # ---- Qt's number handling, without the range -------------------------------------
    def validate(self, text: str, pos: int):  # noqa: D102
        typed = self._typed(text)
        if self.nullable and typed in ("", NOT_SET):
            return QValidator.State.Acceptable, text, pos
        if typed in ("", "-", "+") or typed.endswith((".", ",")) and typed[:-1] in ("", "-",
                                                                                "+"):
            return QValidator.State.Intermediate, text, pos
        value = self._parse(typed)
        if value is None:
            return QValidator.State.Invalid, text, pos
        point = self.locale().decimalPoint()
        if point in typed and len(typed.split(point, 1)[1]) > self.decimals():
            return QValidator.State.Invalid, text, pos  # more decimals than kept
        if abs(value) >= BIG:
            return QValidator.State.Invalid, text, pos
        return QValidator.State.Acceptable, text, pos

    def valueFromText(self, text: str) -> float:  # noqa: N802
        typed = self._typed(text)
        if self.nullable and typed in ("", NOT_SET):
            return NOT_SET_VALUE
        value = self._parse(typed)
        return self.value() if value is None else value

    def stepBy(self, steps: int) -> None:  # noqa: N802
        if self.nullable and self.value() <= NOT_SET_VALUE:
            self.setValue(self.start)
            return
        super().stepBy(steps)

    def _width_of(self, *values: float) -> int:
        fm = self.fontMetrics()
        texts = [self.textFromValue(v) + self.suffix() for v in values]
        if self.nullable:
            texts.append(NOT_SET)
        return max(fm.horizontalAdvance(t) for t in texts)

    def sizeHint(self) -> QSize:  # noqa: N802 - sized for the allowed range, not Qt's
        hint = super().sizeHint()
        frame = hint.width() - self._width_of(-BIG, BIG)
        lo = self.lo if self.lo is not None else -9999.0
        hi = self.hi if self.hi is not None else 99999.0
        return QSize(frame + self._width_of(lo, hi), hint.height())

    def minimumSizeHint(self) -> QSize:  # noqa: N802
        return self.sizeHint()
