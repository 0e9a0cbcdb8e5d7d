"""What a calibration file may hold when it is an input, checked before any use.

:func:`validate_calibration` is the one check every consumer of a calibration
file's content goes through (``dgcalib georef``, ``report --calibration``,
``compare``, the GUI's compare, :meth:`CalibrationParameters.from_dict
<dgcalib_gui.core.georef.CalibrationParameters.from_dict>`): every key is known
(an unknown key is an error naming its key path and the nearest known key,
``boresight.ex: unknown key; did you mean ex_deg?``), every value a consumer
reads has its type, length and range checked, and the message names the key
path: ``FILE: boresight.sigma_deg: expected 3 numbers or nulls, got [0.1]``.
Numbers beyond the range of a float (``1e400``, an integer of 400 digits),
``NaN`` and ``Infinity`` are errors, not infinities (:func:`parse_json`).

**The minimal file** (e.g. typed in from a manufacturer's certificate)::

    {"dgcalib_calibration": 1,
     "boresight": {"ex_deg": 0.0927, "ey_deg": -0.0087, "ez_deg": 0.0597}}

Everything else is optional. Accepted keys (``?``: may be ``null``; a triple
is a list of exactly 3; "unknown" values are ``null``):

=================================  ==============================================
key                                value
=================================  ==============================================
``dgcalib_calibration``            format version: an integer, 1 to
                                   :data:`FORMAT_VERSION` (required)
``boresight``                      ``ex_deg``, ``ey_deg``, ``ez_deg`` (required,
                                   numbers, -360 to 360), ``sigma_deg`` (triple of
                                   numbers >= 0 or null), ``n_images`` (integer?)
``definition``                     must be ``"R_c^b = Rx(ex) Ry(ey) Rz(ez) M"``
                                   (the convention this software applies)
``mounting``                       3x3 rotation ``M`` (rows orthonormal, det +1);
                                   absent: georef takes the project's
``lever_arm``                      ``gnss_antenna_m``, ``camera_m``: triples of
                                   numbers (m, body frame); absent: georef takes
                                   the project's
``camera``                         ``focal_length_mm`` (number > 0?)
``project``, ``software``,         text?
``created``, ``method``
``notes``                          free text, or a list of texts
``frame``                          ``"grid"`` or ``"ltp"``?
``crs``                            a CRS pyproj reads?
``ltp_origin``                     ``[latitude_deg, longitude_deg(, height_m)]``?
``outliers``                       ``k`` (> 0?), ``threshold`` (>= 0?), ``rule``
                                   (text), ``scale_deg``, ``scale_m`` (triples >= 0
                                   or null), ``n_flagged`` (integer?)
``strips[]``                       ``id``, ``n_images``, ``n_used`` (required);
                                   ``enabled``, ``ex_deg``, ``ey_deg``, ``ez_deg``,
                                   ``sigma_deg``, ``pc_mean_m``, ``pc_std_m``,
                                   ``heading_deg``, ``block``
``blocks[]``                       ``id``, ``n_images``, ``n_used`` (required);
                                   ``ex_deg``, ``ey_deg``, ``ez_deg``, ``sigma_deg``,
                                   ``terrain_height_m``,
                                   ``mean_height_above_ground_m``
``images[]``                       ``id``, ``angles_deg``, ``pc_residual_m``
                                   (required); ``strip``, ``time``, ``used``,
                                   ``outlier``
``unmatched``                      ``at_only``, ``navigation_only``: lists of ids
``warnings``                       list of texts
``diagnostics[]``                  ``code``, ``message`` (required), ``check``,
                                   ``severity`` (``warning`` or ``error``)
``system``                         ``shift_model`` (``none``, ``common``, ``block``,
                                   ``strip``, ``strip-drift``),
                                   ``lever_arm_correction_m`` {``value``, ``sigma``,
                                   ``determinable``, ``reason``: triples}?,
                                   ``shifts[]`` {``id``, ``value_m``, ``sigma_m``,
                                   ``drift_m_per_h``?, ``drift_sigma_m_per_h``?},
                                   ``dc_mm`` {``value``, ``sigma``,
                                   ``determinable``, ``reason``}?, ``sigma0``,
                                   ``n_images``, ``boresight_drift[]`` {``block``,
                                   ``value_deg_per_h``, ``sigma_deg_per_h``,
                                   ``significant``, ``level``, ``duration_h``},
                                   ``strip_consistency`` {``chi2``, ``dof``,
                                   ``p_value``, ``worst_strips``,
                                   ``deviating_strips``}?, ``notes``
=================================  ==============================================

A quantity marked determinable must have a value (``system.lever_arm_correction_m``,
``system.dc_mm``); a strip consistency with degrees of freedom must have its
``p_value``.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import re
from collections.abc import Callable
from typing import Any

from ..errors import InputError

FORMAT_VERSION = 1
DEFINITION = "R_c^b = Rx(ex) Ry(ey) Rz(ez) M"
SHIFT_MODELS = ("none", "common", "block", "strip", "strip-drift")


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


def _kind(value: Any) -> str:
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


def _bad(path: str, expected: str, value: Any) -> Invalid:
    return Invalid(f"{path}: expected {expected}, got {_kind(value)} {shown(value)}")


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
            raise _bad(path, self.describe(), value)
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
            raise _bad(path, self.describe(), value)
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
            raise _bad(path, self.describe(), value)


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
            raise _bad(path, self.describe(), value)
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
            raise _bad(path, self.describe(), value)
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
            raise _bad(path, self.describe(), value)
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
            raise _bad(path, self.describe(), value)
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
            raise _bad(path, self.describe(), value)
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
            raise _bad(path, self.describe(), value)


class Images(ListOf):
    """``images[]``: a whole-column check first (a 100,000-image file in some
    10 ms), the per-record walk only to name the first bad record."""

    def check(self, value: Any, path: str) -> None:
        if not isinstance(value, list):
            if hasattr(value, "json_blocks"):  # calibration_file.ImageRecords: ours
                return
            raise _bad(path, self.describe(), value)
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


# -------------------------------------------------------------------- schema


def _determinable_has_value(value: dict, path: str) -> None:
    det, val = value["determinable"], value["value"]
    if isinstance(det, list):
        for j, (d, v) in enumerate(zip(det, val)):
            if d and v is None:
                raise Invalid(f"{path}.value[{j}]: null, but determinable[{j}] is true")
    elif det and val is None:
        raise Invalid(f"{path}.value: null, but determinable is true")


def _dof_has_p(value: dict, path: str) -> None:
    if value.get("dof") and value.get("p_value") is None:
        raise Invalid(f"{path}.p_value: null, but dof is {value['dof']}")


def _num(unit: str = "", nullable: bool = True, **kw) -> tuple[Node, bool]:
    return Number(unit, nullable=nullable, **kw), False


def _triple(unit: str, minimum: float | None = None, nullable_items: bool = True,
            required: bool = False, nullable: bool = False) -> tuple[Node, bool]:
    return Vector(3, Number(unit, minimum=minimum, nullable=nullable_items),
                  nullable=nullable), required


_ANGLE = {"minimum": -360.0, "maximum": 360.0}
_TEXT = (Text(), False)
_TEXT_N = (Text(nullable=True), False)
_IDS = (ListOf(Text()), False)

BORESIGHT = Section({
    "ex_deg": (Number("deg", **_ANGLE), True),
    "ey_deg": (Number("deg", **_ANGLE), True),
    "ez_deg": (Number("deg", **_ANGLE), True),
    "sigma_deg": _triple("deg", 0.0),
    "n_images": (Integer(nullable=True), False),
})
LEVER_ARM = Section({
    "gnss_antenna_m": _triple("m", nullable_items=False),
    "camera_m": _triple("m", nullable_items=False),
})
STRIP = Section({
    "id": (Text(), True), "enabled": (Boolean(), False),
    "n_images": (Integer(), True), "n_used": (Integer(), True),
    "ex_deg": _num("deg", **_ANGLE), "ey_deg": _num("deg", **_ANGLE),
    "ez_deg": _num("deg", **_ANGLE), "sigma_deg": _triple("deg", 0.0),
    "pc_mean_m": _triple("m"), "pc_std_m": _triple("m", 0.0),
    "heading_deg": _num("deg"), "block": _TEXT_N,
})
BLOCK = Section({
    "id": (Text(), True), "n_images": (Integer(), True), "n_used": (Integer(), True),
    "ex_deg": _num("deg", **_ANGLE), "ey_deg": _num("deg", **_ANGLE),
    "ez_deg": _num("deg", **_ANGLE), "sigma_deg": _triple("deg", 0.0),
    "terrain_height_m": _num("m"), "mean_height_above_ground_m": _num("m"),
})
IMAGE = Section({
    "id": (Text(), True), "strip": _TEXT_N, "time": _num("s"),
    "used": (Boolean(), False), "outlier": (Boolean(), False),
    "angles_deg": _triple("deg", required=True), "pc_residual_m": _triple("m", required=True),
})
PARAMETER3 = Section({
    "value": _triple("m", required=True), "sigma": _triple("m", 0.0, required=True),
    "determinable": (Vector(3, Boolean()), True),
    "reason": (Vector(3, Text(nullable=True)), False),
}, nullable=True, post=_determinable_has_value)
PARAMETER1 = Section({
    "value": (Number("mm", nullable=True), True),
    "sigma": (Number("mm", minimum=0.0, nullable=True), True),
    "determinable": (Boolean(), True), "reason": _TEXT_N,
}, nullable=True, post=_determinable_has_value)
SHIFT = Section({
    "id": (Text(), True), "value_m": _triple("m", required=True),
    "sigma_m": _triple("m", 0.0, required=True),
    "drift_m_per_h": _triple("m/h", nullable=True),
    "drift_sigma_m_per_h": _triple("m/h", 0.0, nullable=True),
})
DRIFT = Section({
    "block": (Text(), True), "value_deg_per_h": _triple("deg/h", required=True),
    "sigma_deg_per_h": _triple("deg/h", 0.0, required=True),
    "significant": (Vector(3, Boolean()), True),
    "level": (Number(minimum=0.0, maximum=1.0, exclusive=True), False),
    "duration_h": _num("h", minimum=0.0),
})
CONSISTENCY = Section({
    "chi2": _num(minimum=0.0), "dof": (Integer(), False),
    "p_value": _num(minimum=0.0, maximum=1.0), "worst_strips": _IDS,
    "deviating_strips": _IDS,
}, nullable=True, post=_dof_has_p)
SYSTEM = Section({
    "shift_model": (Text(choices=SHIFT_MODELS), False),
    "lever_arm_correction_m": (PARAMETER3, False),
    "shifts": (ListOf(SHIFT), False),
    "dc_mm": (PARAMETER1, False),
    "sigma0": _num(minimum=0.0), "n_images": (Integer(nullable=True), False),
    "boresight_drift": (ListOf(DRIFT), False),
    "strip_consistency": (CONSISTENCY, False),
    "notes": _IDS,
}, nullable=True)
CALIBRATION = Section({
    "dgcalib_calibration": (Integer(minimum=1), True),
    "project": _TEXT_N, "software": _TEXT_N, "created": _TEXT_N, "method": _TEXT_N,
    "notes": (Notes(), False),
    "frame": (Text(nullable=True, choices=("grid", "ltp")), False),
    "crs": (Crs(nullable=True), False), "ltp_origin": (LtpOrigin(), False),
    "definition": (Text(), False),
    "mounting": (Rotation(), False),
    "lever_arm": (LEVER_ARM, False),
    "camera": (Section({"focal_length_mm": _num("mm", minimum=0.0, exclusive=True)}), False),
    "boresight": (BORESIGHT, True),
    "outliers": (Section({
        "k": _num(minimum=0.0, exclusive=True), "threshold": _num(minimum=0.0),
        "rule": _TEXT_N, "scale_deg": _triple("deg", 0.0), "scale_m": _triple("m", 0.0),
        "n_flagged": (Integer(nullable=True), False)}), False),
    "strips": (ListOf(STRIP), False),
    "blocks": (ListOf(BLOCK), False),
    "images": (Images(IMAGE), False),
    "unmatched": (Section({"at_only": _IDS, "navigation_only": _IDS}), False),
    "warnings": _IDS,
    "diagnostics": (ListOf(Section({
        "code": (Text(), True), "message": (Text(), True), "check": _TEXT_N,
        "severity": (Text(choices=("warning", "error")), False)})), False),
    "system": (SYSTEM, False),
})


def _version(data: dict) -> None:
    if "dgcalib_calibration" not in data:
        if "dgcalib_project" in data:
            raise Invalid("this is a project file, not a calibration file")
        near = [k for k in data if isinstance(k, str)
                and nearest(k, ["dgcalib_calibration"]) is not None]
        raise Invalid("not a dgcalib calibration file: key 'dgcalib_calibration' is missing"
                      + (f" ({near[0]}: did you mean dgcalib_calibration?)" if near else ""))
    version = data["dgcalib_calibration"]
    if isinstance(version, bool) or not isinstance(version, int) or version < 1:
        raise _bad("dgcalib_calibration", "the format version, an integer >= 1", version)
    if version > FORMAT_VERSION:
        raise Invalid(f"calibration format version {shown(version)} is newer than this "
                      f"software reads (up to {FORMAT_VERSION}); update dgcalib")


def validate_calibration(data: Any, path: str | os.PathLike | None = None) -> dict:
    """Check a calibration file's content (module docstring); return it unchanged.

    Raises
    ------
    InputError
        ``path`` (or "calibration" when None) and the key path of the first problem.
    """
    where = path if path is not None else "calibration"
    try:
        if not isinstance(data, dict):
            raise Invalid("not a dgcalib calibration file (expected a JSON object, got "
                          f"{_kind(data)})")
        _version(data)
        CALIBRATION.check(data, "")
        definition = data.get("definition")
        if definition is not None and definition != DEFINITION:
            raise Invalid(f"definition: {shown(definition)} is not the convention this "
                          f"software applies, {DEFINITION!r}: convert the angles (and "
                          "write that definition)")
    except Invalid as exc:
        raise InputError(where, str(exc)) from None
    return data


# --------------------------------------------------------------- strict JSON


def _no_constant(name: str):
    raise Invalid(f"{name} is not a JSON number (write null for an unknown value)")


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict:
    out = dict(pairs)
    if len(out) != len(pairs):
        seen: set = set()
        key = next(k for k, _ in pairs if k in seen or seen.add(k))
        raise Invalid(f"key {json.dumps(key)} is given twice in one object")
    return out


_CONSTANT = re.compile(r"[:\[,]\s*(-?Infinity|NaN)\b")


def parse_json(text: str, path: str | os.PathLike) -> Any:
    """Strict JSON: no NaN/Infinity, no duplicate keys (:class:`InputError`). A float
    literal beyond range (``1e400``) reads as an infinity, which the schema refuses
    with its key path; an integer literal stays an ``int``, likewise."""
    try:
        return json.loads(text, parse_constant=_no_constant, object_pairs_hook=_unique_keys)
    except json.JSONDecodeError as exc:
        raise InputError(path, f"not valid JSON: {exc.msg}", exc.lineno, exc.colno) from None
    except Invalid as exc:
        m = _CONSTANT.search(text) if "JSON number" in str(exc) else None
        line = text.count("\n", 0, m.start(1)) + 1 if m else None
        raise InputError(path, f"not valid JSON: {exc}", line) from None
    except ValueError as exc:  # an integer literal of more than 4300 digits
        digits = re.search(r"has (\d+) digits", str(exc))
        raise InputError(path, "not valid JSON: an integer literal " + (
            f"of {digits.group(1)} digits " if digits else "") + "is beyond the range of a "
            "number") from None
    except RecursionError:
        raise InputError(path, "not valid JSON: nested too deeply") from None
