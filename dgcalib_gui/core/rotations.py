"""Rotation matrices, stacked, with the conventions of ``docs/method.md``.

Every function takes angles in **radians** and works on whole arrays: scalar
input gives a ``(3, 3)`` matrix, ``(N,)`` input a ``(N, 3, 3)`` stack.

Conventions
-----------
- ``Rx(a) = [[1,0,0],[0,cos a,-sin a],[0,sin a,cos a]]`` and so on (active,
  right-handed).
- Omega-phi-kappa: ``R_c^m = Rx(omega) Ry(phi) Rz(kappa)`` maps camera
  coordinates into the AT frame ``m``.
- Navigation angles: ``R_b^n = Rz(heading) Ry(pitch) Rx(roll)`` maps body
  (x forward, y right wing, z down) into NED.
- Boresight: ``R_c^b = Rx(ex) Ry(ey) Rz(ez) M``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

#: Radians per unit of the angle units of the input files: a full circle is 360 deg,
#: 400 gon, 2 pi rad.
RADIANS_PER_UNIT: dict[str, float] = {"deg": np.pi / 180.0, "gon": np.pi / 200.0, "rad": 1.0}


def _trig(a: ArrayLike) -> tuple[np.ndarray, np.ndarray, float, float]:
    a = np.asarray(a, dtype=float)
    return np.cos(a), np.sin(a), 0.0, 1.0


def _stack(rows: list[list[ArrayLike]]) -> np.ndarray:
    """Build ``(..., 3, 3)`` from nine broadcastable arrays (or scalars).

    Written into one preallocated array, element by element (no intermediate
    stacks of rows).
    """
    shape = np.broadcast_shapes(*(np.shape(v) for row in rows for v in row))
    out = np.empty(shape + (3, 3))
    for i, row in enumerate(rows):
        for j, v in enumerate(row):
            out[..., i, j] = v
    return out


def wrap_rad(a: ArrayLike) -> np.ndarray:
    """Angles (radians) wrapped into ``[-pi, pi)``."""
    return np.remainder(np.asarray(a, dtype=float) + np.pi, 2.0 * np.pi) - np.pi


def times_constant(R: np.ndarray, M: ArrayLike) -> np.ndarray:
    """``R @ M`` for a stack ``R`` ``(..., 3, 3)`` and one ``(3, 3)`` matrix ``M``.

    ``M`` is made contiguous first: numpy's broadcast ``matmul`` with a
    transposed view (``R @ M.T``) is three times slower. (A ``(N * 3, 3)`` BLAS
    product is faster still when the machine is idle, but OpenBLAS threads
    spinning against other processes make it ten times slower when it is not.)
    """
    return np.matmul(R, np.ascontiguousarray(M, dtype=float))


def rot_x(a: ArrayLike) -> np.ndarray:
    """Rotation about x by ``a`` radians, shape ``a.shape + (3, 3)``."""
    c, s, z, o = _trig(a)
    return _stack([[o, z, z], [z, c, -s], [z, s, c]])


def rot_y(a: ArrayLike) -> np.ndarray:
    """Rotation about y by ``a`` radians, shape ``a.shape + (3, 3)``."""
    c, s, z, o = _trig(a)
    return _stack([[c, z, s], [z, o, z], [-s, z, c]])


def rot_z(a: ArrayLike) -> np.ndarray:
    """Rotation about z by ``a`` radians, shape ``a.shape + (3, 3)``."""
    c, s, z, o = _trig(a)
    return _stack([[c, -s, z], [s, c, z], [z, z, o]])


def xyz_to_matrix(ax: ArrayLike, ay: ArrayLike, az: ArrayLike) -> np.ndarray:
    """``Rx(ax) Ry(ay) Rz(az)``, built in closed form.

    Used for omega-phi-kappa (``R_c^m``) and for the boresight angles
    ``(ex, ey, ez)``.

    Parameters
    ----------
    ax, ay, az : (N,) array_like
        Angles in radians.

    Returns
    -------
    (N, 3, 3) ndarray
    """
    ca, sa = np.cos(ax), np.sin(ax)
    cb, sb = np.cos(ay), np.sin(ay)
    cc, sc = np.cos(az), np.sin(az)
    return _stack(
        [
            [cb * cc, -cb * sc, sb],
            [ca * sc + sa * sb * cc, ca * cc - sa * sb * sc, -sa * cb],
            [sa * sc - ca * sb * cc, sa * cc + ca * sb * sc, ca * cb],
        ]
    )


def matrix_to_xyz(R: np.ndarray) -> np.ndarray:
    """Exact decomposition ``R = Rx(ax) Ry(ay) Rz(az)``.

    ``ay = asin(R13)``, ``ax = atan2(-R23, R33)``, ``az = atan2(-R12, R11)``
    (method.md). ``ay`` is clipped to [-90, 90] degrees against rounding.

    Parameters
    ----------
    R : (..., 3, 3) array_like

    Returns
    -------
    (..., 3) ndarray
        ``(ax, ay, az)`` in radians.
    """
    R = np.asarray(R, dtype=float)
    ay = np.arcsin(np.clip(R[..., 0, 2], -1.0, 1.0))
    ax = np.arctan2(-R[..., 1, 2], R[..., 2, 2])
    az = np.arctan2(-R[..., 0, 1], R[..., 0, 0])
    return np.stack([ax, ay, az], axis=-1)


def opk_to_matrix(opk_rad: ArrayLike) -> np.ndarray:
    """``R_c^m = Rx(omega) Ry(phi) Rz(kappa)`` from ``(..., 3)`` radians."""
    opk = np.asarray(opk_rad, dtype=float)
    return xyz_to_matrix(opk[..., 0], opk[..., 1], opk[..., 2])


def matrix_to_opk(R: np.ndarray) -> np.ndarray:
    """Omega, phi, kappa (radians, ``(..., 3)``) of ``R_c^m``."""
    return matrix_to_xyz(R)


def rph_to_matrix(rph_rad: ArrayLike) -> np.ndarray:
    """``R_b^n = Rz(heading) Ry(pitch) Rx(roll)`` from ``(..., 3)`` radians.

    Parameters
    ----------
    rph_rad : (..., 3) array_like
        Roll, pitch, heading in radians (heading is true heading, clockwise
        from north).
    """
    a = np.asarray(rph_rad, dtype=float)
    cr, sr = np.cos(a[..., 0]), np.sin(a[..., 0])
    cp, sp = np.cos(a[..., 1]), np.sin(a[..., 1])
    ch, sh = np.cos(a[..., 2]), np.sin(a[..., 2])
    return _stack(
        [
            [ch * cp, ch * sp * sr - sh * cr, ch * sp * cr + sh * sr],
            [sh * cp, sh * sp * sr + ch * cr, sh * sp * cr - ch * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def matrix_to_rph(R: np.ndarray) -> np.ndarray:
    """Roll, pitch, heading (radians, heading in [0, 2 pi)) of ``R_b^n``."""
    R = np.asarray(R, dtype=float)
    pitch = -np.arcsin(np.clip(R[..., 2, 0], -1.0, 1.0))
    roll = np.arctan2(R[..., 2, 1], R[..., 2, 2])
    heading = np.mod(np.arctan2(R[..., 1, 0], R[..., 0, 0]), 2 * np.pi)
    return np.stack([roll, pitch, heading], axis=-1)


def skew(v: ArrayLike) -> np.ndarray:
    """Cross-product matrix ``[v]x`` with ``[v]x w = v x w``; ``(..., 3, 3)``."""
    v = np.asarray(v, dtype=float)
    z = np.zeros_like(v[..., 0])
    return _stack(
        [[z, -v[..., 2], v[..., 1]], [v[..., 2], z, -v[..., 0]], [-v[..., 1], v[..., 0], z]]
    )


def exp_so3(v: ArrayLike) -> np.ndarray:
    """Rotation ``exp([v]x)`` (Rodrigues) of a rotation vector in radians."""
    v = np.asarray(v, dtype=float)
    theta = np.linalg.norm(v, axis=-1)
    K = skew(v)
    small = theta < 1e-8
    safe = np.where(small, 1.0, theta)
    a = np.where(small, 1.0 - theta**2 / 6.0, np.sin(safe) / safe)
    b = np.where(small, 0.5 - theta**2 / 24.0, (1.0 - np.cos(safe)) / safe**2)
    eye = np.broadcast_to(np.eye(3), K.shape)
    return eye + a[..., None, None] * K + b[..., None, None] * (K @ K)


def log_so3(R: np.ndarray) -> np.ndarray:
    """Rotation vector (radians, ``(..., 3)``) of a rotation matrix, angle < pi."""
    R = np.asarray(R, dtype=float)
    cos_t = np.clip((np.trace(R, axis1=-2, axis2=-1) - 1.0) / 2.0, -1.0, 1.0)
    theta = np.arccos(cos_t)
    w = np.stack(
        [R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]],
        axis=-1,
    )
    s = np.sin(theta)
    small = s < 1e-8
    scale = np.where(small, 0.5 + theta**2 / 12.0, theta / (2.0 * np.where(small, 1.0, s)))
    return scale[..., None] * w


def slerp(R0: np.ndarray, R1: np.ndarray, t: ArrayLike) -> np.ndarray:
    """Rotation interpolation ``R0 exp(t log(R0^T R1))``, ``t`` in [0, 1].

    Parameters
    ----------
    R0, R1 : (N, 3, 3) ndarray
    t : (N,) array_like
    """
    t = np.asarray(t, dtype=float)
    d = log_so3(np.swapaxes(R0, -1, -2) @ R1)
    return R0 @ exp_so3(d * t[..., None])


def is_rotation(M: ArrayLike, tol: float = 1e-6) -> bool:
    """True when ``M`` is a 3x3 proper rotation (orthonormal, det +1)."""
    M = np.asarray(M, dtype=float)
    if M.shape != (3, 3) or not np.all(np.isfinite(M)):
        return False
    return bool(np.allclose(M @ M.T, np.eye(3), atol=tol) and abs(np.linalg.det(M) - 1.0) < tol)


def rounding_hint(M: ArrayLike, tol: float = 1e-6) -> str:
    """For a matrix that :func:`is_rotation` refuses: ``"; ..."`` saying that it is a
    rotation rounded to too few digits (orthonormal to 1e-3), else ``""``."""
    M = np.asarray(M, dtype=float)
    if M.shape != (3, 3) or not np.all(np.isfinite(M)) or np.linalg.det(M) < 0:
        return ""
    err = float(np.max(np.abs(M @ M.T - np.eye(3))))
    if tol < err < 1e-3:
        return (f"; it is orthonormal only to {err:.1e} (the limit is {tol:g}): a rotation "
                "rounded to too few digits? give its elements to 7 or more digits (cos 45 deg "
                "= 0.70710678)")
    return ""


def chordal_mean(R: np.ndarray, weights: ArrayLike | None = None) -> np.ndarray:
    """Rotation closest (Frobenius) to the mean of ``R`` (``(N, 3, 3)``), by SVD."""
    R = np.asarray(R, dtype=float)
    S = R.sum(axis=0) if weights is None else np.einsum("n,nij->ij", weights, R)
    U, _, Vt = np.linalg.svd(S)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))])
    return U @ D @ Vt
