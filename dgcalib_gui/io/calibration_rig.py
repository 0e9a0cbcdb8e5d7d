"""A rig's sections of the calibration file: ``cameras[]`` and ``rig`` (docs/camera-rigs.md).

Written only for a rig (``CalibrationResult.cameras``, :mod:`dgcalib_gui.core.rig`):
a one-camera file has neither and is byte for byte what it was. The top-level keys
of a rig's file (``mounting``, ``lever_arm``, ``boresight``, ``strips``, ...) are the
reference head's (:func:`dgcalib_gui.core.rig.calibrate_rig`); each head is in
``cameras[]``, in project order::

    "cameras": [{"id", "enabled", "mounting", "lever_arm": {"camera_m"},
                 "focal_length_mm", "boresight": {ex_deg, ey_deg, ez_deg, sigma_deg,
                 n_images}, "n_images", "n_used", "outliers": {threshold, scale_deg,
                 scale_m, n_flagged}, "lever_arm_correction_m": {value, sigma,
                 determinable, reason} | null, "strips": [{id, enabled, n_images, n_used,
                 ex_deg, ey_deg, ez_deg, sigma_deg, gross, forced, off_deg}], "notes"}]
    "rig": {"reference", "definition", "relative": [{"camera", "enabled", "nominal",
            "rotation", "angles_deg", "sigma_deg", "n_pairs"}], "notes"}

Angles in degrees (9 decimals, as the boresight), lengths in metres, unknown values
``null``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def _num(x: Any, digits: int | None = None) -> float | None:
    if x is None:
        return None
    x = float(x)
    if not math.isfinite(x):
        return None
    return round(x, digits) if digits is not None else x


def _deg(v: Any) -> list:
    return [_num(a, 9) for a in np.degrees(np.asarray(v, dtype=float))]


def _m(v: Any) -> list:
    return [_num(a, 6) for a in np.asarray(v, dtype=float)]


def _matrix(m: Any) -> list | None:
    a = np.asarray(m, dtype=float)
    if not np.isfinite(a).all():
        return None
    return [[_num(v, 12) for v in row] for row in a.tolist()]


def _lever(params) -> dict | None:
    """``{value, sigma, determinable, reason}`` of a head's lever-arm correction (m)."""
    if not params:
        return None
    value = [_num(p.value, 6) for p in params]
    return {"value": value, "sigma": [_num(p.sigma, 6) for p in params],
            # a value that came out unknown is not determinable, whatever the flag said
            "determinable": [bool(p.determinable) and v is not None
                             for p, v in zip(params, value)],
            "reason": [p.reason for p in params]}


def _strip(s) -> dict:
    a = np.degrees(np.asarray(s.angles_rad, dtype=float))
    return {"id": s.id, "enabled": bool(s.enabled), "n_images": int(s.n_images),
            "n_used": int(s.n_used), "ex_deg": _num(a[0], 9), "ey_deg": _num(a[1], 9),
            "ez_deg": _num(a[2], 9), "sigma_deg": _deg(s.sigma_rad),
            "gross": bool(s.gross), "forced": bool(s.forced), "off_deg": _num(s.off_deg, 6)}


def camera_to_dict(cam) -> dict[str, Any]:
    """One head's record of ``cameras[]`` (a :class:`~dgcalib_gui.core.rig.CameraResult`)."""
    a = np.degrees(np.asarray(cam.angles_rad, dtype=float))
    scale = np.asarray(cam.outlier_scale, dtype=float)
    return {
        "id": cam.id, "enabled": bool(cam.enabled),
        "mounting": [[_num(v) for v in row]
                     for row in np.asarray(cam.mounting, dtype=float).tolist()],
        "lever_arm": {"camera_m": [_num(v) for v in np.asarray(cam.lever_camera_m, float)]},
        "focal_length_mm": _num(cam.focal_length_mm),
        "boresight": {"ex_deg": _num(a[0], 9), "ey_deg": _num(a[1], 9),
                      "ez_deg": _num(a[2], 9), "sigma_deg": _deg(cam.sigma_rad),
                      "n_images": int(cam.n_used)},
        "n_images": int(cam.n_images), "n_used": int(cam.n_used),
        "outliers": {"threshold": _num(cam.outlier_threshold, 4),
                     "scale_deg": _deg(scale[:3]), "scale_m": _m(scale[3:]),
                     "n_flagged": int(cam.n_outliers)},
        "lever_arm_correction_m": _lever(cam.lever_arm),
        "strips": [_strip(s) for s in cam.strips],
        "notes": list(cam.notes),
    }


def rig_to_dict(rig) -> dict[str, Any]:
    """The ``rig`` section (a :class:`~dgcalib_gui.core.rig_check.RigCheck`)."""
    return {
        "reference": rig.reference, "definition": rig.definition,
        "relative": [{"camera": h.camera, "enabled": bool(h.enabled),
                      "nominal": _matrix(h.nominal), "rotation": _matrix(h.R_rel),
                      "angles_deg": _deg(h.angles_rad), "sigma_deg": _deg(h.sigma_rad),
                      "n_pairs": int(h.n_pairs)} for h in rig.heads],
        "notes": list(rig.notes),
    }


def with_rig(out: dict[str, Any], result) -> dict[str, Any]:
    """``out`` (the calibration file's content) with ``cameras`` and ``rig`` after
    ``blocks``, for a rig; ``out`` itself for one camera."""
    cameras = getattr(result, "cameras", None)
    if not cameras:
        return out
    rig = getattr(result, "rig", None)
    sections = {"cameras": [camera_to_dict(c) for c in cameras]}
    if rig is not None:
        sections["rig"] = rig_to_dict(rig)
    new: dict[str, Any] = {}
    for key, value in out.items():
        new[key] = value
        if key == "blocks":
            new.update(sections)
    return new
