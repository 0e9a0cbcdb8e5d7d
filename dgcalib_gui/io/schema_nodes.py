"""The value types of dgcalib's two JSON schemas: the project file's (:mod:`.schema`)
and the calibration file's (:mod:`.calibration_schema`).

Small declarative nodes (:class:`Number`, :class:`ListOf`, :class:`Section`, ...):
``check(value, path, style)`` raises ``style.fail(message)``, a one-line message that
starts with the key path (``boresight.sigma_deg: expected 3 numbers or nulls, got
[0.1]``); ``describe()`` is the node's type in the key reference of
``docs/project-file.md``, :meth:`Node.expected` what a message says was expected.

The two files' messages were worded apart, and users read them as they are: a
:class:`Style` holds every difference, one field a difference (its defaults are the
project file's). Plain Python: no numpy or pyproj, difflib imported for a typo's nearest key.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

#: Longest path a path text accepts (Linux PATH_MAX) and longest path component.
MAX_PATH_CHARS = 4096
MAX_NAME_CHARS = 255

Fail = Callable[[str], Exception]


class Invalid(ValueError):
    """A value that does not fit the schema; the message starts with the key path."""


# ------------------------------------------------------------------ messages


def shown(value: Any, limit: int = 60, json_values: bool = False) -> str:
    """A value as text for messages, shortened: text Python-quoted (``'utm'``), an
    integer beyond 10**30 by its number of digits. ``json_values``: text as JSON
    (``"utm"``), the digits counted from the bits (one too many just below a power of
    ten), a value JSON does not know by its ``repr`` inside the JSON text."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 10**30:
        digits = (int(value.bit_length() * math.log10(2)) + 1 if json_values
                  else len(str(abs(value))))
        return f"an integer of {digits} digits"
    if isinstance(value, str) and not json_values:
        text = repr(value)
        return text if len(text) <= limit else text[: limit - 4] + "...'"
    try:
        text = json.dumps(value, ensure_ascii=False, default=repr if json_values else None)
    except (TypeError, ValueError):
        text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def kind_of(value: Any, tuples: bool = False) -> str:
    """The JSON kind of a value for messages (``a number``); ``tuples``: a tuple is a list."""
    kinds = ((type(None), "null"), (bool, "true or false"), ((int, float), "a number"),
             (str, "text"), ((list, tuple) if tuples else list, "a list"), (dict, "an object"))
    return next((name for types, name in kinds if isinstance(value, types)),
                type(value).__name__)


def nearest(key: str, known: Iterable[str]) -> str | None:
    """The known key a typo most likely meant, or None."""
    import difflib  # only when a key is unknown (2 ms of import otherwise)

    known = list(known)
    folded = {k.casefold(): k for k in known}
    if key.casefold() in folded:
        return folded[key.casefold()]
    close = difflib.get_close_matches(key, known, n=1, cutoff=0.6)
    if close:
        return close[0]
    prefix = [k for k in known if k.startswith(key) or key.startswith(k)]
    return prefix[0] if len(prefix) == 1 else None


@dataclass(frozen=True)
class Style:
    """How a schema words its messages and what it takes beyond JSON values.

    The defaults are the project file's; each field after ``fail`` is one way the
    calibration file's differ (:data:`.calibration_schema.STYLE` sets them all).
    """

    fail: Fail = Invalid  #: makes the exception a check raises from its message
    #: values shown as JSON (:func:`shown`), choices listed quoted (``one of "grid", "ltp"``)
    json_values: bool = False
    null_kind: bool = False  #: a null shown by its kind and value: ``got null null``
    or_null: bool = False  #: a nullable value's message says so: ``a number (s) or null``
    tuples: bool = False  #: a tuple is a list (contents built in memory)
    #: an integer beyond float range is refused too, an infinity or NaN named as such
    #: (else every non-finite number is "beyond the range of a number")
    float_range: bool = False
    #: ranges written ``> 0``, ``>= -360 and <= 360``; else ``positive``, ``> 0 <= 180``
    and_ranges: bool = False
    #: lists said by their items' plural (``a list of texts``, ``3 numbers or nulls``), a
    #: wrong length by the value alone (``got [0.1]``, not ``got 1 value(s) [0.1]``)
    plural_lists: bool = False
    #: a choice that is not text is a wrong type; no nearest choice guessed
    typed_choices: bool = False
    #: a section's required keys checked first, then its values in the file's order
    #: (else key by key in the schema's order)
    file_order: bool = False
    #: a missing key lists its section's required keys (``boresight needs ex_deg, ...``),
    #: this name for the top level; empty: the missing key's meaning
    needs: str = ""
    known_keys: str = "known keys here"  #: before the known keys when none is near
    #: the key paths elsewhere in the schema ending in a key, for ``k: unknown key
    #: here; did you mean outliers.k?``
    elsewhere: Callable[[str], list[str]] | None = None

    def show(self, value: Any, limit: int = 60) -> str:
        return shown(value, limit, self.json_values)

    def got(self, value: Any) -> str:
        """``a number 12``, ``text 'x'``: what a message says the value was."""
        if value is None and not self.null_kind:
            return "null"
        return f"{kind_of(value, self.tuples)} {self.show(value)}"

    def is_list(self, value: Any) -> bool:
        return isinstance(value, (list, tuple) if self.tuples else list)

    def expected_error(self, path: str, what: str, value: Any) -> Exception:
        """``path: expected what, got a number 12`` (an id given as a number: in quotes)."""
        hint = ""
        if what.startswith(("an image id", "a strip id")) and kind_of(value) == "a number":
            hint = f" (write it in quotes, \"{value}\": ids are compared as written)"
        return self.fail(f"{path}: expected {what}, got {self.got(value)}{hint}")


# --------------------------------------------------------------------- nodes


class Node:
    """A value's type: :meth:`check` raises ``style.fail(message)`` naming the key path,
    saying ``what`` was expected (default :meth:`expected`; a :class:`Nullable` passes its)."""

    null_suffix = " or null"  #: how "or null" follows the expected text of a nullable value
    plurals = ""  #: the items of a list of these, if not :meth:`expected` (``numbers``)

    def check(self, value: Any, path: str, style: Style, what: str | None = None) -> None:
        raise NotImplementedError

    def describe(self) -> str:
        """The type in the key reference of ``docs/project-file.md`` (default: ``what``)."""
        return self.what  # the nodes that have one; the others define their own

    def expected(self, style: Style) -> str:
        """What a message says was expected (``a number >= 0 (deg)``)."""
        return self.describe()

    def plural(self, style: Style) -> str:
        return self.plurals or self.expected(style)


def _float(value: int | float, path: str, style: Style) -> float:
    """A JSON number as a finite float, else ``style.fail``."""
    try:
        x = float(value)
    except OverflowError:
        raise style.fail(f"{path}: {style.show(value)} is beyond the range of a number") from None
    if math.isfinite(x):
        return x
    if not style.float_range:
        raise style.fail(f"{path}: {style.show(value)} is beyond the range of a number")
    if math.isinf(x):  # a literal such as 1e400 reads as an infinity
        raise style.fail(f"{path}: a number beyond the range of a float (infinite)")
    raise style.fail(f"{path}: NaN is not a number (write null for an unknown value)")


@dataclass
class Number(Node):
    minimum: float | None = None
    maximum: float | None = None
    exclusive_minimum: bool = False
    unit: str = ""
    plurals = "numbers"

    def _words(self, and_ranges: bool) -> str:
        lo, hi = self.minimum, self.maximum
        parts = ["number"]
        if lo is not None:
            if lo == 0 and self.exclusive_minimum and hi is None and not and_ranges:
                parts = ["positive number"]
            else:
                parts.append(f"{'>' if self.exclusive_minimum else '>='} {lo:g}")
        if hi is not None:
            parts.append(("and " if and_ranges and lo is not None else "") + f"<= {hi:g}")
        text = " ".join(parts)
        return f"{text} ({self.unit})" if self.unit else text

    def describe(self) -> str:
        return self._words(False)

    def expected(self, style: Style) -> str:
        return "a " + self._words(style.and_ranges)

    def check(self, value: Any, path: str, style: Style, what: str | None = None) -> None:
        what = what or self.expected(style)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise style.expected_error(path, what, value)
        x = _float(value, path, style)
        lo, hi = self.minimum, self.maximum
        if (lo is not None and (x <= lo if self.exclusive_minimum else x < lo)) or (
                hi is not None and x > hi):
            raise style.fail(f"{path}: expected {what}, got {style.show(value)}")


@dataclass
class Integer(Node):
    minimum: int | None = None

    def describe(self) -> str:
        return "integer" + (f" >= {self.minimum}" if self.minimum is not None else "")

    def expected(self, style: Style) -> str:
        return "an " + self.describe()

    def check(self, value: Any, path: str, style: Style, what: str | None = None) -> None:
        what = what or self.expected(style)
        if isinstance(value, bool) or not isinstance(value, int):
            raise style.expected_error(path, what, value)
        if style.float_range:
            _float(value, path, style)
        if self.minimum is not None and value < self.minimum:
            raise style.fail(f"{path}: expected {what}, got {style.show(value)}")


@dataclass
class Boolean(Node):
    plurals = "values true or false"

    def describe(self) -> str:
        return "true or false"

    def check(self, value: Any, path: str, style: Style, what: str | None = None) -> None:
        if not isinstance(value, bool):
            raise style.expected_error(path, what or self.describe(), value)


@dataclass
class Text(Node):
    """Text; ``nonempty``: not blank; ``nul``: NUL characters allowed; ``is_path``: a
    file path of bounded length."""

    what: str = "text"
    nonempty: bool = True
    is_path: bool = False
    nul: bool = False
    plurals = "texts"

    def check(self, value: Any, path: str, style: Style, what: str | None = None) -> None:
        what = what or self.what
        if not isinstance(value, str):
            raise style.expected_error(path, what, value)
        if self.nonempty and not value.strip():
            raise style.fail(f"{path}: expected {what}, got an empty text")
        if not self.nul and "\0" in value:
            raise style.fail(f"{path}: contains a NUL character")
        if self.is_path:
            if len(value) > MAX_PATH_CHARS:
                raise style.fail(f"{path}: a path of {len(value)} characters is too long "
                                 f"(at most {MAX_PATH_CHARS})")
            long = [p for p in value.replace("\\", "/").split("/") if len(p) > MAX_NAME_CHARS]
            if long:
                raise style.fail(f"{path}: a file or folder name of {len(long[0])} characters "
                                 f"is too long (at most {MAX_NAME_CHARS}): "
                                 f"{style.show(long[0], 40)}")


@dataclass
class Choice(Node):
    values: tuple[str, ...]

    def describe(self) -> str:
        return " \\| ".join(f"`{v}`" for v in self.values)

    def expected(self, style: Style) -> str:
        return "one of " + ", ".join(f'"{v}"' if style.json_values else v for v in self.values)

    def check(self, value: Any, path: str, style: Style, what: str | None = None) -> None:
        if isinstance(value, str) and value in self.values:
            return
        what = what or self.expected(style)
        if style.typed_choices and not isinstance(value, str):
            raise style.expected_error(path, what, value)
        guess = (nearest(value, self.values) if isinstance(value, str)
                 and not style.typed_choices else None)
        raise style.fail(f"{path}: {style.show(value)} is not {what}"
                         + (f"; did you mean {guess}?" if guess else ""))


@dataclass
class Nullable(Node):
    node: Node

    def describe(self) -> str:
        return f"{self.node.describe()} or null"

    def expected(self, style: Style) -> str:
        return self.node.expected(style) + (self.node.null_suffix if style.or_null else "")

    def plural(self, style: Style) -> str:
        return f"{self.node.plural(style)} or nulls"

    def check(self, value: Any, path: str, style: Style, what: str | None = None) -> None:
        if value is not None:
            self.node.check(value, path, style, what or self.expected(style))


@dataclass
class AnyOf(Node):
    nodes: tuple[Node, ...]
    what: str

    def check(self, value: Any, path: str, style: Style, what: str | None = None) -> None:
        for node in self.nodes:
            try:
                node.check(value, path, style)
                return
            except Exception:  # noqa: PERF203 - try the next alternative
                continue
        raise style.expected_error(path, what or self.what, value)


@dataclass
class ListOf(Node):
    item: Node
    lengths: tuple[int, ...] | None = None  # allowed lengths, None: any
    what: str = ""

    @property
    def null_suffix(self) -> str:  # "3 numbers or nulls, or null"
        return " or null" if self.lengths is None else ", or null"

    def describe(self) -> str:
        if self.what:
            return self.what
        n = "" if self.lengths is None else " or ".join(map(str, self.lengths)) + " "
        return f"list of {n}{self.item.describe()}"

    def expected(self, style: Style) -> str:
        if not style.plural_lists:
            return f"a {self.describe()}"
        if self.what:
            return self.what
        if self.lengths is None:
            return f"a list of {self.item.plural(style)}"
        return f"{' or '.join(map(str, self.lengths))} {self.item.plural(style)}"

    def check(self, value: Any, path: str, style: Style, what: str | None = None) -> None:
        what = what or self.expected(style)
        fixed = self.lengths is not None
        if not style.is_list(value):
            if fixed and style.plural_lists:
                raise style.fail(f"{path}: expected {what}, got {style.show(value)}")
            raise style.expected_error(path, what, value)
        if fixed and len(value) not in self.lengths:
            n = "" if style.plural_lists else f"{len(value)} value(s) "
            raise style.fail(f"{path}: expected {what}, got {n}{style.show(value)}")
        for i, v in enumerate(value):
            self.item.check(v, f"{path}[{i}]", style)


@dataclass
class MapOf(Node):
    """An object whose keys are from a set (``columns``: role to column)."""

    keys: Callable[[], tuple[str, ...]]
    value: Node
    what: str

    def expected(self, style: Style) -> str:
        return f"an object ({self.what})"

    def check(self, value: Any, path: str, style: Style, what: str | None = None) -> None:
        if not isinstance(value, dict):
            raise style.expected_error(path, what or self.expected(style), value)
        known = self.keys()
        for key, v in value.items():
            if key not in known:
                guess = nearest(key, known)
                hint = f"did you mean {guess}?" if guess else f"known: {', '.join(known)}"
                raise style.fail(f"{path}.{key}: unknown role; {hint}")
            self.value.check(v, f"{path}.{key}", style)


_MISSING = object()


@dataclass
class Key:
    """One key of an object: its type, default (or required) and meaning."""

    node: Node
    doc: str = ""
    default: Any = _MISSING
    required: bool = False

    @property
    def has_default(self) -> bool:
        return self.default is not _MISSING


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


@dataclass
class Section(Node):
    """A JSON object with known keys; ``extra(value, path, style)`` checks across keys."""

    keys: dict[str, Key]
    what: str = ""
    extra: Callable[[dict, str, Style], None] | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        self.names = frozenset(self.keys)
        self.required = tuple(k for k, spec in self.keys.items() if spec.required)

    def describe(self) -> str:
        return self.what or self.expected(Style())

    def expected(self, style: Style) -> str:
        return "an object {" + ", ".join(self.keys) + "}"

    def plural(self, style: Style) -> str:
        return "objects {" + ", ".join(self.keys) + "}"

    def check(self, value: Any, path: str, style: Style, what: str | None = None) -> None:
        if not isinstance(value, dict):
            where = f"{path}: " if path else ""
            raise style.fail(f"{where}expected {what or self.expected(style)}, got "
                             f"{style.got(value)}")
        for key in value:
            if key not in self.names:
                raise style.fail(self._unknown(str(key), path, style))
        if style.file_order:
            for key in self.required:
                if key not in value:
                    raise style.fail(self._missing(key, path, style))
            for key, v in value.items():
                self.keys[key].node.check(v, _join(path, key), style)
        else:
            for key, spec in self.keys.items():
                if key in value:
                    spec.node.check(value[key], _join(path, key), style)
                elif spec.required:
                    raise style.fail(self._missing(key, path, style))
        if self.extra is not None:
            self.extra(value, path, style)

    def _unknown(self, key: str, path: str, style: Style) -> str:
        sub = _join(path, key)
        guess = nearest(key, self.keys)
        if guess is not None:
            return f"{sub}: unknown key; did you mean {guess}?"
        elsewhere = style.elsewhere(key) if style.elsewhere is not None else []
        if elsewhere:
            return f"{sub}: unknown key here; did you mean {elsewhere[0]}?"
        return f"{sub}: unknown key; {style.known_keys}: {', '.join(self.keys)}"

    def _missing(self, key: str, path: str, style: Style) -> str:
        if not style.needs:
            return f"{_join(path, key)}: missing ({self.keys[key].doc})"
        return (f"{_join(path, key)}: missing ({path or style.needs} needs "
                f"{', '.join(self.required)})")


_ELLIPSOID = (("latitude_deg", -90.0, 90.0), ("longitude_deg", -180.0, 360.0),
              ("height_m", -11000.0, 100000.0))


@dataclass
class LtpOrigin(Node):
    """``[latitude_deg, longitude_deg(, height_m)]``: numbers on the ellipsoid (the
    limits of a point of the Earth, their own message), or each of type ``numbers[i]``."""

    numbers: tuple[Node, Node, Node] | None = None

    def describe(self) -> str:
        return "[latitude_deg, longitude_deg, height_m] (height optional, 0)"

    def expected(self, style: Style) -> str:
        return "[latitude_deg, longitude_deg, height_m]"

    def check(self, value: Any, path: str, style: Style, what: str | None = None) -> None:
        if not style.is_list(value) or len(value) not in (2, 3):
            raise style.expected_error(path, what or self.expected(style), value)
        for i, v in enumerate(value):
            if self.numbers is not None:
                self.numbers[i].check(v, f"{path}[{i}]", style)
                continue
            Number().check(v, f"{path}[{i}]", style)
            name, lo, hi = _ELLIPSOID[i]
            if not lo <= v <= hi:
                raise style.fail(f"{path}[{i}]: {name} {style.show(v)} is not on the ellipsoid "
                                 f"(expected {lo:g} .. {hi:g})")


@dataclass
class Matrix3(Node):
    """Three rows of three numbers."""

    what: str = "a 3x3 matrix (three rows of three numbers)"
    doc: str = "3x3 rotation matrix (rows)"

    def describe(self) -> str:
        return self.doc

    def expected(self, style: Style) -> str:
        return self.what

    def check(self, value: Any, path: str, style: Style, what: str | None = None) -> None:
        if not (style.is_list(value) and len(value) == 3
                and all(style.is_list(r) and len(r) == 3 for r in value)):
            raise style.expected_error(path, what or self.what, value)
        for i, row in enumerate(value):
            for j, v in enumerate(row):
                Number().check(v, f"{path}[{i}][{j}]", style)
