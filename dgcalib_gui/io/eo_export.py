"""Exterior-orientation export (direct georeferencing) and its project glue.

Writers (all atomic, angles in degrees unless said):

``opk``
    The engine's AT format, ``image_id X Y Z omega phi kappa``, space separated,
    ``#`` comment lines first; read back by the project's ``opk`` AT reader.
``metashape``
    Agisoft Metashape reference import (File > Import Reference, or
    ``chunk.importReference(path, format=Metashape.ReferenceFormatCSV,
    columns="nxyzabcXYZABC", delimiter=",")``): comma separated, ``#`` comment
    lines, one row per camera: label, X, Y, Z, omega, phi, kappa, then the
    accuracies of X, Y, Z (m) and of omega, phi, kappa (deg). In Metashape's
    column string ``n`` is the label, ``xyz`` the coordinates, ``XYZ`` their
    accuracies, ``abc`` the rotation angles and ``ABC`` their accuracies; the
    string is positional, so any order of those letters works (layout confirmed
    with the search tool from public scripts calling
    ``importReference(..., columns="nxyzXYZabcABC", delimiter=",")`` and Metashape's
    own reference files beginning ``#Label,X/Easting,Y/Northing,Z/Altitude``).
    Choose "Omega, Phi, Kappa" as the rotation angles in the import dialog.
``pix4d``
    Pix4D's external orientation layout (``*_calibrated_external_camera_parameters.txt``),
    a header line ``imageName X Y Z Omega Phi Kappa`` then space-separated rows,
    degrees, no comments (confirmed with the search tool: Orbit GT's knowledge base
    "Prepare Oblique Data using Pix4D", which gives that header with rows such as
    ``DJI_0870.JPG 2482725.560659 345684.821469 895.604221 -42.006029 -3.705921
    -109.091568``, and the public parsers behind the project's ``pix4d`` AT reader).
    The layout has no accuracy columns.
``csv``
    A plain CSV with a header line: ``image_id,X,Y,Z,omega,phi,kappa,sigma_X,
    sigma_Y,sigma_Z,sigma_omega,sigma_phi,sigma_kappa,shift`` (after ``#`` comment
    lines saying the frame, CRS and units).

**Unknown values are never written.** An image whose position, angles or their
accuracies are not finite (NaN navigation, an attitude at gimbal lock) has no
usable exterior orientation: every format leaves it out, and the export says so
in a note (``ExteriorOrientation.notes``, printed by ``dgcalib georef`` and written
as a ``#`` comment where the format has comments) with their count and the first
ids. A row with a blank or ``nan`` field would be read as a camera at the origin
or break the importer; an image left out is simply not georeferenced, which the
note makes visible. When no image is finite, nothing is written
(``ValueError``). A boresight without sigma is propagated as zero (a note says
so): the accuracies then leave it out.

**Glue** (:func:`georef_project`): the lever arms and mounting the calibration
file does not give (a boresight-only certificate) are the project's, with a
warning; where both give them and they differ, the calibration's win (its
boresight was estimated with them) and a warning names the difference. A
calibration of another project or camera (project name, CRS, mounting, focal
length differ, where both give them) is applied with a warning. Options that
would be ignored are refused, naming the CLI option: ``--events`` with per-image
(``text``) navigation or without ``--navigation``, a number of events files
different from the number of trajectory files, ``--ltp-origin`` with the grid
frame.
"""

from __future__ import annotations

import copy
import csv
import io
import os
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from .. import SOFTWARE
from ..core.frames import navigation_to_geodetic, parse_crs
from ..core.georef import (
    CalibrationParameters,
    ExteriorOrientation,
    GeorefCheck,
    NavigationInput,
    georef_check,
    left_out_note,
)
from .atomic import atomic_write_text
from .georef_rig import georef_images
from .loader import read_project_navigation
from .project import TRAJECTORY_FORMATS, Project

EO_FORMATS = ("opk", "metashape", "pix4d", "csv")
#: Metashape's column string for :func:`write_eo` ``format="metashape"``.
METASHAPE_COLUMNS = "nxyzabcXYZABC"
PIX4D_HEADER = "imageName X Y Z Omega Phi Kappa"
CSV_HEADER = ["image_id", "X", "Y", "Z", "omega", "phi", "kappa", "sigma_X", "sigma_Y",
              "sigma_Z", "sigma_omega", "sigma_phi", "sigma_kappa", "shift"]
_ANGLE = {"deg": (np.degrees, 7), "gon": (lambda a: np.degrees(a) * 400.0 / 360.0, 7),
          "rad": (lambda a: np.asarray(a, float), 9)}


def _frame_comment(eo: ExteriorOrientation) -> str:
    where = (f"grid {eo.crs} (easting, northing, ellipsoidal height; meridian convergence "
             "applied)" if eo.frame == "grid" else
             f"tangent plane at {list(eo.ltp_origin_deg)} (lat, lon deg, h m) on {eo.crs}")
    return f"frame: {where}; R_c^m = Rx(omega) Ry(phi) Rz(kappa)"


def _labels(eo: ExteriorOrientation, suffix: str, spaces_allowed: bool) -> list[str]:
    labels = [f"{i}{suffix}" for i in eo.image_id.tolist()]
    if not spaces_allowed:
        bad = [s for s in labels if any(c.isspace() for c in s) or not s]
        if bad:
            raise ValueError(f"image id {bad[0]!r} has blanks: use format csv or metashape")
    return labels


def eo_text(eo: ExteriorOrientation, format: str = "opk", angle_unit: str = "deg",
            label_suffix: str = "", comments: list[str] | None = None) -> str:
    """The file content of :func:`write_eo` (see the module docstring for the layouts)."""
    if format not in EO_FORMATS:
        raise ValueError(f"unknown format {format!r}; use one of {', '.join(EO_FORMATS)}")
    if format in ("metashape", "pix4d") and angle_unit != "deg":
        raise ValueError(f"format {format} takes degrees")
    to_unit, dec = _ANGLE[angle_unit]
    note = left_out_note(eo)
    if note is not None:  # unknown values: those images are not written (module docstring)
        keep = eo.finite
        if not keep.any():
            raise ValueError(f"no image has a finite exterior orientation ({len(eo)} "
                             "image(s)): nothing to write; check the navigation")
        eo = replace(eo, image_id=eo.image_id[keep], xyz_m=eo.xyz_m[keep],
                     opk_rad=eo.opk_rad[keep], sigma_xyz_m=eo.sigma_xyz_m[keep],
                     sigma_opk_rad=eo.sigma_opk_rad[keep], shift_id=eo.shift_id[keep],
                     notes=eo.notes if note in eo.notes else [*eo.notes, note])
    opk = to_unit(eo.opk_rad)
    s_opk = to_unit(eo.sigma_opk_rad)
    xyz, s_xyz = eo.xyz_m, eo.sigma_xyz_m
    head = [f"{SOFTWARE} georef: {len(eo)} images", _frame_comment(eo),
            f"angles in {angle_unit}, lengths in metres"] + list(comments or []) + \
        [f"note: {n}" for n in eo.notes]
    if format == "opk":
        labels = _labels(eo, label_suffix, False)
        out = [f"# {h}" for h in head] + ["# image_id X Y Z omega phi kappa"]
        fmt = "%s %.4f %.4f %.4f " + " ".join([f"%.{dec}f"] * 3)
        out += [fmt % (lab, *p, *a) for lab, p, a in zip(labels, xyz.tolist(), opk.tolist())]
        return "\n".join(out) + "\n"
    if format == "pix4d":
        labels = _labels(eo, label_suffix, False)
        out = [PIX4D_HEADER]
        out += ["%s %.6f %.6f %.6f %.6f %.6f %.6f" % (lab, *p, *a)
                for lab, p, a in zip(labels, xyz.tolist(), opk.tolist())]
        return "\n".join(out) + "\n"
    buf = io.StringIO()
    labels = _labels(eo, label_suffix, True)
    w = csv.writer(buf, lineterminator="\n")
    if format == "metashape":
        head.append(f"Metashape: Import Reference, delimiter comma, columns {METASHAPE_COLUMNS}"
                    ", rotation angles Omega Phi Kappa (degrees), accuracies in m and deg")
        buf.write("".join(f"# {h}\n" for h in head))
        buf.write("#Label,X/Easting,Y/Northing,Z/Altitude,Omega,Phi,Kappa,X_accuracy,"
                  "Y_accuracy,Z_accuracy,Omega_accuracy,Phi_accuracy,Kappa_accuracy\n")
        for lab, p, a, sp, sa in zip(labels, xyz.tolist(), opk.tolist(), s_xyz.tolist(),
                                     s_opk.tolist()):
            w.writerow([lab] + [f"{v:.4f}" for v in p] + [f"{v:.{dec}f}" for v in a]
                       + [f"{v:.4f}" for v in sp] + [f"{v:.{dec}f}" for v in sa])
        return buf.getvalue()
    buf.write("".join(f"# {h}\n" for h in head))
    w.writerow(CSV_HEADER)
    for lab, p, a, sp, sa, sh in zip(labels, xyz.tolist(), opk.tolist(), s_xyz.tolist(),
                                     s_opk.tolist(), eo.shift_id.tolist()):
        w.writerow([lab] + [f"{v:.4f}" for v in p] + [f"{v:.{dec}f}" for v in a]
                   + [f"{v:.4f}" for v in sp] + [f"{v:.{dec}f}" for v in sa] + [sh])
    return buf.getvalue()


def write_eo(path: str | os.PathLike, eo: ExteriorOrientation, format: str = "opk",
             angle_unit: str = "deg", label_suffix: str = "",
             comments: list[str] | None = None) -> None:
    """Write the exterior orientation atomically in one of :data:`EO_FORMATS`.

    ``label_suffix`` is appended to every image id (e.g. ``".tif"``: Metashape
    and Pix4D match cameras by label / file name).
    """
    atomic_write_text(path, eo_text(eo, format, angle_unit, label_suffix, comments))


# ---------------------------------------------------------------- project glue


@dataclass
class GeorefRun:
    """What :func:`georef_project` computed."""

    eo: ExteriorOrientation
    check: GeorefCheck | None
    warnings: list[str]


def _sigmas(project: Project, position, attitude):
    nav = project.navigation
    return (position if position is not None else nav.get("sigma_position_m"),
            attitude if attitude is not None else nav.get("sigma_attitude_deg"))


def project_navigation(project: Project, navigation_paths: list | None = None,
                       events_paths: list | None = None,
                       time_delay: dict[str, float] | None = None,
                       ) -> tuple[NavigationInput, list[str]]:
    """Navigation of every image: the project's blocks, or other flights' files.

    Other files are read with the (first block's) navigation settings of the
    project: format, CRS, angle unit, columns; trajectory formats need an
    events file each (``events_paths``). Ids found in more than one block or
    file are named ``BLOCK/ID`` (project) or ``FILE-STEM/ID``. ``time_delay``: ``dt``
    (s) per block id to apply (:mod:`.apply_time_delay`; other files take the first
    block's).
    """
    warnings: list[str] = []
    parts = []
    delays = dict(time_delay or {})
    first_dt = delays.get(project.blocks[0].id) if delays else None
    if navigation_paths:
        events_paths = list(events_paths or [])
        for k, p in enumerate(navigation_paths):
            other = Project(copy.deepcopy(project.data), project.path)
            raw = other.blocks[0].raw
            raw["navigation"]["path"] = str(Path(p).resolve())
            if k < len(events_paths):
                raw["navigation"]["events"] = str(Path(events_paths[k]).resolve())
            block = other.blocks[0]
            nav = read_project_navigation(other, block, _trajectory_dt(block, first_dt))
            parts.append((Path(p).stem, None, nav, block.navigation["crs"],
                          (first_dt, block.navigation["format"] in TRAJECTORY_FORMATS)))
    else:
        for block in project.blocks:
            dt = delays.get(block.id)
            nav = read_project_navigation(project, block, _trajectory_dt(block, dt))
            parts.append((block.id, block.id, nav, block.navigation["crs"],
                          (dt, block.navigation["format"] in TRAJECTORY_FORMATS)))
    parts, moved = [q[:4] for q in parts], [q[4] for q in parts]
    ids = [np.asarray(nav.image_id).astype(str) for _, _, nav, _ in parts]
    if len(parts) > 1:
        uniq, counts = np.unique(np.concatenate(ids), return_counts=True)
        shared = uniq[counts > 1]
        if shared.size:
            ids = [np.where(np.isin(i, shared), np.char.add(f"{name}/", i), i)
                   for i, (name, *_) in zip(ids, parts)]
            warnings.append(f"{shared.size} image id(s) occur in more than one navigation "
                            f"file and are named NAME/ID (e.g. {parts[0][0]}/{shared[0]})")
    llh = [navigation_to_geodetic(nav.position, crs, project.crs) for _, _, nav, crs in parts]
    for k, ((name, _, nav, _), (dt, by_events)) in enumerate(zip(parts, moved)):
        if dt is not None:
            if by_events:
                warnings.append(f"--apply-time-delay: {name}: {dt * 1000:+.3f} ms (the net "
                                "correction) added to the event times")
                continue
            from ..core.frames import Ellipsoid
            from .apply_time_delay import move_per_image

            strips = project.settings().strips  # the calibration's own strips
            llh[k], notes = move_per_image(
                llh[k], nav.rph_rad, nav.time_s, Ellipsoid.of_crs(parse_crs(project.crs)), dt,
                strips.max_gap_s, strips.max_turn_deg, name, image_id=nav.image_id,
                strip_column=nav.strip, strips=strips)
            warnings += notes
    times = [nav.time_s if nav.time_s is not None else np.full(len(i), np.nan)
             for (_, _, nav, _), i in zip(parts, ids)]
    block = None
    if all(b is not None for _, b, _, _ in parts):
        block = np.concatenate([np.full(len(i), b) for i, (_, b, _, _) in zip(ids, parts)])
    for _, _, nav, _ in parts:
        warnings += list(nav.warnings)
    return NavigationInput(
        image_id=np.concatenate(ids), nav_llh=np.concatenate(llh),
        rph_rad=np.concatenate([nav.rph_rad for _, _, nav, _ in parts]),
        time_s=np.concatenate(times), block=block), warnings


def _trajectory_dt(block, dt: float | None) -> float:
    """The ``dt`` the loader adds to the event times (trajectory formats only)."""
    return float(dt) if dt is not None and block.navigation["format"] in TRAJECTORY_FORMATS \
        else 0.0


def _at_of_blocks(project: Project) -> tuple[list, list[np.ndarray]]:
    """Each block's AT records (``(block id, ATRecords)``) and its ids, those found in
    more than one block named ``BLOCK/ID`` as the loader does."""
    from .loader import read_project_at  # (heights in metres, as the loader reads them)

    recs = [(block.id, read_project_at(project, block)) for block in project.blocks]
    ids = [r.image_id.astype(str) for _, r in recs]
    if len(recs) > 1:
        uniq, counts = np.unique(np.concatenate(ids), return_counts=True)
        shared = uniq[counts > 1]
        ids = [np.where(np.isin(i, shared), np.char.add(f"{b}/", i), i)
               for i, (b, _) in zip(ids, recs)]
    return recs, ids


def project_at_cameras(project: Project) -> tuple[np.ndarray, np.ndarray]:
    """Ids (as :func:`project_at` names them) and the camera of each image of a rig
    project's AT (io/rig_assign.py)."""
    recs, ids = _at_of_blocks(project)
    return np.concatenate(ids), np.concatenate([r.camera for _, r in recs]).astype(str)


def project_at(project: Project) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Ids, projection centres and omega, phi, kappa of the project's AT (all blocks).

    Ids found in more than one block are named ``BLOCK/ID`` as the loader does.
    """
    ids, _, xyz, opk = project_at_blocks(project)
    return ids, xyz, opk


def project_at_blocks(project: Project
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`project_at` with the block id of each image: ids, blocks, centres, angles."""
    recs, ids = _at_of_blocks(project)
    blocks = np.concatenate([np.full(len(i), b, dtype=object) for i, (b, _) in zip(ids, recs)])
    return (np.concatenate(ids), blocks.astype(str),
            np.concatenate([r.xyz_m for _, r in recs]),
            np.concatenate([r.opk_rad for _, r in recs]))


def _frame_of(project: Project, calibration: dict, frame: str | None, origin=None):
    settings = project.settings().frame
    frame = frame or "grid"
    origin = tuple(origin) if origin is not None else settings.ltp_origin_deg
    if origin is None and isinstance(calibration, dict) and calibration.get("ltp_origin"):
        o = calibration["ltp_origin"]
        origin = (float(o[0]), float(o[1]), float(o[2]) if len(o) > 2 else 0.0)
    if frame == "grid" and not parse_crs(project.crs).is_projected:
        raise ValueError(f"crs {project.crs} is not projected: use --frame ltp")
    if frame == "ltp" and origin is None:
        raise ValueError("frame 'ltp' needs an origin: set at.ltp_origin in the project "
                         "(or give --ltp-origin LAT LON H)")
    return frame, origin


#: Lever arms (m) and mounting elements closer than this count as the same.
LEVER_TOLERANCE_M = 1e-4
MOUNTING_TOLERANCE = 1e-6
FOCAL_TOLERANCE_MM = 1e-3


def _vec(v) -> str:
    return "[" + ", ".join(f"{float(x):g}" for x in np.ravel(v)) + "]"


def _matrix_text(m) -> str:
    return "[" + ", ".join(_vec(r) for r in np.asarray(m, float)) + "]"


def calibration_for_project(project: Project, calibration: dict | CalibrationParameters,
                            source: str | os.PathLike | None = None,
                            ) -> tuple[CalibrationParameters, list[str]]:
    """The parameters georef applies to ``project`` and the warnings that go with them.

    The calibration file's lever arms and mounting where it gives them, else the
    project's (a boresight-only certificate); warnings for each substitution, for
    values that differ between the two, and for a calibration of another project or
    camera (name, CRS, focal length). ``source`` names the file in messages.
    """
    warnings: list[str] = []
    if isinstance(calibration, CalibrationParameters):
        cal, calib = calibration, {}
    else:
        calib = calibration
        cal = CalibrationParameters.from_dict(calib, source)  # validates it
    settings = project.settings()
    raw_lever = project.data.get("lever_arm")
    raw_lever = raw_lever if isinstance(raw_lever, dict) else {}
    given = {"camera_m": cal.lever_camera_m, "gnss_antenna_m": cal.lever_gnss_m}
    own = {"camera_m": np.asarray(settings.lever_camera_m, float),
           "gnss_antenna_m": np.asarray(settings.lever_gnss_m, float)}
    taken = [k for k in given if given[k] is None and k in raw_lever]
    if taken:
        warnings.append("the calibration file gives no " + " or ".join(
            f"lever_arm.{k}" for k in taken) + ": the project's are applied (" + ", ".join(
            f"{k} {_vec(own[k])}" for k in taken) + " m)")
    neither = [k for k in given if given[k] is None and k not in raw_lever]
    if neither:
        warnings.append("neither the calibration file nor the project gives " + " or ".join(
            f"lever_arm.{k}" for k in neither) + ": zero applied; check the lever arms")
    for key, value in given.items():
        if value is not None and key in raw_lever:
            diff = float(np.max(np.abs(value - own[key])))
            if diff > LEVER_TOLERANCE_M:
                warnings.append(
                    f"the calibration's lever_arm.{key} {_vec(value)} differs from the "
                    f"project's {_vec(own[key])} by up to {diff:.3f} m: the calibration's "
                    "is applied (its boresight was estimated with it); check which is right")
    project_mounting = np.asarray(settings.mounting, float)
    if not cal.mounting_given:
        warnings.append("the calibration file gives no mounting: the project's "
                        + ("" if "mounting" in project.data else "(default) ")
                        + f"mounting {_matrix_text(project_mounting)} is applied")
    elif np.max(np.abs(cal.mounting - project_mounting)) > MOUNTING_TOLERANCE:
        warnings.append(f"the calibration's mounting {_matrix_text(cal.mounting)} differs "
                        f"from the project's {_matrix_text(project_mounting)}: the "
                        "calibration's is applied (its boresight is relative to it); check "
                        "that the calibration is of this installation")
    cal = cal.with_installation(
        own["camera_m"] if "camera_m" in raw_lever else np.zeros(3),
        own["gnss_antenna_m"] if "gnss_antenna_m" in raw_lever else np.zeros(3),
        project_mounting)
    warnings += _other_project(project, calib)
    return cal, warnings


def _other_project(project: Project, calib: dict) -> list[str]:
    """Warnings when the calibration names another project, CRS or camera."""
    out = []
    name = calib.get("project")
    if name is not None and name != project.name:
        out.append(f"the calibration is of project {name!r}, this is {project.name!r}: "
                   "check that it belongs to this aircraft and camera")
    crs = calib.get("crs")
    if crs is not None and crs != project.crs and parse_crs(crs) != parse_crs(project.crs):
        out.append(f"the calibration was computed in CRS {crs}, the project is in "
                   f"{project.crs}: check that it belongs to this project")
    cam = (calib.get("camera") or {}).get("focal_length_mm")
    own_camera = project.data.get("camera")
    own = own_camera.get("focal_length_mm") if isinstance(own_camera, dict) else None
    if cam is not None and own is not None and abs(float(cam) - float(own)) > \
            FOCAL_TOLERANCE_MM:
        out.append(f"the calibration's camera.focal_length_mm {float(cam):g} differs from "
                   f"the project's {float(own):g}: a calibration of another camera?")
    return out


def _check_options(project: Project, frame: str | None, ltp_origin_deg,
                   navigation_paths: list | None, events_paths: list | None) -> None:
    """Refuse the options georef would ignore (messages name the CLI option)."""
    if ltp_origin_deg is not None and (frame or "grid") != "ltp":
        raise ValueError("--ltp-origin: only used with --frame ltp (the grid frame has no "
                         "origin)")
    events = list(events_paths or [])
    if not navigation_paths:
        if events:
            raise ValueError("--events: only used with --navigation, one events file per "
                             "navigation file (the project's own events are its "
                             "navigation.events)")
        return
    fmt = project.blocks[0].navigation["format"]
    if fmt in TRAJECTORY_FORMATS:
        if len(events) != len(navigation_paths):
            raise ValueError(f"--events: {len(events)} events file(s) for "
                             f"{len(navigation_paths)} --navigation file(s) of format "
                             f"'{fmt}': give one per navigation file, in the same order")
    elif events:
        raise ValueError(f"--events: the project's navigation format '{fmt}' has one record "
                         "per image; events files are only read with the trajectory formats "
                         "(" + ", ".join(sorted(TRAJECTORY_FORMATS)) + ")")


def georef_project(
    project: Project,
    calibration: dict,
    *,
    frame: str | None = None,
    ltp_origin_deg: tuple[float, float, float] | None = None,
    apply_shifts: bool = False,
    navigation_paths: list | None = None,
    events_paths: list | None = None,
    sigma_position_m=None,
    sigma_attitude_deg=None,
    check: bool = True,
    source: str | os.PathLike | None = None,
    apply_time_delay: bool = False,
) -> GeorefRun:
    """Georeference a project's images (or other flights') with a calibration.

    ``frame`` is ``"grid"`` (default) or ``"ltp"`` (at ``ltp_origin_deg``, else the
    project's ``at.ltp_origin``, else the calibration's). Sigmas: the arguments, else the project's
    ``navigation.sigma_position_m`` / ``sigma_attitude_deg``, else the defaults of
    :mod:`dgcalib_gui.core.georef`. With ``check`` and the project's own
    navigation, the check against the project's AT is computed in the AT's frame.
    The calibration is checked (:func:`.calibration_schema.validate_calibration`,
    ``source`` naming its file) and completed from the project
    (:func:`calibration_for_project`, whose warnings come first in the result's).
    ``apply_time_delay``: the calibration's ``system.time_delay_s`` is applied to the
    navigation (:mod:`.apply_time_delay`; a positive ``dt``, the exposure after the
    logged time; the net correction, offset at calibration + ``dt`` - the project's
    ``navigation.time_offset_s``, is added to the event times, or per-image positions
    are moved by ``v`` times it within the project's strips).

    Raises
    ------
    ValueError
        An option that would be ignored (the message names the CLI option).
    InputError
        A bad calibration or input file.
    """
    _check_options(project, frame, ltp_origin_deg, navigation_paths, events_paths)
    cal, warnings = calibration_for_project(project, calibration, source)
    frame, origin = _frame_of(project, calibration, frame, ltp_origin_deg)
    delays = None
    if apply_time_delay:
        from .apply_time_delay import time_delay_plan

        plan = time_delay_plan(calibration, source, project)  # the net correction per block
        delays = plan.delays
        warnings += plan.warnings + plan.applied
    nav, nav_warnings = project_navigation(project, navigation_paths, events_paths, delays)
    warnings += nav_warnings
    s_pos, s_att = _sigmas(project, sigma_position_m, sigma_attitude_deg)
    kw = dict(crs=project.crs, apply_shifts=apply_shifts, sigma_position_m=s_pos,
              sigma_attitude_deg=s_att)
    eo = georef_images(project, calibration, nav, cal, warnings, frame=frame,
                       ltp_origin_deg=origin, **kw)  # a rig: each image's head
    result = None
    if check and not navigation_paths:
        same = frame == project.at["frame"] and ltp_origin_deg is None
        result = check_project(project, calibration, apply_shifts=apply_shifts, nav=nav,
                               cal=cal, eo=eo if same else None)
        result.warnings = list(warnings)
    return GeorefRun(eo, result, warnings)


def check_project(project: Project, calibration: dict, *, apply_shifts: bool = False,
                  nav: NavigationInput | None = None, cal: CalibrationParameters | None = None,
                  eo: ExteriorOrientation | None = None,
                  source: str | os.PathLike | None = None) -> GeorefCheck:
    """Georef minus AT for the project's own images, in the AT's frame.

    ``cal`` (from :func:`calibration_for_project`) is computed when not given; the
    check's ``warnings`` are then that function's.
    """
    warnings: list[str] = []
    if cal is None:
        cal, warnings = calibration_for_project(project, calibration, source)
    ids, xyz, opk = project_at(project)
    if eo is None:
        if nav is None:
            nav, _ = project_navigation(project)
        if project.data.get("cameras"):
            # a rig knows the head of the AT's images only; the check needs no other
            keep = np.isin(np.asarray(nav.image_id).astype(str), np.asarray(ids).astype(str))
            nav = replace(nav, **{k: None if v is None else np.asarray(v)[keep]
                                  for k, v in vars(nav).items()})
        frame, origin = _frame_of(project, calibration, project.at["frame"])
        eo = georef_images(project, calibration, nav, cal, warnings, frame=frame,
                           ltp_origin_deg=origin, crs=project.crs, apply_shifts=apply_shifts)
    result = georef_check(eo, ids, xyz, opk, shifts_applied=apply_shifts)
    result.warnings = warnings
    return result
