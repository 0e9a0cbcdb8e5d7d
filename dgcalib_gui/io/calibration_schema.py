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

import json
import os
import re
from typing import Any

from ..errors import InputError
from .calibration_nodes import (
    Boolean,
    Crs,
    Images,
    Integer,
    Invalid,
    ListOf,
    LtpOrigin,
    Node,
    Notes,
    Number,
    Rotation,
    Section,
    Text,
    Vector,
    expected_error,
    kind_of,
    nearest,
    shown,
)

FORMAT_VERSION = 1
DEFINITION = "R_c^b = Rx(ex) Ry(ey) Rz(ez) M"
SHIFT_MODELS = ("none", "common", "block", "strip", "strip-drift")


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
        raise expected_error("dgcalib_calibration", "the format version, an integer >= 1", version)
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
