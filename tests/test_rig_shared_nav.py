"""A rig's joint system estimate: the heads of one exposure share its navigation record.

The five heads' images of an exposure have ONE GNSS/IMU position, so their residuals
``PC_nav - PC_AT`` share its error (the AT error is per head): the estimate weights
each exposure with ``a I + b 1 1^T`` (:mod:`dgcalib_gui.core.system_rig`). Checked
against a dense generalised least-squares solution, the one-camera sigma of the same
flight when only the navigation is noisy, closed forms of the sigmas, lever-arm sigmas
that do not grow with the navigation noise, and a small Monte Carlo of the z-scores.
"""

from dataclasses import replace

import numpy as np
import pytest

from dgcalib_gui.core.calibration import CalibrationSettings, calibrate
from dgcalib_gui.core.geometry import FrameSettings
from dgcalib_gui.core.rig import CameraSettings
from dgcalib_gui.core.rotations import exp_so3
from dgcalib_gui.core.system import SystemSettings, estimate_system
from dgcalib_gui.core.system_rig import ExposureCovariance, exposure_index
from dgcalib_gui.simulation.block import SimConfig
from dgcalib_gui.simulation.rig import RigConfig, rig_observations, simulate_rig

BLOCK = SimConfig(n_strips=5, images_per_strip=10, n_cross_strips=2, n_gross=0, seed=11)
#: given minus true lever arm per head (the reference N: its true one)
DL = {"N": (0.0, 0.0, 0.0), "F": (0.03, -0.02, 0.05), "B": (-0.04, 0.02, -0.03),
      "R": (0.02, 0.03, 0.04), "L": (-0.02, -0.03, 0.02)}


def run(block: SimConfig, rig_seed: int = 5, shift: str = "strip", nav_sigma=None):
    sim = simulate_rig(RigConfig(block, seed=rig_seed))
    cams = [CameraSettings(h.id, h.mounting, tuple(np.add(h.lever_cam_m, DL[h.id])))
            for h in sim.heads]
    st = CalibrationSettings(frame=FrameSettings("grid", block.crs),
                             lever_gnss_m=block.lever_gnss_m, cameras=cams,
                             system=SystemSettings(shift=shift, lever_arm=True, dc=False))
    obs = rig_observations(sim)
    if nav_sigma is not None:
        obs = replace(obs, nav_sigma_enu_m=np.tile(nav_sigma, (len(obs.image_id), 1)))
    return sim, st, obs, calibrate(obs, st)


def lever_errors(sim, res):
    """(head, component, error, sigma) of the determinable lever-arm corrections."""
    return [(h.id, j, p.value - DL[h.id][j], p.sigma)
            for h, ps in zip(sim.heads, res.system.camera_lever_arm)
            for j, p in enumerate(ps) if p.determinable]


@pytest.mark.parametrize(("delay", "lever"), [(False, True), (True, True), (False, False)])
def test_normal_equations_equal_a_dense_generalised_least_squares(delay, lever):
    """Lever arms per head (or none), shift and drift per strip (and a time delay: the
    dense design), through the exposure rows, against ``(X^T C^-1 X)^-1 X^T C^-1 y`` with the
    full block-diagonal covariance."""
    rng = np.random.default_rng(4)
    n_heads, n_strips, per = 3, 3, 5
    exp_t = np.arange(n_strips * per, dtype=float) * 10.0
    strip_of = np.repeat(np.arange(n_strips), per)
    t = np.tile(exp_t, n_heads)
    strip = np.tile(strip_of, n_heads)
    cam = np.repeat(np.arange(n_heads), n_strips * per)
    keep = np.ones(t.size, bool)
    keep[[3, 20, 33]] = False  # exposures with fewer heads
    t, strip, cam = t[keep], strip[keep], cam[keep]
    n = t.size
    R = exp_so3(rng.normal(0, 0.8, (n, 3)))
    y = rng.normal(0, 0.05, (n, 3))
    a = np.array([0.02, 0.03, 0.04]) ** 2
    b = rng.uniform(0.5, 2.0, (n, 3)) * np.array([0.05, 0.06, 0.08]) ** 2
    e, n_exp = exposure_index(t, strip)
    assert n_exp == n_strips * per
    b_e = np.stack([np.bincount(e, b[:, k]) / np.bincount(e) for k in range(3)], axis=1)[e]
    ids = [f"c{k}" for k in range(n_heads)]
    vel = rng.normal(0, 50, (n, 3))
    res = estimate_system(y, R, t, np.ones(n, bool), strip, ["s0", "s1", "s2"],
                          np.zeros(n, np.intp), ["b"], None, np.sqrt(a),
                          SystemSettings(shift="strip-drift", lever_arm=lever, dc=False,
                                         time_delay="one" if delay else "off"),
                          velocity_enu_m_s=vel if delay else None,
                          camera_index=cam, camera_ids=ids,
                          exposure_cov=ExposureCovariance(a, b, "test"))
    # the dense reference: rows (image, component), columns lever arms then shift+drift
    tau = (t - np.array([t[strip == s].mean() for s in range(n_strips)])[strip]) / 3600
    X = np.zeros((n, 3, 3 * n_heads + 6 * n_strips + delay))
    for i in range(n):
        X[i, :, 3 * cam[i]:3 * cam[i] + 3] = R[i]
        X[i, :, 3 * n_heads + 6 * strip[i]:3 * n_heads + 6 * strip[i] + 3] = np.eye(3)
        X[i, :, 3 * n_heads + 6 * strip[i] + 3:3 * n_heads + 6 * strip[i] + 6] = \
            np.eye(3) * tau[i]
    if delay:
        X[:, :, -1] = -vel
    L = 3 * n_heads if lever else 0
    X = X[:, :, 3 * n_heads - L:]
    C = np.zeros((n, 3, n, 3))
    for k in range(3):
        C[:, k, :, k] = (e[:, None] == e[None, :]) * b_e[:, k][:, None]
        C[np.arange(n), k, np.arange(n), k] += a[k]
    Ci = np.linalg.inv(C.reshape(3 * n, 3 * n))
    Xf = X.reshape(3 * n, -1)
    N = Xf.T @ Ci @ Xf
    x = np.linalg.solve(N, Xf.T @ Ci @ y.reshape(-1))
    v = y.reshape(-1) - Xf @ x
    s0 = np.sqrt(v @ Ci @ v / (3 * n - Xf.shape[1]))
    sig = s0 * np.sqrt(np.diag(np.linalg.inv(N)))
    assert res.weighting == "test"
    assert res.sigma0 == pytest.approx(s0, rel=1e-9)
    got = [p for ps in res.camera_lever_arm for p in ps]
    assert all(p.determinable for p in got)
    assert len(got) == L
    np.testing.assert_allclose([p.value for p in got], x[:L], rtol=0, atol=1e-10)
    np.testing.assert_allclose([p.sigma for p in got], sig[:L], rtol=1e-8)
    assert len(res.shifts) == n_strips
    if delay:
        dt = res.time_delay.delays[0]
        assert dt.value_s == pytest.approx(x[-1], abs=1e-12)
        assert dt.sigma_s == pytest.approx(sig[-1], rel=1e-8)
    for s, sh in enumerate(res.shifts):
        c0 = L + 6 * s
        np.testing.assert_allclose(sh.value_m, x[c0:c0 + 3], rtol=0, atol=1e-10)
        np.testing.assert_allclose(sh.sigma_m, sig[c0:c0 + 3], rtol=1e-8)
        np.testing.assert_allclose(sh.drift_m_per_h, x[c0 + 3:c0 + 6], rtol=0, atol=1e-8)
        np.testing.assert_allclose(sh.drift_sigma_m_per_h, sig[c0 + 3:c0 + 6], rtol=1e-8)


def test_navigation_noise_only_five_heads_know_the_shift_no_better_than_one():
    """AT noise (nearly) nil: every head of an exposure has the same residual, so the
    rig's shift sigma is the one-camera sigma of the same flight (the nadir head alone);
    the lever arms, from the heads' differences, are sharp and right."""
    block = replace(BLOCK, sigma_at_pos_m=(1e-4, 1e-4, 1e-4))
    sim, st, obs, res = run(block)
    head = sim.heads[0]
    one = replace(obs.take(np.arange(sim.n_exposures)), camera=None)
    plain = replace(st, cameras=[], mounting=head.mounting,
                    lever_camera_m=tuple(np.add(head.lever_cam_m, DL["N"])))
    ref = calibrate(one, plain)
    assert [s.id for s in res.system.shifts] == [s.id for s in ref.system.shifts]
    ratio = np.array([s.sigma_m / r.sigma_m for s, r in zip(res.system.shifts,
                                                             ref.system.shifts)])
    np.testing.assert_allclose(ratio, 1.0, atol=0.05)  # independent images: 1/sqrt(5)
    for s, r in zip(res.system.shifts, ref.system.shifts):
        np.testing.assert_allclose(s.value_m, r.value_m, atol=0.1 * np.max(r.sigma_m))
    errs = lever_errors(sim, res)
    assert len(errs) == 12  # F, B, R, L relative to N
    for hid, j, err, sigma in errs:
        assert sigma < 1e-3, (hid, j, sigma)  # not the navigation's ~1 cm
        assert abs(err) < 3 * sigma + 1e-5, (hid, j, err, sigma)


@pytest.fixture(scope="module")
def noisy():
    return run(BLOCK)


def test_sigmas_match_their_closed_forms_and_the_truth(noisy):
    sim, _, _, res = noisy
    c = sim.config.block
    nav2, at2 = np.square(c.sigma_nav_m), np.square(c.sigma_at_pos_m)
    counts = sim.flight.strip_count
    for s, true, k in zip(res.system.shifts, sim.flight.strip_shift_enu_m, counts):
        closed = np.sqrt((nav2 + at2 / 5) / k)  # the exposure mean's variance / k
        assert np.all(np.abs(s.sigma_m / closed - 1) < 0.3), (s.id, s.sigma_m, closed)
        assert np.all(np.abs(s.value_m - true) < 3.5 * s.sigma_m), (s.id, s.value_m, true)
    for hid, j, err, sigma in lever_errors(sim, res):
        assert abs(err) < 3.5 * sigma, (hid, j, err, sigma)
    assert res.system.weighting == "exposure covariance (fitted variance components)"
    assert any("share its navigation record" in s for s in res.system.notes)


def test_lever_arm_sigmas_do_not_grow_with_the_navigation_noise(noisy):
    """Same AT noise, navigation noise off: the heads' lever arms come from the
    differences within the exposures, which the common error does not touch."""
    sim, _, _, res = noisy
    _, _, _, quiet = run(replace(BLOCK, sigma_nav_m=(0.0, 0.0, 0.0)))
    a = np.array([s for *_, s in lever_errors(sim, res)])
    b = np.array([s for *_, s in lever_errors(sim, quiet)])
    np.testing.assert_allclose(a / b, 1.0, atol=0.1)  # independent weights: about 2.3


def test_navigation_sigmas_give_the_common_part(noisy):
    sim, _, _, fitted = noisy
    _, _, _, res = run(BLOCK, nav_sigma=sim.config.block.sigma_nav_m)
    c = sim.config.block
    for s, k in zip(res.system.shifts, sim.flight.strip_count):
        closed = np.sqrt((np.square(c.sigma_nav_m) + np.square(c.sigma_at_pos_m) / 5) / k)
        assert np.all(np.abs(s.sigma_m / closed - 1) < 0.3)
    for (_, _, _, s1), (_, _, _, s2) in zip(lever_errors(sim, res), lever_errors(sim, fitted)):
        assert abs(s1 / s2 - 1) < 0.15
    assert res.system.weighting == "exposure covariance (navigation sigmas)"
    assert any("from the navigation's sigmas" in s for s in res.system.notes)


def test_monte_carlo_z_scores_of_shifts_and_lever_arms():
    """12 flights: the z-scores' RMS near 1 (independent weights gave about 1.75 for
    the shifts and 0.45 for the lever arms)."""
    zs, zl = [], []
    block = replace(BLOCK, n_strips=4, images_per_strip=8, n_cross_strips=1)
    for seed in range(12):
        sim, _, _, res = run(replace(block, seed=200 + seed), rig_seed=300 + seed)
        for s, true in zip(res.system.shifts, sim.flight.strip_shift_enu_m):
            zs.append((s.value_m - true) / s.sigma_m)
        zl += [err / sigma for *_, err, sigma in lever_errors(sim, res)]
    rms_s = np.sqrt(np.mean(np.square(zs), axis=0))
    rms_l = np.sqrt(np.mean(np.square(zl)))
    assert np.all((rms_s > 0.75) & (rms_s < 1.3)), rms_s
    assert 0.75 < rms_l < 1.3, rms_l
