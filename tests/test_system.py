"""Full system calibration (issue 5) against simulated truth."""

import json
import re
import shutil
from dataclasses import replace

import numpy as np
import pytest
from conftest import SAMPLES

from dgcalib_gui.core.calibration import CalibrationSettings, calibrate
from dgcalib_gui.core.frames import ecef_to_geodetic
from dgcalib_gui.core.geometry import FrameSettings, Observations
from dgcalib_gui.core.system import SystemSettings
from dgcalib_gui.io.calibration_file import calibration_to_dict
from dgcalib_gui.io.loader import load_project_data
from dgcalib_gui.io.project import Project
from dgcalib_gui.simulation.block import SimConfig, simulate
from dgcalib_gui.simulation.system_effects import apply_system_effects, strip_index

TWO = SAMPLES / "oeepe_c1_two_heights" / "project.dgcal"
C1 = dict(scale=5000.0, n_strips=7, images_per_strip=14, n_cross_strips=2,
          boresight_deg=(0.092727, -0.008713, 0.059715), n_gross=0)


def observations(sim, block="1") -> Observations:
    return Observations(sim.image_id, sim.time_s, sim.pc_at_m, sim.opk_at_rad,
                        ecef_to_geodetic(sim.nav_ecef_m), sim.rph_imu_rad,
                        block=np.full(sim.n_images, block))


def settings_for(cfg, lever_cam=None, **system) -> CalibrationSettings:
    return CalibrationSettings(
        frame=FrameSettings("grid", cfg.crs), lever_gnss_m=cfg.lever_gnss_m,
        lever_camera_m=tuple(cfg.lever_cam_m if lever_cam is None else lever_cam),
        system=SystemSettings(**system))


def readme_truth():
    text = (TWO.parent / "README.md").read_text()

    def vec(label):
        m = re.search(re.escape(label) + r"[^:]*: ([-+\d., ]+) (m|mm)", text)
        return np.array([float(v) for v in m.group(1).split(",")])
    return vec("lever arm correction dl"), vec("common GNSS shift E, N, U"), \
        float(re.search(r"camera constant correction dc: ([\d.]+) mm", text).group(1))


def run_project(project):
    data = load_project_data(project)
    return calibrate(data.obs, project.settings())


def test_two_heights_recovers_lever_arm_shift_and_dc():
    dl, shift, dc = readme_truth()
    res = run_project(Project.load(TWO))
    sy = res.system
    assert sy.shift_model == "common" and len(res.blocks) == 2
    for j in (0, 1):  # horizontal lever arm: strips fly in four directions
        p = sy.lever_arm[j]
        assert p.determinable and abs(p.value - dl[j]) < 3 * p.sigma, (j, p)
        assert p.sigma < 0.01
    assert not sy.lever_arm[2].determinable
    assert "height shift" in sy.lever_arm[2].reason and sy.lever_arm[2].value is None
    assert sy.dc_mm.determinable and abs(sy.dc_mm.value - dc) < 3 * sy.dc_mm.sigma
    assert sy.dc_mm.sigma < dc / 3  # dc is really measured, not just within a wide sigma
    (s,) = sy.shifts
    assert s.id == "all"
    np.testing.assert_array_less(np.abs(s.value_m[:2] - shift[:2]), 3 * s.sigma_m[:2])
    # the U shift absorbs the vertical lever arm (body z down: -dl_z in U)
    assert abs(s.value_m[2] - (shift[2] - dl[2])) < 3 * s.sigma_m[2] + 0.003
    # the per-block boresights agree (one installation) and with the truth
    for b in res.blocks:
        assert np.all(np.abs(np.degrees(b.angles_rad) - (0.092727, -0.008713, 0.059715))
                      < 3 * np.degrees(b.sigma_rad))
    # residuals after the model scatter like the noise, not like the shift
    after = sy.residual_after_m[res.used]
    assert np.abs(after.mean(axis=0)).max() < 0.01
    # the calibration file's system section
    d = calibration_to_dict(res, Project.load(TWO).settings(), "two")["system"]
    assert d["lever_arm_correction_m"]["determinable"] == [True, True, False]
    assert d["lever_arm_correction_m"]["value"][2] is None
    assert d["dc_mm"]["determinable"] and d["shifts"][0]["id"] == "all"
    assert d["shifts"][0]["drift_m_per_h"] is None
    assert [x["block"] for x in d["boresight_drift"]] == ["1:5000", "1:10000"]


@pytest.fixture
def two_copy(tmp_path):
    shutil.copytree(TWO.parent, tmp_path / "two")
    return tmp_path / "two" / "project.dgcal"


def edit(path, **changes):
    d = json.loads(path.read_text())
    for k, v in changes.items():
        d[k] = v
    path.write_text(json.dumps(d))
    return Project.load(path)


def test_shift_per_block_makes_dc_not_determinable(two_copy):
    res = run_project(edit(two_copy, system={"shift": "block", "lever_arm": True, "dc": True}))
    assert not res.system.dc_mm.determinable and res.system.dc_mm.value is None
    assert "a shift per block absorbs the height term" in res.system.dc_mm.reason
    assert [s.id for s in res.system.shifts] == ["1:5000", "1:10000"]


def test_one_height_makes_dc_not_determinable(two_copy):
    d = json.loads(two_copy.read_text())
    res = run_project(edit(two_copy, blocks=d["blocks"][:1]))
    assert not res.system.dc_mm.determinable
    assert "two or more distinct heights" in res.system.dc_mm.reason


def test_shift_per_strip_makes_lever_arm_not_determinable(two_copy):
    res = run_project(edit(two_copy, system={"shift": "strip", "lever_arm": True, "dc": True}))
    assert [p.determinable for p in res.system.lever_arm] == [False, False, False]
    assert "a shift per strip absorbs it" in res.system.lever_arm[0].reason
    assert len(res.system.shifts) == len(res.strips) == 16


def test_strips_in_one_direction_hide_the_horizontal_lever_arm():
    cfg = SimConfig(**C1, seed=41)
    sim = simulate(cfg)
    east = np.isclose(sim.strip_course_grid_deg, 90.0)[strip_index(sim)]
    obs = observations(sim).take(east)
    res = calibrate(obs, settings_for(cfg, lever_cam=np.add(cfg.lever_cam_m, 0.05),
                                      shift="common", lever_arm=True, dc=False))
    assert len({round(s.heading_deg) // 10 for s in res.strips}) == 1  # all one way
    assert [p.determinable for p in res.system.lever_arm] == [False, False, False]
    assert "do not fly in different enough directions" in res.system.lever_arm[0].reason
    # all directions, same data otherwise: determinable
    res = calibrate(observations(sim), settings_for(cfg, lever_cam=np.add(cfg.lever_cam_m,
                                                                          0.05),
                                                    shift="common", lever_arm=True, dc=False))
    assert [p.determinable for p in res.system.lever_arm] == [True, True, False]


def test_strip_drift_recovers_shifts_and_drifts():
    cfg = SimConfig(**C1, seed=43)
    base = simulate(cfg)
    rng = np.random.default_rng(43)
    # several m/h, as float GNSS solutions drift; a strip lasts about 90 s
    drift = rng.uniform(-6.0, 6.0, (base.strip_count.size, 3))  # m/h
    sim = apply_system_effects(base, drift_enu_m_per_h=drift)
    res = calibrate(observations(sim), settings_for(cfg, shift="strip-drift", lever_arm=False,
                                                    dc=False))
    z = []
    for k, sh in enumerate(res.system.shifts):
        assert sh.id == str(k + 1)
        z.append((sh.value_m - sim.strip_shift_enu_m[k]) / sh.sigma_m)
        z.append((sh.drift_m_per_h - drift[k]) / sh.drift_sigma_m_per_h)
    z = np.array(z)
    assert np.all(np.abs(z) < 3), z
    assert 0.4 < np.mean(z**2) < 1.8  # the sigmas are realistic, not inflated
    # without the drift term the same data leave larger residuals (RMS in metres; sigma0
    # would not show it: the weights come from the data's own robust scatter)
    no_drift = calibrate(observations(sim), settings_for(cfg, shift="strip", lever_arm=False,
                                                         dc=False))

    def rms(r):
        return np.sqrt(np.mean(r.system.residual_after_m[r.used] ** 2, axis=0))
    assert np.all(rms(no_drift) > 1.04 * rms(res))


def long_block(seed, rate=None):
    cfg = SimConfig(**dict(C1, n_strips=24, images_per_strip=14, n_cross_strips=2), seed=seed)
    sim = simulate(cfg)
    if rate is not None:
        sim = apply_system_effects(sim, boresight_rate_deg_per_h=rate)
    return cfg, sim


def test_boresight_drift_is_detected():
    cfg, sim = long_block(51, rate=(0.01, 0.0, -0.01))
    res = calibrate(observations(sim), settings_for(cfg))
    (d,) = res.system.boresight_drift
    assert d.duration_h > 1.2
    assert d.significant.tolist() == [True, False, True]
    assert np.all(np.abs(d.value_deg_per_h - (0.01, 0.0, -0.01)) < 3 * d.sigma_deg_per_h)


def test_no_drift_no_alarm_at_the_stated_rate():
    """60 tests (20 flights x 3 angles) at level 1 %: 0.6 false alarms expected;
    5 or more has probability 3e-4."""
    alarms = 0
    for seed in range(20):
        cfg = SimConfig(**C1, seed=500 + seed)
        res = calibrate(observations(simulate(cfg)), settings_for(cfg))
        alarms += int(res.system.boresight_drift[0].significant.sum())
    assert alarms <= 4


def test_strip_consistency_names_a_strip_10_sigma_off():
    cfg = SimConfig(**C1, seed=61)
    sim = simulate(cfg)
    clean = calibrate(observations(sim), settings_for(cfg))
    sc = clean.system.strip_consistency
    assert sc.deviating_strips == [] and sc.p_value > 0.001
    s3 = next(s for s in clean.strips if s.id == "3")
    off = np.zeros(3)
    off[1] = 10 * s3.sigma_rad[1]  # ey of strip 3, 10 of its sigmas
    opk = sim.opk_at_rad.copy()
    m = strip_index(sim) == 2
    from dgcalib_gui.core.rotations import matrix_to_opk, opk_to_matrix, xyz_to_matrix

    M = np.diag([1.0, -1.0, -1.0])
    opk[m] = matrix_to_opk(opk_to_matrix(opk[m]) @ M.T @ xyz_to_matrix(*off) @ M)
    res = calibrate(observations(replace(sim, opk_at_rad=opk)), settings_for(cfg))
    sc = res.system.strip_consistency
    assert sc.worst_strips[0] == "3" and sc.deviating_strips == ["3"]
    assert sc.p_value < 1e-6
    assert res.outlier[m].sum() <= 1  # a strip off as a whole is not image outliers


def test_two_images_with_lever_arm_and_dc_is_not_a_linear_algebra_error(two_copy):
    """Too few images for the outlier rule's scale: equal weights, said in a note (once
    'Eigenvalues did not converge', naming nothing)."""
    for name in ("at_5000.txt", "at_10000.txt"):
        f = two_copy.with_name(name)
        rows = f.read_text().splitlines()
        f.write_text("\n".join([r for r in rows if r.startswith("#")]
                               + [r for r in rows if r and not r.startswith("#")][:1]) + "\n")
    result = run_project(Project.load(two_copy))
    system = result.system
    assert "weighted equally" in " ".join(system.notes)
    assert system.n_images == 2
    assert all(np.isfinite(sh.value_m).all() for sh in system.shifts)
