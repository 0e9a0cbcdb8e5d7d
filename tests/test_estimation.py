"""Boresight estimation, outlier rule and strips against simulated truth."""

import numpy as np
import pytest

from dgcalib_gui.core import boresight as bs
from dgcalib_gui.core import rotations as rot
from dgcalib_gui.core.calibration import CalibrationSettings, StripSettings, calibrate
from dgcalib_gui.core.diagnostics import ImplausibleInput
from dgcalib_gui.core.frames import NED_TO_ENU, GridFrame, TangentPlane
from dgcalib_gui.core.geometry import FrameSettings, Observations
from dgcalib_gui.core.outliers import flag_outliers, sidak_threshold
from dgcalib_gui.core.strips import detect_strips, strips_from_list

M_PAPER = np.diag([1.0, -1.0, -1.0])
M_DRONE = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


def random_body(n, seed=0):
    rng = np.random.default_rng(seed)
    rph = np.column_stack([rng.normal(0, 0.03, n), rng.normal(0, 0.03, n),
                           rng.uniform(0, 2 * np.pi, n)])
    return rot.rph_to_matrix(rph)


def paper_printed_eq7(A, B):
    """Eq. (7) exactly as printed in the paper, with -a_i3 at (2, 1)."""
    a1, a2, a3 = A[..., 0], A[..., 1], A[..., 2]
    b1, b2, b3 = B[..., 0], B[..., 1], B[..., 2]
    z = np.zeros_like(a1)
    design = np.stack([np.stack([z, -a3, a2], -1), np.stack([-a3, z, a1], -1),
                       np.stack([-a2, -a1, z], -1)], -2).reshape(-1, 9, 3)
    rhs = np.stack([b1 - a1, b2 + a2, b3 + a3], -1).reshape(-1, 9)
    N = np.einsum("nki,nkj->ij", design, design)
    return np.linalg.solve(N, np.einsum("nki,nk->i", design, rhs))


def test_eq7_sign_linear_solution_recovers_boresight():
    truth_deg = np.array([0.1, 0.1, 0.1])
    R_b = random_body(300)
    R_c = R_b @ rot.xyz_to_matrix(*np.radians(truth_deg)) @ M_PAPER
    est = bs.estimate(R_c, R_b, M_PAPER, np.zeros(300, int), 1, "paper-linear")
    np.testing.assert_allclose(np.degrees(est.angles_rad[0]), truth_deg, atol=1e-4)
    # element (2, 1) of every image's eq. (7) block is +a_k3
    design, _ = bs.eq7_system(R_c, R_b)
    np.testing.assert_array_equal(design[:, 1::3, 0], R_c[:, :, 2])
    # the printed sign misses ex by far more than the tolerance
    wrong = np.degrees(paper_printed_eq7(R_c, R_b))
    assert abs(wrong[0] - truth_deg[0]) > 1e-2


@pytest.mark.parametrize("M", [M_PAPER, M_DRONE], ids=["paper", "drone"])
@pytest.mark.parametrize("truth_deg", [(0.05, -0.03, 0.10), (2.0, -1.5, 1.8)])
def test_iterated_recovers_large_boresight(M, truth_deg):
    R_b = random_body(200, seed=3)
    R_c = R_b @ rot.xyz_to_matrix(*np.radians(truth_deg)) @ M
    est = bs.estimate(R_c, R_b, M, np.zeros(200, int), 1, "iterated")
    np.testing.assert_allclose(np.degrees(est.angles_rad[0]), truth_deg, atol=1e-6)
    lin = bs.estimate(R_c, R_b, M, np.zeros(200, int), 1, "paper-linear")
    if max(truth_deg) > 1:
        # the one-shot linear solution carries a second-order error (method.md)
        assert np.max(np.abs(np.degrees(lin.angles_rad[0]) - truth_deg)) > 1e-3


def test_iterated_is_the_chordal_mean_and_sigma_is_scatter():
    rng = np.random.default_rng(7)
    n = 500
    R_b = random_body(n, seed=7)
    E = rot.xyz_to_matrix(*np.radians([0.3, -0.2, 0.5]))
    noise = rot.exp_so3(rng.normal(0, np.radians(0.01), (n, 3)))
    R_c = R_b @ E @ noise @ M_PAPER
    est = bs.estimate(R_c, R_b, M_PAPER, np.zeros(n, int), 1, "iterated")
    R_i = np.swapaxes(R_b, 1, 2) @ R_c @ M_PAPER.T
    U, _, Vt = np.linalg.svd(R_i.sum(axis=0))  # independent chordal mean
    np.testing.assert_allclose(est.R[0], U @ Vt, atol=1e-12)
    per_image = rot.matrix_to_xyz(R_i)
    np.testing.assert_allclose(est.sigma_rad[0], per_image.std(axis=0, ddof=1) / np.sqrt(n),
                               rtol=1e-9)


def test_grouped_estimates_equal_separate_ones():
    n = 300
    R_b = random_body(n, seed=11)
    group = np.repeat([0, 1, 2], 100)
    truths = np.radians([[0.1, 0.0, 0.2], [0.12, -0.05, 0.18], [0.09, 0.02, 0.21]])
    E = rot.xyz_to_matrix(*truths[group].T)
    R_c = R_b @ E @ M_PAPER
    est = bs.estimate(R_c, R_b, M_PAPER, group, 3)
    np.testing.assert_allclose(est.angles_rad, truths, atol=1e-14)
    assert est.n.tolist() == [100, 100, 100]


def test_empty_group_is_nan_not_error():
    R_b = random_body(5)
    est = bs.estimate(R_b @ M_PAPER, R_b, M_PAPER, np.zeros(5, int), 2)
    assert np.all(np.isnan(est.angles_rad[1])) and est.n[1] == 0
    assert np.all(np.isfinite(est.angles_rad[0]))


# ---- a small flight, written in both AT frames ---------------------------------
def flight(frame: str, truth_deg=(0.092727, -0.008713, 0.059715), n_per=20):
    """Noise-free strips E-W, W-E and a cross strip, forward model written here."""
    lat0, lon0 = 59.25, 10.95
    rng = np.random.default_rng(5)
    strips_ = [(0.0, 90.0), (0.004, 270.0), (0.008, 90.0), (None, 0.0)]
    lat, lon, head, t = [], [], [], []
    t0 = 300000.0
    for k, (dlat, hd) in enumerate(strips_):
        s = np.linspace(-0.03, 0.03, n_per)
        if dlat is None:
            la, lo = lat0 + s * 0.4, np.full(n_per, lon0)
        else:
            la, lo = np.full(n_per, lat0 + dlat), lon0 + (s if hd == 90 else s[::-1])
        lat.append(la)
        lon.append(lo)
        head.append(np.full(n_per, hd) + rng.normal(0, 2, n_per))
        t.append(t0 + k * 400 + np.arange(n_per) * 6.0)
    lat, lon = np.radians(np.concatenate(lat)), np.radians(np.concatenate(lon))
    h = np.full(lat.shape, 865.0)
    n = lat.shape[0]
    rph = np.column_stack([rng.normal(0, 0.02, n), rng.normal(0, 0.02, n),
                           np.radians(np.concatenate(head)) % (2 * np.pi)])
    R_c_enu = NED_TO_ENU @ rot.rph_to_matrix(rph) @ rot.xyz_to_matrix(
        *np.radians(truth_deg)) @ M_PAPER
    if frame == "grid":
        g = GridFrame("EPSG:32632")
        R_c_m = rot.rot_z(g.convergence(lat, lon)) @ R_c_enu
        xyz = np.column_stack([g.from_geodetic(lat, lon), h])
        fs = FrameSettings("grid", "EPSG:32632")
    else:
        plane = TangentPlane.from_degrees(59.25, 10.95, 0.0)
        R_c_m = plane.enu_to_l0(lat, lon) @ R_c_enu
        from dgcalib_gui.core.frames import geodetic_to_ecef

        xyz = plane.from_ecef(geodetic_to_ecef(lat, lon, h))
        fs = FrameSettings("ltp", "EPSG:32632", (59.25, 10.95, 0.0))
    obs = Observations(
        image_id=np.array([f"{i:05d}" for i in range(n)]), time_s=np.concatenate(t),
        at_xyz_m=xyz, at_opk_rad=rot.matrix_to_opk(R_c_m),
        nav_llh=np.column_stack([lat, lon, h]), nav_rph_rad=rph,
    )
    return obs, CalibrationSettings(frame=fs)


def test_grid_and_ltp_give_the_same_boresight():
    truth = (0.092727, -0.008713, 0.059715)
    out = {}
    for frame in ("grid", "ltp"):
        obs, settings = flight(frame, truth)
        res = calibrate(obs, settings)
        out[frame] = np.degrees(res.block_angles_rad)
        assert len(res.strips) == 4
        assert res.n_outliers == 0
        np.testing.assert_allclose(res.pc_residual_m, 0.0, atol=1e-6)
    np.testing.assert_allclose(out["grid"], out["ltp"], atol=1e-5)
    np.testing.assert_allclose(out["grid"], truth, atol=1e-6)


def test_ignoring_convergence_or_curvature_would_be_wrong():
    """The frame chain matters: skipping gamma or the tilt moves the answer."""
    obs, settings = flight("grid")
    g = GridFrame("EPSG:32632")
    gamma = g.convergence(obs.nav_llh[:, 0], obs.nav_llh[:, 1])
    assert np.degrees(gamma).mean() > 1.5  # twenty times the boresight
    obs_l, settings_l = flight("ltp")
    # a tangent-plane origin 557 m north of the true one: the AT's vertical tilts by
    # 0.005 deg, five times the tolerance, and the projection centres move by as much
    settings_l.frame = FrameSettings("ltp", "EPSG:32632", (59.255, 10.95, 0.0))
    bad = calibrate(obs_l, settings_l)
    assert np.max(np.abs(np.degrees(bad.block_angles_rad) - (0.092727, -0.008713, 0.059715))) \
        > 1e-3
    # ... which the positions check names (a warning: under a kilometre)
    assert [d.code for d in bad.diagnostics] == ["positions-apart"]
    assert "557 m apart horizontally" in bad.diagnostics[0].message  # 0.005 deg of arc
    # an origin 61 km off cannot be one flight: an error, no result
    settings_l.frame = FrameSettings("ltp", "EPSG:32632", (59.0, 10.0, 0.0))
    with pytest.raises(ImplausibleInput, match="61 km apart"):
        calibrate(obs_l, settings_l)


def test_disabled_strip_keeps_its_own_figures():
    obs, settings = flight("grid")
    settings.strips = StripSettings(disabled=["2"])
    res = calibrate(obs, settings)
    s2 = next(s for s in res.strips if s.id == "2")
    assert not s2.enabled and s2.n_used == 20
    assert res.block_n_used == 60
    np.testing.assert_allclose(np.degrees(s2.angles_rad), (0.092727, -0.008713, 0.059715),
                               atol=1e-6)


def test_exclude_and_include_win_over_the_rule():
    obs, settings = flight("grid")
    bad = obs.at_opk_rad.copy()
    bad[5, 0] += np.radians(0.5)  # a gross error in omega of image 00005
    obs.at_opk_rad = bad
    res = calibrate(obs, settings)
    assert res.outlier[5] and not res.used[5]
    settings.include = ["00005"]
    settings.exclude = ["00007"]
    res = calibrate(obs, settings)
    assert res.used[5] and not res.used[7] and res.excluded[7]


# ---- outliers --------------------------------------------------------------------
def test_sidak_threshold():
    assert sidak_threshold(3.0, 1) == 3.0
    # scipy: norm.isf((1 - (1 - 2 * norm.sf(3)) ** (1 / 6)) / 2) = 3.50860
    assert sidak_threshold(3.0, 6) == pytest.approx(3.5086, abs=1e-4)


@pytest.mark.parametrize("seed", range(5))
def test_clean_gaussian_flags_at_most_two_percent(seed):
    rng = np.random.default_rng(seed)
    n = 1200
    group = np.repeat(np.arange(80), 15)
    values = rng.normal(0, 1, (n, 6)) * [1e-4, 1e-4, 2e-4, 0.07, 0.07, 0.1]
    values[:, 3:] += rng.normal(0, 0.2, (80, 3))[group]  # a shift per strip is no outlier
    res = flag_outliers(values, group, 80, np.ones(n, bool), k=3.0)
    assert res.flagged.mean() <= 0.02


@pytest.mark.parametrize("seed", range(10))
def test_ten_sigma_error_is_always_flagged(seed):
    rng = np.random.default_rng(100 + seed)
    n = 600
    sig = np.array([1e-4, 1e-4, 2e-4, 0.07, 0.07, 0.1])
    group = np.repeat(np.arange(40), 15)
    values = rng.normal(0, 1, (n, 6)) * sig
    i, j = rng.integers(n), rng.integers(6)
    values[i, j] += 10 * sig[j] * rng.choice([-1, 1])
    res = flag_outliers(values, group, 40, np.ones(n, bool), k=3.0)
    assert res.flagged[i]


def test_a_strip_off_as_a_whole_is_not_image_outliers():
    rng = np.random.default_rng(3)
    group = np.repeat(np.arange(10), 20)
    values = rng.normal(0, 1e-4, (200, 6))
    values[group == 4, 0] += 5e-3  # 50 sigma, the whole strip
    res = flag_outliers(values, group, 10, np.ones(200, bool), k=3.0)
    assert res.flagged[group == 4].sum() <= 1


# ---- strips ----------------------------------------------------------------------
def test_detect_strips_gap_turn_and_heading_wrap():
    t = np.array([0, 5, 10, 100, 105, 110, 115, 120, 125], float)
    h = np.radians([359, 1, 358, 90, 91, 89, 270, 271, 269])
    labels, ids = detect_strips(t[::-1], h[::-1], 30, 30)  # any input order
    assert ids == ["1", "2", "3"]
    assert labels[::-1].tolist() == ["1", "1", "1", "2", "2", "2", "3", "3", "3"]


def test_strips_from_list_reports_unknown_and_duplicates():
    ids = np.array(["01001", "01002", "1002", "02001"])
    labels, order, unknown, dup = strips_from_list(
        ids, [{"id": "a", "images": ["01001", "01002", "9"]}, {"id": "b", "images": ["02001",
                                                                                  "01002"]}])
    assert order == ["a", "b"] and unknown == ["9"] and dup == ["01002"]
    assert labels[2] == "" and labels[0] == "a" and labels[3] == "b"


def test_rows_block_by_block_equal_the_subset(monkeypatch):
    """``rows`` (read in blocks) gives the estimate of the subset itself; the iterated
    method starts at its fixed point, so one eq. (7) step confirms it."""
    rng = np.random.default_rng(21)
    n = 700
    R_b = random_body(n, seed=21)
    E = rot.xyz_to_matrix(*np.radians([0.2, -0.1, 0.4]))
    R_c = R_b @ E @ rot.exp_so3(rng.normal(0, np.radians(0.01), (n, 3))) @ M_PAPER
    group = rng.integers(0, 4, n)
    rows = np.sort(rng.choice(n, 500, replace=False))
    subset = bs.estimate(R_c[rows], R_b[rows], M_PAPER, group[rows], 4)
    monkeypatch.setattr(bs, "_ROWS", 64)  # eight blocks
    blocked = bs.estimate(R_c, R_b, M_PAPER, group, 4, rows=rows)
    np.testing.assert_allclose(blocked.R, subset.R, atol=1e-15)
    np.testing.assert_allclose(blocked.sigma_rad, subset.sigma_rad, rtol=1e-12)
    assert blocked.n.tolist() == subset.n.tolist() == np.bincount(group[rows], minlength=4).tolist()
    assert blocked.iterations == subset.iterations == 1
