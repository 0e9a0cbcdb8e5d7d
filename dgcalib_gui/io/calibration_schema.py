"""What a calibration file may hold when it is an input, checked before any use.

:func:`validate_calibration` is the one check every consumer of a calibration
file's content goes through (``dgcalib georef``, ``report --calibration``,
``compare``, the GUI's compare, :meth:`CalibrationParameters.from_dict
<dgcalib_gui.core.georef.CalibrationParameters.from_dict>`): every key is known
(an unknown key is an error naming its key path and the nearest known key,
``boresight.ex: unknown key; did you mean ex_deg?``), every value a consumer
reads has its type, length and range checked, and the message names the key
path, worded as the project file's messages are (:mod:`.schema_nodes`):
``FILE: boresight.sigma_deg: expected a list of 3 numbers >= 0 (deg) or nulls, got
1 value(s) [0.1]``. Numbers beyond the range of a float (``1e400``, an integer of
400 digits), ``NaN`` and ``Infinity`` are errors, not infinities
(:func:`.strict_json.loads`); texts are not empty and hold no NUL character, except
where this software writes an empty text for none (``strips[].block``,
``images[].strip``, ``diagnostics[].check`` and the ``reason`` of a determinable
``system`` quantity).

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
``ltp_origin``                     ``[latitude_deg, longitude_deg(, height_m)]``
                                   on the ellipsoid?
``outliers``                       ``k`` (> 0?), ``threshold`` (>= 0?), ``rule``
                                   (text), ``scale_deg``, ``scale_m`` (triples >= 0
                                   or null), ``n_flagged`` (integer?)
``strips[]``                       ``id``, ``n_images``, ``n_used`` (required);
                                   ``enabled``, ``ex_deg``, ``ey_deg``, ``ez_deg``,
                                   ``sigma_deg``, ``pc_mean_m``, ``pc_std_m``,
                                   ``heading_deg``, ``block``; ``gross`` (far off
                                   the others: left out), ``forced`` (gross, forced
                                   in; needs ``gross``), ``off_deg`` (0 to 180?),
                                   ``track_deg`` (0 to 360?), ``speed_m_s``
``blocks[]``                       ``id``, ``n_images``, ``n_used`` (required);
                                   ``ex_deg``, ``ey_deg``, ``ez_deg``, ``sigma_deg``,
                                   ``terrain_height_m``,
                                   ``mean_height_above_ground_m``
``images[]``                       ``id``, ``angles_deg``, ``pc_residual_m``
                                   (required); ``strip``, ``camera`` (a rig's),
                                   ``time``, ``used``, ``outlier``
``cameras[]``, ``rig``             a rig's heads and rig check
                                   (:mod:`.calibration_rig_schema`)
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
                                   ``deviating_strips``}?, ``notes``,
                                   ``weighting`` (text?), ``time_delay_s``
                                   {``value``, ``sigma`` (s, null when not
                                   determinable), ``determinable``, ``reason``,
                                   ``blocks[]`` {``block``, ``value``, ``sigma``,
                                   ``determinable``, ``reason``}, ``convention``,
                                   ``velocity_source``, ``n_one_sided``,
                                   ``n_left_out``, ``attitude_reinterpolated``,
                                   ``boresight_change_deg`` (triple?),
                                   ``time_offsets[]``? {``block``,
                                   ``time_offset_s`` (s?)}}; a
                                   positive ``dt``: the exposure happened ``dt``
                                   after the logged time (add it to
                                   ``navigation.time_offset_s``)
=================================  ==============================================

A quantity marked determinable must have a value (``system.lever_arm_correction_m``,
``system.dc_mm``, ``system.time_delay_s``); a strip consistency with degrees of
freedom must have its ``p_value``.
"""

from __future__ import annotations

import itertools
import math
import os
import sys
from dataclasses import dataclass
from typing import Any

from ..errors import InputError
from .calibration_rig_schema import build as rig_keys
from .schema_nodes import (
    Boolean,
    Choice,
    Context,
    Integer,
    Invalid,
    Key,
    ListOf,
    LtpOrigin,
    Matrix3,
    Node,
    Nullable,
    Number,
    Section,
    Text,
    kind_of,
    nearest,
    shown,
)

FORMAT_VERSION = 1
DEFINITION = "R_c^b = Rx(ex) Ry(ey) Rz(ez) M"
SHIFT_MODELS = ("none", "common", "block", "strip", "strip-drift")


# ---------------------------------------------------------------- value types
# The calibration file's own; the ones both schemas use are in schema_nodes.py.


@dataclass
class Crs(Text):
    """Text that pyproj reads as a CRS (pyproj imported when one is checked)."""

    what: str = 'a CRS such as "EPSG:32632"'

    def check(self, value: Any, path: str, ctx: Context, what: str | None = None) -> None:
        super().check(value, path, ctx, what)
        from ..core.frames import parse_crs

        try:
            parse_crs(value)
        except Exception:  # pyproj.exceptions.CRSError and friends
            raise ctx.fail(f"{path}: unknown CRS {shown(value)}") from None


class Rotation(Matrix3):
    """A 3x3 rotation: rows orthonormal, determinant +1 (numpy imported when checked)."""

    def check(self, value: Any, path: str, ctx: Context, what: str | None = None) -> None:
        super().check(value, path, ctx, what)
        import numpy as np

        from ..core.rotations import is_rotation

        if not is_rotation(np.array(value, dtype=float), tol=1e-6):
            raise ctx.fail(f"{path}: not a rotation (rows must be orthonormal with "
                           f"determinant +1): {shown(value, 120)}")


class Notes(Node):
    """Free text (empty allowed, as the project's ``notes``) or a list of texts."""

    def describe(self) -> str:
        return "text or a list of texts"

    def check(self, value: Any, path: str, ctx: Context, what: str | None = None) -> None:
        if isinstance(value, str):
            _FREE_TEXT.check(value, path, ctx)
        elif isinstance(value, list) and all(isinstance(v, str) for v in value):
            for i, v in enumerate(value):
                _FREE_TEXT.check(v, f"{path}[{i}]", ctx)
        else:
            raise ctx.expected(path, what or self.describe(), value)


class Images(ListOf):
    """``images[]``: a whole-column check first (a 100,000-image file in some
    0.2 s, a tenth of the walk's time), the per-record walk only to name the first
    bad record."""

    def check(self, value: Any, path: str, ctx: Context, what: str | None = None) -> None:
        if not isinstance(value, list):
            if hasattr(value, "json_blocks"):  # calibration_file.ImageRecords: ours
                return
            raise ctx.expected(path, what or self.expected(), value)
        if not self._fast_ok(value):
            super().check(value, path, ctx, what)

    def _fast_ok(self, images: list) -> bool:
        item = self.item
        assert isinstance(item, Section)
        if not set(map(type, images)) <= {dict}:
            return False
        keys, required = item.names, item.required
        if not all(map(keys.issuperset, images)):
            return False
        if not all(k in im for im in images for k in required):
            return False
        none = type(None)
        ids = [im["id"] for im in images]
        if not set(map(type, ids)) <= {str} or not all(map(str.strip, ids)):
            return False
        strips = [im.get("strip") for im in images]
        if not set(map(type, strips)) <= {str, none}:
            return False
        cameras = [im["camera"] for im in images if "camera" in im]  # a rig's
        if not set(map(type, cameras)) <= {str} or not all(map(str.strip, cameras)) or \
                "\0" in "".join(cameras):
            return False
        if "\0" in "".join(ids) or "\0" in "".join(s for s in strips if s is not None):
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


def _determinable_has_value(value: dict, path: str, ctx: Context) -> None:
    det, val = value["determinable"], value["value"]
    if isinstance(det, list):
        for j, (d, v) in enumerate(zip(det, val)):
            if d and v is None:
                raise ctx.fail(f"{path}.value[{j}]: null, but determinable[{j}] is true")
    elif det and val is None:
        raise ctx.fail(f"{path}.value: null, but determinable is true")


def _forced_is_gross(value: dict, path: str, ctx: Context) -> None:
    if value.get("forced") and not value.get("gross"):
        raise ctx.fail(f"{path}.gross: false, but forced is true (a strip forced into the "
                       "block estimate is a gross one)")


def _dof_has_p(value: dict, path: str, ctx: Context) -> None:
    if value.get("dof") and value.get("p_value") is None:
        raise ctx.fail(f"{path}.p_value: null, but dof is {value['dof']}")


def _maybe(node: Node, nullable: bool) -> Node:
    return Nullable(node) if nullable else node


def _num(unit: str = "", nullable: bool = True, **kw) -> Key:
    return Key(_maybe(Number(unit=unit, **kw), nullable))


def _triple(unit: str, minimum: float | None = None, nullable_items: bool = True,
            required: bool = False, nullable: bool = False) -> Key:
    item = _maybe(Number(unit=unit, minimum=minimum), nullable_items)
    return Key(_maybe(ListOf(item, (3,)), nullable), required=required)


def _req(node: Node) -> Key:
    return Key(node, required=True)


_ANGLE = {"minimum": -360.0, "maximum": 360.0}
_TEXT = Text()  # not blank, no NUL (as the project's texts)
_TEXT_N = Key(Nullable(_TEXT))
#: what this software writes empty for none (a strip without images has no block, an
#: image in no strip no strip, a determinable quantity no reason): files of format
#: version 1 hold it, so it is read
_NONE_TEXT = Key(Nullable(Text(nonempty=False)))
_FREE_TEXT = Text(nonempty=False)  # ``notes``
_IDS = Key(ListOf(_TEXT))
_COUNT = Integer(minimum=0)
_COUNT_N = Key(Nullable(_COUNT))

BORESIGHT = Section({
    "ex_deg": _req(Number(unit="deg", **_ANGLE)),
    "ey_deg": _req(Number(unit="deg", **_ANGLE)),
    "ez_deg": _req(Number(unit="deg", **_ANGLE)),
    "sigma_deg": _triple("deg", 0.0),
    "n_images": _COUNT_N,
})
LEVER_ARM = Section({
    "gnss_antenna_m": _triple("m", nullable_items=False),
    "camera_m": _triple("m", nullable_items=False),
})
STRIP = Section({
    "id": _req(_TEXT), "enabled": Key(Boolean()),
    "n_images": _req(_COUNT), "n_used": _req(_COUNT),
    "ex_deg": _num("deg", **_ANGLE), "ey_deg": _num("deg", **_ANGLE),
    "ez_deg": _num("deg", **_ANGLE), "sigma_deg": _triple("deg", 0.0),
    "pc_mean_m": _triple("m"), "pc_std_m": _triple("m", 0.0),
    "heading_deg": _num("deg"), "block": _NONE_TEXT,
    # since gross strips are left out (older files: absent)
    "gross": Key(Boolean()), "forced": Key(Boolean()),
    "off_deg": _num("deg", minimum=0.0, maximum=180.0),
    "track_deg": _num("deg", minimum=0.0, maximum=360.0), "speed_m_s": _num("m/s", minimum=0.0),
}, extra=_forced_is_gross)
BLOCK = Section({
    "id": _req(_TEXT), "n_images": _req(_COUNT), "n_used": _req(_COUNT),
    "ex_deg": _num("deg", **_ANGLE), "ey_deg": _num("deg", **_ANGLE),
    "ez_deg": _num("deg", **_ANGLE), "sigma_deg": _triple("deg", 0.0),
    "terrain_height_m": _num("m"), "mean_height_above_ground_m": _num("m"),
})
IMAGE = Section({
    "id": _req(_TEXT), "strip": _NONE_TEXT, "camera": Key(_TEXT), "time": _num("s"),
    "used": Key(Boolean()), "outlier": Key(Boolean()),
    "angles_deg": _triple("deg", required=True), "pc_residual_m": _triple("m", required=True),
})
PARAMETER3 = Nullable(Section({
    "value": _triple("m", required=True), "sigma": _triple("m", 0.0, required=True),
    "determinable": _req(ListOf(Boolean(), (3,))),
    "reason": Key(ListOf(_NONE_TEXT.node, (3,))),
}, extra=_determinable_has_value))
PARAMETER1 = Nullable(Section({
    "value": _req(Nullable(Number(unit="mm"))),
    "sigma": _req(Nullable(Number(unit="mm", minimum=0.0))),
    "determinable": _req(Boolean()), "reason": _NONE_TEXT,
}, extra=_determinable_has_value))
SHIFT = Section({
    "id": _req(_TEXT), "value_m": _triple("m", required=True),
    "sigma_m": _triple("m", 0.0, required=True),
    "drift_m_per_h": _triple("m/h", nullable=True),
    "drift_sigma_m_per_h": _triple("m/h", 0.0, nullable=True),
})
DRIFT = Section({
    "block": _req(_TEXT), "value_deg_per_h": _triple("deg/h", required=True),
    "sigma_deg_per_h": _triple("deg/h", 0.0, required=True),
    "significant": _req(ListOf(Boolean(), (3,))),
    "level": Key(Number(minimum=0.0, maximum=1.0, exclusive_minimum=True)),
    "duration_h": _num("h", minimum=0.0),
})
CONSISTENCY = Nullable(Section({
    "chi2": _num(minimum=0.0), "dof": Key(_COUNT),
    "p_value": _num(minimum=0.0, maximum=1.0), "worst_strips": _IDS,
    "deviating_strips": _IDS,
}, extra=_dof_has_p))
_DELAY = {
    "value": _req(Nullable(Number(unit="s", minimum=-3600.0, maximum=3600.0))),
    "sigma": _req(Nullable(Number(unit="s", minimum=0.0))),
    "determinable": _req(Boolean()), "reason": _NONE_TEXT,
}
TIME_DELAY = Section({
    **_DELAY,
    "blocks": Key(ListOf(Section({"block": _req(_TEXT), **_DELAY},
                                 extra=_determinable_has_value))),
    "convention": _TEXT_N, "velocity_source": _TEXT_N,
    "n_one_sided": _COUNT_N, "n_left_out": _COUNT_N,
    "attitude_reinterpolated": Key(Boolean()),
    "boresight_change_deg": _triple("deg", nullable=True),
    # the navigation.time_offset_s each block's dt was estimated with (absent or null in
    # files written before it was recorded: unknown, io/apply_time_delay.py says so)
    "time_offsets": Key(Nullable(ListOf(Section({
        "block": _req(_TEXT),
        "time_offset_s": _req(Nullable(Number(unit="s")))})))),
}, extra=_determinable_has_value)
SYSTEM = Nullable(Section({
    "shift_model": Key(Choice(SHIFT_MODELS)),
    "lever_arm_correction_m": Key(PARAMETER3),
    "shifts": Key(ListOf(SHIFT)),
    "dc_mm": Key(PARAMETER1),
    "sigma0": _num(minimum=0.0), "n_images": _COUNT_N,
    "boresight_drift": Key(ListOf(DRIFT)),
    "strip_consistency": Key(CONSISTENCY),
    "notes": _IDS,
    "weighting": _TEXT_N,
    "time_delay_s": Key(TIME_DELAY),
}))
#: a rig's cameras[] and rig (io/calibration_rig_schema.py, from the types above)
CAMERAS, RIG = rig_keys(sys.modules[__name__])
CALIBRATION = Section({
    "dgcalib_calibration": _req(Integer(minimum=1)),
    "project": _TEXT_N, "software": _TEXT_N, "created": _TEXT_N, "method": _TEXT_N,
    "notes": Key(Notes()),
    "frame": Key(Nullable(Choice(("grid", "ltp")))),
    "crs": Key(Nullable(Crs())),
    "ltp_origin": Key(Nullable(LtpOrigin())),
    "definition": Key(_TEXT),
    "mounting": Key(Rotation("a 3x3 rotation matrix (three rows of three numbers)")),
    "lever_arm": Key(LEVER_ARM),
    "camera": Key(Section({"focal_length_mm": _num("mm", minimum=0.0,
                                                   exclusive_minimum=True)})),
    "boresight": _req(BORESIGHT),
    "outliers": Key(Section({
        "k": _num(minimum=0.0, exclusive_minimum=True), "threshold": _num(minimum=0.0),
        "rule": _TEXT_N, "scale_deg": _triple("deg", 0.0), "scale_m": _triple("m", 0.0),
        "n_flagged": _COUNT_N})),
    "strips": Key(ListOf(STRIP)),
    "blocks": Key(ListOf(BLOCK)),
    "images": Key(Images(IMAGE)),
    "unmatched": Key(Section({"at_only": _IDS, "navigation_only": _IDS})),
    "warnings": _IDS,
    "diagnostics": Key(ListOf(Section({
        "code": _req(_TEXT), "message": _req(_TEXT), "check": _NONE_TEXT,
        "severity": Key(Choice(("warning", "error")))}))),
    "system": Key(SYSTEM),
    "cameras": CAMERAS,
    "rig": RIG,
}, "a calibration file")
#: How :func:`validate_calibration` checks (an unknown key known elsewhere is named there).
CONTEXT = Context(Invalid, CALIBRATION)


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
        raise CONTEXT.expected("dgcalib_calibration", "the format version, an integer >= 1",
                               version)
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
                          f"{kind_of(data)})")
        _version(data)
        CALIBRATION.check(data, "", CONTEXT)
        if "cameras" in data or "rig" in data:
            from .calibration_rig_schema import check_rig

            check_rig(data)
        definition = data.get("definition")
        if definition is not None and definition != DEFINITION:
            raise Invalid(f"definition: {shown(definition)} is not the convention this "
                          f"software applies, {DEFINITION!r}: convert the angles (and "
                          "write that definition)")
    except Invalid as exc:
        raise InputError(where, str(exc)) from None
    return data
