"""The lever arms of a rig in the system estimate (:func:`.system.estimate_system`).

One antenna, several heads: each head ``c`` has its own lever-arm error ``dl_c``
(body frame), whose columns are ``R_b^l`` on that head's images only, next to
the GNSS shifts that all heads share. Within a strip (constant attitude) the sum
of the heads' columns is the shift's, so a shift per strip leaves the heads'
*differences* determinable but not their common part; the vertical one is never
separable from a height shift. The estimate then drops that component for the
reference head (fixed at its given value) and the other heads are determined
relative to it: :func:`_rig_lever_parameters` says so in a note.

The heads' images of one exposure share ONE navigation record (one GNSS/IMU
position): their residuals ``PC_nav - PC_AT`` have the navigation error in common,
the AT error per head. Per component, the ``n_g`` images of exposure ``g`` have::

    Cov = a I + b_g 1 1^T,   Cov^-1 = (1/a) (I - b_g / (a + n_g b_g) 1 1^T)

(``a``: the per-head AT variance; ``b_g``: the common navigation variance), images of
different exposures independent. An exposure (:func:`exposure_index`) is the images
of EQUAL ``time_s`` (the rig check's common exposures,
:func:`.rig_check.paired_cross_covariance`) in one shift group; an image without a
partner (or without a time) is its own. The normal equations are today's diagonal
sums plus one pseudo-observation per exposure and component (:class:`ExposureRows`,
Sherman-Morrison: weight ``-gamma S^2``, the exposure's weighted mean row), so the
shifts and drifts are still eliminated group by group and nothing loops over images.
The variance components (:func:`variance_components`, a moment / ANOVA estimator):
``a`` from the images' scatter about their exposure's mean (the lever arms, fitted
from those differences, take their degrees of freedom), ``b`` from the exposure
means' scatter (``E[vbar^2] = b + a / n_g``, less the shifts' degrees of freedom,
at least zero), or ``b_g`` the navigation's own variances (``nav_sigma_enu_m``, NaN
filled as :func:`.time_delay.nav_weights` does) when given. :func:`estimate_rig_system`
starts from the residuals less each head's mean per strip, solves, refits the
components to the solution's residuals and solves again until they settle
(:data:`REWEIGHT_TOL`, at most :data:`N_REWEIGHT` solutions; one or two in practice);
the covariance is scaled by the a-posteriori
``sigma0^2`` as for one camera (close to 1 with fitted components). Treating the
images as independent made the shifts' sigmas about 1.7 times too small and the
lever-arm corrections' about 2.2 times too large (``tests/test_rig_shared_nav.py``).
A one-camera project never comes here (``exposure_cov`` None: today's code path).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

LEVER_NAMES = ("dl_x", "dl_y", "dl_z")

#: A component of the reference head's lever arm is dropped instead of the worst
#: parameter when its correlation figure (variance inflation, or share of the null
#: space) is at least this fraction of the worst's (and over the limit itself): the
#: shifts (or the time delay) are then determined relative to the given lever arm of
#: the reference, the other heads' lever arms relative to it as well.
PREFER_REFERENCE = 0.1


class RigColumns:
    """The per-head lever-arm columns of the used images, block-sparse.

    Image ``i`` of head ``h`` has ``R_b^l`` (``R[i]``, ``(3, 3)``) in the three columns
    ``3 k_h .. 3 k_h + 2`` (``k_h`` the head's place among the heads with images) and
    zeros elsewhere; the normal equations are summed head by head on the compact
    ``(n, 3, 3)`` arrays (the dense ``(n, 3, 3 H)`` design is five times larger for a
    five-head rig, and most of it zero).
    """

    def __init__(self, R: np.ndarray, slot: np.ndarray, n_heads: int) -> None:
        self.R, self.slot, self.n_heads = R, slot, n_heads
        self.rows = [np.flatnonzero(slot == k) for k in range(n_heads)]

    @classmethod
    def build(cls, R_b_enu: np.ndarray, camera: np.ndarray, camera_ids: list[str],
              names: list[str]) -> tuple[set[str], RigColumns]:
        """From the used images' ``R_b_enu`` and head index; appends ``dl_x:<id>`` ... to
        ``names``; returns the heads without an image (no columns) and the columns."""
        counts = np.bincount(camera, minlength=len(camera_ids))
        heads = [c for c in range(len(camera_ids)) if counts[c]]
        missing = {camera_ids[c] for c in range(len(camera_ids)) if not counts[c]}
        for c in heads:
            names += [f"{LEVER_NAMES[j]}:{camera_ids[c]}" for j in range(3)]
        place = np.full(len(camera_ids), -1, np.intp)
        place[heads] = np.arange(len(heads))
        return missing, cls(R_b_enu, place[camera], len(heads))

    def dense(self) -> np.ndarray:
        """The ``(n, 3, 3 H)`` design (for a system with other global parameters)."""
        G = np.zeros((self.R.shape[0], 3, 3 * self.n_heads))
        for k, rows in enumerate(self.rows):
            G[rows, :, 3 * k:3 * k + 3] = self.R[rows]
        return G

    def normal(self, W: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``G^T W G`` (block diagonal) and ``G^T W r``."""
        p = 3 * self.n_heads
        N, b = np.zeros((p, p)), np.zeros(p)
        for k, rows in enumerate(self.rows):
            a = self.R[rows] * W[rows][:, :, None]
            sl = slice(3 * k, 3 * k + 3)
            N[sl, sl] = np.einsum("nkp,nkq->pq", a, self.R[rows])
            b[sl] = np.einsum("nkp,nk->p", a, r[rows])
        return N, b

    def coupling(self, W: np.ndarray, group: np.ndarray, n_groups: int,
                 tau: np.ndarray | None, q: int) -> np.ndarray:
        """``X^T W G`` per shift group, ``(n_groups, q, p)`` (``tau``: the drift's
        times, None without drifts)."""
        out = np.zeros((n_groups, q, 3 * self.n_heads))
        for h, rows in enumerate(self.rows):
            a = self.R[rows] * W[rows][:, :, None]
            g = group[rows]
            for k in range(3):
                for j in range(3):
                    out[:, k, 3 * h + j] = np.bincount(g, a[:, k, j], n_groups)
                    if tau is not None:
                        out[:, 3 + k, 3 * h + j] = np.bincount(g, a[:, k, j] * tau[rows],
                                                               n_groups)
        return out

    def fit(self, x: np.ndarray) -> np.ndarray:
        """``G x`` per image, ``(n, 3)``."""
        per_head = x[:3 * self.n_heads].reshape(self.n_heads, 3)
        return np.einsum("nkj,nj->nk", self.R, per_head[self.slot])


def _prefer_reference(names: list[str], keep: list[int], score: np.ndarray, worst: int,
                      camera_ids: list[str], reference: int, floor: float = 0.0) -> int:
    """The position in ``keep`` to drop: the reference head's lever-arm component with
    the largest ``score`` when that is at least :data:`PREFER_REFERENCE` times the
    worst's and over ``floor`` (the determinability limit); else ``worst``."""
    suffix = f":{camera_ids[reference]}"
    limit = max(floor, PREFER_REFERENCE * float(score[worst]))
    cands = [k for k, j in enumerate(keep) if names[j].startswith("dl_")
             and names[j].endswith(suffix) and score[k] > limit]
    return max(cands, key=lambda k: score[k]) if cands else worst


def _rig_lever_parameters(names: list[str], param: Callable, camera_ids: list[str],
                          no_image: set[str], dropped: dict[int, str],
                          notes: list[str]) -> list[list]:
    """Each head's three ``Parameter`` (``param(j)`` of the estimate's column ``j``), and
    the note for components determined only relative to a dropped head's."""
    from .system import Parameter

    out = []
    for cid in camera_ids:
        if cid in no_image:
            out.append([Parameter(None, None, False, f"no image of camera {cid} is used")
                        for _ in range(3)])
            continue
        out.append([param(names.index(f"{LEVER_NAMES[j]}:{cid}")) for j in range(3)])
    for j, comp in enumerate(LEVER_NAMES):
        off = [cid for cid, ps in zip(camera_ids, out) if cid not in no_image
               and not ps[j].determinable]
        on = [cid for cid, ps in zip(camera_ids, out) if ps[j].determinable]
        if off and on:
            notes.append(f"{comp} of camera(s) {', '.join(off)} not determinable (fixed at the "
                         f"given lever arm); the {comp} of camera(s) {', '.join(on)} are "
                         f"estimated relative to it: they are right if the given "
                         f"{comp} of {', '.join(off)} is")
    return out


# ---- the exposure's covariance: the heads share one navigation record ---------------

def exposure_index(time_s: np.ndarray, group: np.ndarray | None) -> tuple[np.ndarray, int]:
    """The exposure of each image, ``(n,)`` compact indices, and their number.

    Images of equal ``time_s`` (one navigation record; as :mod:`.rig_check`'s common
    exposures) in the same shift ``group`` are one exposure; an image without a finite
    time, or without a partner, is its own.
    """
    n = time_s.shape[0]
    g = np.zeros(n, np.intp) if group is None else np.asarray(group, np.intp)
    ok = np.isfinite(time_s)
    _, t_idx = np.unique(np.where(ok, time_s, 0.0), return_inverse=True)
    key = np.where(ok, t_idx.astype(np.int64) * (int(g.max(initial=0)) + 1) + g,
                   -1 - np.arange(n, dtype=np.int64))
    _, e = np.unique(key, return_inverse=True)
    e = e.reshape(-1)
    return e, int(e.max(initial=-1)) + 1


def compact(index: np.ndarray) -> tuple[np.ndarray, int]:
    """Non-negative labels renumbered ``0 .. m - 1`` in their order, and ``m``."""
    present = np.zeros(int(index.max(initial=-1)) + 1, bool)
    present[index] = True
    label = np.cumsum(present) - 1
    return label[index], int(present.sum())


class ExposureCovariance:
    """``Cov`` of one exposure's residuals, per component: ``a I + b 1 1^T``.

    ``a_m2`` ``(3,)``: the per-head (AT) variance of dE, dN, dU; ``b_m2`` ``(3,)`` the
    common (navigation) variance, or ``(N, 3)`` per image over all images like the
    estimate's other per-image inputs (the exposure takes the mean of its images').
    """

    def __init__(self, a_m2: np.ndarray, b_m2: np.ndarray, how: str,
                 exposure: np.ndarray | None = None) -> None:
        self.a_m2, self.b_m2, self.how = np.asarray(a_m2, float), np.asarray(b_m2, float), how
        #: ``(N,)`` each image's exposure (:func:`exposure_index` of the used images, -1
        #: elsewhere) when known; else found from ``time_s`` and the shift groups
        self.exposure = exposure

    def exposures(self, time_s: np.ndarray, sel: np.ndarray,
                  group: np.ndarray | None) -> tuple[np.ndarray, int]:
        """The compact exposure index of the images ``sel`` and the number of exposures."""
        if self.exposure is None:
            return exposure_index(time_s[sel], group)
        return compact(self.exposure[sel])

    def rows(self, time_s: np.ndarray, sel: np.ndarray, group: np.ndarray | None,
             W: np.ndarray, r: np.ndarray, tau: np.ndarray, G: np.ndarray,
             lever_block: RigColumns | None) -> ExposureRows:
        """The :class:`ExposureRows` of the used images ``sel``."""
        b = np.broadcast_to(self.b_m2, (sel.size, 3)) if self.b_m2.ndim == 1 else \
            self.b_m2[sel]
        return ExposureRows(*self.exposures(time_s, sel, group), W, b, r, group, tau, G,
                            lever_block)


class ExposureRows:
    """The correction of the normal equations for the exposures' common error.

    With ``w_i`` the images' (diagonal) weights, the inverse of ``diag(1/w) + b 1 1^T``
    (Sherman-Morrison) is ``diag(w) - gamma w w^T``, ``gamma = b / (1 + b sum w)``, so
    ``X^T Cov^-1 Y`` is today's diagonal sum minus ``gamma S^2 xbar ybar^T`` per exposure,
    ``S = sum w`` and ``xbar``, ``ybar`` the exposure's weighted means of the rows: one
    pseudo-observation per exposure and component, of weight ``-gamma S^2``, whose
    design row is the exposure's mean row (the shift's column stays the unit one, the
    drift's the exposure's time). Whole-array sums over the exposures (``bincount``).
    """

    def __init__(self, e: np.ndarray, n_exp: int, W: np.ndarray, b_m2: np.ndarray,
                 r: np.ndarray, group: np.ndarray | None, tau: np.ndarray,
                 G: np.ndarray, lever_block: RigColumns | None) -> None:
        self.e, self.n_exp = e, n_exp
        cnt = np.bincount(e, minlength=n_exp).astype(float)
        def total(x: np.ndarray) -> np.ndarray:  # per exposure; a broadcast x: times cnt
            if x.strides[0] == 0:
                return cnt[:, None] * x[0]
            return np.stack([np.bincount(e, x[:, k], n_exp) for k in range(3)], axis=1)
        S = total(W)
        b = total(b_m2) / cnt[:, None]
        self.S = S
        self.Wp = -(b / (1.0 + b * S)) * S**2
        self.W = W
        self.rp = self.mean(r)
        p = G.shape[2] if lever_block is None else 3 * lever_block.n_heads
        Gp = np.zeros((n_exp, 3, p))
        if lever_block is None:
            for k in range(3):
                for j in range(p):
                    Gp[:, k, j] = np.bincount(e, W[:, k] * G[:, k, j], n_exp)
        else:
            H = lever_block.n_heads
            idx = e * H + lever_block.slot
            for k in range(3):
                for j in range(3):
                    s = np.bincount(idx, W[:, k] * lever_block.R[:, k, j], n_exp * H)
                    Gp[:, k, j::3] = s.reshape(n_exp, H)
        self.Gp = Gp / S[:, :, None]
        first = np.full(n_exp, -1, np.intp)
        first[e[::-1]] = np.arange(e.size)[::-1]
        self.group = np.zeros(n_exp, np.intp) if group is None else group[first]
        self.tau = np.bincount(e, tau, n_exp) / cnt

    def mean(self, x: np.ndarray) -> np.ndarray:
        """The exposures' weighted means of ``(n, 3)`` per-component values."""
        return np.stack([np.bincount(self.e, self.W[:, k] * x[:, k], self.n_exp)
                         for k in range(3)], axis=1) / self.S

    def add_normal(self, Ngg: np.ndarray, bg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``G^T W G`` and ``G^T W r`` with the exposures' corrections."""
        p = self.Gp.shape[2]
        if not p:  # no global parameter (no lever arm): nothing to correct
            return Ngg, bg
        WG = (self.Gp * self.Wp[:, :, None]).reshape(-1, p)
        return Ngg + WG.T @ self.Gp.reshape(-1, p), bg + WG.T @ self.rp.reshape(-1)

    def add_nuisance(self, Nnn: np.ndarray, Nng: np.ndarray, bn: np.ndarray,
                     drift: bool) -> None:
        """Adds the corrections of the per-group blocks in place."""
        g, n_groups, Wp, tau = self.group, Nnn.shape[0], self.Wp, self.tau
        for k in range(3):
            Nnn[:, k, k] += np.bincount(g, Wp[:, k], n_groups)
            bn[:, k] += np.bincount(g, Wp[:, k] * self.rp[:, k], n_groups)
            if drift:
                Nnn[:, k, 3 + k] += np.bincount(g, Wp[:, k] * tau, n_groups)
                Nnn[:, 3 + k, k] += np.bincount(g, Wp[:, k] * tau, n_groups)
                Nnn[:, 3 + k, 3 + k] += np.bincount(g, Wp[:, k] * tau * tau, n_groups)
                bn[:, 3 + k] += np.bincount(g, Wp[:, k] * self.rp[:, k] * tau, n_groups)
        if not Nng.shape[2]:
            return
        # Nng: the exposures' rows summed per group (sorted once, np.add.reduceat)
        order = np.argsort(g, kind="stable")
        gs = g[order]
        starts = np.flatnonzero(np.r_[True, gs[1:] != gs[:-1]])
        a = (Wp[:, :, None] * self.Gp)[order]                      # (E, 3, p)
        Nng[gs[starts], :3, :] += np.add.reduceat(a, starts, axis=0)
        if drift:
            Nng[gs[starts], 3:, :] += np.add.reduceat(a * tau[order][:, None, None], starts,
                                                      axis=0)

    def quadratic(self, v: np.ndarray) -> float:
        """The correction of ``v^T W v`` for the residuals ``v`` ``(n, 3)``."""
        return float(np.sum(self.Wp * self.mean(v) ** 2))


#: the rig's joint estimate: at most this many solutions with the fitted exposure
#: covariance; they stop when the components refitted to the residuals change by less
#: than :data:`REWEIGHT_TOL` (relative, in variance): usually after one or two (more
#: when the start was far, e.g. AT noise nil); 0: independent images (as before)
N_REWEIGHT = 4
REWEIGHT_TOL = 0.05


def variance_components(v_all: np.ndarray, exposure: np.ndarray, n_lever: int, n_shift: int,
                        b_known: np.ndarray | None
                        ) -> tuple[np.ndarray, np.ndarray, int] | None:
    """``a`` ``(3,)`` and ``b`` ``(N, 3)`` of :class:`ExposureCovariance` from residuals.

    ``v_all`` ``(N, 3)``: residuals after the fit (NaN: not used); ``exposure`` ``(N,)``
    each image's exposure (at least for the used ones). ``a``: the scatter of
    the images about their exposure's mean, ``sum (v - vbar)^2 / (n - E - n_lever / 3)``
    (``E`` exposures; the lever arms are fitted from those differences); ``b``: the
    exposure means' scatter minus the per-head part, ``(sum vbar^2 - a sum 1/n_e) /
    (E - n_shift)`` (``E[vbar^2] = b + a / n_e``), at least zero; or ``b_known``
    (the navigation's own variances) when given. None without an exposure of two
    images or more (nothing to separate). Also returns the number of such exposures.
    """
    rows = np.flatnonzero(np.all(np.isfinite(v_all), axis=1))
    v = v_all[rows]
    e, n_exp = compact(exposure[rows])
    cnt = np.bincount(e, minlength=n_exp).astype(float)
    n_multi = int(np.count_nonzero(cnt > 1))
    dof_w = rows.size - n_exp - n_lever / 3.0
    if n_multi == 0 or dof_w < 1.0:
        return None
    vbar = np.stack([np.bincount(e, v[:, k], n_exp) for k in range(3)], axis=1) / cnt[:, None]
    a = np.sum((v - vbar[e]) ** 2, axis=0) / dof_w
    if b_known is not None:
        b = np.asarray(b_known, float)
    else:
        dof_b = max(n_exp - n_shift, 1)
        b = np.maximum((np.sum(vbar**2, axis=0) - a * np.sum(1.0 / cnt)) / dof_b, 0.0)
    b_max = b if b_known is None else np.nanmax(b[rows], axis=0)
    a = np.maximum(a, np.maximum(1e-8 * np.maximum(a, b_max), 1e-12))  # AT noise (nearly) nil
    return a, b, n_multi


def estimate_rig_system(residual_m: np.ndarray, R_b_enu: np.ndarray, time_s: np.ndarray,
                        used: np.ndarray, strip_index: np.ndarray, strip_ids: list[str],
                        block_index: np.ndarray, block_ids: list[str],
                        height_above_ground_m: np.ndarray | None,
                        component_sigma_m: np.ndarray, settings, **kw):
    """:func:`.system.estimate_system` of a rig, weighted with the exposures' covariance.

    The first components come from the residuals less each head's mean per strip (a
    head's lever-arm term and the strip's shift are constant within a strip); then the
    system is solved with :class:`ExposureCovariance` and the components refitted by
    :func:`variance_components` to its residuals, until they change by less than
    :data:`REWEIGHT_TOL` (at most :data:`N_REWEIGHT` solutions); ``b`` from
    ``nav_sigma_enu_m`` when given. Without an exposure of two heads (or
    ``camera_index``) the independent solution is returned. A note gives the components.
    """
    from .system import _groups, estimate_system
    from .time_delay import nav_weights

    args = (residual_m, R_b_enu, time_s, used, strip_index, strip_ids, block_index, block_ids,
            height_above_ground_m, component_sigma_m, settings)
    camera = kw.get("camera_index")
    if camera is None or not N_REWEIGHT:
        return estimate_system(*args, **kw)
    group, _ = _groups(settings.shift, strip_index, block_index, strip_ids, block_ids)
    nav = kw.get("nav_sigma_enu_m")
    used_rows = np.flatnonzero(used)
    b_known = None
    if nav is not None:
        sigma_m = np.asarray(component_sigma_m, float)
        w, _ = nav_weights(nav[used_rows], np.where(np.isfinite(sigma_m), sigma_m, 1.0))
        b_known = np.full(residual_m.shape, np.nan)
        b_known[used_rows] = 1.0 / w
    how = "exposure covariance (" + ("navigation sigmas" if nav is not None else
                                     "fitted variance components") + ")"
    exposure = np.full(used.shape[0], -1, np.intp)
    exposure[used_rows] = exposure_index(time_s[used_rows],
                                         None if group is None else group[used_rows])[0]
    # the start: residuals less each head's mean per strip
    key, n_keys = compact(camera[used_rows].astype(np.int64) * (int(strip_index.max()) + 1)
                          + strip_index[used_rows])
    n_strips = np.unique(strip_index[used_rows]).size
    v0 = np.full(residual_m.shape, np.nan)
    r = residual_m[used_rows]
    cnt = np.bincount(key, minlength=n_keys)
    v0[used_rows] = r - np.stack([np.bincount(key, r[:, k], n_keys) / cnt
                                  for k in range(3)], axis=1)[key]
    comps = variance_components(v0, exposure, 3 * (n_keys - n_strips), n_strips, b_known)
    if comps is None:
        return estimate_system(*args, **kw)
    a, b, n_multi = comps

    def level(a, b):  # b changes only when fitted (one value per component)
        return np.concatenate([a, b if b_known is None else np.zeros(3)])

    for _ in range(N_REWEIGHT):
        res = estimate_system(*args, exposure_cov=ExposureCovariance(a, b, how, exposure),
                              **kw)
        n_lever = sum(p.determinable for ps in res.camera_lever_arm for p in ps)
        n_shift = len(res.shifts) * (2 if settings.shift == "strip-drift" else 1)
        new = variance_components(res.residual_after_m, exposure, n_lever, n_shift, b_known)
        if new is None or np.all(np.abs(level(*new[:2]) - level(a, b))
                                 <= REWEIGHT_TOL * level(a, b)):
            break  # settled: ``res`` is weighted with (a, b) within the tolerance
        a, b, n_multi = new
    b_rms = np.sqrt(b if b.ndim == 1 else np.nanmean(b[np.all(np.isfinite(b), axis=1)], axis=0))
    res.notes.append(
        "the heads' images of an exposure share its navigation record: dE, dN, dU weighted "
        "with the exposure's covariance a I + b 1 1^T (per head sqrt(a) "
        f"{', '.join(f'{x:.4f}' for x in np.sqrt(a))} m, common sqrt(b) "
        f"{', '.join(f'{x:.4f}' for x in b_rms)} m"
        + (" from the navigation's sigmas" if nav is not None else "")
        + f"; {n_multi} exposures of two heads or more)")
    return res
