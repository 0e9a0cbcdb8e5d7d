"""The simulator's forward model, its files and the sample projects.

The rotation chain is rebuilt here independently of ``dgcalib_gui.simulation.block``
(from ``docs/method.md``): grid ``R_b^grid = Rz(gamma) NED_TO_ENU R_b^n``, tangent
plane ``R_b^l0 = R_e^l0 R_li^e NED_TO_ENU R_b^n``, and files are parsed with numpy.
"""

from __future__ import annotations

import hashlib
import importlib.util
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pyproj
import pytest

from dgcalib_gui.core.frames import (
    NED_TO_ENU,
    TangentPlane,
    ecef_to_geodetic,
    enu_to_ecef_matrix,
)
from dgcalib_gui.core.rotations import log_so3, rot_x, rot_y, rot_z, xyz_to_matrix
from dgcalib_gui.simulation.block import (
    SimConfig,
    nav_positions,
    simulate,
    simulate_n_images,
    write_at_file,
    write_nav_file,
)

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ROOT / "sample_projects"
CFG = SimConfig(seed=7)
UTM = "EPSG:32632"


def _T(R: np.ndarray) -> np.ndarray:
    return np.swapaxes(R, -1, -2)


def _rph_matrix(rph: np.ndarray) -> np.ndarray:
    return rot_z(rph[:, 2]) @ rot_y(rph[:, 1]) @ rot_x(rph[:, 0])


def _opk_matrix(opk: np.ndarray) -> np.ndarray:
    return rot_x(opk[:, 0]) @ rot_y(opk[:, 1]) @ rot_z(opk[:, 2])


def _utm_to_latlon(e: np.ndarray, n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    t = pyproj.Transformer.from_crs(UTM, "EPSG:4326", always_xy=True)
    lon, lat = t.transform(e, n)
    return np.radians(lat), np.radians(lon)


def _convergence(lat: np.ndarray, lon: np.ndarray) -> np.ndarray:
    f = pyproj.Proj(UTM).get_factors(np.degrees(lon), np.degrees(lat))
    return np.radians(np.asarray(f.meridian_convergence))


def _read(path: Path) -> tuple[np.ndarray, np.ndarray]:
    rows = [ln.split() for ln in path.read_text(encoding="utf-8").splitlines()
            if ln.strip() and not ln.startswith("#")]
    return np.array([r[0] for r in rows]), np.array([r[1:] for r in rows], dtype=float)


def _sha(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file() and p.suffix != ".py"}


def _tracked(folder: Path) -> set[str] | None:
    """The files git tracks under ``folder`` (relative), or None outside a git checkout."""
    import subprocess

    try:
        out = subprocess.run(["git", "ls-files", "-z", "."], cwd=folder, capture_output=True,
                             check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    return {p for p in out.decode().split("\0") if p}


def _load_make_samples():
    spec = importlib.util.spec_from_file_location("make_samples", SAMPLES / "make_samples.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["make_samples"] = mod
    spec.loader.exec_module(mod)
    return mod


# ----------------------------------------------------------------- forward model


@pytest.mark.parametrize("frame", ["grid", "ltp"])
def test_noise_free_boresight_rebuilt(frame):
    sim = simulate(replace(CFG, at_frame=frame).noise_free())
    np.testing.assert_allclose(sim.rph_imu_rad, sim.rph_true_rad, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(sim.opk_at_rad, sim.opk_true_rad)
    R_b_n = _rph_matrix(sim.rph_imu_rad)
    if frame == "grid":
        lat, lon = _utm_to_latlon(sim.pc_at_m[:, 0], sim.pc_at_m[:, 1])
        R_b_m = rot_z(_convergence(lat, lon)) @ NED_TO_ENU @ R_b_n
    else:
        tp = TangentPlane.from_degrees(59.25, 10.95, 0.0)
        llh = ecef_to_geodetic(tp.to_ecef(sim.pc_at_m))
        R_e_l0 = enu_to_ecef_matrix(np.radians(59.25), np.radians(10.95)).T
        R_b_m = R_e_l0 @ enu_to_ecef_matrix(llh[:, 0], llh[:, 1]) @ NED_TO_ENU @ R_b_n
    M = np.diag([1.0, -1.0, -1.0])
    R_e = _T(R_b_m) @ _opk_matrix(sim.opk_at_rad) @ M.T
    truth = xyz_to_matrix(*np.radians(CFG.boresight_deg))
    # 1e-12 in the tangent plane; in the grid the two convergences (PROJ's
    # get_factors here, a central difference in the simulator) are both
    # numerical derivatives, which agree to about 1e-11 rad (6e-10 degrees).
    tol = 1e-12 if frame == "ltp" else 3e-11
    np.testing.assert_allclose(R_e, np.broadcast_to(truth, R_e.shape), rtol=0, atol=tol)


def test_noise_free_projection_centre_eq2():
    sim = simulate(CFG.noise_free())
    llh = ecef_to_geodetic(sim.nav_ecef_m)  # the navigation's own position, as a user has it
    R_b_e = enu_to_ecef_matrix(llh[:, 0], llh[:, 1]) @ NED_TO_ENU @ _rph_matrix(sim.rph_imu_rad)
    lever = np.subtract(CFG.lever_cam_m, CFG.lever_gnss_m)
    pc_nav = sim.nav_ecef_m + R_b_e @ lever
    np.testing.assert_allclose(pc_nav, sim.pc_ecef_m, rtol=0, atol=1e-6)
    # and the AT projection centre (grid E, N, h) is the same point
    lat, lon = _utm_to_latlon(sim.pc_at_m[:, 0], sim.pc_at_m[:, 1])
    to_ecef = pyproj.Transformer.from_crs("EPSG:4979", "EPSG:4978", always_xy=True)
    x, y, z = to_ecef.transform(np.degrees(lon), np.degrees(lat), sim.pc_at_m[:, 2])
    np.testing.assert_allclose(np.column_stack([x, y, z]), sim.pc_ecef_m, rtol=0, atol=1e-6)


def test_gnss_shift_is_the_strip_mean_residual():
    z = (0.0, 0.0, 0.0)
    sim = simulate(replace(CFG, sigma_at_pos_m=z, sigma_nav_m=z, n_gross=0))
    R_e_enu = _T(enu_to_ecef_matrix(sim.lat_rad, sim.lon_rad))
    d_enu = np.einsum("nij,nj->ni", R_e_enu, sim.nav_ecef_m - sim.antenna_ecef_m)
    np.testing.assert_allclose(d_enu, sim.strip_shift_enu_m[sim.strip - 1], atol=1e-9)
    norms = np.linalg.norm(sim.strip_shift_enu_m, axis=1)
    assert np.all((norms >= 0.10) & (norms <= 0.30))


def test_noise_levels_and_gross_errors():
    cfg = SimConfig(n_strips=20, images_per_strip=400, n_cross_strips=0, n_gross=6, seed=3)
    sim, ref = simulate(cfg), simulate(cfg.noise_free())
    np.testing.assert_array_equal(sim.rph_true_rad, ref.rph_true_rad)
    np.testing.assert_array_equal(sim.pc_ecef_m, ref.pc_ecef_m)
    d_at = np.degrees(log_so3(_T(_opk_matrix(sim.opk_true_rad)) @ _opk_matrix(sim.opk_at_rad)))
    d_imu = np.degrees(log_so3(_T(_rph_matrix(sim.rph_true_rad)) @ _rph_matrix(sim.rph_imu_rad)))
    R_e_enu = _T(enu_to_ecef_matrix(sim.lat_rad, sim.lon_rad))
    d_nav = np.einsum("nij,nj->ni", R_e_enu, sim.nav_ecef_m - sim.antenna_ecef_m)
    d_nav -= sim.strip_shift_enu_m[sim.strip - 1]
    bad = {g.kind: [] for g in sim.gross_errors}
    for g in sim.gross_errors:
        bad[g.kind].append(g.index)
        assert sim.image_id[g.index] == g.image_id
        big = {"at_angle": d_at, "imu_angle": d_imu, "nav_position": d_nav}[g.kind][g.index]
        assert np.linalg.norm(big) > (0.02 if g.unit == "deg" else 0.8)
        lim = (0.03, 0.1) if g.unit == "deg" else (1.0, 3.0)
        assert lim[0] <= g.magnitude <= lim[1]
    assert len(sim.gross_errors) == 6 and set(bad) == {"at_angle", "imu_angle", "nav_position"}
    for d, kind, sigma in [(d_at, "at_angle", cfg.sigma_at_deg),
                           (d_imu, "imu_angle", cfg.sigma_imu_deg),
                           (d_nav, "nav_position", cfg.sigma_nav_m)]:
        good = np.delete(d, bad.get(kind, []), axis=0)
        np.testing.assert_allclose(good.std(axis=0), sigma, rtol=0.05)
        assert np.all(np.abs(good) < 6 * np.asarray(sigma))


def test_flight_plan():
    sim = simulate(CFG)
    ids = sim.image_id
    assert ids.dtype.kind == "U" and len(set(ids.tolist())) == sim.n_images == 126
    assert ids[0] == "01001" and ids[13] == "01014" and ids[14] == "02001" and ids[-1] == "09014"
    dt = np.diff(sim.time_s)
    same = sim.strip[1:] == sim.strip[:-1]
    np.testing.assert_allclose(dt[same], 0.4 * 0.23 * 5000 / 70.0, rtol=0, atol=1e-9)
    assert np.all(dt[~same] > 60.0) and sim.time_s[0] == 300000.0
    rph = np.degrees(sim.rph_true_rad)
    assert np.all(np.abs(rph[:, :2]) <= 2.0) and np.all((rph[:, 2] >= 0) & (rph[:, 2] < 360))
    gamma = np.degrees(sim.gamma_rad)
    course = sim.strip_course_grid_deg[sim.strip - 1]
    off = (rph[:, 2] - gamma - course + 180.0) % 360.0 - 180.0  # the crab
    assert np.all(np.abs(off) < 4.5) and np.ptp(off[:14]) < 0.5
    assert list(sim.strip_course_grid_deg) == [90, 270, 90, 270, 90, 270, 90, 0, 180]
    step = np.linalg.norm(np.diff(sim.pc_at_m[:14, :2], axis=0), axis=1)
    np.testing.assert_allclose(step, 460.0, atol=8.0)
    np.testing.assert_allclose(sim.h_m, 100.0 + 765.0, atol=10.0)


def test_benchmark_block_has_exactly_n_images():
    sim = simulate_n_images(12345, seed=1, images_per_strip=100, n_lines=10)
    assert sim.n_images == 12345 and len(set(sim.image_id.tolist())) == 12345
    assert sim.strip_count[-1] == 45 and sim.image_id[-1] == "124045"
    assert np.ptp(sim.pc_at_m[:, 1]) < 10 * 805.0 + 20


def test_simulator_imports_no_estimator_and_no_qt():
    code = ("import sys, dgcalib_gui.simulation.block as s; s.simulate(s.SimConfig(n_strips=2));"
            "bad = [m for m in sys.modules if m.startswith(('PySide6', 'pyqtgraph'))"
            " or m.startswith('dgcalib_gui') and m not in ('dgcalib_gui', 'dgcalib_gui.simulation',"
            " 'dgcalib_gui.simulation.block', 'dgcalib_gui.core', 'dgcalib_gui.core.frames',"
            " 'dgcalib_gui.core.rotations')];"
            "print(bad); sys.exit(1 if bad else 0)")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


# ------------------------------------------------------------------------- files


@pytest.mark.parametrize("unit, factor, dec", [("deg", 180 / np.pi, 6), ("gon", 200 / np.pi, 6),
                                               ("rad", 1.0, 9)])
def test_files_read_back(tmp_path, unit, factor, dec):
    sim = simulate(CFG)
    write_at_file(sim, tmp_path / "at.txt", unit)
    write_nav_file(sim, tmp_path / "nav.txt", UTM, unit)
    write_nav_file(sim, tmp_path / "geo.txt", "EPSG:4979", unit)
    tol_a = 0.5 * 10.0**-dec + 1e-12
    assert (tmp_path / "at.txt").read_text().splitlines()[0] == "# image_id X Y Z omega phi kappa"
    ids, at = _read(tmp_path / "at.txt")
    assert ids.tolist() == sim.image_id.tolist()
    np.testing.assert_allclose(at[:, :3], sim.pc_at_m, rtol=0, atol=5e-5 + 1e-9)
    np.testing.assert_allclose(at[:, 3:], sim.opk_at_rad * factor, rtol=0, atol=tol_a)
    ids, nav = _read(tmp_path / "nav.txt")
    assert ids.tolist() == sim.image_id.tolist()
    np.testing.assert_allclose(nav[:, 0], sim.time_s, rtol=0, atol=5e-5 + 1e-9)
    np.testing.assert_allclose(nav[:, 1:4], nav_positions(sim, UTM), rtol=0, atol=5e-5 + 1e-9)
    np.testing.assert_allclose(nav[:, 4:], sim.rph_imu_rad * factor, rtol=0, atol=tol_a)
    _, geo = _read(tmp_path / "geo.txt")
    llh = ecef_to_geodetic(sim.nav_ecef_m)
    np.testing.assert_allclose(geo[:, 1:3], np.degrees(llh[:, :2]), rtol=0, atol=5e-10 + 1e-12)
    np.testing.assert_allclose(geo[:, 3], llh[:, 2], rtol=0, atol=5e-5 + 1e-9)
    e, n = pyproj.Transformer.from_crs("EPSG:4326", UTM, always_xy=True).transform(
        geo[:, 2], geo[:, 1])
    np.testing.assert_allclose(np.column_stack([e, n]), nav[:, 1:3], rtol=0, atol=2e-4)


def test_make_samples_is_deterministic_and_committed(tmp_path):
    mod = _load_make_samples()
    mod.main([str(tmp_path / "a")])
    mod.main([str(tmp_path / "b")])
    a, b = _sha(tmp_path / "a"), _sha(tmp_path / "b")
    assert a == b and len(a) == 1 + 4 * len(mod.SAMPLES)
    # every file make_samples writes is committed as written; files a user makes beside
    # them (a calibration, a report: ignored by git) are not the generator's business
    committed = {k: hashlib.sha256((SAMPLES / k).read_bytes()).hexdigest()
                 for k in a if (SAMPLES / k).is_file()}
    assert committed == a
    tracked = _tracked(SAMPLES)
    if tracked is not None:
        ours = {"README.md"} | {s.name for s in mod.SAMPLES}
        assert {k for k in tracked if k.split("/")[0] in ours and not k.endswith(".py")} == set(a)
    for name in a:
        assert (tmp_path / "a" / name).stat().st_size < 100_000


def test_geographic_gon_sample_equals_deg_sample():
    deg, gon = SAMPLES / "oeepe_c2_5000", SAMPLES / "oeepe_c2_5000_geographic_gon"
    assert (deg / "at_eo.txt").read_bytes() == (gon / "at_eo.txt").read_bytes()
    ids_d, nav_d = _read(deg / "gnss_imu.txt")
    ids_g, nav_g = _read(gon / "gnss_imu.txt")
    assert ids_d.tolist() == ids_g.tolist() and ids_d[0] == "01001"
    d = (nav_g[:, 4:] * 0.9 - nav_d[:, 4:] + 180.0) % 360.0 - 180.0
    assert np.abs(d).max() <= 0.5e-6 + 0.45e-6 + 1e-9
    e, n = pyproj.Transformer.from_crs("EPSG:4326", UTM, always_xy=True).transform(
        nav_g[:, 2], nav_g[:, 1])
    np.testing.assert_allclose(np.column_stack([e, n]), nav_d[:, 1:3], rtol=0, atol=2e-4)
    np.testing.assert_allclose(nav_g[:, [0, 3]], nav_d[:, [0, 3]], rtol=0, atol=0)


def test_ltp_sample_is_the_grid_sample_in_another_frame():
    grid, ltp = SAMPLES / "oeepe_c1_5000", SAMPLES / "oeepe_c1_5000_ltp"
    assert (grid / "gnss_imu.txt").read_bytes() == (ltp / "gnss_imu.txt").read_bytes()
    _, a_g = _read(grid / "at_eo.txt")
    _, a_l = _read(ltp / "at_eo.txt")
    tp = TangentPlane.from_degrees(59.25, 10.95, 0.0)
    x_l = tp.to_ecef(a_l[:, :3])
    lat, lon = _utm_to_latlon(a_g[:, 0], a_g[:, 1])
    to_ecef = pyproj.Transformer.from_crs("EPSG:4979", "EPSG:4978", always_xy=True)
    x_g = np.column_stack(to_ecef.transform(np.degrees(lon), np.degrees(lat), a_g[:, 2]))
    np.testing.assert_allclose(x_l, x_g, rtol=0, atol=3e-4)
    R_enu = enu_to_ecef_matrix(lat, lon)
    R_from_ltp = _T(R_enu) @ tp.R_l0_e @ _opk_matrix(np.radians(a_l[:, 3:]))
    R_from_grid = rot_z(-_convergence(lat, lon)) @ _opk_matrix(np.radians(a_g[:, 3:]))
    d = np.degrees(log_so3(_T(R_from_grid) @ R_from_ltp))
    assert np.abs(d).max() < 3e-6
