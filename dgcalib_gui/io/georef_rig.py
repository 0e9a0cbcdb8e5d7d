"""Georeferencing a rig's images: each image with its own head (docs/camera-rigs.md).

A rig's calibration file gives every head in ``cameras[]`` (mounting, boresight,
lever arm and its correction); the flight's shared part (GNSS shifts, the antenna
lever arm, ``dc``) is the file's top level. Each image's head comes from the
project: ``at.camera_pattern`` on its id (also for other flights' navigation), else
the camera the project's AT gives it (column or per-camera files), else the
calibration's ``images[].camera``. An image whose head is not known, a head the
calibration does not give, or a rig project with a one-camera calibration, is
refused with one line; a head whose mounting or lever arm differs from the
project's is named in a warning (the calibration's is applied, as for one camera).
:func:`dgcalib_gui.core.georef_rig.georef_cameras` does the work.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from ..core.georef import CalibrationParameters, NavigationInput, georef
from ..errors import InputError
from .project_rig import has_rig

if TYPE_CHECKING:  # pragma: no cover
    from ..core.georef import ExteriorOrientation
    from .project import Project

#: the notes of CalibrationParameters.from_dict that are the (reference) head's own
_HEAD_NOTES = ("lever-arm correction not determinable", "boresight sigma unknown")
#: as io/eo_export.py compares one camera's installation
LEVER_TOLERANCE_M = 1e-4
MOUNTING_TOLERANCE = 1e-6


def is_rig_calibration(calib: dict) -> bool:
    return isinstance(calib, dict) and bool(calib.get("cameras"))


def _pattern_cameras(project: Project, block, ids: list[str], pattern: str) -> list[str]:
    import re

    compiled = re.compile(pattern)
    found = [m.group("camera") if (m := compiled.fullmatch(i)) else None for i in ids]
    missing = [k for k, c in enumerate(found) if c is None]
    if missing:
        raise InputError(project.path, f"image {ids[missing[0]]!r}: {block.prefix}"
                         f"at.camera_pattern {pattern!r} does not match the whole id "
                         f"({len(missing)} of {len(ids)} images): its camera is not known")
    return found  # type: ignore[return-value]


def image_cameras(project: Project, calib: dict, nav: NavigationInput) -> np.ndarray:
    """The head of each image to georeference (see the module notes); InputError naming
    an image whose head is not known. The project's own navigation (``nav.block``
    known): each block's way; other flights: the first block's pattern, else the AT's
    or the calibration's cameras by id."""
    ids = np.asarray(nav.image_id).astype(str)
    out = np.full(len(ids), "", dtype=object)
    rig = has_rig(project.data)
    blocks = {b.id: b for b in project.blocks}
    todo = np.ones(len(ids), bool)
    if rig:
        if nav.block is not None:  # each block's own pattern, ids without "BLOCK/"
            block_of = np.asarray(nav.block).astype(str)
            for bid, block in blocks.items():
                pattern = (block.raw.get("at") or {}).get("camera_pattern")
                rows = np.flatnonzero(block_of == bid)
                if pattern is None or not rows.size:
                    continue
                own = [i[len(bid) + 1:] if i.startswith(f"{bid}/") else i
                       for i in ids[rows].tolist()]
                out[rows] = _pattern_cameras(project, block, own, pattern)
                todo[rows] = False
        else:
            first = project.blocks[0]
            pattern = (first.raw.get("at") or {}).get("camera_pattern")
            if pattern is not None:
                return np.array(_pattern_cameras(project, first, ids.tolist(), pattern),
                                dtype=str)
    if todo.any():
        if rig:
            from .eo_export import project_at_cameras

            at_ids, at_cameras = project_at_cameras(project)
            known = dict(zip(at_ids.tolist(), at_cameras.tolist()))
            source = "the project's AT (at.columns.camera or at.files)"
        else:
            known = {str(im["id"]): str(im["camera"]) for im in calib.get("images") or []
                     if "camera" in im}
            source = "the calibration's images[].camera"
        rows = np.flatnonzero(todo)
        out[rows] = [known.get(i, "") for i in ids[rows].tolist()]
        unknown = rows[out[rows] == ""]
        if unknown.size:
            raise InputError(project.path, f"image {str(ids[unknown[0]])!r}: its camera is "
                             f"not in {source} ({unknown.size} of {len(ids)} images); give "
                             "at.camera_pattern to georeference images the AT does not list")
    return out.astype(str)


def camera_parameters_of(project: Project, calib: dict, base: CalibrationParameters,
                         ) -> tuple[dict[str, CalibrationParameters], list[str]]:
    """Each head's parameters from the calibration's ``cameras[]`` (the shared part from
    ``base``) and the warnings of heads whose installation differs from the project's."""
    from ..core.georef_rig import camera_parameters

    warnings: list[str] = []
    own = {c.id: c for c in project.settings().cameras}
    out: dict[str, CalibrationParameters] = {}
    # the top level's notes on its lever-arm correction and boresight sigma are the
    # reference head's: each head gets its own
    base = replace(base, notes=[n for n in base.notes if not n.startswith(_HEAD_NOTES)])
    for cam in calib["cameras"]:
        b = cam["boresight"]
        angles = [b[k] for k in ("ex_deg", "ey_deg", "ez_deg")]
        if None in angles:
            continue  # no estimate: an image of it is refused by georef_cameras
        sigma = [np.nan if s is None else s for s in (b.get("sigma_deg") or [None] * 3)]
        lever = np.asarray(cam.get("lever_arm", {}).get("camera_m") or
                           (own[cam["id"]].lever_camera_m if cam["id"] in own else
                            (0.0, 0.0, 0.0)), float)
        corr = cam.get("lever_arm_correction_m")
        mounting = np.asarray(cam["mounting"], float)
        out[cam["id"]] = camera_parameters(
            base, mounting, np.radians(angles), np.radians(sigma), lever,
            None if corr is None else [np.nan if v is None else v for v in corr["value"]],
            None if corr is None else [np.nan if v is None else v for v in corr["sigma"]],
            None if corr is None else corr["determinable"])
        missing = [n for n, d in zip("xyz", corr["determinable"]) if not d] if corr else []
        if missing:
            out[cam["id"]].notes.append("lever-arm correction not determinable in "
                                        + ", ".join(missing) + ": the given lever arm is "
                                        "used there")
        if not all(np.isfinite(sigma)):
            out[cam["id"]].notes.append("boresight sigma unknown: not propagated")
        mine = own.get(cam["id"])
        if mine is None:
            continue
        if np.max(np.abs(mounting - np.asarray(mine.mounting, float))) > MOUNTING_TOLERANCE:
            warnings.append(f"camera {cam['id']}: the calibration's mounting differs from the "
                            "project's: the calibration's is applied (its boresight is "
                            "relative to it); check that it is of this rig")
        diff = float(np.max(np.abs(lever - np.asarray(mine.lever_camera_m, float))))
        if diff > LEVER_TOLERANCE_M:
            warnings.append(f"camera {cam['id']}: the calibration's lever arm differs from "
                            f"the project's by up to {diff:.3f} m: the calibration's is "
                            "applied")
    missing = [c for c in own if c not in {x["id"] for x in calib["cameras"]}]
    if missing:
        warnings.append("camera(s) " + ", ".join(missing) + " of the project are not in the "
                        "calibration: their images cannot be georeferenced")
    return out, warnings


def georef_images(project: Project, calib: dict, nav: NavigationInput,
                  cal: CalibrationParameters, warnings: list[str] | None = None,
                  **kwargs) -> ExteriorOrientation:
    """:func:`~dgcalib_gui.core.georef.georef` of a one-camera calibration, each head's of
    a rig's (warnings appended to ``warnings``); InputError for a rig project with a
    one-camera calibration."""
    if not is_rig_calibration(calib):
        if has_rig(project.data) and len(project.data["cameras"]) > 1:
            raise InputError(project.path, "the project lists cameras (a rig) but the "
                             "calibration file has no cameras[]: each head needs its own "
                             "boresight; calibrate the rig project")
        return georef(nav, cal, **kwargs)
    from ..core.georef_rig import georef_cameras

    per_camera, notes = camera_parameters_of(project, calib, cal)
    if warnings is not None:
        warnings += notes
    camera = image_cameras(project, calib, nav)
    try:
        return georef_cameras(nav, camera, per_camera, **kwargs)
    except ValueError as exc:  # an image of a head the calibration does not give
        raise InputError(project.path, str(exc)) from None
