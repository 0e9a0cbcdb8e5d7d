"""The rig check: each head's calibrated rotation relative to a reference head.

Definitions (``docs/method.md``: ``R_c^b = Rx(ex) Ry(ey) Rz(ez) M``):

- calibrated relative rotation of head ``c`` to the reference head ``r``:
  ``R_rel = (R_cr^b)^T R_cc^b = M_r^T E_r^T E_c M_c`` with ``E = Rx(ex) Ry(ey) Rz(ez)``
  the head's boresight;
- nominal relative rotation ``M_r^T M_c`` (what the rig's drawing says);
- the **deviation** ``D = E_r^T E_c``, in BODY axes (x forward, y right, z down),
  so that ``R_rel = M_r^T D M_c``; reported as its ``Rx Ry Rz`` angles. A rig whose
  heads kept their nominal relative orientation gives zeros; the reference row is
  zero with sigma zero. Body axes are the same for every head, so the table reads
  like roll, pitch and yaw differences whatever the heads' mountings.

Sigmas, to first order: with left perturbations ``E(a + da) = (I + [J(a) da]x) E(a)``
(``J`` of :func:`.georef._jacobian_xyz`), ``D`` moves by ``[E_r^T (J_c da_c - J_r da_r)]x D``
and its angles by ``J(d)^-1`` of that. Both heads' boresight covariances enter
(``diag(sigma^2)``), and their cross-covariance when known: images of two heads at
the same exposure share the navigation attitude, so its noise is common to both
heads' boresights and cancels in ``D`` (:func:`paired_cross_covariance` estimates it
from the exposures both heads have; without it the sigma is the larger, independent
one).

The change of a head between two calibrations A and B (:func:`relative_change`) is
``D_A^T D_B`` composed (never differenced), with the same first-order sigma from the
two files' sigmas (independent flights), and significant when ``|d| > z sigma`` as
``io/compare.py`` tests the boresight.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .diagnostics import LARGE_MISALIGNMENT_DEG, WARNING, Diagnostic, deg_text
from .rotations import log_so3, matrix_to_xyz, wrap_rad, xyz_to_matrix
from .strips import rotation_angle_between

DEFINITION = ("deviation D = E_ref^T E_cam of each head's calibrated rotation from the nominal "
              "relative rotation: R_rel = (R_c_ref^b)^T R_c^b = M_ref^T D M_cam, D as "
              "Rx(a) Ry(b) Rz(c) angles in body axes (x forward, y right, z down); zeros for a "
              "rig that kept its nominal geometry; sigmas first order from both heads' "
              "boresight sigmas")


@dataclass
class RelativeRotation:
    """One head's rotation relative to the reference head (angles in radians)."""

    camera: str
    enabled: bool
    R_rel: np.ndarray        # (3, 3) (R_c_ref^b)^T R_c^b calibrated; NaN unknown
    nominal: np.ndarray      # (3, 3) M_ref^T M_cam
    angles_rad: np.ndarray   # (3,) Rx Ry Rz angles of D = E_ref^T E_cam; NaN unknown
    sigma_rad: np.ndarray    # (3,) NaN unknown
    #: exposures both heads have (their cross-covariance from them); 0: independent
    n_pairs: int = 0


@dataclass
class RigCheck:
    reference: str
    heads: list[RelativeRotation]
    definition: str = DEFINITION
    notes: list[str] = field(default_factory=list)


def _jacobian_xyz(a: np.ndarray) -> np.ndarray:
    from .georef import _jacobian_xyz as j

    return j(a)


def relative_rotation(angles_ref_rad, sigma_ref_rad, angles_cam_rad, sigma_cam_rad,
                      cross_cov_rad2=None) -> tuple[np.ndarray, np.ndarray]:
    """Angles of ``D = E_ref^T E_cam`` and their first-order sigmas.

    Parameters
    ----------
    angles_ref_rad, angles_cam_rad : (3,) array_like
        The two boresights ``(ex, ey, ez)``.
    sigma_ref_rad, sigma_cam_rad : (3,) array_like
        Their standard deviations (NaN unknown: the sigma is NaN).
    cross_cov_rad2 : (3, 3) array_like, optional
        ``Cov(da_ref, da_cam)`` (row: reference angle, column: camera angle).

    Returns
    -------
    angles : (3,) ndarray
    sigma : (3,) ndarray
    """
    a_r, a_c = np.asarray(angles_ref_rad, float), np.asarray(angles_cam_rad, float)
    if not (np.isfinite(a_r).all() and np.isfinite(a_c).all()):
        return np.full(3, np.nan), np.full(3, np.nan)
    E_r, E_c = xyz_to_matrix(*a_r), xyz_to_matrix(*a_c)
    d = matrix_to_xyz(E_r.T @ E_c)
    s_r, s_c = np.asarray(sigma_ref_rad, float), np.asarray(sigma_cam_rad, float)
    if not (np.isfinite(s_r).all() and np.isfinite(s_c).all()):
        return d, np.full(3, np.nan)
    J_inv = np.linalg.inv(_jacobian_xyz(d))
    A = J_inv @ E_r.T @ _jacobian_xyz(a_c)     # per camera angle
    B = -J_inv @ E_r.T @ _jacobian_xyz(a_r)    # per reference angle
    cov = A @ np.diag(s_c**2) @ A.T + B @ np.diag(s_r**2) @ B.T
    if cross_cov_rad2 is not None:
        C = np.asarray(cross_cov_rad2, float)  # Cov(ref, cam)
        cov = cov + B @ C @ A.T + A @ C.T @ B.T
    return d, np.sqrt(np.maximum(np.diag(cov), 0.0))


def relative_change(angles_a_rad, sigma_a_rad, angles_b_rad, sigma_b_rad, z: float):
    """A head's relative rotation in calibration B against A: ``D_A^T D_B``, tested.

    Returns ``(diff_rad (3,), sigma_rad (3,), significant)``: the angles of the
    composed change, their first-order sigma from both (independent) calibrations,
    and per angle ``|diff| > z sigma`` (a list of bool, None where a sigma is unknown
    or zero on both sides, as ``io/compare.py`` does for the boresight).
    """
    diff, sigma = relative_rotation(angles_a_rad, sigma_a_rad, angles_b_rad, sigma_b_rad)
    sig: list[bool | None] = []
    for j in range(3):
        if not (np.isfinite(diff[j]) and np.isfinite(sigma[j]) and sigma[j] > 0):
            sig.append(None)
        else:
            sig.append(bool(abs(diff[j]) > z * sigma[j]))
    return diff, sigma, sig


def paired_cross_covariance(time_r: np.ndarray, dev_r: np.ndarray, time_c: np.ndarray,
                            dev_c: np.ndarray) -> tuple[np.ndarray | None, int]:
    """``Cov(mean_r, mean_c)`` of two heads' boresights from their common exposures.

    ``time_*``: exposure times of each head's used images; ``dev_*``: their per-image
    angles minus the head's boresight (wrapped). Images pair when their times are
    equal (one navigation record per exposure); with ``m`` pairs the per-image
    cross-covariance ``sum dev_r dev_c^T / (m - 1)`` times ``m / (n_r n_c)``. None
    (independent) with fewer than 3 pairs or when a head has two images at one time.
    """
    ok_r, ok_c = np.isfinite(time_r), np.isfinite(time_c)
    t_r, t_c = time_r[ok_r], time_c[ok_c]
    if np.unique(t_r).size != t_r.size or np.unique(t_c).size != t_c.size:
        return None, 0
    _, i, k = np.intersect1d(t_r, t_c, assume_unique=True, return_indices=True)
    m = i.size
    if m < 3:
        return None, m
    a, b = dev_r[ok_r][i], dev_c[ok_c][k]
    a = a - a.mean(axis=0)
    b = b - b.mean(axis=0)
    s = a.T @ b / (m - 1)
    return s * m / (dev_r.shape[0] * dev_c.shape[0]), m


def rig_check(ids: list[str], reference: int, enabled: list[bool], mountings: list,
              angles: list[np.ndarray], sigmas: list[np.ndarray],
              pairs: list[tuple[np.ndarray, np.ndarray]]) -> RigCheck:
    """The rig table: every head against head ``reference``.

    ``pairs[c]`` is ``(time_s, deviation_rad)`` of head ``c``'s used images (for
    :func:`paired_cross_covariance`).
    """
    heads = []
    M_r = np.asarray(mountings[reference], float)
    E_r = xyz_to_matrix(*angles[reference]) if np.isfinite(angles[reference]).all() else None
    for c, cid in enumerate(ids):
        M_c = np.asarray(mountings[c], float)
        nominal = M_r.T @ M_c
        if c == reference:
            ok = E_r is not None
            heads.append(RelativeRotation(
                cid, enabled[c], nominal.copy() if ok else np.full((3, 3), np.nan), nominal,
                np.zeros(3) if ok else np.full(3, np.nan),
                np.zeros(3) if ok else np.full(3, np.nan)))
            continue
        cross, m = paired_cross_covariance(pairs[reference][0], pairs[reference][1],
                                           pairs[c][0], pairs[c][1])
        d, s = relative_rotation(angles[reference], sigmas[reference], angles[c], sigmas[c],
                                 cross)
        if E_r is None or not np.isfinite(d).all():
            R_rel = np.full((3, 3), np.nan)
        else:
            R_rel = M_r.T @ E_r.T @ xyz_to_matrix(*angles[c]) @ M_c
        heads.append(RelativeRotation(cid, enabled[c], R_rel, nominal, d, s, m))
    return RigCheck(ids[reference], heads)


def deviation_of(per_image_rad: np.ndarray, block_rad: np.ndarray) -> np.ndarray:
    """Per-image angles minus the head's boresight, wrapped (for the pairs)."""
    return wrap_rad(per_image_rad - block_rad[None, :])


def check_mounting(index: int, camera_id: str, angles_rad: np.ndarray, mounting: np.ndarray,
                   others: list[tuple[int, str, np.ndarray]]) -> list[Diagnostic]:
    """A head whose calibrated misalignment is a mounting error, not a boresight.

    Over :data:`.diagnostics.LARGE_MISALIGNMENT_DEG`: names the head, the rotation
    between its declared and its calibrated mounting (angle and body axis), and, when
    another head's declared mounting fits within that limit, that head (swapped?).
    """
    a = np.asarray(angles_rad, float)
    if not np.isfinite(a).all():
        return []
    E = xyz_to_matrix(*a)
    angle = float(rotation_angle_between(E, np.eye(3)))
    if angle <= np.radians(LARGE_MISALIGNMENT_DEG):
        return []
    v = log_so3(E)
    axis = v / max(np.linalg.norm(v), 1e-300)
    total = E @ np.asarray(mounting, float)
    fits = [(float(rotation_angle_between(total, np.asarray(M, float))), j, oid)
            for j, oid, M in others]
    fits = [f for f in fits if f[0] < np.radians(LARGE_MISALIGNMENT_DEG)]
    hint = ""
    if fits:
        best = min(fits)
        hint = (f"; the mounting of camera {best[2]} (cameras[{best[1]}].mounting) fits it "
                f"within {deg_text(best[0])} deg: heads swapped?")
    e = np.degrees(a)
    return [Diagnostic(
        "camera-mounting",
        f"camera {camera_id}: its misalignment is {deg_text(angle)} deg (ex, ey, ez = "
        f"{e[0]:.3f}, {e[1]:.3f}, {e[2]:.3f} deg), a rotation about the body axis "
        f"({axis[0]:+.2f}, {axis[1]:+.2f}, {axis[2]:+.2f}) (x forward, y right, z down): "
        f"a boresight is a fraction of a degree, so the declared mounting of this head is "
        f"wrong" + hint,
        f"cameras[{index}].mounting of camera {camera_id} (an oblique declared nadir, or "
        "tilted the wrong way?), and its images' camera assignment", WARNING)]
