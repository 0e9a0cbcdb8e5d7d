"""The boresight misalignment: per image, and by least squares (paper eqs. 5-8).

Definitions (``docs/method.md``):

- ``R_c^b = Rx(ex) Ry(ey) Rz(ez) M``, with ``M`` the nominal mounting.
- Per image, exactly: ``R(e_i) = (R_b^m)^T R_c^m M^T``, decomposed into
  ``Rx(ex) Ry(ey) Rz(ez)`` (:func:`misalignment_matrices`).
- The least-squares estimate of eq. (8), ``x = (sum A_i^T A_i)^-1 sum A_i^T B_i``,
  from the nine equations of eq. (7) per image, **with the paper's sign error
  corrected**: element (2, 1) of the eq. (7) matrix is ``+a_k3`` (the paper
  prints ``-a_i3``, which drives ``ex`` to zero whatever its true value).

Eq. (7) is written for the paper's mounting ``M_p = diag(1, -1, -1)`` and for an
expansion about zero. For any mounting ``M`` and an expansion about a current
estimate ``E_j`` we apply it to the *reduced* camera attitude
``A = R_c^m M^T E_j^T M_p``: for ``M = M_p`` and ``E_j = I`` this is the
paper's ``A = R_c^m`` itself. ``method="paper-linear"`` is one such solve about
``E_0 = I``; ``method="iterated"`` repeats it, ``E_{j+1} = exp([x_j]) E_j``,
until the update is below 1e-13 rad. Its fixed point is the chordal rotation
mean of the per-image misalignments (the eq. (7) normal equations vanish where
``sum_i R(e_i)`` times ``E^T`` is symmetric), so the iteration starts there
(:func:`chordal_of_sums`, one SVD per group) and normally stops after one
step that confirms it.

Every estimate is computed for many groups at once (the block, or every strip)
with ``np.bincount``: no per-image or per-strip Python loops, and the normal
equations are summed from ``A`` and ``B`` directly
(:func:`eq7_normal_equations`), without the ``(N, 9, 3)`` design matrix.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .rotations import exp_so3, matrix_to_xyz, times_constant, wrap_rad, xyz_to_matrix

#: The paper's mounting: camera x forward, y left, z up.
M_PAPER = np.diag([1.0, -1.0, -1.0])

METHODS = ("iterated", "paper-linear")


def misalignment_matrices(R_c_m: np.ndarray, R_b_m: np.ndarray, M: np.ndarray) -> np.ndarray:
    """``R(e_i) = (R_b^m)^T R_c^m M^T`` for each image, ``(N, 3, 3)``."""
    return np.swapaxes(R_b_m, -1, -2) @ times_constant(R_c_m, np.asarray(M, dtype=float).T)


def chordal_of_sums(S: np.ndarray, count: np.ndarray) -> np.ndarray:
    """``U diag(1, 1, det(U V^T)) V^T`` of the SVD of each group's sum ``S`` ``(G, 3, 3)``
    of rotations (see :func:`~dgcalib_gui.core.rotations.chordal_mean`); the
    identity where ``count`` is 0."""
    S = np.array(S, dtype=float)
    S[count == 0] = np.eye(3)
    U, _, Vt = np.linalg.svd(S)
    UV = U @ Vt
    U[..., :, 2] *= np.sign(np.linalg.det(UV))[..., None]
    return U @ Vt


def eq7_system(A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (7), corrected: the nine equations of each image in ``(ex, ey, ez)``.

    For each row ``k`` of ``A = R_c^l`` (camera in the paper's mounting) and
    ``B = R_b^l``::

        [  0     -a_k3   a_k2 ]           [ b_k1 - a_k1 ]
        [ +a_k3   0      a_k1 ] * e   =   [ b_k2 + a_k2 ]
        [ -a_k2  -a_k1   0    ]           [ b_k3 + a_k3 ]

    Parameters
    ----------
    A, B : (N, 3, 3) ndarray

    Returns
    -------
    design : (N, 9, 3) ndarray
        Rows ordered k = 1..3, three equations each.
    rhs : (N, 9) ndarray
    """
    a1, a2, a3 = A[..., 0], A[..., 1], A[..., 2]  # (N, 3): column j of A over rows k
    b1, b2, b3 = B[..., 0], B[..., 1], B[..., 2]
    z = np.zeros_like(a1)
    # (N, 3 rows k, 3 equations, 3 unknowns)
    design = np.stack(
        [
            np.stack([z, -a3, a2], axis=-1),
            np.stack([a3, z, a1], axis=-1),  # +a_k3: the corrected sign
            np.stack([-a2, -a1, z], axis=-1),
        ],
        axis=-2,
    )
    rhs = np.stack([b1 - a1, b2 + a2, b3 + a3], axis=-1)
    n = A.shape[0]
    return design.reshape(n, 9, 3), rhs.reshape(n, 9)


def eq7_normal_equations(A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per image, ``A_i^T A_i`` (six distinct entries) and ``A_i^T b_i`` of eq. (7).

    The same sums as from :func:`eq7_system`'s ``(N, 9, 3)`` design, taken in the
    same order (rows k = 1..3, equations 1..3) with the zero terms left out, so
    the values are identical; nothing of size ``(N, 9, 3)`` is built.

    Parameters
    ----------
    A, B : (N, 3, 3) ndarray

    Returns
    -------
    ntn : (N, 6) ndarray
        ``N00, N01, N02, N11, N12, N22`` of ``A_i^T A_i``.
    ntb : (N, 3) ndarray
    """
    n = A.shape[0]
    ntn = np.empty((6, n))
    ntb = np.empty((3, n))
    for s in range(0, n, _CHUNK):  # blocks that stay in the cache
        e = min(n, s + _CHUNK)
        a = np.ascontiguousarray(A[s:e].transpose(1, 2, 0))  # (3 rows k, 3 columns, c)
        bm = np.ascontiguousarray(B[s:e].transpose(1, 2, 0))
        nn = ntn[:, s:e]
        nb = ntb[:, s:e]
        nn[...] = 0.0
        nb[...] = 0.0
        t = np.empty(e - s)
        r = np.empty((3, e - s))
        for k in range(3):
            a1, a2, a3 = a[k]
            r1 = np.subtract(bm[k, 0], a1, out=r[0])
            r2 = np.add(bm[k, 1], a2, out=r[1])
            r3 = np.add(bm[k, 2], a3, out=r[2])
            # rows [0, -a3, a2], [a3, 0, a1], [-a2, -a1, 0] and right-hand sides
            # r1, r2, r3: the design's non-zero products, summed in its order
            for acc, x, y, add in (
                (nn[0], a3, a3, True), (nn[0], a2, a2, True), (nn[1], a2, a1, True),
                (nn[2], a3, a1, True), (nn[3], a3, a3, True), (nn[3], a1, a1, True),
                (nn[4], a3, a2, False), (nn[5], a2, a2, True), (nn[5], a1, a1, True),
                (nb[0], a3, r2, True), (nb[0], a2, r3, False), (nb[1], a3, r1, False),
                (nb[1], a1, r3, False), (nb[2], a2, r1, True), (nb[2], a1, r2, True),
            ):
                np.multiply(x, y, out=t)
                (np.add if add else np.subtract)(acc, t, out=acc)
    return ntn.T, ntb.T


_CHUNK = 16384  # images per block of eq7_normal_equations (fits the cache)
_SYMMETRIC = (0, 1, 2, 1, 3, 4, 2, 4, 5)  # (3, 3) entries from the six


#: Images per block of :func:`estimate`: its temporaries stay a few MB however
#: large the block of images (and in the cache).
_ROWS = 65536


def _solve_groups(N6: np.ndarray, b: np.ndarray, count: np.ndarray) -> np.ndarray:
    """Eq. (8) per group from summed normal equations: ``x_g = N_g^-1 b_g``; NaN where empty.

    ``N6``: ``(G, 6)`` distinct entries of ``sum A^T A``; ``b``: ``(G, 3)``.
    """
    n_groups = count.shape[0]
    N = N6[:, _SYMMETRIC].reshape(n_groups, 3, 3)
    ok = count > 0
    x = np.full((n_groups, 3), np.nan)
    if ok.any():
        x[ok] = np.linalg.solve(N[ok], b[ok][..., None])[..., 0]
    return x


@dataclass
class BoresightEstimate:
    """Boresight estimates for ``G`` groups.

    Attributes
    ----------
    R : (G, 3, 3) ndarray
        ``Rx(ex) Ry(ey) Rz(ez)`` of each group (NaN where the group is empty).
    angles_rad : (G, 3) ndarray
        ``(ex, ey, ez)`` in radians.
    sigma_rad : (G, 3) ndarray
        Standard deviation of the per-image angles over sqrt(n); NaN for n < 2.
    n : (G,) ndarray of int
        Images used per group.
    iterations : int
    """

    R: np.ndarray
    angles_rad: np.ndarray
    sigma_rad: np.ndarray
    n: np.ndarray
    iterations: int


def estimate(
    R_c_m: np.ndarray,
    R_b_m: np.ndarray,
    M: np.ndarray,
    group: np.ndarray,
    n_groups: int,
    method: str = "iterated",
    per_image_rad: np.ndarray | None = None,
    R_i: np.ndarray | None = None,
    rows: np.ndarray | None = None,
    max_iterations: int = 30,
    tol_rad: float = 1e-13,
) -> BoresightEstimate:
    """Least-squares boresight per group (eqs. 7 and 8).

    Parameters
    ----------
    R_c_m : (N, 3, 3) ndarray
        Camera attitudes from AT in frame ``m``.
    R_b_m : (N, 3, 3) ndarray
        Navigation body attitudes in the same frame.
    M : (3, 3) array_like
        Nominal mounting.
    group : (N,) ndarray of int
        Group index of each image in ``[0, n_groups)``.
    n_groups : int
    method : {"iterated", "paper-linear"}
    per_image_rad : (N, 3) ndarray, optional
        Per-image ``(ex, ey, ez)`` for the sigma; computed when not given.
    R_i : (N, 3, 3) ndarray, optional
        :func:`misalignment_matrices` of the images, when already computed.
    rows : (K,) ndarray of int, optional
        The images to use (default: all N). They are read block by block
        (:data:`_ROWS` images at a time), so no ``(K, 3, 3)`` copies are made:
        the memory of an estimate does not grow with the block of images.
    """
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; use one of {', '.join(METHODS)}")
    Mt = np.ascontiguousarray(np.asarray(M, dtype=float).T)
    group = np.asarray(group, dtype=np.intp)
    rows = np.arange(group.shape[0]) if rows is None else np.asarray(rows, dtype=np.intp)
    blocks = [rows[s:s + _ROWS] for s in range(0, rows.size, _ROWS)]
    count = np.bincount(group[rows], minlength=n_groups)

    def reduced(r: np.ndarray) -> np.ndarray:  # camera attitude with the mounting taken out
        return R_c_m[r] @ Mt

    def misalignment(r: np.ndarray) -> np.ndarray:  # misalignment_matrices
        return R_i[r] if R_i is not None else np.swapaxes(R_b_m[r], -1, -2) @ reduced(r)

    if method == "iterated":
        # Start at the fixed point, the chordal mean of the per-image
        # misalignments; the eq. (7) step below then only confirms it (one step
        # below the tolerance, unless the start was off).
        S = np.zeros((n_groups, 9))
        for r in blocks:
            S += _grouped_sums(misalignment(r).reshape(-1, 9), group[r], n_groups)
        E = chordal_of_sums(S.reshape(n_groups, 3, 3), count)
    else:
        E = np.broadcast_to(np.eye(3), (n_groups, 3, 3)).copy()
    iterations = 0
    for iterations in range(1, (1 if method == "paper-linear" else max_iterations) + 1):
        # (E^T M_PAPER: a signed permutation, exact) per group, then one product
        G = np.swapaxes(E, -1, -2) @ M_PAPER
        N6 = np.zeros((n_groups, 6))
        b = np.zeros((n_groups, 3))
        for r in blocks:
            ntn, ntb = eq7_normal_equations(reduced(r) @ G[group[r]], R_b_m[r])
            N6 += _grouped_sums(ntn, group[r], n_groups)
            b += _grouped_sums(ntb, group[r], n_groups)
        x = _solve_groups(N6, b, count)
        x = np.where(np.isfinite(x), x, 0.0)
        if method == "paper-linear":
            # The paper's one-shot solution: x are the small angles themselves.
            E = xyz_to_matrix(x[:, 0], x[:, 1], x[:, 2])
            break
        E = exp_so3(x) @ E
        if np.max(np.abs(x), initial=0.0) < tol_rad:
            break
    empty = count == 0
    E[empty] = np.nan
    angles = matrix_to_xyz(E)
    if per_image_rad is None:
        per_image_rad = np.concatenate([matrix_to_xyz(misalignment(r)) for r in blocks]) \
            if blocks else np.zeros((0, 3))
    else:
        per_image_rad = per_image_rad[rows]
    sigma = grouped_sigma(per_image_rad, group[rows], n_groups)
    return BoresightEstimate(E, angles, sigma, count, iterations)


def _grouped_sums(values: np.ndarray, group: np.ndarray, n_groups: int) -> np.ndarray:
    """``(G, m)`` sums of the ``(n, m)`` values per group."""
    return np.stack([np.bincount(group, values[:, j], n_groups)
                     for j in range(values.shape[1])], -1)


def grouped_mean_std(
    values: np.ndarray, group: np.ndarray, n_groups: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean and standard deviation (ddof=1) of ``(N, m)`` values per group.

    Two-pass (deviations from the group mean), so large offsets do not cost
    precision. Std is NaN for groups with fewer than two values, mean NaN for
    empty groups.

    Returns
    -------
    mean : (G, m) ndarray
    std : (G, m) ndarray
    count : (G,) ndarray of int
    """
    values = np.asarray(values, dtype=float)
    count = np.bincount(group, minlength=n_groups)
    m = values.shape[1]
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.stack([np.bincount(group, values[:, j], n_groups) for j in range(m)], -1)
        mean = mean / count[:, None]
        dev = values - mean[group]
        ss = np.stack([np.bincount(group, dev[:, j] ** 2, n_groups) for j in range(m)], -1)
        std = np.sqrt(ss / (count[:, None] - 1))
    mean[count == 0] = np.nan
    std[count < 2] = np.nan
    return mean, std, count


def grouped_sigma(per_image_rad: np.ndarray, group: np.ndarray, n_groups: int) -> np.ndarray:
    """Std of the per-image angles over sqrt(n), per group (NaN for n < 2).

    Angles are unwrapped about each group's first value so a misalignment near
    +-180 degrees (a wrong mounting) does not blow up the scatter.
    """
    if per_image_rad.shape[0] == 0:
        return np.full((n_groups, 3), np.nan)
    first = np.full((n_groups, 3), 0.0)
    order = np.argsort(group, kind="stable")
    g_sorted = group[order]
    starts = np.flatnonzero(np.r_[True, g_sorted[1:] != g_sorted[:-1]])
    first[g_sorted[starts]] = per_image_rad[order[starts]]
    ref = first[group]
    unwrapped = ref + wrap_rad(per_image_rad - ref)
    _, std, count = grouped_mean_std(unwrapped, group, n_groups)
    with np.errstate(invalid="ignore", divide="ignore"):
        return std / np.sqrt(count)[:, None]
