"""The value types of the calibration-file schema (:mod:`.calibration_schema`).

Small declarative nodes (:class:`Number`, :class:`Vector`, :class:`Section`, ...):
``check(value, path)`` raises :class:`Invalid` whose message starts with the key
path (``boresight.sigma_deg: expected 3 numbers or nulls, got [0.1]``);
``describe()`` is what the message says was expected. No numpy, pyproj or difflib
at import (a rotation check, a CRS and a typo's nearest key import what they need).
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Callable
from typing import Any


class Invalid(ValueError):
    """A value that does not fit the schema; the message starts with the key path."""


# ------------------------------------------------------------------ messages


def shown(value: Any, limit: int = 60) -> str:
    """A value as JSON text for messages, shortened."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 10**30:
        return f"an integer of {int(value.bit_length() * math.log10(2)) + 1} digits"
    try:
        text = json.dumps(value, ensure_ascii=False, default=repr)
    except (TypeError, ValueError):
        text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def kind_of(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true or false"
    if isinstance(value, (int, float)):
        return "a number"
    if isinstance(value, str):
        return "text"
    if isinstance(value, (list, tuple)):
        return "a list"
    if isinstance(value, dict):
        return "an object"
    return type(value).__name__


def expected_error(path: str, expected: str, value: Any) -> Invalid:
    return Invalid(f"{path}: expected {expected}, got {kind_of(value)} {shown(value)}")


def nearest(key: str, known) -> str | None:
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


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


# --------------------------------------------------------------------- nodes


class Node:
    """A value's type; :meth:`check` raises :class:`Invalid` with the key path."""

    nullable = False

    def check(self, value: Any, path: str) -> None:
        raise NotImplementedError

    def describe(self) -> str:
        raise NotImplementedError

    def plural(self) -> str:
        return self.describe()


def _float(value: Any, path: str) -> float:
    """A JSON number as a float; :class:`Invalid` beyond float range."""
    try:
        x = float(value)
    except OverflowError:
        raise Invalid(f"{path}: {shown(value)} is beyond the range of a number") from None
    if math.isinf(x):  # a literal such as 1e400 reads as an infinity
        raise Invalid(f"{path}: a number beyond the range of a float (infinite)")
    if not math.isfinite(x):
        raise Invalid(f"{path}: NaN is not a number (write null for an unknown value)")
    return x


class Number(Node):
    def __init__(self, unit: str = "", minimum: float | None = None,
                 maximum: float | None = None, exclusive: bool = False,
                 nullable: bool = False) -> None:
        self.unit, self.minimum, self.maximum = unit, minimum, maximum
        self.exclusive, self.nullable = exclusive, nullable

    def _range(self) -> str:
        lo, hi = self.minimum, self.maximum
        if lo is not None and hi is not None:
            return f" {'>' if self.exclusive else '>='} {lo:g} and <= {hi:g}"
        if lo is not None:
            return f" {'>' if self.exclusive else '>='} {lo:g}"
        return f" <= {hi:g}" if hi is not None else ""

    def describe(self) -> str:
        unit = f" ({self.unit})" if self.unit else ""
        return f"a number{self._range()}{unit}" + (" or null" if self.nullable else "")

    def plural(self) -> str:
        return "numbers or nulls" if self.nullable else "numbers"

    def check(self, value: Any, path: str) -> None:
        if value is None and self.nullable:
            return
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise expected_error(path, self.describe(), value)
        x = _float(value, path)
        lo, hi = self.minimum, self.maximum
        if (lo is not None and (x <= lo if self.exclusive else x < lo)) or (
                hi is not None and x > hi):
            raise Invalid(f"{path}: expected {self.describe()}, got {shown(value)}")


class Integer(Node):
    def __init__(self, minimum: int | None = 0, nullable: bool = False) -> None:
        self.minimum, self.nullable = minimum, nullable

    def describe(self) -> str:
        lo = f" >= {self.minimum}" if self.minimum is not None else ""
        return f"an integer{lo}" + (" or null" if self.nullable else "")

    def check(self, value: Any, path: str) -> None:
        if value is None and self.nullable:
            return
        if isinstance(value, bool) or not isinstance(value, int):
            raise expected_error(path, self.describe(), value)
        _float(value, path)
        if self.minimum is not None and value < self.minimum:
            raise Invalid(f"{path}: expected {self.describe()}, got {shown(value)}")


class Boolean(Node):
    def describe(self) -> str:
        return "true or false"

    def plural(self) -> str:
        return "values true or false"

    def check(self, value: Any, path: str) -> None:
        if not isinstance(value, bool):
            raise expected_error(path, self.describe(), value)


class Text(Node):
    def __init__(self, nullable: bool = False, choices: tuple[str, ...] | None = None) -> None:
        self.nullable, self.choices = nullable, choices

    def describe(self) -> str:
        what = ("one of " + ", ".join(f'"{c}"' for c in self.choices) if self.choices
                else "text")
        return what + (" or null" if self.nullable else "")

    def plural(self) -> str:
        return "texts or nulls" if self.nullable else "texts"

    def check(self, value: Any, path: str) -> None:
        if value is None and self.nullable:
            return
        if not isinstance(value, str):
            raise expected_error(path, self.describe(), value)
        if self.choices and value not in self.choices:
            raise Invalid(f"{path}: {shown(value)} is not {self.describe()}")


class Crs(Text):
    def describe(self) -> str:
        return 'a CRS such as "EPSG:32632"' + (" or null" if self.nullable else "")

    def check(self, value: Any, path: str) -> None:
        super().check(value, path)
        if value is None:
            return
        from ..core.frames import parse_crs

        try:
            parse_crs(value)
        except Exception:  # pyproj.exceptions.CRSError and friends
            raise Invalid(f"{path}: unknown CRS {shown(value)}") from None


class Vector(Node):
    """A list of exactly ``n`` items."""

    def __init__(self, n: int, item: Node, nullable: bool = False) -> None:
        self.n, self.item, self.nullable = n, item, nullable

    def describe(self) -> str:
        return f"{self.n} {self.item.plural()}" + (", or null" if self.nullable else "")

    def check(self, value: Any, path: str) -> None:
        if value is None and self.nullable:
            return
        if not isinstance(value, (list, tuple)) or len(value) != self.n:
            raise Invalid(f"{path}: expected {self.describe()}, got {shown(value)}")
        for i, v in enumerate(value):
            self.item.check(v, f"{path}[{i}]")


class ListOf(Node):
    def __init__(self, item: Node, what: str = "") -> None:
        self.item, self.what = item, what

    def describe(self) -> str:
        return self.what or f"a list of {self.item.plural()}"

    def check(self, value: Any, path: str) -> None:
        if not isinstance(value, (list, tuple)):
            raise expected_error(path, self.describe(), value)
        for i, v in enumerate(value):
            self.item.check(v, f"{path}[{i}]")


class Section(Node):
    """An object of known keys: ``fields`` maps a key to ``(node, required)``."""

    def __init__(self, fields: dict[str, tuple[Node, bool]], what: str = "",
                 nullable: bool = False,
                 post: Callable[[dict, str], None] | None = None) -> None:
        self.fields, self.what, self.nullable, self.post = fields, what, nullable, post
        self.keys = frozenset(fields)
        self.required = tuple(k for k, (_, req) in fields.items() if req)

    def describe(self) -> str:
        what = self.what or "an object {" + ", ".join(self.fields) + "}"
        return what + (" or null" if self.nullable else "")

    def plural(self) -> str:
        return "objects {" + ", ".join(self.fields) + "}"

    def check(self, value: Any, path: str) -> None:
        if value is None and self.nullable:
            return
        if not isinstance(value, dict):
            raise expected_error(path, self.describe(), value)
        self.check_keys(value, path)
        for key, v in value.items():
            self.fields[key][0].check(v, _join(path, key))
        if self.post is not None:
            self.post(value, path)

    def check_keys(self, value: dict, path: str) -> None:
        for key in value:
            if key not in self.keys:
                where = _join(path, str(key))
                near = nearest(str(key), self.fields)
                raise Invalid(f"{where}: unknown key; " + (
                    f"did you mean {near}?" if near else
                    "known keys: " + ", ".join(self.fields)))
        for key in self.required:
            if key not in value:
                raise Invalid(f"{_join(path, key)}: missing (" + (
                    f"{path} needs " if path else "a calibration file needs ")
                    + ", ".join(self.required) + ")")


class Rotation(Node):
    def describe(self) -> str:
        return "a 3x3 rotation matrix (3 rows of 3 numbers)"

    def check(self, value: Any, path: str) -> None:
        if not (isinstance(value, (list, tuple)) and len(value) == 3 and all(
                isinstance(r, (list, tuple)) and len(r) == 3 for r in value)):
            raise expected_error(path, self.describe(), value)
        for i, row in enumerate(value):
            for j, v in enumerate(row):
                Number().check(v, f"{path}[{i}][{j}]")
        import numpy as np

        from ..core.rotations import is_rotation

        if not is_rotation(np.array(value, dtype=float), tol=1e-6):
            raise Invalid(f"{path}: not a rotation (rows must be orthonormal with "
                          f"determinant +1): {shown(value, 120)}")


class LtpOrigin(Node):
    nullable = True

    def describe(self) -> str:
        return "[latitude_deg, longitude_deg, height_m] or null"

    def check(self, value: Any, path: str) -> None:
        if value is None:
            return
        if not isinstance(value, (list, tuple)) or len(value) not in (2, 3):
            raise expected_error(path, self.describe(), value)
        Number("deg", -90.0, 90.0).check(value[0], f"{path}[0]")
        Number("deg", -360.0, 360.0).check(value[1], f"{path}[1]")
        if len(value) == 3:
            Number("m").check(value[2], f"{path}[2]")


class Notes(Node):
    def describe(self) -> str:
        return "text or a list of texts"

    def check(self, value: Any, path: str) -> None:
        if isinstance(value, str):
            return
        if not (isinstance(value, list) and all(isinstance(v, str) for v in value)):
            raise expected_error(path, self.describe(), value)


class Images(ListOf):
    """``images[]``: a whole-column check first (a 100,000-image file in some
    10 ms), the per-record walk only to name the first bad record."""

    def check(self, value: Any, path: str) -> None:
        if not isinstance(value, list):
            if hasattr(value, "json_blocks"):  # calibration_file.ImageRecords: ours
                return
            raise expected_error(path, self.describe(), value)
        if not self._fast_ok(value):
            super().check(value, path)

    def _fast_ok(self, images: list) -> bool:
        item = self.item
        assert isinstance(item, Section)
        if not set(map(type, images)) <= {dict}:
            return False
        keys, required = item.keys, item.required
        if not all(map(keys.issuperset, images)):
            return False
        if not all(k in im for im in images for k in required):
            return False
        none = type(None)
        ids = [im["id"] for im in images]
        if not set(map(type, ids)) <= {str}:
            return False
        if not set(type(im.get("strip")) for im in images) <= {str, none}:
            return False
        if not set(type(im.get("used", False)) for im in images) | set(
                type(im.get("outlier", False)) for im in images) <= {bool}:
            return False
        times = [im.get("time") for im in images]
        if not set(map(type, times)) <= {float, none}:
            return False
        floats = [t for t in times if t is not None]
        for key in ("angles_deg", "pc_residual_m"):
            col = [im[key] for im in images]
            if not set(map(type, col)) <= {list} or not set(map(len, col)) <= {3}:
                return False
            flat = list(itertools.chain.from_iterable(col))
            if not set(map(type, flat)) <= {float, none}:
                return False
            floats += [v for v in flat if v is not None]
        return all(map(math.isfinite, floats))
