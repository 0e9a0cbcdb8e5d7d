"""The value types of dgcalib's two JSON schemas: the project file's (:mod:`.schema`)
and the calibration file's (:mod:`.calibration_schema`).

Small declarative nodes (:class:`Number`, :class:`ListOf`, :class:`Section`, ...):
``check(value, path, ctx)`` raises ``ctx.fail(message)``, a one-line message that
starts with the key path (``boresight.sigma_deg: expected a list of 3 numbers >= 0
(deg) or nulls, got 1 value(s) [0.1]``); ``describe()`` is the node's type in the
key reference of ``docs/project-file.md``, :meth:`Node.expected` what a message says
was expected. Both files' messages are worded alike: a :class:`Context` carries what
differs between the two files' checks, which is no wording (see its docstring).
Plain Python: no numpy or pyproj, difflib imported for a typo's nearest key.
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


def digit_count(n: int) -> int:
    """The number of decimal digits of ``abs(n)``, exactly, without ``str(n)`` (which
    refuses integers of more than 4300 digits)."""
    n = abs(n)
    d = int(n.bit_length() * math.log10(2)) + 1  # the float product may be one off
    if d > 1 and n < 10 ** (d - 1):
        d -= 1
    elif n >= 10**d:
        d += 1
    return d


def shown(value: Any, limit: int = 60) -> str:
    """A value as text for messages, shortened: text Python-quoted (``'utm'``), other
    values as JSON (``[0.1, null]``), an integer beyond 10**30 by its number of digits."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 10**30:
        return f"an integer of {digit_count(value)} digits"
    if isinstance(value, str):
        text = repr(value)
        return text if len(text) <= limit else text[: limit - 4] + "...'"
    try:
        text = json.dumps(value, ensure_ascii=False)
    except (TypeError, ValueError):
        text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def kind_of(value: Any) -> str:
    """The JSON kind of a value for messages (``a number``); else its type's name."""
    kinds = ((type(None), "null"), (bool, "true or false"), ((int, float), "a number"),
             (str, "text"), (list, "a list"), (dict, "an object"))
    return next((name for types, name in kinds if isinstance(value, types)),
                type(value).__name__)


def got(value: Any) -> str:
    """``a number 12``, ``text 'x'``, ``null``, ``an integer of 401 digits``: what a
    message says the value was."""
    text = shown(value)
    return text if value is None or text.startswith("an integer of ") else \
        f"{kind_of(value)} {text}"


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
class Context:
    """What a check needs besides the value and its key path.

    No wording: both files' messages are worded alike. What does differ:

    - ``fail``: the exception a message becomes. The project validation raises its
      :class:`~dgcalib_gui.errors.InputError` at once (``Project._fail``, which names
      the project file); the calibration check raises :class:`Invalid`, which
      :func:`.calibration_schema.validate_calibration` turns into an ``InputError``
      naming the file (or ``"calibration"`` for a content built in memory).
    - ``root``: the whole schema, for an unknown key that is known elsewhere in it
      (``k: unknown key here; did you mean outliers.k?``); None: no such hint.
    """

    fail: Fail = Invalid
    root: Section | None = None

    def expected(self, path: str, what: str, value: Any) -> Exception:
        """``path: expected what, got a number 12`` (an id given as a number: in quotes)."""
        hint = ""
        if what.startswith(("an image id", "a strip id")) and kind_of(value) == "a number":
            hint = f" (write it in quotes, \"{value}\": ids are compared as written)"
        return self.fail(f"{path}: expected {what}, got {got(value)}{hint}")

    def elsewhere(self, key: str) -> list[str]:
        """The key paths of the schema (its sections, not list items) ending in ``key``."""
        if self.root is None:
            return []
        return sorted(p for p in key_paths(self.root) if p.rsplit(".", 1)[-1] == key)


# --------------------------------------------------------------------- nodes


class Node:
    """A value's type: :meth:`check` raises ``ctx.fail(message)`` naming the key path,
    saying ``what`` was expected (default :meth:`expected`; a :class:`Nullable` passes its)."""

    def check(self, value: Any, path: str, ctx: Context, what: str | None = None) -> None:
        raise NotImplementedError

    def describe(self) -> str:
        """The type in the key reference of ``docs/project-file.md`` (default: ``what``)."""
        return self.what  # the nodes that have one; the others define their own

    def expected(self) -> str:
        """What a message says was expected (``a number >= 0 (deg)``)."""
        return self.describe()

    def plural(self) -> str:
        """The items of a list of these (``numbers >= 0 (deg)``)."""
        return self.expected()


def _float(value: int | float, path: str, ctx: Context) -> float:
    """A JSON number as a finite float, else ``ctx.fail``."""
    try:
        x = float(value)
    except OverflowError:  # an integer beyond float range
        raise ctx.fail(f"{path}: {shown(value)} is beyond the range of a number") from None
    if math.isfinite(x):
        return x
    if math.isnan(x):  # only in contents built in memory: strict JSON has no NaN
        raise ctx.fail(f"{path}: NaN is not a number (write null for an unknown value)")
    # a literal such as 1e400 reads as an infinity
    raise ctx.fail(f"{path}: {shown(x)} is beyond the range of a number")


@dataclass
class Number(Node):
    minimum: float | None = None
    maximum: float | None = None
    exclusive_minimum: bool = False
    unit: str = ""

    def _words(self, noun: str) -> str:
        lo, hi = self.minimum, self.maximum
        parts = [noun]
        if lo is not None:
            if lo == 0 and self.exclusive_minimum and hi is None:
                parts = [f"positive {noun}"]
            else:
                parts.append(f"{'>' if self.exclusive_minimum else '>='} {lo:g}")
        if hi is not None:
            parts.append(f"<= {hi:g}")
        text = " ".join(parts)
        return f"{text} ({self.unit})" if self.unit else text

    def describe(self) -> str:
        return self._words("number")

    def expected(self) -> str:
        return "a " + self._words("number")

    def plural(self) -> str:
        return self._words("numbers")

    def check(self, value: Any, path: str, ctx: Context, what: str | None = None) -> None:
        what = what or self.expected()
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ctx.expected(path, what, value)
        x = _float(value, path, ctx)
        lo, hi = self.minimum, self.maximum
        if (lo is not None and (x <= lo if self.exclusive_minimum else x < lo)) or (
                hi is not None and x > hi):
            raise ctx.fail(f"{path}: expected {what}, got {shown(value)}")


@dataclass
class Integer(Node):
    minimum: int | None = None

    def describe(self) -> str:
        return "integer" + (f" >= {self.minimum}" if self.minimum is not None else "")

    def expected(self) -> str:
        return "an " + self.describe()

    def plural(self) -> str:
        return "integers" + (f" >= {self.minimum}" if self.minimum is not None else "")

    def check(self, value: Any, path: str, ctx: Context, what: str | None = None) -> None:
        what = what or self.expected()
        if isinstance(value, bool) or not isinstance(value, int):
            raise ctx.expected(path, what, value)
        _float(value, path, ctx)  # an integer of 400 digits is no count or index
        if self.minimum is not None and value < self.minimum:
            raise ctx.fail(f"{path}: expected {what}, got {shown(value)}")


@dataclass
class Boolean(Node):
    def describe(self) -> str:
        return "true or false"

    def plural(self) -> str:
        return "values true or false"

    def check(self, value: Any, path: str, ctx: Context, what: str | None = None) -> None:
        if not isinstance(value, bool):
            raise ctx.expected(path, what or self.describe(), value)


@dataclass
class Text(Node):
    """Text without NUL characters; ``nonempty``: not blank; ``is_path``: a file path
    of bounded length."""

    what: str = "text"
    nonempty: bool = True
    is_path: bool = False

    def plural(self) -> str:
        return "texts"

    def check(self, value: Any, path: str, ctx: Context, what: str | None = None) -> None:
        what = what or self.what
        if not isinstance(value, str):
            raise ctx.expected(path, what, value)
        if self.nonempty and not value.strip():
            raise ctx.fail(f"{path}: expected {what}, got an empty text")
        if "\0" in value:
            raise ctx.fail(f"{path}: contains a NUL character")
        if self.is_path:
            if len(value) > MAX_PATH_CHARS:
                raise ctx.fail(f"{path}: a path of {len(value)} characters is too long "
                               f"(at most {MAX_PATH_CHARS})")
            long = [p for p in value.replace("\\", "/").split("/") if len(p) > MAX_NAME_CHARS]
            if long:
                raise ctx.fail(f"{path}: a file or folder name of {len(long[0])} characters "
                               f"is too long (at most {MAX_NAME_CHARS}): {shown(long[0], 40)}")


@dataclass
class Choice(Node):
    values: tuple[str, ...]

    def describe(self) -> str:
        return " \\| ".join(f"`{v}`" for v in self.values)

    def expected(self) -> str:
        return "one of " + ", ".join(self.values)

    def check(self, value: Any, path: str, ctx: Context, what: str | None = None) -> None:
        if isinstance(value, str) and value in self.values:
            return
        guess = nearest(value, self.values) if isinstance(value, str) else None
        raise ctx.fail(f"{path}: {shown(value)} is not {what or self.expected()}"
                       + (f"; did you mean {guess}?" if guess else ""))


@dataclass
class Nullable(Node):
    node: Node

    def describe(self) -> str:
        return f"{self.node.describe()} or null"

    def expected(self) -> str:
        return self.node.expected()

    def plural(self) -> str:
        return f"{self.node.plural()} or nulls"

    def check(self, value: Any, path: str, ctx: Context, what: str | None = None) -> None:
        if value is not None:
            self.node.check(value, path, ctx, what)


@dataclass
class AnyOf(Node):
    nodes: tuple[Node, ...]
    what: str

    def check(self, value: Any, path: str, ctx: Context, what: str | None = None) -> None:
        for node in self.nodes:
            try:
                node.check(value, path, ctx)
                return
            except Exception:  # noqa: PERF203 - try the next alternative
                continue
        raise ctx.expected(path, what or self.what, value)


@dataclass
class ListOf(Node):
    """A list of ``item`` values; ``lengths``: the allowed lengths (None: any)."""

    item: Node
    lengths: tuple[int, ...] | None = None
    what: str = ""

    def describe(self) -> str:
        if self.what:
            return self.what
        n = "" if self.lengths is None else " or ".join(map(str, self.lengths)) + " "
        return f"list of {n}{self.item.plural()}"

    def expected(self) -> str:
        return f"a {self.describe()}"

    def check(self, value: Any, path: str, ctx: Context, what: str | None = None) -> None:
        what = what or self.expected()
        if not isinstance(value, list):
            raise ctx.expected(path, what, value)
        if self.lengths is not None and len(value) not in self.lengths:
            raise ctx.fail(f"{path}: expected {what}, got {len(value)} value(s) "
                           f"{shown(value)}")
        for i, v in enumerate(value):
            self.item.check(v, f"{path}[{i}]", ctx)


@dataclass
class MapOf(Node):
    """An object whose keys are from a set (``columns``: role to column)."""

    keys: Callable[[], tuple[str, ...]]
    value: Node
    what: str

    def expected(self) -> str:
        return f"an object ({self.what})"

    def check(self, value: Any, path: str, ctx: Context, what: str | None = None) -> None:
        if not isinstance(value, dict):
            raise ctx.expected(path, what or self.expected(), value)
        known = self.keys()
        for key, v in value.items():
            if key not in known:
                raise ctx.fail(unknown_role(f"{path}.{key}", str(key), known))
            self.value.check(v, f"{path}.{key}", ctx)


def unknown_role(path: str, key: str, known: tuple[str, ...], whose: str = "") -> str:
    """``at.columns.omgea: unknown role; did you mean omega?`` (else the known roles);
    ``whose``: what the roles are of (``for format 'trajectory-text'``)."""
    guess = nearest(key, known)
    hint = f"did you mean {guess}?" if guess else f"known: {', '.join(known)}"
    return f"{path}: unknown role{' ' + whose if whose else ''}; {hint}"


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
    """A JSON object with known keys, checked in the schema's order;
    ``extra(value, path, ctx)`` checks across keys. ``what`` names the object in the
    docs and, for the top level, in a missing key's message."""

    keys: dict[str, Key]
    what: str = ""
    extra: Callable[[dict, str, Context], None] | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        self.names = frozenset(self.keys)
        self.required = tuple(k for k, spec in self.keys.items() if spec.required)

    def describe(self) -> str:
        return self.what or self.expected()

    def expected(self) -> str:
        return "an object {" + ", ".join(self.keys) + "}"

    def plural(self) -> str:
        return "objects {" + ", ".join(self.keys) + "}"

    def check(self, value: Any, path: str, ctx: Context, what: str | None = None) -> None:
        if not isinstance(value, dict):
            where = f"{path}: " if path else ""
            raise ctx.fail(f"{where}expected {what or self.expected()}, got {got(value)}")
        for key in value:
            if key not in self.names:
                raise ctx.fail(self._unknown(str(key), path, ctx))
        for key, spec in self.keys.items():
            if key in value:
                spec.node.check(value[key], _join(path, key), ctx)
            elif spec.required:
                raise ctx.fail(self._missing(key, path))
        if self.extra is not None:
            self.extra(value, path, ctx)

    def _unknown(self, key: str, path: str, ctx: Context) -> str:
        sub = _join(path, key)
        guess = nearest(key, self.keys)
        if guess is not None:
            return f"{sub}: unknown key; did you mean {guess}?"
        elsewhere = ctx.elsewhere(key)
        if elsewhere:
            return f"{sub}: unknown key here; did you mean {elsewhere[0]}?"
        return f"{sub}: unknown key; known keys here: {', '.join(self.keys)}"

    def _missing(self, key: str, path: str) -> str:
        """``key: missing (its meaning)``; a key without one documented: what its
        section needs (``boresight needs ex_deg, ey_deg, ez_deg``)."""
        doc = self.keys[key].doc
        if doc:
            return f"{_join(path, key)}: missing ({doc})"
        return (f"{_join(path, key)}: missing ({path or self.what} needs "
                f"{', '.join(self.required)})")


def key_paths(section: Section, prefix: str = "") -> list[str]:
    """Every key path of a section and of its sections (nullable ones too; not the
    sections of list items), in schema order."""
    out = []
    for key, spec in section.keys.items():
        path = f"{prefix}{key}"
        out.append(path)
        node = spec.node.node if isinstance(spec.node, Nullable) else spec.node
        if isinstance(node, Section):
            out += key_paths(node, path + ".")
    return out


_ELLIPSOID = (("latitude_deg", -90.0, 90.0), ("longitude_deg", -180.0, 360.0),
              ("height_m", -11000.0, 100000.0))
#: ``(name, minimum, maximum)`` of each value of an :class:`LtpOrigin` (the GUI's range).
ELLIPSOID_LIMITS = _ELLIPSOID


@dataclass
class LtpOrigin(Node):
    """``[latitude_deg, longitude_deg(, height_m)]``: numbers on the ellipsoid (the
    limits of a point of the Earth, with their own message)."""

    def describe(self) -> str:
        return "[latitude_deg, longitude_deg, height_m] (height optional, 0)"

    def expected(self) -> str:
        return "[latitude_deg, longitude_deg, height_m]"

    def check(self, value: Any, path: str, ctx: Context, what: str | None = None) -> None:
        if not isinstance(value, list) or len(value) not in (2, 3):
            raise ctx.expected(path, what or self.expected(), value)
        for i, v in enumerate(value):
            Number().check(v, f"{path}[{i}]", ctx)
            name, lo, hi = _ELLIPSOID[i]
            if not lo <= v <= hi:
                raise ctx.fail(f"{path}[{i}]: {name} {shown(v)} is not on the ellipsoid "
                               f"(expected {lo:g} .. {hi:g})")


@dataclass
class Matrix3(Node):
    """Three rows of three numbers."""

    what: str = "a 3x3 matrix (three rows of three numbers)"
    doc: str = "3x3 rotation matrix (rows)"

    def describe(self) -> str:
        return self.doc

    def expected(self) -> str:
        return self.what

    def check(self, value: Any, path: str, ctx: Context, what: str | None = None) -> None:
        if not (isinstance(value, list) and len(value) == 3
                and all(isinstance(r, list) and len(r) == 3 for r in value)):
            raise ctx.expected(path, what or self.what, value)
        for i, row in enumerate(value):
            for j, v in enumerate(row):
                Number().check(v, f"{path}[{i}][{j}]", ctx)
