"""Plausibility diagnostics, sections b and c: strips off the others, hypotheses.

:func:`assess_strips` compares each strip's mean misalignment rotation with the
robust centre of the strips (every run: the rotation sums the calibration has
already); when something is implausible it re-runs the per-image step under
the likely mistakes (:func:`try_angle_units`: the AT and/or navigation angles in
another unit; a gross strip's heading reversed) from the angles as read, with
no new frames.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

from .boresight import chordal_of_sums
from .diagnostics import (
    DECISIVE_RATIO,
    ERROR,
    GROSS_STRIP_DEG,
    LARGE_MISALIGNMENT_DEG,
    MAX_NAMED,
    RAD_PER_UNIT,
    SCATTER_DEG,
    SPREAD_DEG,
    Diagnostic,
    ImplausibleInput,
    RunContext,
    deg_text,
    median_of,
)
from .frames import NED_TO_ENU
from .rotations import opk_to_matrix, rph_to_matrix
from .strips import rotation_angle_between, rotation_medoid


@dataclass
class StripAssessment:
    """The strips' mean misalignment rotations against their robust centre.

    Attributes
    ----------
    off_rad : (S,) ndarray
        Angle of each strip's mean rotation from the centre (NaN: no image used).
    gross : (S,) ndarray of bool
        Over :data:`GROSS_STRIP_DEG` (left out or forced in).
    left_out, forced : (S,) ndarray of bool
        Gross and left out of the block estimate; gross and forced in by
        ``strips.include``.
    spread_rad : float
        Largest angle of a strip's mean from the mean of all their images.
    centre : (3, 3) ndarray
    diagnostics : list of Diagnostic
    """

    off_rad: np.ndarray
    gross: np.ndarray
    left_out: np.ndarray
    forced: np.ndarray
    spread_rad: float
    centre: np.ndarray
    diagnostics: list[Diagnostic] = field(default_factory=list)


def _chordal_one(S: np.ndarray, n: int) -> np.ndarray:
    return chordal_of_sums(np.asarray(S, float)[None], np.array([n]))[0]


def strip_spread(R_i: np.ndarray, group: np.ndarray, n_groups: int) -> float:
    """Largest angle (rad) of a group's chordal mean from the chordal mean of all ``R_i``."""
    flat = R_i.reshape(-1, 9)
    S = np.stack([np.bincount(group, flat[:, j], n_groups) for j in range(9)], -1)
    count = np.bincount(group, minlength=n_groups)
    has = count > 0
    C = chordal_of_sums(S[has].reshape(-1, 3, 3), count[has])
    mean = _chordal_one(S[has].sum(axis=0).reshape(3, 3), int(count.sum()))
    return float(rotation_angle_between(C, mean).max()) if C.shape[0] else 0.0


def assess_strips(ctx: RunContext, R_i: np.ndarray, strip_R: np.ndarray, count: np.ndarray,
                  used_in_strip: np.ndarray, enabled_strip: np.ndarray, include: list[str],
                  angle_scale_rad: np.ndarray) -> StripAssessment:
    """Which strips are gross, and (when something is implausible) the hypotheses.

    Every run: the image-weighted medoid of the strips' mean rotations, the
    weighted chordal mean of the strips near it (the centre), the angle of each
    strip from it; all on ``S`` rotations, nothing per image.

    Parameters
    ----------
    R_i : (N, 3, 3) ndarray
        Per-image misalignments.
    strip_R, count : (S, 3, 3), (S,) ndarray
        Each strip's mean misalignment rotation (its chordal mean, the iterated
        estimate's fixed point) over ``used_in_strip``, and its number of images.
    used_in_strip : (N,) ndarray of bool
    enabled_strip : (S,) ndarray of bool
        Strips the project has on (disabled strips are out already).
    include : list of str
        ``strips.include``: gross strips forced into the block estimate.
    angle_scale_rad : (3,) ndarray
        Robust per-image scale of ex, ey, ez (the outlier rule's).

    Raises
    ------
    ImplausibleInput
        An angle-unit hypothesis fits decisively.
    """
    n_s = len(ctx.strip_ids)
    none = np.zeros(n_s, bool)
    w = np.where(enabled_strip, count, 0)
    has = w > 0
    if not has.any():
        return StripAssessment(np.full(n_s, np.nan), none, none.copy(), none.copy(), 0.0,
                               np.eye(3))
    C = np.where(has[:, None, None], strip_R, np.eye(3))  # (no NaN of empty strips)
    weighted = C * w[:, None, None].astype(float)
    medoid = rotation_medoid(C, w)
    gross_rad = np.radians(GROSS_STRIP_DEG)
    scale = float(np.nanmax(angle_scale_rad)) if np.isfinite(angle_scale_rad).any() else 0.0
    # the strips' own noise: their sigma from the robust per-image scale, five of them
    agree_rad = np.maximum(np.radians(SPREAD_DEG), 5.0 * scale / np.sqrt(np.maximum(w, 1)))
    # the centre: the chordal mean of the strips near the medoid, then of those that
    # agree with that within their noise (a strip a few degrees off does not pull it)
    near = has & (rotation_angle_between(C, C[medoid]) <= gross_rad)
    centre = _chordal_one(weighted[near].sum(axis=0), int(w[near].sum()))
    agree = has & (rotation_angle_between(C, centre) <= agree_rad)
    if agree.any():
        centre = _chordal_one(weighted[agree].sum(axis=0), int(w[agree].sum()))
    off = np.full(n_s, np.nan)
    off[has] = rotation_angle_between(C[has], centre)
    mean_all = _chordal_one(weighted[has].sum(axis=0), int(w.sum()))
    spread = float(rotation_angle_between(C[has], mean_all).max())
    implausible = (max(spread, float(np.nanmax(off))) > np.radians(SPREAD_DEG)
                   or rotation_angle_between(centre, np.eye(3)) > np.radians(LARGE_MISALIGNMENT_DEG)
                   or scale > np.radians(SCATTER_DEG))
    if not implausible:
        return StripAssessment(off, none, none.copy(), none.copy(), spread, centre)

    rows = np.flatnonzero(used_in_strip & ctx.in_strip & enabled_strip[ctx.group])
    try_angle_units(ctx, R_i, rows)  # raises when a unit mistake fits decisively
    out: list[Diagnostic] = []
    gross = has & (off > gross_rad)
    forced = gross & np.isin(np.asarray(ctx.strip_ids, dtype=str), np.asarray(include, str))
    left_out = gross & ~forced
    ids = ctx.strip_ids
    if 2 * int(w[gross].sum()) > int(w.sum()):  # no majority: none is gross then
        gross, forced, left_out = none.copy(), none.copy(), none.copy()
        worst = np.argsort(-np.where(has, off, -1.0))[:MAX_NAMED]
        out.append(Diagnostic(
            "strips-disagree",
            f"the strips' misalignments disagree by up to {deg_text(np.nanmax(off))} deg and no "
            f"group of strips holding half the images agrees within {GROSS_STRIP_DEG:g} deg, "
            "so none is left out: " + ", ".join(f"strip {ids[s]} {deg_text(off[s])} deg"
                                               for s in worst if off[s] > gross_rad),
            "the angle units (at.angle_unit, navigation.angle_unit), the headings and times "
            "of the navigation, the strips (strips.mode)"))
    else:
        for s in np.flatnonzero(gross)[:MAX_NAMED]:
            out.append(_gross_diagnostic(ctx, s, off[s], centre, rows, forced[s],
                                         agree_rad[s]))
        if gross.sum() > MAX_NAMED:
            out.append(Diagnostic("strip-gross", f"{int(gross.sum()) - MAX_NAMED} more gross "
                                  "strip(s): " + ", ".join(ids[s] for s in np.flatnonzero(
                                      gross)[MAX_NAMED:MAX_NAMED + 20]),
                                  "the strips' navigation headings"))
        dis = has & ~gross & (off > agree_rad)
        if dis.any():
            worst = np.flatnonzero(dis)[np.argsort(-off[dis])][:MAX_NAMED]
            out.append(Diagnostic(
                "strips-disagree",
                "strips disagree with the others by far more than their sigmas: "
                + ", ".join(f"strip {ids[s]} {deg_text(off[s])} deg" for s in worst),
                "the navigation headings and times of these strips, the angle units"))
    if scale > np.radians(SCATTER_DEG):
        out += _image_scatter(R_i, rows, ctx.group, C)
    return StripAssessment(off, gross, left_out, forced, spread, centre, out)


def _gross_diagnostic(ctx: RunContext, s: int, off: float, centre: np.ndarray,
                      rows: np.ndarray, forced: bool, agree_rad: float) -> Diagnostic:
    sid = ctx.strip_ids[s]
    r = rows[ctx.group[rows] == s]
    reversed_off = _heading_reversed_off(ctx, r, centre)
    hint = ""
    if reversed_off <= agree_rad:
        hint = (f"; with its navigation heading turned by 180 deg it agrees with the others to "
                f"{deg_text(reversed_off)} deg: its heading (yaw) is probably reversed")
    if forced:
        return Diagnostic(
            "strip-forced",
            f"strip {sid} is {deg_text(off)} deg off the others (its mean misalignment rotation "
            f"against theirs) and forced into the block estimate by strips.include{hint}",
            f"strip {sid}'s navigation headings; the block result includes it")
    return Diagnostic(
        "strip-gross",
        f"strip {sid} is {deg_text(off)} deg off the others (its mean misalignment rotation "
        f"against theirs): left out of the block estimate and the system calibration{hint}",
        f"strip {sid}'s navigation headings (strips.include: [\"{sid}\"] forces it in)")


def _navigation_in_frame(ctx: RunContext, r: np.ndarray, rph_rad: np.ndarray) -> np.ndarray:
    """``R_b^m`` from other navigation angles: ``R_ENU^m R_NED->ENU R_b^n`` (no new frames)."""
    geo = ctx.geometry
    R_enu_m = geo.R_b_m[r] @ np.swapaxes(geo.R_b_enu[r], -1, -2)
    return R_enu_m @ (NED_TO_ENU @ rph_to_matrix(rph_rad))


def _misalignment(R_b_m: np.ndarray, R_c_m: np.ndarray, M: np.ndarray) -> np.ndarray:
    return np.swapaxes(R_b_m, -1, -2) @ (R_c_m @ np.ascontiguousarray(M.T))


def _heading_reversed_off(ctx: RunContext, r: np.ndarray, centre: np.ndarray) -> float:
    """Angle of the strip's mean misalignment from ``centre`` with its heading + 180 deg."""
    if r.size == 0:
        return float("nan")
    rph = ctx.obs.nav_rph_rad[r].copy()
    rph[:, 2] += np.pi
    R_i = _misalignment(_navigation_in_frame(ctx, r, rph), ctx.geometry.R_c_m[r], ctx.mounting)
    return float(rotation_angle_between(_chordal_one(R_i.sum(axis=0), r.size), centre))


def try_angle_units(ctx: RunContext, R_i: np.ndarray, rows: np.ndarray) -> None:
    """Re-run the per-image step with the AT and/or navigation angles in other units.

    Per block, from the angles as read (``value x factor``, no new frames): a
    hypothesis that brings the strips' spread from over :data:`SPREAD_DEG` to
    under it and :data:`DECISIVE_RATIO` times smaller is raised as an error
    naming the key to set.
    """
    obs, geo, M = ctx.obs, ctx.geometry, ctx.mounting
    for b in range(len(ctx.block_ids)):
        r = rows[ctx.block_index[rows] == b]
        if r.size < 2:
            continue
        uniq, g = np.unique(ctx.group[r], return_inverse=True)
        now = strip_spread(R_i[r], g, uniq.size)
        if uniq.size < 2 or now <= np.radians(SPREAD_DEG):
            continue
        bi = ctx.block_inputs(b)
        if bi.at_angle_unit not in RAD_PER_UNIT or bi.nav_angle_unit not in (*RAD_PER_UNIT,
                                                                             None):
            continue  # (the project validation refuses these)
        at_units = [u for u in RAD_PER_UNIT if u != bi.at_angle_unit]
        nav_units = ([u for u in RAD_PER_UNIT if u != bi.nav_angle_unit]
                     if bi.nav_angle_unit is not None else [])
        R_c = {None: geo.R_c_m[r]}
        R_c.update({u: opk_to_matrix(obs.at_opk_rad[r] * (RAD_PER_UNIT[u] / RAD_PER_UNIT[
            bi.at_angle_unit])) for u in at_units})
        R_b = {None: geo.R_b_m[r]}
        R_b.update({u: _navigation_in_frame(ctx, r, obs.nav_rph_rad[r] * (
            RAD_PER_UNIT[u] / RAD_PER_UNIT[bi.nav_angle_unit])) for u in nav_units})
        best = None
        for a_u, n_u in itertools.product([None, *at_units], [None, *nav_units]):
            if a_u is None and n_u is None:
                continue
            s = strip_spread(_misalignment(R_b[n_u], R_c[a_u], M), g, uniq.size)
            if best is None or s < best[0]:
                best = (s, a_u, n_u)
        if best is None:
            continue
        s, a_u, n_u = best
        if s <= np.radians(SPREAD_DEG) and s * DECISIVE_RATIO <= now:
            keys = [(ctx.key(b, "at.angle_unit"), a_u, "AT")] if a_u else []
            keys += [(ctx.key(b, "navigation.angle_unit"), n_u, "navigation")] if n_u else []
            said = " and ".join(f'{k} "{u}"' for k, u, _ in keys)
            files = " and ".join(f"the {side} file" for _, _, side in keys)
            raise ImplausibleInput(Diagnostic(
                "angle-unit",
                f"{ctx.where(b)}with {said} the strips agree to {deg_text(s)} deg (now "
                f"{deg_text(now)} deg): {files} {'is' if len(keys) == 1 else 'are'} probably in "
                + " and ".join(u for _, u, _ in keys),
                "set " + " and ".join(f'{k} to "{u}"' for k, u, _ in keys), ERROR))


def _image_scatter(R_i: np.ndarray, rows: np.ndarray, group: np.ndarray,
                   C: np.ndarray) -> list[Diagnostic]:
    """Per-image rotations far from their strip's mean (median angle): a warning."""
    if rows.size == 0:
        return []
    med = median_of(rotation_angle_between(R_i[rows], C[group[rows]]))
    if med <= np.radians(SCATTER_DEG):
        return []
    return [Diagnostic(
        "image-scatter",
        f"the per-image misalignments scatter by {deg_text(med)} deg about their strips' means "
        "(median angle), far more than an IMU and an AT (0.005 deg aerial, 0.5 deg a drone "
        "gimbal)",
        "that AT and navigation records are of the same images (image ids), the event times, "
        "the angle units")]


