"""The rig check's arithmetic (issue 19): relative rotation, its sigma, the change test.

The first-order sigma of ``D = E_ref^T E_cam`` against a Monte Carlo of the two
boresights (independent, and correlated as heads sharing the navigation are), and
the change between two calibrations composed, not differenced.
"""

import numpy as np
import pytest

from dgcalib_gui.core.rig_check import (
    paired_cross_covariance,
    relative_change,
    relative_rotation,
)
from dgcalib_gui.core.rotations import exp_so3, matrix_to_xyz, xyz_to_matrix

#: two heads' "boresights" large enough that every Jacobian matters (radians)
A_REF = np.radians([8.0, -25.0, 40.0])
A_CAM = np.radians([-15.0, 30.0, -60.0])
S_REF = np.radians([0.010, 0.020, 0.015])
S_CAM = np.radians([0.025, 0.012, 0.018])


def monte_carlo_sigma(cov6: np.ndarray, n: int = 20000) -> np.ndarray:
    rng = np.random.default_rng(19)
    d = rng.multivariate_normal(np.zeros(6), cov6, size=n)
    ar, ac = A_REF + d[:, :3], A_CAM + d[:, 3:]
    E_r = xyz_to_matrix(ar[:, 0], ar[:, 1], ar[:, 2])
    E_c = xyz_to_matrix(ac[:, 0], ac[:, 1], ac[:, 2])
    D = matrix_to_xyz(np.swapaxes(E_r, -1, -2) @ E_c)
    return D.std(axis=0)


def test_relative_rotation_is_the_composed_deviation():
    d, _ = relative_rotation(A_REF, S_REF, A_CAM, S_CAM)
    want = matrix_to_xyz(xyz_to_matrix(*A_REF).T @ xyz_to_matrix(*A_CAM))
    np.testing.assert_allclose(d, want, atol=1e-15)
    # not the transpose, not the difference of the angles
    back = matrix_to_xyz(xyz_to_matrix(*A_CAM).T @ xyz_to_matrix(*A_REF))
    assert np.abs(d - back).min() > 0.1 and np.abs(d - (A_CAM - A_REF)).max() > 0.05
    same, s0 = relative_rotation(A_REF, np.zeros(3), A_REF, np.zeros(3))
    np.testing.assert_allclose(same, 0.0, atol=1e-15)
    np.testing.assert_allclose(s0, 0.0)


@pytest.mark.parametrize("correlated", [False, True])
def test_first_order_sigma_matches_monte_carlo(correlated):
    cov = np.zeros((6, 6))
    cov[:3, :3] = np.diag(S_REF**2)
    cov[3:, 3:] = np.diag(S_CAM**2)
    cross = None
    if correlated:  # shared navigation noise: positively correlated like heads of a rig
        cross = 0.5 * np.diag(S_REF * S_CAM) + 0.1 * np.outer(S_REF, S_CAM)  # PSD
        cov[:3, 3:] = cross
        cov[3:, :3] = cross.T
        assert np.linalg.eigvalsh(cov).min() > 0
    _, sigma = relative_rotation(A_REF, S_REF, A_CAM, S_CAM, cross)
    mc = monte_carlo_sigma(cov)
    np.testing.assert_allclose(sigma, mc, rtol=0.03)
    # both heads' shares are in it: without the reference's it is clearly smaller
    _, no_ref = relative_rotation(A_REF, np.zeros(3), A_CAM, S_CAM)
    if not correlated:
        assert np.all(no_ref < 0.9 * mc)
    else:
        _, independent = relative_rotation(A_REF, S_REF, A_CAM, S_CAM)
        assert np.all(independent > 1.1 * sigma)


def test_unknown_sigmas_and_angles_are_nan_without_warnings():
    with np.errstate(all="raise"):
        d, s = relative_rotation(A_REF, [np.nan] * 3, A_CAM, S_CAM)
        assert np.isfinite(d).all() and np.isnan(s).all()
        d, s = relative_rotation([np.nan] * 3, S_REF, A_CAM, S_CAM)
        assert np.isnan(d).all() and np.isnan(s).all()


def test_change_between_two_calibrations_is_composed_and_tested():
    D_a = np.radians([0.02, -0.15, 0.30])
    turn = np.radians([0.004, -0.001, 0.0005])   # the head moved by this (body axes)
    D_b = matrix_to_xyz(xyz_to_matrix(*D_a) @ exp_so3(turn))
    sa, sb = np.radians([0.0005] * 3), np.radians([0.0004] * 3)
    diff, sigma, sig = relative_change(D_a, sa, D_b, sb, z=2.576)
    np.testing.assert_allclose(diff, matrix_to_xyz(exp_so3(turn)), atol=1e-12)
    np.testing.assert_allclose(sigma, np.hypot(sa, sb), rtol=1e-5)
    assert sig == [True, False, False]  # 0.004 deg is 6 sigma, 0.001 deg 1.6 sigma
    _, _, unknown = relative_change(D_a, [np.nan] * 3, D_b, sb, z=3.0)
    assert unknown == [None, None, None]
    _, _, zero = relative_change(D_a, np.zeros(3), D_b, np.zeros(3), z=3.0)
    assert zero == [None, None, None]


def test_paired_cross_covariance_from_common_exposures():
    rng = np.random.default_rng(5)
    n = 4000
    shared = rng.standard_normal((n, 3)) * 0.002   # navigation noise: both heads
    dev_r = shared + rng.standard_normal((n, 3)) * 0.001
    dev_c = shared + rng.standard_normal((n, 3)) * 0.001
    t = np.arange(n) * 2.0
    order = rng.permutation(n)  # any order of the images
    C, m = paired_cross_covariance(t, dev_r, t[order], dev_c[order])
    assert m == n
    np.testing.assert_allclose(np.diag(C) * n, 0.002**2, rtol=0.1)
    assert np.abs(C - np.diag(np.diag(C))).max() * n < 0.2 * 0.002**2
    # only half the exposures in common: the covariance of the means halves
    C2, m2 = paired_cross_covariance(t, dev_r, t[: n // 2], dev_c[: n // 2])
    assert m2 == n // 2
    np.testing.assert_allclose(np.diag(C2) * n * (n // 2), 0.002**2 * (n // 2), rtol=0.15)
    # two images of one head at one time: not paired
    assert paired_cross_covariance(np.r_[t[:5], t[0]], dev_r[:6], t, dev_c) == (None, 0)


def test_block_sparse_lever_columns_equal_the_dense_design():
    """The rig's lever-arm normal equations summed head by head = the dense design's."""
    from dgcalib_gui.core.system_rig import RigColumns

    rng = np.random.default_rng(2)
    n, groups = 60, 4
    R = np.linalg.qr(rng.standard_normal((n, 3, 3)))[0]
    camera = rng.integers(0, 3, n)
    camera[camera == 1] = 2  # head 1 has no image: no columns
    names: list[str] = []
    missing, cols = RigColumns.build(R, camera, ["A", "B", "C"], names)
    assert missing == {"B"} and names == ["dl_x:A", "dl_y:A", "dl_z:A", "dl_x:C", "dl_y:C",
                                          "dl_z:C"]
    G = cols.dense()
    W, r = rng.uniform(0.5, 2, (n, 3)), rng.standard_normal((n, 3))
    N, b = cols.normal(W, r)
    np.testing.assert_allclose(N, np.einsum("nkp,nk,nkq->pq", G, W, G), atol=1e-12)
    np.testing.assert_allclose(b, np.einsum("nkp,nk,nk->p", G, W, r), atol=1e-12)
    g, tau = rng.integers(0, groups, n), rng.standard_normal(n)
    C = cols.coupling(W, g, groups, tau, 6)
    for k in range(3):
        np.testing.assert_allclose(C[:, k], [np.sum((G * W[:, :, None])[g == j, k], axis=0)
                                             for j in range(groups)], atol=1e-12)
        np.testing.assert_allclose(C[:, 3 + k], [np.sum(((G * W[:, :, None])[:, k]
                                                         * tau[:, None])[g == j], axis=0)
                                                 for j in range(groups)], atol=1e-12)
    x = rng.standard_normal(6)
    np.testing.assert_allclose(cols.fit(x), G @ x, atol=1e-12)
