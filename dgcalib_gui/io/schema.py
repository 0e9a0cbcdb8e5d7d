"""The project file's schema: every key, its type, range, default and meaning.

One declarative table (:func:`build`, :func:`project_schema`) that the project
validation walks (:func:`check`), that gives the defaults (:func:`defaults`) and
that writes the key reference of ``docs/project-file.md``
(:func:`reference_markdown`). Every key is known: an unknown key is an error naming
its key path and the nearest known key (``lever_arm.camera: unknown key; did you
mean camera_m?``); every value has its type and range checked, sections included,
with the key path in the message. Free text goes into ``notes``. The value types
are :mod:`.schema_nodes`', worded as the calibration file's.

The formats, their ``columns`` roles and the height units are the table of
formats' (:mod:`.formats`): a format added there is validated by being added. The
``columns`` of an ``at`` or ``navigation`` section are checked against the roles of
the section's declared format (``trajectory-text`` takes no ``image_id``). Other
checks that join several keys (a grid frame needs a projected CRS, a trajectory
needs its events file, ...) are in :mod:`dgcalib_gui.io.project`.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from . import formats, schema_rig
from .schema_nodes import (
    AnyOf,
    Boolean,
    Choice,
    Context,
    Fail,
    Integer,
    Key,
    ListOf,
    LtpOrigin,
    MapOf,
    Matrix3,
    Nullable,
    Number,
    Section,
    Text,
    unknown_role,
)
from .schema_nodes import nearest as nearest  # re-exported: io/project.py uses them
from .schema_nodes import shown as shown

# ---------------------------------------------------------------- the project


def _column_spec() -> AnyOf:
    return AnyOf((Text(what="header name"), Integer(minimum=0)),
                 "a header name or a 0-based column number")


IMAGE_ID = Text(what="an image id (text)")
STRIP_ID = Text(what="a strip id (text)")


def vector3(unit: str) -> ListOf:
    return ListOf(Number(unit=unit), (3,))  # "list of 3 numbers (m)"


def positive_sigmas(lengths: tuple[int, ...], unit: str, what: str) -> AnyOf:
    one = Number(minimum=0.0, exclusive_minimum=True, unit=unit)
    return AnyOf((one, ListOf(one, lengths)), what)


@dataclass
class Choices:
    """The allowed values of the choice keys (from the modules that define them)."""

    at_formats: tuple[str, ...]
    navigation_formats: tuple[str, ...]
    trajectory_formats: tuple[str, ...]  #: navigation formats read with events
    height_units: tuple[str, ...]
    #: every ``columns`` key a format takes (:func:`.formats.column_roles`)
    column_roles: Callable[[str], tuple[str, ...]]
    frames: tuple[str, ...]
    angle_units: tuple[str, ...]
    time_systems: tuple[str, ...]
    strip_modes: tuple[str, ...]
    shift_models: tuple[str, ...]
    methods: tuple[str, ...]
    #: ``navigation.attitude`` and ``navigation.height_system`` of ``dji-images``
    attitudes: tuple[str, ...] = ("gimbal",)
    height_systems: tuple[str, ...] = ("ellipsoidal",)


def _roles_of(names: tuple[str, ...], column_roles: Callable[[str], tuple[str, ...]]
              ) -> tuple[str, ...]:
    """Every ``columns`` key of any of these formats, in table order."""
    out: list[str] = []
    for name in names:
        out += [r for r in column_roles(name) if r not in out]
    return tuple(out)


def _roles_doc(names: tuple[str, ...], column_roles: Callable[[str], tuple[str, ...]]) -> str:
    """``opk, pix4d: `image_id x y ...`; none with sbet``: the roles of each format."""
    groups: dict[tuple[str, ...], list[str]] = {}
    for name in names:
        groups.setdefault(column_roles(name), []).append(f"`{name}`")
    return "; ".join(f"{', '.join(n)}: `{' '.join(roles)}`" if roles else
                     f"none with {', '.join(n)}" for roles, n in groups.items())


def _columns_fit_format(default: str, column_roles: Callable[[str], tuple[str, ...]]
                        ) -> Callable[[dict, str, Context], None]:
    """The check of a section whose ``columns`` keys must be roles of its declared
    ``format`` (``default`` when absent); the roles of every format of the section's
    kind are checked before, with the other values (:class:`.schema_nodes.MapOf`)."""

    def columns_fit_format(value: dict, path: str, ctx: Context) -> None:
        columns = value.get("columns")
        if columns is None:
            return
        fmt = value.get("format", default)
        roles = column_roles(fmt)
        where = f"{path}.columns" if path else "columns"
        if not roles:
            raise ctx.fail(f"{where}: not used with format '{fmt}' (the record layout is "
                           "fixed)")
        for key in columns:
            if key not in roles:
                raise ctx.fail(unknown_role(f"{where}.{key}", key, roles,
                                            f"for format '{fmt}'"))

    return columns_fit_format


def build(c: Choices) -> Section:
    """The project schema for the given choices."""
    at_roles = _roles_of(c.at_formats, c.column_roles)
    navigation_roles = _roles_of(c.navigation_formats, c.column_roles)
    at_format = Key(Choice(c.at_formats), "the AT file's format (docs/formats.md)", "opk")
    navigation_format = Key(Choice(c.navigation_formats), "the navigation file's format "
                            "(docs/formats.md)", "text")
    at = Section({
        "path": Key(Text(what="a file path", is_path=True),
                    "AT exterior orientation file, relative to the project file (required "
                    "unless `files` is given)"),
        **schema_rig.at_keys(),  # a rig's files, camera_pattern (io/schema_rig.py)
        "format": at_format,
        "frame": Key(Choice(c.frames), "`grid`: the projected `crs` with meridian "
                     "convergence; `ltp`: the tangent plane at `ltp_origin`", "grid"),
        "angle_unit": Key(Choice(c.angle_units), "unit of omega, phi, kappa", "deg"),
        "ltp_origin": Key(Nullable(LtpOrigin()), "origin of the tangent plane (frame `ltp`; "
                          "also `georef --frame ltp`), on the ellipsoid", None),
        "columns": Key(Nullable(MapOf(lambda: at_roles, _column_spec(),
                                      "role to header name or 0-based column")),
                       "column of each role of the format instead of its positions ("
                       + _roles_doc(c.at_formats, c.column_roles) + ")", None),
        "height_unit": Key(Nullable(Choice(c.height_units)), "unit of the heights Z; null: "
                           "the CRS's vertical unit (its horizontal unit for a 2D grid), "
                           "metres for `ltp`", None),
        "reference_lla": Key(Nullable(LtpOrigin()), "format `opensfm`: OpenSfM's "
                             "`reference_lla` when no `reference_lla.json` is beside the "
                             "reconstruction or in the folder above; it is the `ltp` origin",
                             None),
    }, "object (the AT file)", schema_rig.at_checks(_columns_fit_format(at_format.default,
                                                                      c.column_roles)))
    navigation = Section({
        "path": Key(Text(what="a file path", is_path=True),
                    "GPS/IMU file (per image, or a trajectory), relative to the project "
                    "file", required=True),
        "format": navigation_format,
        "crs": Key(Nullable(Text(what="a CRS such as \"EPSG:4979\"")),
                   "CRS of the navigation positions; null: `crs` (SBET: EPSG:4979)", None),
        "angle_unit": Key(Choice(c.angle_units), "unit of roll, pitch, heading (not SBET, "
                          "which is radians)", "deg"),
        "columns": Key(Nullable(MapOf(lambda: navigation_roles, _column_spec(),
                                      "role to header name or 0-based column")),
                       "column of each role of the format instead of its positions ("
                       + _roles_doc(c.navigation_formats, c.column_roles) + ")", None),
        "height_unit": Key(Nullable(Choice(c.height_units)), "unit of the heights; null: "
                           "the CRS's vertical unit (its horizontal unit for a 2D grid)",
                           None),
        "events": Key(Nullable(Text(what="a file path", is_path=True)),
                      "exposure events file `image_id time` (formats "
                      + ", ".join(f"`{f}`" for f in c.trajectory_formats) + " only)", None),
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
        "attitude": Key(Choice(c.attitudes), "`dji-images` only: the XMP angles read: "
                        "`gimbal` (absolute gimbal angles; mounting default "
                        "[[0,0,-1],[1,0,0],[0,-1,0]]), `flight` (the airframe), "
                        "`gimbal-flight-yaw` (gimbal roll, pitch; airframe yaw)", "gimbal"),
        "height_system": Key(Choice(c.height_systems), "`dji-images` only: what "
                             "AbsoluteAltitude is relative to (`ellipsoidal`, or a geoid model "
                             "whose PROJ grid must be installed)", "ellipsoidal"),
        "time_zone": Key(Nullable(Text(what="a time zone such as \"+08:00\" or \"UTC\"")),
                         "`dji-images` only: the zone of the images' DateTimeOriginal; null: "
                         "their OffsetTimeOriginal, else UTC", None),
        "image_names": Key(Choice(("file", "stem")), "`dji-images` only: image ids are the "
                           "file names (`DJI_0001.JPG`) or the names without suffix "
                           "(`DJI_0001`)", "file"),
    }, "object (the GPS/IMU file)",
        _columns_fit_format(navigation_format.default, c.column_roles))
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
        **schema_rig.top_keys(vector3),  # a rig's cameras, reference_camera
        "mounting": Key(Matrix3(), "nominal mounting `M` (a rotation: columns are the "
                        "camera axes in body axes); absent: the one the navigation's angles "
                        "define (`dji-images` gimbal angles [[0,0,-1],[1,0,0],[0,-1,0]], "
                        "`metashape-reference` [[0,1,0],[1,0,0],[0,0,-1]]), else this "
                        "default", [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]]),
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
                                "`auto`: a new strip after a heading change, or a turn of "
                                "the track (the course over ground between consecutive "
                                "images, steps under 1 m or 20 % of the median step "
                                "ignored), larger than this", 30.0),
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
            "time_delay": Key(AnyOf((Boolean(), Choice(("block",))),
                                    "true, false or \"block\""),
                              "estimate the camera's event delay `dt` (s): `true` one for the "
                              "project, `\"block\"` one per block; a positive `dt` means the "
                              "exposure happened `dt` after the logged time, so adding it to "
                              "`navigation.time_offset_s` removes it (docs/method.md)", False),
        }, "object {shift, lever_arm, dc, boresight_drift, time_delay}"),
            "the system calibration"),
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
        listed = node.node if isinstance(node, Nullable) else node
        if isinstance(listed, ListOf) and isinstance(listed.item, Section):
            rows.append((path, node.describe(), json.dumps(spec.default)
                         if spec.has_default else "", spec.doc))
            rows += reference_rows(listed.item, path + "[].")
            continue
        default = ("required" if spec.required else
                   "" if not spec.has_default else json.dumps(spec.default))
        rows.append((path, node.describe(), default, spec.doc))
    return rows


def check(section: Section, value: Any, fail: Fail) -> None:
    """Validate a project dictionary; raise ``fail(message)`` at the first problem."""
    section.check(value, "", Context(fail, section))


_SCHEMA: list[Section] = []


def project_schema() -> Section:
    """The project schema, with the choices of the modules that implement them."""
    if not _SCHEMA:
        from ..core.boresight import METHODS
        from ..core.calibration import STRIP_MODES
        from ..core.geometry import FRAMES
        from ..core.system import SHIFT_MODELS
        from .dji_images import ATTITUDES, HEIGHT_SYSTEMS
        from .units import ANGLE_UNITS

        _SCHEMA.append(build(Choices(
            at_formats=formats.AT_FORMATS, navigation_formats=formats.NAVIGATION_FORMATS,
            trajectory_formats=formats.TRAJECTORY_FORMATS,
            height_units=tuple(formats.HEIGHT_UNITS), column_roles=formats.column_roles,
            frames=FRAMES, angle_units=ANGLE_UNITS, time_systems=TIME_SYSTEMS,
            strip_modes=STRIP_MODES, shift_models=SHIFT_MODELS, methods=METHODS,
            attitudes=tuple(ATTITUDES), height_systems=HEIGHT_SYSTEMS)))
    return _SCHEMA[0]


TIME_SYSTEMS = tuple(formats.TIME_SYSTEMS)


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
