"""The calibration as one plain function: observations + settings -> result.

:func:`calibrate` is the long task. The CLI calls it with a text progress bar
and the GUI runs it in a worker thread; both pass ``progress(fraction, text)``
and ``is_cancelled()`` hooks. It never touches files or Qt.

Steps: frames (:mod:`.geometry`), per-image misalignment (exact decomposition),
strips, the outlier rule (:mod:`.outliers`), then the block and per-strip
least-squares estimates (:mod:`.boresight`) and the per-strip projection-centre
means (the paper's s_x, s_y, s_z).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..errors import Cancelled
from . import along_track, boresight, diagnostics, parallel, strips
from .diagnostics import Diagnostic, InputDescription, RunContext
from .diagnostics_positions import check_positions
from .diagnostics_strips import assess_strips
from .diagnostics_time import check_time_delay
from .geometry import FrameSettings, Geometry, Observations, compute_geometry
from .outliers import flag_outliers
from .rotations import matrix_to_xyz, wrap_rad
from .strip_assign import (  # noqa: F401 (assign_strips, STRIP_MODES: importable from here)
    STRIP_MODES,
    _unwrapped_by_strip,
    assign_strips,
    block_indices,
)
from .system import (
    SystemResult,
    SystemSettings,
    boresight_drift,
    estimate_system,
    strip_consistency,
)
from .time_delay import (
    describe_velocity,
    exposure_velocity,
    pass_progress,
    reoriented,
    strip_level_note,
)

if TYPE_CHECKING:
    from .rig import CameraResult, CameraSettings, RigCheck

#: Scale floors of the outlier rule: angles (rad) and positions (m); only
#: noise-free data comes near them.
ANGLE_SCALE_FLOOR_RAD = 1e-8
POSITION_SCALE_FLOOR_M = 1e-5

Progress = Callable[[float, str], None]
IsCancelled = Callable[[], bool]


@dataclass
class StripSettings:
    mode: str = "auto"
    max_gap_s: float = 30.0
    max_turn_deg: float = 30.0
    strip_list: list[dict] = field(default_factory=list)
    disabled: list[str] = field(default_factory=list)
    #: strips forced into the block estimate although gross (``strips.include``)
    include: list[str] = field(default_factory=list)


@dataclass
class CalibrationSettings:
    """Everything the computation needs besides the observations."""

    frame: FrameSettings = field(default_factory=FrameSettings)
    mounting: np.ndarray = field(default_factory=lambda: boresight.M_PAPER.copy())
    lever_gnss_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    lever_camera_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    method: str = "iterated"
    k: float = 3.0
    strips: StripSettings = field(default_factory=StripSettings)
    exclude: list[str] = field(default_factory=list)
    include: list[str] = field(default_factory=list)
    system: SystemSettings = field(default_factory=lambda: SystemSettings(
        shift="strip", lever_arm=False, dc=False))
    terrain_height_m: dict[str, float] = field(default_factory=dict)
    #: what the project claims per block (angle units, navigation CRS and format),
    #: for the diagnostics' hypotheses; None: the defaults (degrees, EPSG:4979, text)
    inputs: InputDescription | None = None
    #: a rig (:mod:`.rig`): each head's mounting and lever arm; empty: one camera
    cameras: list[CameraSettings] = field(default_factory=list)
    #: the rig check's reference head (None: the first of ``cameras``)
    reference_camera: str | None = None
    #: heads switched off: their own estimate is shown, nothing shared uses them
    disabled_cameras: list[str] = field(default_factory=list)
    #: a rig's strips switched off for one head only (camera id -> strip ids): that
    #: head's images of the strip are out of its estimate and of the shared ones
    disabled_camera_strips: dict[str, list[str]] = field(default_factory=dict)

    def geometry_key(self) -> tuple:
        """What :func:`compute_geometry` depends on (to reuse it between runs)."""
        key = (self.frame, tuple(self.lever_gnss_m), tuple(self.lever_camera_m))
        if self.cameras:
            key += (tuple((c.id, tuple(map(float, c.lever_camera_m))) for c in self.cameras),)
        return key


@dataclass
class StripResult:
    id: str
    enabled: bool
    n_images: int
    n_used: int
    angles_rad: np.ndarray   # (3,) ex, ey, ez; NaN when no image is used
    sigma_rad: np.ndarray    # (3,) NaN when fewer than two
    pc_mean_m: np.ndarray    # (3,) dE, dN, dU mean (s_x, s_y, s_z)
    pc_std_m: np.ndarray     # (3,)
    heading_deg: float       # mean flight heading
    time_range_s: tuple[float, float]
    block: str = ""
    gross: bool = False      # far off the other strips: left out of the block estimate
    forced: bool = False     # gross, but forced into the block estimate (strips.include)
    off_deg: float = float("nan")  # angle of its mean misalignment from the strips' centre
    #: direction of flight: azimuth clockwise from north in local ENU (radians), from the
    #: AT projection centres against time (the mean heading without times); NaN unknown
    track_rad: float = float("nan")
    speed_m_s: float = float("nan")  # mean ground speed; NaN without times

    @property
    def state(self) -> str:
        """``"disabled"`` (by the project), ``"forced"`` (gross, forced in), ``"gross"``
        (far off the others: left out), or ``"on"``."""
        if not self.enabled:
            return "disabled"
        if self.forced:
            return "forced"
        return "gross" if self.gross else "on"


@dataclass
class BlockResult:
    id: str
    n_images: int
    n_used: int
    angles_rad: np.ndarray   # (3,)
    sigma_rad: np.ndarray    # (3,)
    terrain_height_m: float | None
    mean_height_above_ground_m: float | None


@dataclass
class CalibrationResult:
    """What :func:`calibrate` returns. Per-image arrays have length N."""

    image_id: np.ndarray
    time_s: np.ndarray
    strip: np.ndarray              # (N,) str
    strip_index: np.ndarray        # (N,) int into ``strips`` (-1 for none)
    angles_rad: np.ndarray         # (N, 3) per-image ex, ey, ez
    pc_residual_m: np.ndarray      # (N, 3) dE, dN, dU
    outlier: np.ndarray            # (N,) bool, flagged by the rule
    excluded: np.ndarray           # (N,) bool, forced out by the project
    included: np.ndarray           # (N,) bool, forced in by the project
    used: np.ndarray               # (N,) bool, in the block estimate
    used_in_strip: np.ndarray      # (N,) bool, in its strip's estimate
    normalised: np.ndarray         # (N, 6) standardised residuals of the rule
    block_angles_rad: np.ndarray   # (3,)
    block_sigma_rad: np.ndarray    # (3,)
    block_n_used: int
    strips: list[StripResult]
    method: str
    frame: str
    k: float
    outlier_threshold: float
    outlier_scale: np.ndarray      # (6,) rad, rad, rad, m, m, m
    iterations: int
    warnings: list[str]
    block: np.ndarray | None = None          # (N,) str block id of each image
    blocks: list[BlockResult] = field(default_factory=list)
    system: SystemResult | None = None
    #: plausibility findings (:mod:`.diagnostics`); each one's ``str()`` is in ``warnings``
    diagnostics: list[Diagnostic] = field(default_factory=list)
    #: a rig (:mod:`.rig`): (N,) camera id and index into ``cameras`` of each image, the
    #: per-head results and the rig check; None / [] for one camera
    camera: np.ndarray | None = None
    camera_index: np.ndarray | None = None
    cameras: list[CameraResult] = field(default_factory=list)
    rig: RigCheck | None = None

    @property
    def n_outliers(self) -> int:
        return int(self.outlier.sum())


def _check(is_cancelled: IsCancelled | None) -> None:
    if is_cancelled is not None and is_cancelled():
        raise Cancelled()


def geometry_for(obs: Observations, settings: CalibrationSettings) -> Geometry:
    """:func:`compute_geometry` with the settings' lever arms: for a rig
    (``settings.cameras``) each image with its head's (:func:`.rig.rig_geometry`)."""
    if settings.cameras:
        from .rig import rig_geometry

        return rig_geometry(obs, settings)
    return compute_geometry(obs, settings.frame, settings.lever_camera_m, settings.lever_gnss_m)


def calibrate(
    obs: Observations,
    settings: CalibrationSettings,
    progress: Progress | None = None,
    is_cancelled: IsCancelled | None = None,
    geometry: Geometry | None = None,
    _first_pass: CalibrationResult | None = None,
    _strips: tuple[np.ndarray, list[str]] | None = None,
) -> CalibrationResult:
    """Run the boresight calibration.

    Parameters
    ----------
    obs : Observations
        Matched AT and navigation observations.
    settings : CalibrationSettings
    progress : callable, optional
        ``progress(fraction, text)``, fraction in [0, 1].
    is_cancelled : callable, optional
        Polled between the steps; when it returns True, :class:`Cancelled`
        is raised.
    geometry : Geometry, optional
        A geometry computed before with the same ``settings.geometry_key()``.

    Notes
    -----
    With ``settings.system.time_delay`` on and navigation from a trajectory
    (``obs.reorient``), the calibration runs twice: the first pass estimates ``dt``,
    the navigation attitude is then taken again at ``t + dt`` and everything is
    estimated once more; the result is the second pass, with the change of the
    block boresight in ``system.time_delay.boresight_change_rad``. The positions
    stay at the logged times (the model's ``- v dt`` takes them).

    With ``settings.cameras`` (a rig) the work is :func:`.rig.calibrate_rig`'s.

    Raises
    ------
    ValueError
        Settings that cannot be applied (message for the user).
    Cancelled
    """
    if settings.cameras:
        from .rig import calibrate_rig

        return calibrate_rig(obs, settings, progress, is_cancelled, geometry)
    given_progress = progress
    two_pass = _first_pass is None and obs.reorient is not None and \
        settings.system is not None and settings.system.time_delay != "off"
    if two_pass or _first_pass is not None:
        progress = pass_progress(progress, _first_pass is not None)

    def step(fraction: float, text: str) -> None:
        _check(is_cancelled)
        if progress is not None:
            progress(fraction, text)

    warnings: list[str] = []
    n = len(obs)
    step(0.0, "frames")
    if geometry is None:
        geometry = compute_geometry(obs, settings.frame, settings.lever_camera_m,
                                    settings.lever_gnss_m)
    step(0.4, "per-image misalignment")
    M = np.asarray(settings.mounting, dtype=float)
    R_i = boresight.misalignment_matrices(geometry.R_c_m, geometry.R_b_m, M)
    angles = matrix_to_xyz(R_i)

    step(0.5, "strips")
    labels, strip_ids = (assign_strips(obs, settings.strips, warnings) if _strips is None
                         else _strips)  # (a rig's heads: the flight's strips)
    index_of = {sid: i for i, sid in enumerate(strip_ids)}
    n_strips = len(strip_ids)
    uniq, inv = np.unique(labels, return_inverse=True)
    uniq_index = np.array([index_of.get(str(u), -1) for u in uniq], dtype=np.intp)
    strip_index = uniq_index[inv] if n else np.zeros(0, np.intp)
    disabled = set(map(str, settings.strips.disabled))
    unknown_disabled = sorted(disabled - set(strip_ids))
    if unknown_disabled:
        warnings.append("disabled strip(s) not found: " + ", ".join(unknown_disabled))
    enabled_strip = np.array([sid not in disabled for sid in strip_ids], dtype=bool)
    unknown_include = sorted(set(map(str, settings.strips.include)) - set(strip_ids))
    if unknown_include:
        warnings.append("strips.include: strip(s) not found: " + ", ".join(unknown_include))
    in_strip = strip_index >= 0
    group = np.where(in_strip, strip_index, 0)
    image_enabled = in_strip & enabled_strip[group] if n_strips else np.zeros(n, bool)
    n_groups = max(n_strips, 1)
    block_ids, block_index = block_indices(obs.block, n)
    ctx = RunContext(obs, geometry, M, settings.frame, group, in_strip, list(strip_ids),
                     block_ids, block_index, settings.inputs)
    found = check_positions(ctx)  # raises ImplausibleInput (no result then)

    forced = {}
    for name, ids in (("exclude", settings.exclude), ("include", settings.include)):
        ids_arr = np.asarray([str(i) for i in ids], dtype=str)
        if ids_arr.size == 0:  # np.isin would still sort all the ids (1M: 1.2 s)
            forced[name] = np.zeros(n, dtype=bool)
            continue
        forced[name] = np.isin(obs.image_id, ids_arr)
        missing = ids_arr[~np.isin(ids_arr, obs.image_id)]
        if missing.size:
            warnings.append(f"images.{name}: {len(missing)} id(s) not in the data: "
                            + ", ".join(missing[:10].tolist()))
    exclude = forced["exclude"]
    include = forced["include"] & ~exclude

    step(0.6, "outliers")
    candidate = in_strip & ~exclude
    values = np.column_stack([_unwrapped_by_strip(angles, R_i, candidate, group, n_groups),
                              geometry.pc_residual_m])
    floor = np.array([ANGLE_SCALE_FLOOR_RAD] * 3 + [POSITION_SCALE_FLOOR_M] * 3)

    def estimate_of(rows: np.ndarray, of_group: np.ndarray, n_groups: int):
        return lambda: boresight.estimate(
            geometry.R_c_m, geometry.R_b_m, M, of_group, n_groups, settings.method,
            per_image_rad=angles, R_i=R_i, rows=rows)

    def rule_and_estimates(image_enabled: np.ndarray):
        """The outlier rule (its scale from the strips on), then the estimates."""
        rule = flag_outliers(values, group, n_groups, candidate=candidate,
                             k=settings.k, scale_floor=floor, scale_from=image_enabled)
        outlier = rule.flagged & in_strip
        used_in_strip = in_strip & ~exclude & (~outlier | include)
        used = used_in_strip & image_enabled
        step(0.7, "block and strip estimates")
        sel, sel_s = np.flatnonzero(used), np.flatnonzero(used_in_strip)
        # the block, every strip and (for several blocks) every block: independent
        # estimates, computed side by side on the cores (core/parallel.py)
        tasks = [estimate_of(sel, np.zeros(n, np.intp), 1),
                 estimate_of(sel_s, group, max(n_strips, 1))]
        if len(block_ids) > 1:
            tasks.append(estimate_of(sel, block_index, len(block_ids)))
        block, per_strip, *by_block = parallel.run(*tasks)
        return rule, outlier, used_in_strip, used, sel_s, block, per_strip, by_block

    rule, outlier, used_in_strip, used, sel_s, block, per_strip, by_block = \
        rule_and_estimates(image_enabled)
    # whole strips far off the others, from the strips' mean rotations; one left out
    # (rare) is then out of everything as a disabled strip is: the rule's scale, the
    # block and system estimates
    strip_R = per_strip.R[:n_strips]
    if settings.method != "iterated":  # its fixed point is the chordal mean; this is not
        S, c = strips.rotation_sums(R_i, used_in_strip, group, n_groups)
        strip_R = boresight.chordal_of_sums(S, c)[:n_strips]
    assessment = assess_strips(
        ctx, R_i, strip_R, per_strip.n[:n_strips], used_in_strip, enabled_strip,
        [str(s) for s in settings.strips.include], rule.scale[:3])
    found += assessment.diagnostics
    strip_on = enabled_strip & ~assessment.left_out  # gross strips out, like outliers
    if assessment.left_out.any():
        image_enabled = in_strip & strip_on[group]
        rule, outlier, used_in_strip, used, sel_s, block, per_strip, by_block = \
            rule_and_estimates(image_enabled)
    pc_mean, pc_std, _ = boresight.grouped_mean_std(geometry.pc_residual_m[sel_s],
                                                    group[sel_s], max(n_strips, 1))
    heading = strips.mean_heading_deg(obs.nav_rph_rad[in_strip, 2], group[in_strip],
                                       max(n_strips, 1))
    tracks = along_track.strip_tracks(geometry.pc_at_ecef_m, obs.time_s,
                                      group, in_strip, max(n_strips, 1), obs.nav_rph_rad[:, 2])
    n_images = np.bincount(group[in_strip], minlength=max(n_strips, 1))
    t = np.where(np.isfinite(obs.time_s), obs.time_s, np.nan)
    t_start = np.full(max(n_strips, 1), np.nan)
    t_end = np.full(max(n_strips, 1), np.nan)
    if np.isfinite(t[in_strip]).any():
        np.fmin.at(t_start, group[in_strip], t[in_strip])
        np.fmax.at(t_end, group[in_strip], t[in_strip])
    strip_results = [
        StripResult(
            id=sid, enabled=bool(enabled_strip[i]), n_images=int(n_images[i]),
            n_used=int(per_strip.n[i]), angles_rad=per_strip.angles_rad[i],
            sigma_rad=per_strip.sigma_rad[i], pc_mean_m=pc_mean[i], pc_std_m=pc_std[i],
            heading_deg=float(heading[i]), time_range_s=(float(t_start[i]), float(t_end[i])),
            gross=bool(assessment.gross[i]), forced=bool(assessment.forced[i]),
            off_deg=float(np.degrees(assessment.off_rad[i])),
            track_rad=float(tracks.track_rad[i]), speed_m_s=float(tracks.speed_m_s[i]),
        )
        for i, sid in enumerate(strip_ids)
    ]

    step(0.9, "blocks and system calibration")
    if len(block_ids) == 1:  # the same images in one group: the block estimate again
        per_block = boresight.BoresightEstimate(
            block.R.copy(), block.angles_rad.copy(), block.sigma_rad.copy(), block.n.copy(),
            block.iterations)
    else:
        per_block = by_block[0]
    terrain = np.array([settings.terrain_height_m.get(b, np.nan) for b in block_ids], float)
    height_above_ground = geometry.at_height_m - terrain[block_index]
    block_results = []
    for b, bid in enumerate(block_ids):
        mb = block_index == b
        hb = height_above_ground[mb & used]
        block_results.append(BlockResult(
            id=bid, n_images=int(mb.sum()), n_used=int(per_block.n[b]),
            angles_rad=per_block.angles_rad[b], sigma_rad=per_block.sigma_rad[b],
            terrain_height_m=None if not np.isfinite(terrain[b]) else float(terrain[b]),
            mean_height_above_ground_m=float(hb.mean()) if hb.size and np.all(
                np.isfinite(hb)) else None))
    strip_block = np.zeros(max(n_strips, 1), np.intp)  # strips lie within one block
    strip_block[group[in_strip]] = block_index[in_strip]
    for i, sr in enumerate(strip_results):
        sr.block = block_ids[int(strip_block[i])] if sr.n_images else ""
    system = None
    if settings.system is not None and used.any():
        velocity, source, n_gap, n_none, why = None, "", 0, 0, ""
        if settings.system.time_delay != "off":
            velocity, source, n_gap, n_none, why = exposure_velocity(
                obs, geometry, group, in_strip, settings)
        system = estimate_system(
            geometry.pc_residual_m, geometry.R_b_enu, obs.time_s, used,
            group, list(strip_ids) or ["-"], block_index, block_ids,
            height_above_ground if np.all(np.isfinite(terrain)) else None,
            rule.scale[3:], settings.system, velocity_enu_m_s=velocity,
            nav_sigma_enu_m=obs.nav_sigma_enu_m, no_velocity_reason=why)
        describe_velocity(system, source, n_gap, n_none, settings.strips.max_gap_s)
        if settings.system.boresight_drift:
            system.boresight_drift = boresight_drift(
                angles, per_block.angles_rad, obs.time_s, used, block_index, block_ids,
                settings.system.alpha)
        # per-strip sigmas from the pooled within-strip scatter (one-way analysis
        # of variance): a strip's own 9 to 15 images would make the chi-square heavy-tailed
        ins = used_in_strip & image_enabled
        dev = wrap_rad(angles[ins] - per_strip.angles_rad[group[ins]])
        dof_w = int(ins.sum()) - int(np.count_nonzero(np.bincount(group[ins],
                                                                  minlength=n_strips)))
        pooled = np.sqrt(np.sum(dev**2, axis=0) / dof_w) if dof_w > 0 else np.full(3, np.nan)
        with np.errstate(divide="ignore", invalid="ignore"):
            strip_sigma = pooled[None, :] / np.sqrt(per_strip.n[:n_strips])[:, None]
        system.strip_consistency = strip_consistency(
            per_strip.angles_rad[:n_strips], strip_sigma, strip_block[:n_strips],
            per_block.angles_rad, list(strip_ids), strip_on, settings.system.alpha)
        strip_level_note(system, pc_mean[:n_strips], per_strip.n[:n_strips], tracks,
                         strip_block[:n_strips], strip_on, block_ids)

    n_used = int(block.n[0])
    if n_used == 0:
        warnings.append("no image is used: the block estimate is undefined")
    elif n_used == 1:
        warnings.append("only one image is used: its sigma is unknown")
    if n and outlier.sum() == n:
        warnings.append("every image is flagged as an outlier")
    small = [s.id for s in strip_results if 0 < s.n_images < 3]
    if small:
        warnings.append(f"{len(small)} strip(s) with fewer than 3 images are not tested for "
                        "outliers: " + ", ".join(small[:10]))
    if n_used:
        found += diagnostics.check_block(block.angles_rad[0], M)
    if settings.system is None or settings.system.time_delay == "off":
        found += check_time_delay(ctx, pc_mean[:n_strips], pc_std[:n_strips],
                                  per_strip.n[:n_strips], tracks, strip_block[:n_strips],
                                  strip_on, [d.code for d in found])
    warnings += [str(d) for d in found]
    step(1.0, "done")
    result = CalibrationResult(
        image_id=obs.image_id, time_s=obs.time_s, strip=labels, strip_index=strip_index,
        angles_rad=angles, pc_residual_m=geometry.pc_residual_m, outlier=outlier,
        excluded=exclude, included=include, used=used, used_in_strip=used_in_strip,
        normalised=rule.normalised, block_angles_rad=block.angles_rad[0],
        block_sigma_rad=block.sigma_rad[0], block_n_used=n_used, strips=strip_results,
        method=settings.method, frame=settings.frame.frame, k=settings.k,
        outlier_threshold=rule.threshold, outlier_scale=rule.scale,
        iterations=block.iterations, warnings=warnings,
        block=None if obs.block is None else obs.block, blocks=block_results, system=system,
        diagnostics=found,
    )
    if _first_pass is not None:
        td = result.system.time_delay if result.system is not None else None
        if td is not None:
            td.attitude_reinterpolated = True
            td.boresight_change_rad = wrap_rad(result.block_angles_rad
                                               - _first_pass.block_angles_rad)
        return result
    moved = reoriented(obs, result, block_ids, block_index)
    if moved is None:
        if two_pass and given_progress is not None:
            given_progress(1.0, "done")
        return result
    return calibrate(moved, settings, given_progress, is_cancelled, None, _first_pass=result)
