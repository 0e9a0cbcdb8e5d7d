"""The calibration as GIS layers: images, strips, residual vectors, navigation track.

:func:`build_layers` turns a calibration (the calibration file's content, or a fresh
run's :func:`.calibration_file.calibration_to_dict`) and its project into
:class:`~.geopackage.Layer` tables; :func:`write_layers` writes them as one
GeoPackage with a QGIS style per layer (embedded as the default, and a ``.qml``
beside the file). Layers (docs/qgis.md has every field):

``images``
    PointZ at the AT projection centre: id, strip, block, camera, time_s, used,
    outlier, forced, ex/ey/ez_deg (the image's misalignment), dE/dN/dU_m (GNSS
    minus AT projection centre, local east-north-up), along_m/across_m.
``strips``
    LineString through the strip's images in time order: the strip's boresight,
    its sigmas, mean residuals and the GNSS shift estimated for it.
``residuals``
    LineString from the AT centre towards the GNSS centre, the plan residual
    multiplied by ``scale`` (default :data:`RESIDUAL_SCALE`: 1 m drawn 1 km long).
``navigation``
    The trajectory (``sbet``, ``trajectory-text``) as lines, one sample per
    :data:`NAVIGATION_STEP_S`, split at gaps; only for trajectory navigation.

**CRS.** The project CRS. The residuals are in the local ENU frame at each image;
drawn in the grid they are turned by the meridian convergence there (``Rz(gamma)``,
as the engine's ``R_ENU^grid``); the grid scale (1 +- 0.001) is not applied to a
drawing. A project whose AT is in the tangent plane (``at.frame: "ltp"``) is
written in its projected ``crs`` too, the AT centres taken from the plane to the
ellipsoid and the grid exactly; with a geographic ``crs`` it is refused (a map in
degrees cannot show vectors in metres).

**Along/across track** (positive forward and to the right of the direction of
flight): the plan residual in the grid resolved along the strip's direction, the
chord from its first to its last image in time (file order without times); NULL
for an image in no strip or in a strip of one image. (:func:`along_across`: a small
local function until the core has one.)

**Camera**: ``"1"`` for every image (one camera per project; no camera rigs yet).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.frames import (
    Ellipsoid,
    GridFrame,
    TangentPlane,
    ecef_to_geodetic,
    navigation_to_geodetic,
    parse_crs,
)
from ..core.strips import compass
from ..errors import InputError
from . import layer_styles
from .atomic import atomic_write_text
from .geopackage import Layer, Srs, srs_of, write_geopackage
from .project import TRAJECTORY_FORMATS, Project

#: Default factor of the residual vectors (map length / residual length).
RESIDUAL_SCALE = 1000.0
#: Time between the navigation track's vertices (s) and the gap that splits it.
NAVIGATION_STEP_S = 1.0
NAVIGATION_GAP_S = 5.0
#: The camera of every image of a one-camera calibration (a rig's: images[].camera).
CAMERA = "1"
LAYER_NAMES = ("images", "strips", "residuals", "navigation")


@dataclass
class LayerSet:
    """What :func:`build_layers` makes: the layers, their CRS and what to tell."""

    layers: list[Layer]
    srs: Srs
    crs: str
    scale: float
    warnings: list[str] = field(default_factory=list)

    def layer(self, name: str) -> Layer:
        return next(la for la in self.layers if la.name == name)


def along_across(d_en: np.ndarray, azimuth_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Plan vectors ``(N, 2)`` (east, north) resolved along and across a direction.

    ``azimuth_rad`` is the direction of flight, clockwise from north, in the same
    frame as ``d_en``. Along is positive forward, across positive to the right.
    """
    s, c = np.sin(azimuth_rad), np.cos(azimuth_rad)
    return d_en[:, 0] * s + d_en[:, 1] * c, d_en[:, 0] * c - d_en[:, 1] * s


def strip_azimuth(xy: np.ndarray, time_s: np.ndarray, group: np.ndarray,
                  n_groups: int) -> np.ndarray:
    """Direction of flight (radians, clockwise from north) of each group: the chord from
    its first to its last image in time (file order where a time is not finite); NaN for
    a group of fewer than two images with finite positions."""
    ok = np.isfinite(xy).all(axis=1) & (group >= 0)
    idx = np.flatnonzero(ok)
    out = np.full(n_groups, np.nan)
    if not idx.size:
        return out
    t = time_s[idx]
    key = t if np.isfinite(t).all() else idx.astype(float)
    order = idx[np.lexsort((idx, key, group[idx]))]
    g = group[order]
    first = np.r_[True, g[1:] != g[:-1]]
    last = np.r_[g[1:] != g[:-1], True]
    d = xy[order[last]] - xy[order[first]]
    az = np.arctan2(d[:, 0], d[:, 1])
    az[np.all(d == 0, axis=1)] = np.nan
    out[g[first]] = az
    return out


# ------------------------------------------------------------------ positions


def _at_positions(project: Project) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Ids (named as the loader names them), block ids and the AT centres of every block."""
    from .eo_export import project_at_blocks

    ids, blocks, xyz, _ = project_at_blocks(project)
    return ids, blocks, xyz


def layer_grid(project: Project) -> GridFrame:
    crs = parse_crs(project.crs)
    if not crs.is_projected:
        raise InputError(project.path, f"crs {project.crs} is not projected: the layers are "
                         "drawn in the project CRS and a map in degrees cannot show the "
                         "residual vectors in metres; give the project a projected crs")
    return GridFrame(project.crs)


def _to_grid(project: Project, grid: GridFrame, xyz: np.ndarray):
    """AT centres in the grid (E, N, h) and the meridian convergence there (rad)."""
    at = project.at
    if at["frame"] == "ltp":
        o = at["ltp_origin"]
        ell = Ellipsoid.of_crs(grid.crs)
        plane = TangentPlane.from_degrees(o[0], o[1], o[2] if len(o) > 2 else 0.0, ell=ell)
        llh = ecef_to_geodetic(plane.to_ecef(xyz), ell)
        en = grid.from_geodetic(llh[:, 0], llh[:, 1])
        xyz = np.column_stack([en, llh[:, 2]])
        lat, lon = llh[:, 0], llh[:, 1]
    else:
        lat, lon = grid.to_geodetic(xyz[:, :2])
    return xyz, grid.convergence(lat, lon)


# ------------------------------------------------------------------ the layers


def _image_columns(images) -> dict[str, np.ndarray]:
    """The calibration's per-image records as columns, the values of the calibration file
    (rounded as it writes them; NaN for null). The columns of a fresh run's
    :class:`~.calibration_file.ImageRecords` are taken whole; a file's list of dicts is
    read record by record (its JSON was parsed so anyway)."""
    from .calibration_file import ImageRecords

    if isinstance(images, ImageRecords):
        angles, pc = images._columns(0, len(images))
        return {"id": images.image_id.astype(str), "strip": images.strip.astype(str),
                "time": np.where(np.isfinite(images.time_s), images.time_s, np.nan),
                "used": images.used.copy(), "outlier": images.outlier.copy(),
                "angles_deg": angles, "pc_residual_m": pc,
                "camera": None if images.camera is None else images.camera.astype(str)}

    def vectors(key):
        return np.array([[np.nan if v is None else v for v in r[key]] for r in images],
                        dtype=float).reshape(len(images), 3)

    return {"id": np.array([str(r["id"]) for r in images], dtype=str),
            "strip": np.array([str(r["strip"]) for r in images], dtype=str),
            "time": np.array([np.nan if r["time"] is None else r["time"] for r in images],
                             dtype=float),
            "used": np.array([bool(r["used"]) for r in images], dtype=bool),
            "outlier": np.array([bool(r["outlier"]) for r in images], dtype=bool),
            "angles_deg": vectors("angles_deg"), "pc_residual_m": vectors("pc_residual_m"),
            "camera": np.array([str(r["camera"]) for r in images], dtype=str)
            if images and "camera" in images[0] else None}  # (a rig's)


def _same_crs(a: str, b: str) -> bool:
    try:
        return parse_crs(a) == parse_crs(b)
    except Exception:  # an unreadable CRS text: not the same
        return False


def build_layers(project: Project, calibration: dict, scale: float = RESIDUAL_SCALE,
                 navigation: bool = True, source: str | None = None) -> LayerSet:
    """The layers of a calibration of ``project`` (see the module docstring).

    Raises
    ------
    InputError
        A project CRS that is not projected, an input that cannot be read, or a
        calibration none of whose images is in the project (``source``: its file).
    """
    if not (np.isfinite(scale) and scale > 0):
        raise ValueError(f"the residual scale must be a positive number, got {scale}")
    grid = layer_grid(project)
    warnings: list[str] = []
    cols = _image_columns(calibration.get("images") or [])
    ids = cols["id"]
    n = len(ids)
    at_ids, at_blocks, at_xyz = _at_positions(project)
    at_xyz, gamma_at = _to_grid(project, grid, np.asarray(at_xyz, float))
    # the calibration's images in the AT (ids as the loader names them)
    order = np.argsort(at_ids, kind="stable")
    pos = np.clip(np.searchsorted(at_ids[order], ids), 0, max(len(at_ids) - 1, 0))
    hit = (at_ids[order][pos] == ids) if len(at_ids) else np.zeros(n, bool)
    row = np.where(hit, order[pos] if len(at_ids) else 0, -1)
    if n and not hit.any():
        raise InputError(source, f"none of its {n} image(s) is in the AT of "
                         f"{project.path or 'the project'} (e.g. {ids[0]}): not this "
                         "project's calibration")
    calib_crs = calibration.get("crs")
    if calib_crs and not _same_crs(calib_crs, project.crs):
        warnings.append(f"the calibration was computed in {calib_crs}, the project is in "
                        f"{project.crs}: is the calibration of this project?")
    if (~hit).any():
        missing = ids[~hit]
        warnings.append(f"{missing.size} image(s) of the calibration are not in the project's "
                        f"AT (e.g. {missing[0]}): their geometry is NULL; is the calibration "
                        "of this project?")
    xyz = np.full((n, 3), np.nan)
    xyz[hit] = at_xyz[row[hit]]
    gamma = np.full(n, np.nan)
    gamma[hit] = gamma_at[row[hit]]
    strips = list(calibration.get("strips") or [])
    strip_ids = [str(s["id"]) for s in strips]
    index_of = {s: i for i, s in enumerate(strip_ids)}
    strip = cols["strip"]
    uniq, inverse = np.unique(strip, return_inverse=True)
    group = np.array([index_of.get(str(u), -1) for u in uniq], dtype=np.intp)[inverse] \
        if n else np.zeros(0, np.intp)
    strip_block = {str(s["id"]): s.get("block") or None for s in strips}
    block = np.full(n, None, dtype=object)
    block[hit] = at_blocks[row[hit]]
    time_s, angles, d_enu = cols["time"], cols["angles_deg"], cols["pc_residual_m"]
    c, s = np.cos(gamma), np.sin(gamma)
    d_grid = np.column_stack([c * d_enu[:, 0] - s * d_enu[:, 1],
                              s * d_enu[:, 0] + c * d_enu[:, 1]])
    azimuth = strip_azimuth(xyz[:, :2], time_s, group, len(strips))
    az_img = np.where(group >= 0, azimuth[np.maximum(group, 0)] if len(strips) else np.nan,
                      np.nan)
    along, across = along_across(d_grid, az_img)
    settings = project.settings()
    forced = np.isin(ids, np.array([str(i) for i in settings.exclude + settings.include],
                                   dtype=str))
    used, outlier = cols["used"], cols["outlier"]
    common = {"id": ids, "strip": strip, "block": block, "used": used, "outlier": outlier,
              "forced": forced, "dE_m": d_enu[:, 0], "dN_m": d_enu[:, 1],
              "dU_m": d_enu[:, 2]}
    images_layer = Layer(
        "images", "POINT", True, xyz,
        [("id", "text"), ("strip", "text"), ("block", "text"), ("camera", "text"),
         ("time_s", "real"), ("used", "bool"), ("outlier", "bool"), ("forced", "bool"),
         ("ex_deg", "real"), ("ey_deg", "real"), ("ez_deg", "real"), ("dE_m", "real"),
         ("dN_m", "real"), ("dU_m", "real"), ("along_m", "real"), ("across_m", "real")],
        {**common, "camera": np.full(n, CAMERA, dtype=object) if cols["camera"] is None
         else cols["camera"].astype(object), "time_s": time_s,
         "ex_deg": angles[:, 0], "ey_deg": angles[:, 1], "ez_deg": angles[:, 2],
         "along_m": along, "across_m": across},
        description="AT projection centres with the per-image misalignment and "
        "GNSS - AT residuals (dgcalib)", style_qml=layer_styles.images_qml())
    end = xyz[:, :2] + scale * d_grid
    residuals_layer = Layer(
        "residuals", "LINESTRING", False, np.stack([xyz[:, :2], end], axis=1),
        [("id", "text"), ("strip", "text"), ("block", "text"), ("used", "bool"),
         ("outlier", "bool"), ("forced", "bool"), ("dE_m", "real"), ("dN_m", "real"),
         ("dU_m", "real"), ("plan_m", "real"), ("scale", "real")],
        {**common, "plan_m": np.hypot(d_enu[:, 0], d_enu[:, 1]),
         "scale": np.full(n, float(scale))},
        description=f"GNSS - AT projection-centre residuals in plan, drawn x{scale:g} "
        "(dgcalib)", style_qml=layer_styles.residuals_qml())
    layers = [images_layer, _strips_layer(calibration, strips, xyz, time_s, group, azimuth,
                                          strip_block),
              residuals_layer]
    if navigation:
        nav = _navigation_layer(project, grid, warnings)
        if nav is not None:
            layers.append(nav)
    return LayerSet(layers, srs_of(project.crs), project.crs, float(scale), warnings)


def _shifts_by_strip(calibration: dict, strips: list[dict]) -> dict[str, dict]:
    """The GNSS shift that applies to each strip (per strip, per block, or common)."""
    system = calibration.get("system") or {}
    shifts = {str(s["id"]): s for s in system.get("shifts") or []}
    model = system.get("shift_model")
    out = {}
    for s in strips:
        sid = str(s["id"])
        key = {"strip": sid, "strip-drift": sid, "block": str(s.get("block") or "")}.get(
            model, None)
        hit = shifts.get(key) if key is not None else (next(iter(shifts.values()))
                                                       if len(shifts) == 1 else None)
        if hit is not None:
            out[sid] = hit
    return out


def _strips_layer(calibration, strips, xyz, time_s, group, azimuth, strip_block) -> Layer:
    k = len(strips)
    lines = []
    has = np.isfinite(xyz[:, :2]).all(axis=1) & (group >= 0)
    idx = np.flatnonzero(has)
    t = time_s[idx] if np.isfinite(time_s[idx]).all() else idx.astype(float)
    order = idx[np.lexsort((idx, t, group[idx]))]
    bounds = np.searchsorted(group[order], np.arange(k + 1))
    for i in range(k):
        lines.append(xyz[order[bounds[i]:bounds[i + 1]], :2])
    shifts = _shifts_by_strip(calibration, strips)

    def col(key, j=None, src=strips):
        vals = [s.get(key) if j is None else (s.get(key) or [None] * 3)[j] for s in src]
        return np.array([np.nan if v is None else v for v in vals], float)

    def shift_col(key, j):
        vals = []
        for s in strips:
            sh = shifts.get(str(s["id"]))
            v = None if sh is None or sh.get(key) is None else sh[key][j]
            vals.append(np.nan if v is None else v)
        return np.array(vals, float)

    state = [("disabled" if not s.get("enabled", True) else "forced" if s.get("forced")
              else "gross" if s.get("gross") else "on") for s in strips]
    az_deg = np.mod(np.degrees(azimuth), 360.0)
    fields = [("id", "text"), ("block", "text"), ("direction", "text"),
              ("azimuth_deg", "real"), ("heading_deg", "real"), ("n", "int"),
              ("n_used", "int"), ("used", "bool"), ("state", "text")]
    columns: dict = {
        "id": [str(s["id"]) for s in strips],
        "block": [strip_block.get(str(s["id"])) for s in strips],
        "direction": [compass(a) or None for a in az_deg.tolist()],
        "azimuth_deg": az_deg, "heading_deg": col("heading_deg"),
        "n": [s.get("n_images") for s in strips], "n_used": [s.get("n_used") for s in strips],
        "used": [st in ("on", "forced") for st in state], "state": state}
    for j, a in enumerate(("ex", "ey", "ez")):
        fields.append((f"{a}_deg", "real"))
        columns[f"{a}_deg"] = col(f"{a}_deg")
    for j, a in enumerate(("ex", "ey", "ez")):
        fields.append((f"sigma_{a}_deg", "real"))
        columns[f"sigma_{a}_deg"] = col("sigma_deg", j)
    for j, a in enumerate(("dE", "dN", "dU")):
        fields += [(f"mean_{a}_m", "real"), (f"std_{a}_m", "real")]
        columns[f"mean_{a}_m"] = col("pc_mean_m", j)
        columns[f"std_{a}_m"] = col("pc_std_m", j)
    for j, a in enumerate(("dE", "dN", "dU")):
        fields += [(f"shift_{a}_m", "real"), (f"sigma_shift_{a}_m", "real")]
        columns[f"shift_{a}_m"] = shift_col("value_m", j)
        columns[f"sigma_shift_{a}_m"] = shift_col("sigma_m", j)
    return Layer("strips", "LINESTRING", False, lines, fields, columns,
                 description="strips through their images in time order, with their "
                 "boresight, sigmas, mean residuals and GNSS shifts (dgcalib)",
                 style_qml=layer_styles.strips_qml())


def _navigation_layer(project: Project, grid: GridFrame, warnings: list[str]) -> Layer | None:
    from .loader import _navigation_height_unit
    from .trajectory import read_trajectory

    lines, cols = [], {"block": [], "t_start_s": [], "t_end_s": [], "n_samples": []}
    for block in project.blocks:
        nav = block.navigation
        if nav["format"] not in TRAJECTORY_FORMATS:
            continue
        unit, why = _navigation_height_unit(block)
        traj = read_trajectory(block.navigation_path, nav["format"], nav["angle_unit"],
                               nav["columns"], parse_crs(nav["crs"]).is_geographic,
                               unit, why, f"{block.prefix}navigation", nav["crs"])
        t = traj.time_s
        if not t.size:
            continue
        take = np.flatnonzero(np.r_[True, np.diff(np.floor((t - t[0]) / NAVIGATION_STEP_S))
                                    > 0])
        take = np.unique(np.r_[take, t.size - 1])
        samples = traj.take(take)
        llh = navigation_to_geodetic(samples.position, nav["crs"], project.crs)
        en = grid.from_geodetic(llh[:, 0], llh[:, 1])
        ok = np.isfinite(en).all(axis=1)
        en, tt = en[ok], t[take][ok]
        cut = np.flatnonzero(np.diff(tt) > NAVIGATION_GAP_S) + 1
        for a, b in zip(np.r_[0, cut], np.r_[cut, len(tt)]):
            if b - a < 2:
                continue
            lines.append(en[a:b])
            first, last = np.searchsorted(t, [tt[a], tt[b - 1]])
            cols["block"].append(block.id)
            cols["t_start_s"].append(float(tt[a]))
            cols["t_end_s"].append(float(tt[b - 1]))
            cols["n_samples"].append(int(last - first + 1))
    if not lines:
        return None
    return Layer("navigation", "LINESTRING", False, lines,
                 [("block", "text"), ("t_start_s", "real"), ("t_end_s", "real"),
                  ("n_samples", "int")], cols,
                 description=f"trajectory track, one vertex per {NAVIGATION_STEP_S:g} s, "
                 f"split at gaps over {NAVIGATION_GAP_S:g} s (dgcalib)",
                 style_qml=layer_styles.navigation_qml())


# ------------------------------------------------------------------ calibrate, write


def calibration_of(project: Project, progress: Callable | None = None,
                   is_cancelled: Callable | None = None) -> tuple[dict, list[str]]:
    """A fresh calibration of ``project`` as the calibration file's content, and the
    loader's warnings."""
    from ..core.calibration import calibrate
    from .calibration_file import calibration_to_dict
    from .loader import load_project_data

    settings = project.settings()
    data = load_project_data(project)
    result = calibrate(data.obs, settings, progress=progress, is_cancelled=is_cancelled)
    unmatched = (data.report.at_only, data.report.navigation_only)
    return (calibration_to_dict(result, settings, project.name, unmatched),
            list(data.report.warnings))


def style_path(gpkg: str | os.PathLike, layer: str) -> Path:
    """The QML file of a layer beside the GeoPackage: ``OUT.gpkg`` -> ``OUT.images.qml``."""
    p = Path(gpkg)
    return p.with_name(f"{p.stem}.{layer}.qml")


def write_layers(path: str | os.PathLike, layer_set: LayerSet) -> list[Path]:
    """Write the GeoPackage and the layers' QML files beside it; the files written."""
    write_geopackage(path, layer_set.layers, layer_set.srs)
    written = [Path(path)]
    for la in layer_set.layers:
        if la.style_qml:
            q = style_path(path, la.name)
            atomic_write_text(q, la.style_qml)
            written.append(q)
    return written
