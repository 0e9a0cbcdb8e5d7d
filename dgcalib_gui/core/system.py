"""System calibration from the projection-centre residuals and the angle series.

The model for each used image ``i`` (residuals in local ENU at the image, m)::

    PC_nav - PC_AT = R_b^l dl + s_g (+ d_g (t_i - t_g)) + (H_i / c) dc e_up - u_i dt + e_i

- ``dl`` (body frame, m): the given lever arm ``l_cam - l_gnss`` minus the true one;
- ``s_g``: the GNSS shift of the image's group: one for all (``"common"``), per
  block, per strip, or per strip with a linear drift ``d_g`` (``"strip-drift"``,
  ``t_g`` the strip's mean time);
- ``dc`` (mm): correction to the camera constant ``c`` the AT used; ``H_i`` the
  AT projection-centre height above the block's terrain;
- ``dt`` (s, ``system.time_delay``; one, or one per block): the camera's event delay,
  ``u_i`` the velocity at the exposure (local ENU). A positive ``dt`` means the
  exposure happened ``dt`` after the logged time; adding it to the event times
  (``navigation.time_offset_s``) removes it (:mod:`.time_delay`);
- ``e_i``: the residuals.

The shifts and drifts are eliminated group by group (reduced normal
equations), so the cost is linear in the number of images and strips. Each
component is weighted by ``1 / sigma_c^2`` (E, N, U noise), or per image by the
navigation's own sigmas (:func:`.time_delay.nav_weights`), and the covariance
scaled by the a-posteriori variance factor.

Determinability: a global parameter (a lever-arm component or ``dc``) whose
multiple correlation with all the other parameters exceeds ``R_MAX`` (variance
inflation factor ``1 / (1 - R^2)`` over ``VIF_MAX = 100``), or that lies in a
null space of the normal equations, is reported as not determinable with the
reason, and left out (fixed at zero) before the others are solved. The worst
is removed first, then the test is repeated.

Also here: the boresight drift in time per block (a linear trend of each
angle, tested at level ``alpha``), and the chi-square test of whether the
per-strip boresights agree within their sigmas.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .rotations import wrap_rad
from .stats import chi2_critical, chi2_sf
from .system_drift import ALPHA, DriftEstimate, boresight_drift
from .system_rig import ExposureCovariance, RigColumns, _prefer_reference, _rig_lever_parameters
from .time_delay import TIME_DELAY_MODES, TimeDelay, TimeDelayResult, dt_reason, nav_weights

__all__ = ["ALPHA", "TIME_DELAY_MODES", "DriftEstimate", "TimeDelay", "TimeDelayResult",
           "boresight_drift", "estimate_system", "nav_weights"]

SHIFT_MODELS = ("none", "common", "block", "strip", "strip-drift")
VIF_MAX = 100.0
R_MAX = math.sqrt(1.0 - 1.0 / VIF_MAX)
LEVER_NAMES = ("dl_x", "dl_y", "dl_z")


@dataclass
class SystemSettings:
    shift: str = "common"
    lever_arm: bool = True
    dc: bool = True
    boresight_drift: bool = True
    focal_length_mm: float | None = None
    alpha: float = ALPHA
    #: ``"off"``, ``"one"`` (one ``dt`` for the project) or ``"block"`` (one per block)
    time_delay: str = "off"


@dataclass
class Parameter:
    """One estimated quantity: value and sigma are None when not determinable."""

    value: float | None
    sigma: float | None
    determinable: bool
    reason: str = ""


@dataclass
class ShiftEstimate:
    id: str
    value_m: np.ndarray            # (3,) E, N, U
    sigma_m: np.ndarray            # (3,)
    drift_m_per_h: np.ndarray | None = None
    drift_sigma_m_per_h: np.ndarray | None = None


@dataclass
class StripConsistency:
    chi2: float
    dof: int
    p_value: float
    worst_strips: list[str]
    deviating_strips: list[str]


@dataclass
class SystemResult:
    shift_model: str
    lever_arm: list[Parameter]            # three components, or [] when not estimated
    dc_mm: Parameter | None
    shifts: list[ShiftEstimate]
    sigma0: float
    n_images: int
    residual_after_m: np.ndarray          # (N,) x 3: residuals minus the fitted model
    boresight_drift: list[DriftEstimate] = field(default_factory=list)
    strip_consistency: StripConsistency | None = None
    notes: list[str] = field(default_factory=list)
    #: ``dt`` (``system.time_delay``); None when off
    time_delay: TimeDelayResult | None = None
    #: how dE, dN, dU were weighted: ``"navigation sigmas"`` (``Observations.nav_sigma_enu_m``,
    #: NaN filled as :func:`nav_weights` says) or ``"robust component scale"``
    weighting: str = "robust component scale"
    #: a rig (``camera_index`` given): each head's ``dl`` (three components), in the
    #: order of ``camera_ids``; ``lever_arm`` is then the reference head's
    camera_lever_arm: list[list[Parameter]] = field(default_factory=list)


def _groups(model: str, strip_index: np.ndarray, block_index: np.ndarray,
            strip_ids: list[str], block_ids: list[str]):
    if model == "common":
        return np.zeros(strip_index.shape[0], np.intp), ["all"]
    if model == "block":
        return block_index, list(block_ids)
    if model in ("strip", "strip-drift"):
        return strip_index, list(strip_ids)
    return None, []


def _reason(name: str, model: str, n_heights: int, corr: float,
            shift_corr: float = float("nan")) -> str:
    if name.startswith("dl_"):  # a rig's "dl_x:<camera>"
        name = name.split(":", 1)[0]
    how = "singular normal equations" if not np.isfinite(corr) else \
        f"multiple correlation {corr:.4f} with the other parameters"
    if name == "dl_z":
        why = "the vertical lever arm is not separable from the GNSS height shift at " \
              "constant attitude"
    elif name in ("dl_x", "dl_y"):
        if model in ("strip", "strip-drift"):
            why = "a shift per strip absorbs it (R_b^l dl is nearly constant within a strip)"
        else:
            why = "the strips sharing a shift do not fly in different enough directions"
        if name == "dl_x" and not np.isfinite(shift_corr):
            why += "; with the time delay dt, the forward lever arm needs strips at different " \
                   "speeds (R_b^l dl_x and v dt both point along the track)"
    elif name == "dc":
        if model in ("block", "strip", "strip-drift"):
            why = f"a shift per {'block' if model == 'block' else 'strip'} absorbs the height " \
                  "term; dc needs shift 'common' over blocks at two or more heights"
        elif n_heights < 2:
            why = "dc needs blocks flown at two or more distinct heights"
        else:
            why = "the flying heights do not separate it from the shift"
    elif name.startswith("dt"):
        return dt_reason(model, corr, shift_corr, R_MAX)
    else:
        why = "not separable"
    return f"{why} ({how})"


def estimate_system(
    residual_m: np.ndarray,
    R_b_enu: np.ndarray,
    time_s: np.ndarray,
    used: np.ndarray,
    strip_index: np.ndarray,
    strip_ids: list[str],
    block_index: np.ndarray,
    block_ids: list[str],
    height_above_ground_m: np.ndarray | None,
    component_sigma_m: np.ndarray,
    settings: SystemSettings,
    velocity_enu_m_s: np.ndarray | None = None,
    nav_sigma_enu_m: np.ndarray | None = None,
    no_velocity_reason: str = "",
    camera_index: np.ndarray | None = None,
    camera_ids: list[str] | None = None,
    reference_camera: int = 0,
    exposure_cov: ExposureCovariance | None = None,
) -> SystemResult:
    """Lever arm, shifts (and drifts), camera constant and time delay by least squares.

    Parameters
    ----------
    residual_m : (N, 3) ndarray
        ``PC_nav - PC_AT`` in local ENU (dE, dN, dU).
    R_b_enu : (N, 3, 3) ndarray
        Body to local ENU at each image.
    time_s : (N,) ndarray
    used : (N,) bool
        Images taking part.
    strip_index, block_index : (N,) ndarray of int
    strip_ids, block_ids : list of str
    height_above_ground_m : (N,) ndarray or None
        ``H_i`` for ``dc``.
    component_sigma_m : (3,) ndarray
        A-priori noise of dE, dN, dU (weights).
    settings : SystemSettings
    velocity_enu_m_s : (N, 3) ndarray, optional
        Velocity at each exposure (local ENU, m/s), for ``settings.time_delay``; an
        image without a finite velocity is left out of the estimate (then).
    nav_sigma_enu_m : (N, 3) ndarray, optional
        A-priori sigmas of the navigation positions (E, N, U, m; NaN unknown): the
        per-image weights (:func:`nav_weights`) instead of ``component_sigma_m``.
    no_velocity_reason : str
        Why there is no velocity (``velocity_enu_m_s`` None with the time delay on).
    camera_index : (N,) ndarray of int, optional
        A rig: the head of each image (into ``camera_ids``). Then the lever arm is one
        ``dl`` per head (its columns ``R_b^l`` on its images only), estimated with the
        shifts shared by all heads; ``camera_lever_arm`` has them and ``lever_arm`` is
        head ``reference_camera``'s. A component that the shifts absorb for all heads
        together is dropped for the reference head first (when its correlation is as
        bad as the worst's within a factor of two): the other heads' are then
        determined relative to it (a note says so). ``dc`` is not estimated for a rig.
    camera_ids : list of str, optional
    reference_camera : int
    exposure_cov : ExposureCovariance, optional
        A rig: each exposure's images weighted with ``(a I + b 1 1^T)^-1`` (:mod:`.system_rig`).

    Notes
    -----
    The time delay enters as ``- v_i dt``: with ``dt > 0`` the exposure happened
    ``dt`` after the logged time, so the navigation (taken at the logged time) lags
    the AT by ``v_i dt``. Its determinability is tested as the others'; its reason
    names the shifts when its correlation with the shifts alone exceeds ``R_MAX``.
    """
    model = settings.shift
    if model not in SHIFT_MODELS:
        raise ValueError(f"system.shift: {model!r} is not one of {', '.join(SHIFT_MODELS)}")
    if settings.time_delay not in TIME_DELAY_MODES:
        raise ValueError(f"system.time_delay: {settings.time_delay!r} is not one of "
                         f"{', '.join(TIME_DELAY_MODES)}")
    notes: list[str] = []
    delay = settings.time_delay != "off"
    n_no_velocity = 0
    if delay and velocity_enu_m_s is not None:
        has_v = np.all(np.isfinite(velocity_enu_m_s), axis=1)
        n_no_velocity = int(np.count_nonzero(used & ~has_v))
        if n_no_velocity:
            notes.append(f"{n_no_velocity} image(s) without a velocity are left out of the "
                         "system estimate (time delay)")
            used = used & has_v
    sel = np.flatnonzero(used)
    n = sel.size
    r = residual_m[sel]
    sigma_m = np.asarray(component_sigma_m, float)
    if not np.all(np.isfinite(sigma_m)):  # too few images for the outlier rule's scale
        notes.append("the residuals' scale is unknown (too few images): dE, dN, dU weighted "
                     "equally")
        sigma_m = np.ones(3)
    weighting = "robust component scale"
    if nav_sigma_enu_m is not None:
        W, note = nav_weights(nav_sigma_enu_m[sel], sigma_m)
        notes.append(note)
        weighting = "navigation sigmas"
    else:
        W = np.broadcast_to(1.0 / np.maximum(sigma_m, 1e-6) ** 2, (n, 3))
    if exposure_cov is not None:
        W = np.broadcast_to(1.0 / exposure_cov.a_m2, (n, 3))
        weighting = exposure_cov.how

    # ---- global parameters: columns G_i (n, 3, p) ----------------------------
    names: list[str] = []
    cols: list[np.ndarray] = []
    rig = camera_index is not None
    no_image: set[str] = set()
    lever_block = None
    if settings.lever_arm and not rig:
        for j in range(3):
            names.append(LEVER_NAMES[j])
            cols.append(R_b_enu[sel][:, :, j])
    elif settings.lever_arm:
        no_image, lever_block = RigColumns.build(R_b_enu[sel], camera_index[sel], camera_ids,
                                                 names)
    heights_known = height_above_ground_m is not None and np.all(
        np.isfinite(height_above_ground_m[sel]))
    n_heights = 0
    dc_reason = ""
    if settings.dc:
        if rig:
            dc_reason = "not estimated for a rig of cameras (one camera constant per head)"
        elif settings.focal_length_mm is None:
            dc_reason = "camera.focal_length_mm is not given"
        elif not heights_known:
            dc_reason = "terrain_height_m is not given for every block"
        else:
            H = height_above_ground_m[sel]
            hb = np.round(np.bincount(block_index[sel], H, len(block_ids))
                          / np.maximum(np.bincount(block_index[sel], minlength=len(block_ids)),
                                       1), 0)
            n_heights = len(set(hb[np.bincount(block_index[sel],
                                               minlength=len(block_ids)) > 0].tolist()))
            c = np.zeros((n, 3))
            c[:, 2] = H / settings.focal_length_mm
            names.append("dc")
            cols.append(c)
    dt_names: list[tuple[str, str | None]] = []  # (parameter name, block id or None)
    if delay and velocity_enu_m_s is not None:
        v = velocity_enu_m_s[sel]
        if settings.time_delay == "one":
            dt_names.append(("dt", None))
            names.append("dt")
            cols.append(-v)
        else:
            bsel = block_index[sel]
            for b, bid in enumerate(block_ids):
                if not np.any(bsel == b):
                    continue
                dt_names.append((f"dt:{bid}", bid))
                names.append(f"dt:{bid}")
                cols.append(-v * (bsel == b)[:, None])
    p = len(names)
    # a rig's lever arms alone: block-sparse columns, summed head by head (system_rig)
    sparse = lever_block is not None and not cols
    G = np.stack(cols, axis=-1) if cols else np.zeros((n, 3, 0))
    if lever_block is not None and not sparse:  # the heads' block first, as in ``names``
        G = np.concatenate([lever_block.dense(), G], axis=-1)

    # ---- nuisance parameters per group: X_i (n, 3, q) ------------------------
    group, group_ids = _groups(model, strip_index[sel], block_index[sel], strip_ids, block_ids)
    drift = model == "strip-drift"
    n_groups = len(group_ids)
    tau = np.zeros(n)
    if drift:
        t = time_s[sel]
        cnt = np.bincount(group, minlength=n_groups)
        tmean = np.bincount(group, np.nan_to_num(t), n_groups) / np.maximum(cnt, 1)
        tau = (t - tmean[group]) / 3600.0
        if not np.all(np.isfinite(tau)):
            notes.append("strip-drift needs exposure times; drifts not estimated")
            drift = False
            tau = np.zeros(n)
    q = 0 if group is None else (6 if drift else 3)

    if sparse:
        Ngg, bg = lever_block.normal(W, r)
    else:
        WG = G * W[:, :, None]
        Ngg = np.einsum("nkp,nkq->pq", WG, G)
        bg = np.einsum("nkp,nk->p", WG, r)
    xr = None if exposure_cov is None else \
        exposure_cov.rows(time_s, sel, group, W, r, tau, G, lever_block if sparse else None)
    if xr is not None:
        Ngg, bg = xr.add_normal(Ngg, bg)
    diag_full = np.diag(Ngg).copy()
    if q:
        # X_i = [I, tau_i I]; with a diagonal W_i the group sums are weighted moments.
        cnt = np.bincount(group, minlength=n_groups).astype(float)
        s2 = np.bincount(group, tau * tau, n_groups)
        Nnn = np.zeros((n_groups, q, q))
        for k in range(3):
            Nnn[:, k, k] = np.bincount(group, W[:, k], n_groups)
            if drift:
                Nnn[:, k, 3 + k] = Nnn[:, 3 + k, k] = np.bincount(group, W[:, k] * tau,
                                                                  n_groups)
                Nnn[:, 3 + k, 3 + k] = np.bincount(group, W[:, k] * tau * tau, n_groups)
        Nng = np.zeros((n_groups, q, p)) if not sparse else \
            lever_block.coupling(W, group, n_groups, tau if drift else None, q)
        bn = np.zeros((n_groups, q))
        for k in range(3):
            for j in range(0 if sparse else p):
                Nng[:, k, j] = np.bincount(group, WG[:, k, j], n_groups)
                if drift:
                    Nng[:, 3 + k, j] = np.bincount(group, WG[:, k, j] * tau, n_groups)
            bn[:, k] = np.bincount(group, W[:, k] * r[:, k], n_groups)
            if drift:
                bn[:, 3 + k] = np.bincount(group, W[:, k] * r[:, k] * tau, n_groups)
        if xr is not None:
            xr.add_nuisance(Nnn, Nng, bn, drift)
        # groups whose drift cannot be estimated (one time) keep a shift only
        if drift:
            bad = (cnt < 2) | (s2 <= 1e-12 * np.maximum(cnt, 1))
            for k in range(3, 6):
                Nnn[bad, k, :] = 0.0
                Nnn[bad, :, k] = 0.0
                Nnn[bad, k, k] = 1.0
                Nng[bad, k, :] = 0.0
                bn[bad, k] = 0.0
            if bad.any():
                notes.append(f"{int(bad.sum())} strip(s) with fewer than two exposure times: "
                             "drift not determinable")
        empty = cnt == 0
        Nnn[empty] = np.eye(q)
        Ninv = np.linalg.inv(Nnn)
        NinvNng = Ninv @ Nng                          # (G, q, p)
        S = Ngg - np.einsum("gqp,gqr->pr", Nng, NinvNng)
        rhs = bg - np.einsum("gqp,gq->p", NinvNng, bn)
    else:
        S, rhs = Ngg, bg
    # correlation of each parameter with the shifts alone (the reduced diagonal)
    with np.errstate(invalid="ignore", divide="ignore"):
        shift_corr = np.sqrt(np.clip(1.0 - np.diag(S) / diag_full, 0.0, 1.0))
    shift_corr[~(diag_full > 0)] = np.inf

    # ---- drop what is not determinable, worst first --------------------------
    keep = list(range(p))
    dropped: dict[int, str] = {}
    while keep:
        Sk = S[np.ix_(keep, keep)]
        d = np.sqrt(np.maximum(diag_full[keep], 1e-300))
        C = Sk / np.outer(d, d)
        evals, evecs = np.linalg.eigh(C)
        if evals.min() <= 1e-10 * max(evals.max(), 1e-300):
            null = evecs[:, evals <= 1e-10 * max(evals.max(), 1e-300)]
            part = np.sum(null**2, axis=1)
            worst = int(np.argmax(part))
            corr = float("inf")
            if rig:
                worst = _prefer_reference(names, keep, part, worst, camera_ids, reference_camera,
                                          1e-6)
        else:
            vif = np.diag(np.linalg.inv(C))
            worst = int(np.argmax(vif))
            if vif[worst] <= VIF_MAX:
                break
            if rig:
                worst = _prefer_reference(names, keep, vif, worst, camera_ids, reference_camera,
                                          VIF_MAX)
            corr = math.sqrt(max(0.0, 1.0 - 1.0 / vif[worst]))
        j = keep.pop(worst)
        sc = float(shift_corr[j])
        if names[j].split(":")[0] == "dl_x":  # its partner is dt when dt is still in
            sc = float("inf") if any(names[i].startswith("dt") for i in keep) else sc
        dropped[j] = _reason(names[j], model, n_heights, corr, sc)

    x = np.zeros(p)
    cov = np.zeros((p, p))
    if keep:
        Sk_inv = np.linalg.inv(S[np.ix_(keep, keep)])
        x[keep] = Sk_inv @ rhs[keep]
    # back-substitution and residuals
    xn = np.zeros((n_groups, q))
    if q:
        Nng_k = Nng[:, :, keep]
        xn = np.einsum("gqr,gr->gq", Ninv, bn - np.einsum("gqp,p->gq", Nng_k, x[keep]))
    fitted = lever_block.fit(x) if sparse else np.einsum("nkp,p->nk", G, x)
    if q:
        fitted = fitted + xn[group, :3]
        if drift:
            fitted = fitted + xn[group, 3:] * tau[:, None]
    v_res = r - fitted
    n_obs = 3 * n
    n_par = len(keep) + (int(np.sum(np.bincount(group, minlength=n_groups) > 0)) * q
                         if q else 0)
    dof = n_obs - n_par
    vwv = float(np.sum(v_res**2 * W))
    vwv = vwv if xr is None else max(vwv + xr.quadratic(v_res), 0.0)
    sigma0 = math.sqrt(vwv / dof) if dof > 0 else float("nan")
    if keep:
        cov_k = sigma0**2 * Sk_inv
        cov[np.ix_(keep, keep)] = cov_k
    sig = np.sqrt(np.maximum(np.diag(cov), 0.0))

    def param(j: int) -> Parameter:
        if j in dropped:
            return Parameter(None, None, False, dropped[j])
        return Parameter(float(x[j]), float(sig[j]) if np.isfinite(sigma0) else None, True)

    lever = [param(j) for j in range(3)] if settings.lever_arm and not rig else []
    by_camera: list[list[Parameter]] = []
    if settings.lever_arm and rig:
        by_camera = _rig_lever_parameters(names, param, camera_ids, no_image, dropped, notes)
        lever = by_camera[reference_camera]
    dc = None
    if settings.dc:
        dc = param(names.index("dc")) if "dc" in names else Parameter(None, None, False,
                                                                        dc_reason)
    time_delay = None
    if delay:
        delays = []
        for name, bid in dt_names:
            pj = param(names.index(name))
            delays.append(TimeDelay(pj.value, pj.sigma, pj.determinable, pj.reason, bid))
        if velocity_enu_m_s is None:
            why = no_velocity_reason or "no velocity at the exposures"
            delays = [TimeDelay(None, None, False, why, bid)
                      for bid in ([None] if settings.time_delay == "one" else block_ids)]
        time_delay = TimeDelayResult(settings.time_delay, delays, n_left_out=n_no_velocity)
    shifts: list[ShiftEstimate] = []
    if q:
        # Cov(x_n) = s0^2 [Ninv + Ninv Nng S^-1 Ngn Ninv] (global part over the kept ones)
        extra = np.zeros((n_groups, q, q))
        if keep:
            extra = np.einsum("gqp,pr,gsr->gqs", NinvNng[:, :, keep], Sk_inv,
                              NinvNng[:, :, keep])
        cov_n = sigma0**2 * (Ninv + extra)
        sd = np.sqrt(np.maximum(np.diagonal(cov_n, axis1=1, axis2=2), 0.0))
        cnt = np.bincount(group, minlength=n_groups)
        for g, gid in enumerate(group_ids):
            if cnt[g] == 0:
                continue
            shifts.append(ShiftEstimate(
                gid, xn[g, :3], sd[g, :3],
                xn[g, 3:] if drift else None, sd[g, 3:] if drift else None))
    after = np.full(residual_m.shape, np.nan)
    after[sel] = v_res
    return SystemResult(model, lever, dc, shifts, sigma0, n, after, notes=notes,
                        time_delay=time_delay, weighting=weighting, camera_lever_arm=by_camera)


def strip_consistency(strip_angles_rad: np.ndarray, strip_sigma_rad: np.ndarray,
                      strip_block: np.ndarray, block_angles_rad: np.ndarray,
                      strip_ids: list[str], include: np.ndarray,
                      alpha: float = ALPHA) -> StripConsistency:
    """Chi-square test of the per-strip boresights against their block's.

    ``chi2 = sum_s sum_j ((e_sj - e_block,j) / sigma_sj)^2`` over the included
    strips with a finite sigma, ``dof = 3 (S - B)`` for S strips in B blocks.
    ``worst_strips``: the three largest contributions; ``deviating_strips``:
    those whose own chi-square (3 dof) has ``p < alpha / S`` (Bonferroni over
    the strips, so a clean block names none at level ``alpha``).
    """
    ok = include & np.all(np.isfinite(strip_sigma_rad), axis=1) & \
        np.all(strip_sigma_rad > 0, axis=1) & np.all(np.isfinite(strip_angles_rad), axis=1)
    idx = np.flatnonzero(ok)
    if idx.size < 2:
        return StripConsistency(0.0, 0, 1.0, [], [])
    d = wrap_rad(strip_angles_rad[idx] - block_angles_rad[strip_block[idx]])
    contrib = np.sum((d / strip_sigma_rad[idx]) ** 2, axis=1)
    chi2 = float(contrib.sum())
    n_blocks = len(set(strip_block[idx].tolist()))
    dof = 3 * (idx.size - n_blocks)
    order = np.argsort(-contrib)
    worst = [strip_ids[idx[i]] for i in order[:3]]
    # p < alpha / S  <=>  contribution above the 3-dof critical value
    critical = chi2_critical(alpha / idx.size, 3)
    deviating = [strip_ids[idx[i]] for i in order[:int(np.count_nonzero(contrib > critical))]]
    return StripConsistency(chi2, dof, chi2_sf(chi2, dof), worst, deviating)
