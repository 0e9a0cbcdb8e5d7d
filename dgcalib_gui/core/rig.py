"""Multi-camera rigs: one IMU and one antenna, several heads (issue 19).

Each head ``c`` has its nominal mounting ``M_c`` and lever arm ``l_cam,c``; per
image ``R(e_i) = (R_b^m)^T R_c^m M_c^T`` with the image's own head, and
``PC_nav = P_nav + R_b^e (l_cam,c - l_gnss)``. :func:`calibrate_rig` (called by
:func:`.calibration.calibrate` when ``settings.cameras`` is not empty):

1. the frames once for all images, each with its head's lever arm;
2. the strips once, on all images: the flight's strips, shared by the heads;
3. per head (a loop over the heads, whole arrays inside), the one-camera
   calibration on that head's images with its mounting and the flight's strips:
   its per-image misalignments, its outlier rule (scale from its own images,
   medians per strip), its boresight and sigma, and per strip (the paper's
   Fig. 5), its gross strips and plausibility checks;
4. the system estimate once, on the used images of all enabled heads: the GNSS
   shift model (common / block / strip / strip-drift) shared by all heads (one
   antenna), a lever-arm error ``dl_c`` per head (:mod:`.system_rig`);
5. the rig check (:mod:`.rig_check`) and a mounting check per head.

What the top-level fields of the result mean for a rig: see
``/docs`` or the ``CalibrationResult`` notes in :func:`calibrate_rig`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from . import along_track
from .boresight import grouped_mean_std
from .diagnostics import Diagnostic, ImplausibleInput
from .geometry import Observations, compute_geometry
from .rig_check import RelativeRotation, RigCheck, check_mounting, deviation_of, rig_check
from .rotations import is_rotation, wrap_rad, xyz_to_matrix
from .system import DriftEstimate, Parameter, StripConsistency, SystemSettings
from .system_rig import estimate_rig_system
from .time_delay import (
    describe_velocity,
    exposure_velocity,
    pass_progress,
    reoriented,
    strip_level_note,
)

__all__ = ["CameraResult", "CameraSettings", "RelativeRotation", "RigCheck", "calibrate_rig",
           "camera_indices", "rig_geometry", "validate_cameras"]

#: Diagnostics of a head's own run that concern the head (prefixed with it); the
#: others concern the flight and are kept once.
_PER_HEAD_CODES = ("large-misalignment", "gimbal-lock", "image-scatter", "strip-gross",
                   "strip-forced", "strips-disagree", "angle-unit")


#: a head with fewer used images than this gets a note that its sigma rests on few
#: degrees of freedom
FEW_IMAGES = 5


@dataclass
class CameraSettings:
    """One head of a rig.

    ``mounting``: the nominal ``M`` of this head (``R_c^b = Rx(ex) Ry(ey) Rz(ez) M``);
    ``lever_camera_m``: IMU centre to this head's projection centre (body frame, m).
    """

    id: str
    mounting: np.ndarray
    lever_camera_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    focal_length_mm: float | None = None


@dataclass
class CameraResult:
    """One head's calibration (angles in radians; NaN unknown: written as null).

    ``strips`` are this head's per-strip estimates (same ids and order as the result's
    strips); ``lever_arm`` its ``dl`` (given minus true, body frame), estimated with
    the shifts shared by all heads ([] when not estimated).
    """

    id: str
    index: int
    mounting: np.ndarray
    lever_camera_m: np.ndarray
    focal_length_mm: float | None
    enabled: bool
    n_images: int
    n_used: int
    angles_rad: np.ndarray
    sigma_rad: np.ndarray
    R_c_b: np.ndarray
    n_outliers: int = 0
    outlier_threshold: float = float("nan")
    outlier_scale: np.ndarray = field(default_factory=lambda: np.full(6, np.nan))
    strips: list = field(default_factory=list)
    blocks: list = field(default_factory=list)
    lever_arm: list[Parameter] = field(default_factory=list)
    boresight_drift: list[DriftEstimate] = field(default_factory=list)
    strip_consistency: StripConsistency | None = None
    notes: list[str] = field(default_factory=list)
    diagnostics: list[Diagnostic] = field(default_factory=list)
    iterations: int = 0


def validate_cameras(cameras: list[CameraSettings]) -> None:
    """Refuse a head whose mounting is not a rotation, a lever arm that is not three
    finite numbers, an empty or repeated id (``ValueError`` naming ``cameras[i]``)."""
    seen: set[str] = set()
    for i, cam in enumerate(cameras):
        where = f"cameras[{i}] (id {cam.id!r})"
        if not isinstance(cam.id, str) or not cam.id:
            raise ValueError(f"cameras[{i}]: the id must be a non-empty text")
        if cam.id in seen:
            raise ValueError(f"{where}: the id is given twice")
        seen.add(cam.id)
        M = np.asarray(cam.mounting, dtype=float)
        if M.shape != (3, 3):
            raise ValueError(f"{where}: mounting must be a 3x3 matrix, got shape {M.shape}")
        if not is_rotation(M):
            det = float(np.linalg.det(M)) if np.isfinite(M).all() else float("nan")
            raise ValueError(f"{where}: mounting is not a rotation (orthonormal with "
                             f"determinant +1; determinant {det:.6g}): check cameras[{i}]."
                             "mounting")
        lever = np.asarray(cam.lever_camera_m, dtype=float)
        if lever.shape != (3,) or not np.isfinite(lever).all():
            raise ValueError(f"{where}: the lever arm must be three finite numbers (m)")


def camera_indices(obs: Observations, ids: list[str]) -> np.ndarray:
    """Index into ``ids`` of each image's camera (``ValueError`` naming unknown ones)."""
    if obs.camera is None:
        raise ValueError("a project with cameras needs the camera of every image "
                         "(at.columns.camera, at.files or at.camera_pattern)")
    cam = np.asarray(obs.camera).astype(str)
    uniq, inv = np.unique(cam, return_inverse=True)
    position = {c: i for i, c in enumerate(ids)}
    unknown = [str(u) for u in uniq if str(u) not in position]
    if unknown:
        first = obs.image_id[np.isin(cam, unknown)][:3].tolist()
        raise ValueError(f"camera(s) {', '.join(unknown[:5])} of image(s) {', '.join(first)} "
                         f"not in cameras ({', '.join(ids)})")
    return np.array([position[str(u)] for u in uniq], dtype=np.intp)[inv].reshape(-1) \
        if cam.size else np.zeros(0, np.intp)


def _head_diagnostic(d: Diagnostic, index: int, cam_id: str) -> Diagnostic:
    """A head's own finding, naming the head and its project keys."""
    check = d.check
    if check.startswith("mounting"):
        check = f"cameras[{index}].mounting" + check[len("mounting"):]
    return replace(d, message=f"camera {cam_id}: {d.message}", check=check)


def rig_geometry(obs: Observations, settings, camera_index: np.ndarray | None = None,
                 geometry=None):
    """The frames of a rig's images, each with its head's lever arm; ``geometry`` itself
    when it was computed with those (``Geometry.lever_m``), else computed anew (a
    geometry of one lever arm for all images is not a rig's)."""
    cams = settings.cameras
    if camera_index is None:
        camera_index = camera_indices(obs, [c.id for c in cams])
    levers = np.array([np.asarray(c.lever_camera_m, float) for c in cams])[camera_index]
    lever = levers - np.asarray(settings.lever_gnss_m, float)
    if geometry is not None and geometry.lever_m is not None and \
            np.shape(geometry.lever_m) == lever.shape and np.array_equal(geometry.lever_m, lever):
        return geometry
    return compute_geometry(obs, settings.frame, levers, settings.lever_gnss_m)


def _sub_settings(settings, cam: CameraSettings, image_ids: np.ndarray):
    """The one-camera settings of a head: its mounting and lever arm, no system
    estimate of its own (the shared one is done on all heads), the project's
    exclude/include lists cut to its images, the strips switched off for all heads
    and for this one (``settings.disabled_camera_strips``)."""
    system = settings.system
    if system is not None:
        system = SystemSettings(shift="none", lever_arm=False, dc=False,
                                boresight_drift=system.boresight_drift, alpha=system.alpha,
                                time_delay="off")

    def mine(ids: list) -> list:
        arr = np.asarray([str(i) for i in ids], dtype=str)
        return arr[np.isin(arr, image_ids)].tolist() if arr.size else []
    own = [str(x) for x in settings.disabled_camera_strips.get(cam.id, [])]
    strips = settings.strips if not own else replace(
        settings.strips, disabled=list(settings.strips.disabled) + own)
    return replace(settings, mounting=np.asarray(cam.mounting, float),
                   lever_camera_m=tuple(map(float, cam.lever_camera_m)), cameras=[],
                   system=system, exclude=mine(settings.exclude), include=mine(settings.include),
                   strips=strips)


def calibrate_rig(obs: Observations, settings, progress=None, is_cancelled=None,
                  geometry=None, _first_pass=None):
    """The calibration of a rig (see the module notes); returns a ``CalibrationResult``.

    For a rig the result's per-image arrays cover all images (each angle against its
    own head's mounting; ``used``, ``outlier``, ``normalised`` from its head's rule;
    ``used`` is False for a disabled head). ``block_angles_rad``, ``block_sigma_rad``,
    ``block_n_used``, ``blocks``, ``iterations``, ``outlier_scale``,
    ``outlier_threshold`` are the reference head's; ``strips`` are the flight's strips
    with the reference head's angles, sigmas and gross flags, and ``n_images``,
    ``n_used``, ``pc_mean_m``, ``pc_std_m`` over all (enabled) heads; ``system`` is the
    joint estimate (shared shifts; ``lever_arm`` the reference head's, each head's in
    ``cameras[i].lever_arm``; drift and strip consistency the reference head's).

    The time delay (``system.time_delay``) is one ``dt`` (or one per block) shared by
    the heads (one event line); the velocities are taken head by head
    (:func:`.time_delay.exposure_velocity` on each head's images: the neighbouring
    images of a strip are the same head's), and with navigation from a trajectory the
    calibration runs twice as :func:`.calibration.calibrate` does.

    Raises
    ------
    ValueError
        Invalid cameras, an image of an unknown camera, an unknown reference, a
        reference head without images.
    """
    from .calibration import CalibrationResult, _check, assign_strips, block_indices, calibrate

    cams = list(settings.cameras)
    validate_cameras(cams)
    ids = [c.id for c in cams]
    delay = settings.system is not None and settings.system.time_delay != "off"
    two_pass = _first_pass is None and delay and obs.reorient is not None
    given_progress = progress
    if two_pass or _first_pass is not None:
        progress = pass_progress(progress, _first_pass is not None)
    ref = 0
    if settings.reference_camera is not None:
        if settings.reference_camera not in ids:
            raise ValueError(f"reference_camera {settings.reference_camera!r} is not in "
                             f"cameras ({', '.join(ids)})")
        ref = ids.index(settings.reference_camera)
    camera_index = camera_indices(obs, ids)
    n, n_cam = len(obs), len(cams)
    counts = np.bincount(camera_index, minlength=n_cam)
    if counts[ref] == 0:
        raise ValueError(f"the reference camera {ids[ref]} has no image: choose another "
                         "(reference_camera)")
    warnings: list[str] = []
    disabled = set(map(str, settings.disabled_cameras))
    if disabled - set(ids):
        warnings.append("disabled camera(s) not found: " + ", ".join(sorted(disabled - set(ids))))
    enabled = [cid not in disabled for cid in ids]
    unknown = sorted(set(map(str, settings.disabled_camera_strips)) - set(ids))
    if unknown:
        warnings.append("disabled_camera_strips: camera(s) not found: " + ", ".join(unknown))

    def step(fraction: float, text: str) -> None:
        _check(is_cancelled)
        if progress is not None:
            progress(fraction, text)

    step(0.0, "frames")
    geometry = rig_geometry(obs, settings, camera_index, geometry)
    step(0.3, "strips")
    labels, strip_ids = assign_strips(obs, settings.strips, warnings)
    for name, listed in (("exclude", settings.exclude), ("include", settings.include)):
        arr = np.asarray([str(i) for i in listed], dtype=str)
        missing = arr[~np.isin(arr, obs.image_id)] if arr.size else arr
        if missing.size:
            warnings.append(f"images.{name}: {len(missing)} id(s) not in the data: "
                            + ", ".join(missing[:10].tolist()))

    subs: list = [None] * n_cam
    rows_of = [np.flatnonzero(camera_index == c) for c in range(n_cam)]
    for c, cam in enumerate(cams):
        rows = rows_of[c]
        if rows.size == 0:
            continue
        lo, hi = 0.3 + 0.55 * c / n_cam, 0.3 + 0.55 * (c + 1) / n_cam

        def sub_progress(f: float, text: str, lo=lo, hi=hi, cid=cam.id) -> None:
            if progress is not None:
                progress(lo + (hi - lo) * f, f"camera {cid}: {text}")
        sub_obs = obs.take(rows)
        try:
            subs[c] = calibrate(sub_obs, _sub_settings(settings, cam, sub_obs.image_id),
                                sub_progress, is_cancelled, geometry.take(rows),
                                _strips=(labels[rows], list(strip_ids)))
        except ImplausibleInput as e:
            raise ImplausibleInput(_head_diagnostic(e.diagnostic, c, cam.id)) from None

    step(0.85, "rig: shared system estimate")
    angles = np.zeros((n, 3))
    normalised = np.full((n, 6), np.nan)
    flags = {k: np.zeros(n, bool) for k in ("outlier", "excluded", "included", "used",
                                              "used_in_strip")}
    strip_index = np.full(n, -1, np.intp)
    for c, sub in enumerate(subs):
        if sub is None:
            continue
        rows = rows_of[c]
        angles[rows] = sub.angles_rad
        normalised[rows] = sub.normalised
        strip_index[rows] = sub.strip_index
        for k in flags:
            flags[k][rows] = getattr(sub, k)
        if not enabled[c]:
            flags["used"][rows] = False
            flags["used_in_strip"][rows] = False
    used, used_in_strip = flags["used"], flags["used_in_strip"]
    n_strips = len(strip_ids)
    group = np.where(strip_index >= 0, strip_index, 0)
    block_ids, block_index = block_indices(obs.block, n)

    system = None
    ref_sub = subs[ref]
    if settings.system is not None and used.any():
        terrain = np.array([settings.terrain_height_m.get(b, np.nan) for b in block_ids], float)
        hag = geometry.at_height_m - terrain[block_index]
        scales = np.array([s.outlier_scale[3:] for c, s in enumerate(subs)
                           if s is not None and enabled[c]
                           and np.isfinite(s.outlier_scale[3:]).all()])
        scale = np.median(scales, axis=0) if scales.size else np.full(3, np.nan)
        velocity, source, n_gap, n_none, why = None, "", 0, 0, ""
        if delay:
            velocity, source, n_gap, n_none, why = _rig_velocity(
                obs, geometry, group, strip_index >= 0, settings, rows_of)
        system = estimate_rig_system(
            geometry.pc_residual_m, geometry.R_b_enu, obs.time_s, used, group,
            list(strip_ids) or ["-"], block_index, block_ids,
            hag if np.all(np.isfinite(terrain)) else None, scale, settings.system,
            velocity_enu_m_s=velocity, nav_sigma_enu_m=obs.nav_sigma_enu_m,
            no_velocity_reason=why, camera_index=camera_index, camera_ids=ids,
            reference_camera=ref)
        describe_velocity(system, source, n_gap, n_none, settings.strips.max_gap_s)
        if ref_sub.system is not None:
            system.boresight_drift = ref_sub.system.boresight_drift
            system.strip_consistency = ref_sub.system.strip_consistency

    # the flight's strips: the reference head's angles, all heads' counts and residuals
    sel = np.flatnonzero(used_in_strip)
    pc_mean, pc_std, _ = grouped_mean_std(geometry.pc_residual_m[sel], group[sel],
                                          max(n_strips, 1))
    n_img = np.bincount(group[strip_index >= 0], minlength=max(n_strips, 1))
    n_use = np.bincount(group[used_in_strip & (strip_index >= 0)], minlength=max(n_strips, 1))
    strips = [replace(s, n_images=int(n_img[i]), n_used=int(n_use[i]), pc_mean_m=pc_mean[i],
                      pc_std_m=pc_std[i]) for i, s in enumerate(ref_sub.strips)]
    if delay and system is not None and n_strips:  # as calibrate(): dt from the strip means
        tracks = along_track.strip_tracks(geometry.pc_at_ecef_m, obs.time_s, group,
                                          strip_index >= 0, n_strips, obs.nav_rph_rad[:, 2])
        strip_block = np.zeros(n_strips, np.intp)
        strip_block[group[strip_index >= 0]] = block_index[strip_index >= 0]
        strip_on = np.array([st.state in ("on", "forced") for st in strips], bool)
        strip_level_note(system, pc_mean[:n_strips], n_use[:n_strips], tracks, strip_block,
                         strip_on, block_ids)

    found: list[Diagnostic] = []
    cameras: list[CameraResult] = []
    seen_warnings: dict[str, int] = {}
    others = [(j, c.id, np.asarray(c.mounting, float)) for j, c in enumerate(cams)]
    for c, cam in enumerate(cams):
        sub = subs[c]
        M = np.asarray(cam.mounting, float)
        if sub is None:
            cameras.append(CameraResult(
                cam.id, c, M, np.asarray(cam.lever_camera_m, float), cam.focal_length_mm,
                enabled[c], 0, 0, np.full(3, np.nan), np.full(3, np.nan),
                np.full((3, 3), np.nan),
                lever_arm=[] if system is None else system.camera_lever_arm[c]
                if system.camera_lever_arm else [],
                notes=[f"camera {cam.id}: no image of this camera in the data: no estimate"]))
            continue  # its note goes to the warnings with every head's notes below
        head = [_head_diagnostic(d, c, cam.id) for d in sub.diagnostics
                if d.code in _PER_HEAD_CODES and d.code != "large-misalignment"]
        head += check_mounting(c, cam.id, sub.block_angles_rad, M,
                               [o for o in others if o[0] != c])
        if not any(d.code == "camera-mounting" for d in head):
            head += [_head_diagnostic(d, c, cam.id) for d in sub.diagnostics
                     if d.code == "large-misalignment"]
        found += head
        flight = {d.code for d in found}
        found += [d for d in sub.diagnostics
                  if d.code not in _PER_HEAD_CODES and d.code not in flight
                  and not (delay and d.code == "time-delay")]
        diag_text = {str(d) for d in sub.diagnostics}
        notes = []
        for w in sub.warnings:
            if w not in diag_text:
                seen_warnings[w] = seen_warnings.get(w, 0) + 1
                notes.append(f"camera {cam.id}: {w}")
        if 2 <= sub.block_n_used < FEW_IMAGES:
            notes.append(f"camera {cam.id}: only {sub.block_n_used} images used: its "
                         f"boresight sigma rests on {sub.block_n_used - 1} degree(s) of "
                         "freedom, and its outliers are hardly tested")
        a = sub.block_angles_rad
        cameras.append(CameraResult(
            cam.id, c, M, np.asarray(cam.lever_camera_m, float), cam.focal_length_mm,
            enabled[c], int(rows_of[c].size), int(sub.block_n_used), a, sub.block_sigma_rad,
            xyz_to_matrix(*a) @ M if np.isfinite(a).all() else np.full((3, 3), np.nan),
            n_outliers=int(sub.outlier.sum()), outlier_threshold=sub.outlier_threshold,
            outlier_scale=sub.outlier_scale, strips=sub.strips, blocks=sub.blocks,
            lever_arm=system.camera_lever_arm[c] if system is not None
            and system.camera_lever_arm else [],
            boresight_drift=sub.system.boresight_drift if sub.system is not None else [],
            strip_consistency=sub.system.strip_consistency if sub.system is not None else None,
            notes=notes, diagnostics=head, iterations=sub.iterations))
    # a warning every head's run gave (a disabled strip not found ...) once, plainly
    shared = {w for w, k in seen_warnings.items() if k == sum(s is not None for s in subs)}
    warnings += sorted(shared, key=list(seen_warnings).index)
    for cr in cameras:
        warnings += [w for w in cr.notes if w.split(": ", 1)[-1] not in shared]
        cr.notes = [w for w in cr.notes if w.split(": ", 1)[-1] not in shared]

    pairs = []
    for c, sub in enumerate(subs):
        if sub is None:
            pairs.append((np.zeros(0), np.zeros((0, 3))))
            continue
        u = sub.used
        pairs.append((sub.time_s[u], deviation_of(sub.angles_rad[u], sub.block_angles_rad)))
    rig = rig_check(ids, ref, enabled, [c.mounting for c in cams],
                    [cr.angles_rad for cr in cameras], [cr.sigma_rad for cr in cameras], pairs)
    note = shared_outliers(obs.time_s, obs.image_id, flags["outlier"], camera_index, ids)
    if note:
        rig.notes.append(note)
        warnings.append(note)
    warnings += [str(d) for d in found]
    step(1.0, "done")
    result = CalibrationResult(
        image_id=obs.image_id, time_s=obs.time_s, strip=labels, strip_index=strip_index,
        angles_rad=angles, pc_residual_m=geometry.pc_residual_m, outlier=flags["outlier"],
        excluded=flags["excluded"], included=flags["included"], used=used,
        used_in_strip=used_in_strip, normalised=normalised,
        block_angles_rad=ref_sub.block_angles_rad, block_sigma_rad=ref_sub.block_sigma_rad,
        block_n_used=ref_sub.block_n_used, strips=strips, method=settings.method,
        frame=settings.frame.frame, k=settings.k, outlier_threshold=ref_sub.outlier_threshold,
        outlier_scale=ref_sub.outlier_scale, iterations=ref_sub.iterations, warnings=warnings,
        block=obs.block, blocks=ref_sub.blocks, system=system, diagnostics=found,
        camera=np.asarray(obs.camera).astype(str), camera_index=camera_index, cameras=cameras,
        rig=rig)
    if _first_pass is not None:  # the second pass: attitude at t + dt
        td = system.time_delay if system is not None else None
        if td is not None:
            td.attitude_reinterpolated = True
            td.boresight_change_rad = wrap_rad(result.block_angles_rad
                                               - _first_pass.block_angles_rad)
        return result
    moved = reoriented(obs, result, block_ids, block_index) if two_pass else None
    if moved is None:
        if two_pass and given_progress is not None:
            given_progress(1.0, "done")
        return result
    return calibrate_rig(moved, settings, given_progress, is_cancelled, None,
                         _first_pass=result)


#: At most this many exposures are named by :func:`shared_outliers`.
MAX_NAMED_EXPOSURES = 5


def shared_outliers(time_s: np.ndarray, image_id: np.ndarray, outlier: np.ndarray,
                    camera_index: np.ndarray, ids: list[str]) -> str | None:
    """The exposures flagged in two or more heads, as one line (None if none).

    The heads' images of one exposure share its navigation record (same time): an
    error of the navigation attitude or position there shows in every head, an error
    of one head's AT in that head only; so an exposure flagged in several heads points
    at its navigation.
    """
    rows = np.flatnonzero(outlier & np.isfinite(time_s))
    if rows.size < 2:
        return None
    t, first, count = np.unique(time_s[rows], return_index=True, return_counts=True)
    many = np.flatnonzero(count >= 2)
    if many.size == 0:
        return None
    named = []
    for k in many[np.argsort(-count[many], kind="stable")][:MAX_NAMED_EXPOSURES]:
        heads = sorted({ids[c] for c in camera_index[rows][time_s[rows] == t[k]]},
                       key=ids.index)
        named.append(f"t = {t[k]:.3f} s ({image_id[rows[first[k]]]}: {len(heads)} heads, "
                     f"{', '.join(heads)})")
    return (f"{many.size} exposure(s) are outliers in two or more heads: "
            + "; ".join(named) + ": the heads share the navigation record of an exposure "
            "(one IMU, one antenna), so check those navigation records (attitude, position) "
            "before the heads' AT")


def _rig_velocity(obs: Observations, geometry, group: np.ndarray, in_strip: np.ndarray,
                  settings, rows_of: list[np.ndarray]):
    """:func:`.time_delay.exposure_velocity` head by head (the neighbouring images of a
    strip are the same head's; the heads' images of one exposure share its time)."""
    v = np.full((len(obs), 3), np.nan)
    sources, n_gap, n_none, why = [], 0, 0, ""
    for rows in rows_of:
        if rows.size == 0:
            continue
        vh, source, gap, none, why = exposure_velocity(
            obs.take(rows), geometry.take(rows), group[rows], in_strip[rows], settings)
        if vh is None:
            return None, "", 0, 0, why
        v[rows] = vh
        sources.append(source)
        n_gap += gap
        n_none += none
    return v, (sources[0] if len(set(sources)) == 1 else " and ".join(
        dict.fromkeys(sources))), n_gap, n_none, why
