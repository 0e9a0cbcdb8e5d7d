"""The project file's schema: every key, its type, range, default and meaning.

One declarative table (:data:`PROJECT`) that the project validation walks
(:func:`check`), that gives the defaults (:func:`defaults`) and that writes the
key reference of ``docs/project-file.md`` (:func:`reference_markdown`). Every
key is known: an unknown key is an error naming its key path and the nearest
known key (``lever_arm.camera: unknown key; did you mean camera_m?``); every
value has its type and range checked, sections included, with the key path in
the message. Free text goes into ``notes``.

Checks that join several keys (a grid frame needs a projected CRS, a
trajectory needs its events file, ...) are in :mod:`dgcalib_gui.io.project`.
"""

from __future__ import annotations

import difflib
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

#: Longest path the project accepts (Linux PATH_MAX) and longest path component.
MAX_PATH_CHARS = 4096
MAX_NAME_CHARS = 255

Fail = Callable[[str], Exception]


def shown(value: Any, limit: int = 60) -> str:
    """A value as JSON text for messages, shortened."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 10**30:
        return f"an integer of {len(str(abs(value)))} digits"
    if isinstance(value, str):
        text = repr(value)
        return text if len(text) <= limit else text[: limit - 4] + "...'"
    try:
        text = json.dumps(value, ensure_ascii=False)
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
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "an object"
    return type(value).__name__


def nearest(key: str, known: Sequence[str]) -> str | None:
    """The known key a typo most likely meant, or None."""
    folded = {k.casefold(): k for k in known}
    if key.casefold() in folded:
        return folded[key.casefold()]
    close = difflib.get_close_matches(key, list(known), n=1, cutoff=0.6)
    if close:
        return close[0]
    prefix = [k for k in known if k.startswith(key) or key.startswith(k)]
    return prefix[0] if len(prefix) == 1 else None


# ----------------------------------------------------------------------- nodes


class Node:
    """A value's type. ``check`` raises through ``fail(message)``."""

    def check(self, value: Any, path: str, fail: Fail) -> None:
        raise NotImplementedError

    def describe(self) -> str:
        raise NotImplementedError


def _bad(path: str, expected: str, value: Any, fail: Fail):
    got = "null" if value is None else f"{_kind(value)} {shown(value)}"
    hint = ""
    if expected.startswith("an image id") or expected.startswith("a strip id"):
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            hint = f" (write it in quotes, \"{value}\": ids are compared as written)"
    return fail(f"{path}: expected {expected}, got {got}{hint}")


def finite_number(value: Any) -> float | None:
    """``value`` as a finite float, or None when it is not a JSON number in range."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    try:
        x = float(value)
    except OverflowError:
        return None
    return x if math.isfinite(x) else None


@dataclass
class Number(Node):
    minimum: float | None = None
    maximum: float | None = None
    exclusive_minimum: bool = False
    unit: str = ""

    def describe(self) -> str:
        parts = ["number"]
        if self.minimum is not None:
            if self.minimum == 0 and self.exclusive_minimum and self.maximum is None:
                parts = ["positive number"]
            else:
                parts.append(f"{'>' if self.exclusive_minimum else '>='} {self.minimum:g}")
        if self.maximum is not None:
            parts.append(f"<= {self.maximum:g}")
        text = " ".join(parts)
        return f"{text} ({self.unit})" if self.unit else text

    def check(self, value: Any, path: str, fail: Fail) -> None:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise _bad(path, f"a {self.describe()}", value, fail)
        x = finite_number(value)
        if x is None:
            raise fail(f"{path}: {shown(value)} is beyond the range of a number")
        lo, hi = self.minimum, self.maximum
        if lo is not None and (x <= lo if self.exclusive_minimum else x < lo) or (
                hi is not None and x > hi):
            raise fail(f"{path}: expected a {self.describe()}, got {shown(value)}")


@dataclass
class Integer(Node):
    minimum: int | None = None

    def describe(self) -> str:
        return "integer" + (f" >= {self.minimum}" if self.minimum is not None else "")

    def check(self, value: Any, path: str, fail: Fail) -> None:
        if isinstance(value, bool) or not isinstance(value, int):
            raise _bad(path, f"an {self.describe()}", value, fail)
        if self.minimum is not None and value < self.minimum:
            raise fail(f"{path}: expected an {self.describe()}, got {shown(value)}")


@dataclass
class Boolean(Node):
    def describe(self) -> str:
        return "true or false"

    def check(self, value: Any, path: str, fail: Fail) -> None:
        if not isinstance(value, bool):
            raise _bad(path, "true or false", value, fail)


@dataclass
class Text(Node):
    what: str = "text"
    nonempty: bool = True
    is_path: bool = False

    def describe(self) -> str:
        return self.what

    def check(self, value: Any, path: str, fail: Fail) -> None:
        if not isinstance(value, str):
            raise _bad(path, self.what, value, fail)
        if self.nonempty and not value.strip():
            raise fail(f"{path}: expected {self.what}, got an empty text")
        if "\0" in value:
            raise fail(f"{path}: contains a NUL character")
        if self.is_path:
            if len(value) > MAX_PATH_CHARS:
                raise fail(f"{path}: a path of {len(value)} characters is too long "
                           f"(at most {MAX_PATH_CHARS})")
            long = [p for p in value.replace("\\", "/").split("/") if len(p) > MAX_NAME_CHARS]
            if long:
                raise fail(f"{path}: a file or folder name of {len(long[0])} characters is "
                           f"too long (at most {MAX_NAME_CHARS}): {shown(long[0], 40)}")


@dataclass
class Choice(Node):
    values: tuple[str, ...]

    def describe(self) -> str:
        return " \\| ".join(f"`{v}`" for v in self.values)

    def check(self, value: Any, path: str, fail: Fail) -> None:
        if value in self.values and isinstance(value, str):
            return
        message = f"{path}: {shown(value)} is not one of {', '.join(self.values)}"
        guess = nearest(value, self.values) if isinstance(value, str) else None
        raise fail(message + (f"; did you mean {guess}?" if guess else ""))


@dataclass
class Nullable(Node):
    node: Node

    def describe(self) -> str:
        return f"{self.node.describe()} or null"

    def check(self, value: Any, path: str, fail: Fail) -> None:
        if value is not None:
            self.node.check(value, path, fail)


@dataclass
class AnyOf(Node):
    nodes: tuple[Node, ...]
    what: str

    def describe(self) -> str:
        return self.what

    def check(self, value: Any, path: str, fail: Fail) -> None:
        for node in self.nodes:
            try:
                node.check(value, path, fail)
                return
            except Exception:  # noqa: PERF203 - try the next alternative
                continue
        raise _bad(path, self.what, value, fail)


@dataclass
class ListOf(Node):
    item: Node
    lengths: tuple[int, ...] | None = None  # allowed lengths, None: any
    what: str = ""

    def describe(self) -> str:
        if self.what:
            return self.what
        n = "" if self.lengths is None else " or ".join(map(str, self.lengths)) + " "
        return f"list of {n}{self.item.describe()}"

    def check(self, value: Any, path: str, fail: Fail) -> None:
        if not isinstance(value, list):
            raise _bad(path, f"a {self.describe()}", value, fail)
        if self.lengths is not None and len(value) not in self.lengths:
            raise fail(f"{path}: expected a {self.describe()}, got {len(value)} value(s) "
                       f"{shown(value)}")
        for i, v in enumerate(value):
            self.item.check(v, f"{path}[{i}]", fail)


@dataclass
class MapOf(Node):
    """An object whose keys are from a set (``columns``: role to column)."""

    keys: Callable[[], tuple[str, ...]]
    value: Node
    what: str

    def describe(self) -> str:
        return self.what

    def check(self, value: Any, path: str, fail: Fail) -> None:
        if not isinstance(value, dict):
            raise _bad(path, f"an object ({self.what})", value, fail)
        known = self.keys()
        for key, v in value.items():
            if key not in known:
                guess = nearest(key, known)
                hint = f"did you mean {guess}?" if guess else f"known: {', '.join(known)}"
                raise fail(f"{path}.{key}: unknown role; {hint}")
            self.value.check(v, f"{path}.{key}", fail)


_MISSING = object()


@dataclass
class Key:
    """One key of an object: its type, default (or required) and meaning."""

    node: Node
    doc: str
    default: Any = _MISSING
    required: bool = False

    @property
    def has_default(self) -> bool:
        return self.default is not _MISSING


@dataclass
class Section(Node):
    """A JSON object with known keys."""

    keys: dict[str, Key]
    what: str = "object"
    extra: Callable[[dict, str, Fail], None] | None = field(default=None, repr=False)

    def describe(self) -> str:
        return self.what

    def check(self, value: Any, path: str, fail: Fail) -> None:
        where = f"{path}: " if path else ""
        if not isinstance(value, dict):
            names = ", ".join(self.keys)
            got = "null" if value is None else f"{_kind(value)} {shown(value)}"
            raise fail(f"{where}expected an object {{{names}}}, got {got}")
        for key in value:
            if key not in self.keys:
                raise fail(unknown_key_message(self, key, path))
        for key, spec in self.keys.items():
            sub = f"{path}.{key}" if path else key
            if key not in value:
                if spec.required:
                    raise fail(f"{sub}: missing ({spec.doc})")
                continue
            spec.node.check(value[key], sub, fail)
        if self.extra is not None:
            self.extra(value, path, fail)


def unknown_key_message(section: Section, key: str, path: str) -> str:
    sub = f"{path}.{key}" if path else key
    guess = nearest(key, list(section.keys))
    if guess is not None:
        return f"{sub}: unknown key; did you mean {guess}?"
    elsewhere = sorted(p for p in _leaf_paths(project_schema()) if p.rsplit(".", 1)[-1] == key)
    if elsewhere:
        return f"{sub}: unknown key here; did you mean {elsewhere[0]}?"
    return f"{sub}: unknown key; known keys here: {', '.join(section.keys)}"


def _leaf_paths(section: Section, prefix: str = "") -> list[str]:
    out = []
    for key, spec in section.keys.items():
        path = f"{prefix}{key}"
        out.append(path)
        node = spec.node.node if isinstance(spec.node, Nullable) else spec.node
        if isinstance(node, Section):
            out += _leaf_paths(node, path + ".")
    return out


# ---------------------------------------------------------------- the project

def _column_spec() -> Node:
    return AnyOf((Text(what="header name"), Integer(minimum=0)),
                 "a header name or a 0-based column number")


IMAGE_ID = Text(what="an image id (text)")
STRIP_ID = Text(what="a strip id (text)")
HEIGHT_UNITS = ("m", "ft", "us-ft")


def _ltp_origin(value: Any, path: str, fail: Fail) -> None:
    if not isinstance(value, list) or len(value) not in (2, 3):
        raise _bad(path, "[latitude_deg, longitude_deg, height_m]", value, fail)
    names = ("latitude_deg", "longitude_deg", "height_m")
    limits = ((-90.0, 90.0), (-180.0, 360.0), (-11000.0, 100000.0))
    for i, v in enumerate(value):
        Number().check(v, f"{path}[{i}]", fail)
        lo, hi = limits[i]
        if not lo <= v <= hi:
            raise fail(f"{path}[{i}]: {names[i]} {shown(v)} is not on the ellipsoid "
                       f"(expected {lo:g} .. {hi:g})")


@dataclass
class LtpOrigin(Node):
    def describe(self) -> str:
        return "[latitude_deg, longitude_deg, height_m] (height optional, 0)"

    def check(self, value: Any, path: str, fail: Fail) -> None:
        _ltp_origin(value, path, fail)


@dataclass
class Matrix3(Node):
    def describe(self) -> str:
        return "3x3 rotation matrix (rows)"

    def check(self, value: Any, path: str, fail: Fail) -> None:
        if not (isinstance(value, list) and len(value) == 3
                and all(isinstance(r, list) and len(r) == 3 for r in value)):
            raise _bad(path, "a 3x3 matrix (three rows of three numbers)", value, fail)
        for i, row in enumerate(value):
            for j, v in enumerate(row):
                Number().check(v, f"{path}[{i}][{j}]", fail)


def vector3(unit: str) -> ListOf:
    return ListOf(Number(unit=unit), (3,), what=f"list of 3 numbers ({unit})")


def positive_sigmas(lengths: tuple[int, ...], unit: str, what: str) -> AnyOf:
    one = Number(minimum=0.0, exclusive_minimum=True, unit=unit)
    return AnyOf((one, ListOf(one, lengths)), what)


@dataclass
class Choices:
    """The allowed values of the choice keys (from the modules that define them)."""

    at_formats: tuple[str, ...]
    navigation_formats: tuple[str, ...]
    frames: tuple[str, ...]
    angle_units: tuple[str, ...]
    time_systems: tuple[str, ...]
    strip_modes: tuple[str, ...]
    shift_models: tuple[str, ...]
    methods: tuple[str, ...]
    at_roles: Callable[[], tuple[str, ...]]
    navigation_roles: Callable[[], tuple[str, ...]]


def build(c: Choices) -> Section:
    """The project schema for the given choices."""
    at = Section({
        "path": Key(Text(what="a file path", is_path=True),
                    "AT exterior orientation file, relative to the project file",
                    required=True),
        "format": Key(Choice(c.at_formats), "the AT file's format (docs/formats.md)", "opk"),
        "frame": Key(Choice(c.frames), "`grid`: the projected `crs` with meridian "
                     "convergence; `ltp`: the tangent plane at `ltp_origin`", "grid"),
        "angle_unit": Key(Choice(c.angle_units), "unit of omega, phi, kappa", "deg"),
        "ltp_origin": Key(Nullable(LtpOrigin()), "origin of the tangent plane (frame `ltp`; "
                          "also `georef --frame ltp`), on the ellipsoid", None),
        "columns": Key(Nullable(MapOf(c.at_roles, _column_spec(),
                                      "role to header name or 0-based column")),
                       "column of each role (`image_id x y z omega phi kappa`) instead of "
                       "the format's positions", None),
        "height_unit": Key(Nullable(Choice(HEIGHT_UNITS)), "unit of the heights Z; null: "
                           "the CRS's vertical unit (its horizontal unit for a 2D grid), "
                           "metres for `ltp`", None),
    }, "object (the AT file)")
    navigation = Section({
        "path": Key(Text(what="a file path", is_path=True),
                    "GPS/IMU file (per image, or a trajectory), relative to the project "
                    "file", required=True),
        "format": Key(Choice(c.navigation_formats), "the navigation file's format "
                      "(docs/formats.md)", "text"),
        "crs": Key(Nullable(Text(what="a CRS such as \"EPSG:4979\"")),
                   "CRS of the navigation positions; null: `crs` (SBET: EPSG:4979)", None),
        "angle_unit": Key(Choice(c.angle_units), "unit of roll, pitch, heading (not SBET, "
                          "which is radians)", "deg"),
        "columns": Key(Nullable(MapOf(c.navigation_roles, _column_spec(),
                                      "role to header name or 0-based column")),
                       "column of each role instead of the format's positions", None),
        "height_unit": Key(Nullable(Choice(HEIGHT_UNITS)), "unit of the heights; null: "
                           "the CRS's vertical unit (its horizontal unit for a 2D grid)",
                           None),
        "events": Key(Nullable(Text(what="a file path", is_path=True)),
                      "exposure events file `image_id time` (formats `sbet`, "
                      "`trajectory-text` only)", None),
        "time_offset_s": Key(Number(unit="s"), "added to every event time (trajectory "
                             "formats only)", 0.0),
        "time_system": Key(Nullable(Choice(c.time_systems)), "time scale of the trajectory "
                           "and events; null: `gps-sow` for SBET, else not checked", None),
        "sigma_position_m": Key(Nullable(positive_sigmas(
            (1, 2, 3), "m", "a positive number or a list of 1 to 3 (all; plan, height; "
            "E, N, U), m")), "a-priori sigma of the navigation positions for georef; "
            "null: 0.05 0.05 0.10", None),
        "sigma_attitude_deg": Key(Nullable(positive_sigmas(
            (1, 3), "deg", "a positive number or a list of 1 or 3 (roll, pitch, heading), "
            "deg")), "a-priori sigma of roll, pitch, heading for georef; null: 0.005 "
            "0.005 0.008", None),
    }, "object (the GPS/IMU file)")
    terrain = Key(Nullable(Number(minimum=-11000.0, maximum=10000.0, unit="m")),
                  "mean terrain height of the block (ellipsoidal, m), for `dc`", None)
    block = Section({
        "id": Key(Text(what="a block name (text without '/')"), "the block's name",
                  required=True),
        "at": Key(at, "the block's AT file", required=True),
        "navigation": Key(navigation, "the block's GPS/IMU file", required=True),
        "terrain_height_m": terrain,
    }, "object (one block)")
    strip_entry = Section({
        "id": Key(STRIP_ID, "the strip's id", required=True),
        "images": Key(ListOf(IMAGE_ID, what="list of image ids"), "its images",
                      required=True),
    }, "object {id, images}")
    return Section({
        "dgcalib_project": Key(Integer(minimum=1), "format version of the project file "
                               "(1; a newer one is refused, naming it)", required=True),
        "name": Key(Nullable(Text(what="text")), "shown in the window, the calibration "
                    "file and the report; default: the file name", None),
        "notes": Key(Nullable(Text(what="text", nonempty=False)), "free text (kept on save, not "
                     "read)", None),
        "crs": Key(Text(what="a CRS such as \"EPSG:32632\""), "the project CRS; for "
                   "`frame: \"grid\"` the projected AT CRS; its datum is the computing "
                   "datum", required=True),
        "at": Key(at, "the AT file (one-block shorthand; else in `blocks[]`)"),
        "navigation": Key(navigation, "the GPS/IMU file (one-block shorthand; else in "
                          "`blocks[]`)"),
        "terrain_height_m": terrain,
        "blocks": Key(ListOf(block, what="list of blocks {id, at, navigation, "
                             "terrain_height_m}"),
                      "several blocks of one installation sharing `crs`, `mounting`, "
                      "`lever_arm`, `camera`, `system`", None),
        "mounting": Key(Matrix3(), "nominal mounting `M` (a rotation: columns are the "
                        "camera axes in body axes)", [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0],
                                                      [0.0, 0.0, -1.0]]),
        "lever_arm": Key(Section({
            "gnss_antenna_m": Key(vector3("m"), "IMU centre to GNSS antenna, body frame",
                                  [0.0, 0.0, 0.0]),
            "camera_m": Key(vector3("m"), "IMU centre to camera projection centre, body "
                            "frame", [0.0, 0.0, 0.0]),
        }, "object {gnss_antenna_m, camera_m}"), "lever arms in the body frame (m)"),
        "camera": Key(Section({
            "focal_length_mm": Key(Nullable(Number(minimum=0.0, exclusive_minimum=True,
                                                   unit="mm")),
                                   "the camera constant `c` the AT used", None),
        }, "object {focal_length_mm}"), "the camera"),
        "strips": Key(Section({
            "mode": Key(Choice(c.strip_modes), "`auto` (time gaps and turns), `column` "
                        "(a strip column of the navigation), `explicit` (`list`)", "auto"),
            "max_gap_s": Key(Number(minimum=0.0, exclusive_minimum=True, unit="s"),
                             "`auto`: a new strip after a time gap longer than this", 30.0),
            "max_turn_deg": Key(Number(minimum=0.0, maximum=180.0, exclusive_minimum=True,
                                       unit="deg"),
                                "`auto`: a new strip after a heading change larger than "
                                "this", 30.0),
            "column": Key(Nullable(_column_spec()), "`column`: header name or 0-based index "
                          "of the strip column in the navigation (or events) file", None),
            "list": Key(ListOf(strip_entry, what="list of {id, images}"),
                        "`explicit`: the strips and their images", []),
            "disabled": Key(ListOf(STRIP_ID, what="list of strip ids"),
                            "strips left out of the block estimate", []),
            "include": Key(ListOf(STRIP_ID, what="list of strip ids"),
                           "strips forced into the block estimate although gross (far "
                           "off the others)", []),
        }, "object {mode, max_gap_s, max_turn_deg, column, list, disabled, include}"),
            "the strips"),
        "images": Key(Section({
            "exclude": Key(ListOf(IMAGE_ID, what="list of image ids"), "images forced "
                           "out (wins over the outlier rule)", []),
            "include": Key(ListOf(IMAGE_ID, what="list of image ids"), "images forced in "
                           "although flagged", []),
        }, "object {exclude, include}"), "images forced out or in"),
        "outliers": Key(Section({
            "k": Key(Number(minimum=0.0, exclusive_minimum=True),
                     "outlier threshold in sigmas of one normal value", 3.0),
        }, "object {k}"), "the outlier rule"),
        "method": Key(Choice(c.methods), "`iterated` (exact) or `paper-linear` (the paper's "
                      "eq. (8), one step)", "iterated"),
        "system": Key(Section({
            "shift": Key(Choice(c.shift_models), "GNSS shift model", "strip"),
            "lever_arm": Key(Boolean(), "estimate the lever-arm correction", False),
            "dc": Key(Boolean(), "estimate the camera-constant correction", False),
            "boresight_drift": Key(Boolean(), "estimate the boresight drift in time", True),
        }, "object {shift, lever_arm, dc, boresight_drift}"), "the system calibration"),
    }, "object (a dgcalib project)")


def defaults(section: Section) -> dict[str, Any]:
    """The default of every key of a section (sections recursively), as a dict."""
    out: dict[str, Any] = {}
    for key, spec in section.keys.items():
        if spec.has_default:
            out[key] = json.loads(json.dumps(spec.default))  # a copy
        elif isinstance(spec.node, Section) and not spec.required:
            out[key] = defaults(spec.node)
    return out


def reference_rows(section: Section, prefix: str = "") -> list[tuple[str, str, str, str]]:
    """``(key path, type, default, meaning)`` rows of every key, in schema order."""
    rows = []
    for key, spec in section.keys.items():
        path = f"{prefix}{key}"
        node = spec.node
        if isinstance(node, Section):
            rows.append((path, "object", "required" if spec.required else "", spec.doc))
            rows += reference_rows(node, path + ".")
            continue
        if isinstance(node, ListOf) and isinstance(node.item, Section):
            rows.append((path, node.describe(), "" if spec.default is _MISSING
                         else json.dumps(spec.default), spec.doc))
            rows += reference_rows(node.item, path + "[].")
            continue
        default = ("required" if spec.required else
                   "" if not spec.has_default else json.dumps(spec.default))
        rows.append((path, node.describe(), default, spec.doc))
    return rows


def check(section: Section, value: Any, fail: Fail) -> None:
    """Validate a project dictionary; raise ``fail(message)`` at the first problem."""
    section.check(value, "", fail)


_SCHEMA: list[Section] = []


def project_schema() -> Section:
    """The project schema, with the choices of the modules that implement them."""
    if not _SCHEMA:
        from ..core.boresight import METHODS
        from ..core.calibration import STRIP_MODES
        from ..core.geometry import FRAMES
        from ..core.system import SHIFT_MODELS
        from .at_readers import AT_FORMATS, AT_ROLES
        from .units import ANGLE_UNITS

        _SCHEMA.append(build(Choices(
            at_formats=AT_FORMATS, navigation_formats=NAVIGATION_FORMATS, frames=FRAMES,
            angle_units=ANGLE_UNITS, time_systems=TIME_SYSTEMS, strip_modes=STRIP_MODES,
            shift_models=SHIFT_MODELS, methods=METHODS, at_roles=lambda: AT_ROLES,
            navigation_roles=lambda: NAVIGATION_ROLES)))
    return _SCHEMA[0]


NAVIGATION_FORMATS = ("text", "sbet", "trajectory-text")
TIME_SYSTEMS = ("gps-sow", "gps-sod", "utc-sod")
NAVIGATION_ROLES = ("image_id", "time", "easting", "northing", "latitude", "longitude",
                    "height", "roll", "pitch", "heading", "strip", "x", "y", "z")


def reference_markdown() -> str:
    """The key reference of ``docs/project-file.md`` (``python -m dgcalib_gui.io.schema``)."""
    lines = ["| key | type | default | meaning |", "|---|---|---|---|"]
    for path, kind, default, doc in reference_rows(project_schema()):
        cells = [f"`{path}`", kind, f"`{default}`" if default and default != "required"
                 else default, doc]
        lines.append("| " + " | ".join(c.replace("|", "\\|") if i != 1 else c
                                         for i, c in enumerate(cells)) + " |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":  # pragma: no cover - writes the docs table
    print(reference_markdown(), end="")
