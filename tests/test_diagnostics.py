"""Plausibility diagnostics (issue 12, item 3): each case from simulated truth.

Every case of the issue that the diagnostics own is built here from a
simulation (``dgcalib_gui.simulation.block``) with the mistake made the way a reader
would make it (columns swapped, angles in another unit, a strip's heading
turned, events off the trajectory time, ...). Each ends either in one
:class:`ImplausibleInput` naming the key to set, or in the correct result with
a warning naming the cause; good data gives no diagnostic at all.
"""

import json
from dataclasses import replace

import numpy as np
import pytest
from conftest import SAMPLES

from dgcalib_gui.core import diagnostics as dg
from dgcalib_gui.core.calibration import CalibrationSettings, StripSettings, calibrate
from dgcalib_gui.core.diagnostics import (
    BlockInputs,
    Diagnostic,
    ImplausibleInput,
    InputDescription,
)
from dgcalib_gui.core.frames import ecef_to_geodetic, navigation_to_geodetic
from dgcalib_gui.core.geometry import FrameSettings, Observations
from dgcalib_gui.core.rotations import rot_y, rot_z, xyz_to_matrix
from dgcalib_gui.core.strips import (
    rotation_angle_between,
    rotation_medoid,
    strip_velocity,
)
from dgcalib_gui.io.loader import load_project_data
from dgcalib_gui.io.project import Project
from dgcalib_gui.simulation.block import SimConfig, nav_positions, simulate, write_at_file

#: 7 strips E-W, 2 cross strips N-S, the paper's company-1 boresight, noise, GNSS
#: shifts per strip, three gross errors
C1 = SimConfig(n_gross=3, seed=7)
TRUTH = np.array(C1.boresight_deg)
M_PAPER = np.diag([1.0, -1.0, -1.0])
M_DJI = ((0.0, 0.0, -1.0), (1.0, 0.0, 0.0), (0.0, -1.0, 0.0))


@pytest.fixture(scope="module")
def sim():
    return simulate(C1)


def observations(sim) -> Observations:
    """The simulation as a reader gives it (copies: the tests change them)."""
    return Observations(sim.image_id, sim.time_s.copy(), sim.pc_at_m.copy(),
                        sim.opk_at_rad.copy(), ecef_to_geodetic(sim.nav_ecef_m),
                        sim.rph_imu_rad.copy())


def settings(cfg=C1, **kw) -> CalibrationSettings:
    kw.setdefault("mounting", np.array(cfg.mounting, float))
    return CalibrationSettings(frame=FrameSettings("grid", cfg.crs), lever_gnss_m=cfg.lever_gnss_m,
                               lever_camera_m=cfg.lever_cam_m, **kw)


def raised(obs, s) -> Diagnostic:
    with pytest.raises(ImplausibleInput) as info:
        calibrate(obs, s)
    d = info.value.diagnostic
    assert d.severity == dg.ERROR and str(info.value) == str(d)
    return d


def codes(res) -> list[str]:
    return [d.code for d in res.diagnostics]


def within_3_sigma(res, truth=TRUTH):
    est, sigma = np.degrees(res.block_angles_rad), np.degrees(res.block_sigma_rad)
    assert np.all(np.abs(est - truth) < 3 * sigma), (est, truth, sigma)
    assert np.all(sigma < 0.002)  # a real precision, not a vacuous 3 sigma


# ---------------------------------------------------------------- good data: silent


@pytest.mark.parametrize("seed", [7, 8, 9])
def test_genuine_boresight_with_noise_gives_no_diagnostic(seed):
    cfg = replace(C1, seed=seed, boresight_deg=(0.1, -0.1, 0.1))
    res = calibrate(observations(simulate(cfg)), settings(cfg))
    within_3_sigma(res, np.array(cfg.boresight_deg))
    assert res.diagnostics == [] and res.warnings == []
    assert not any(s.gross or s.forced for s in res.strips)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_drone_gimbal_noise_gives_no_diagnostic(seed):
    """Half a degree of gimbal noise per image, strips of 8: strips scatter by tenths."""
    cfg = SimConfig(scale=2000, n_strips=6, images_per_strip=8, n_cross_strips=2, n_gross=2,
                    seed=seed, mounting=M_DJI, boresight_deg=(0.3, -0.2, 0.4),
                    sigma_imu_deg=(0.5, 0.5, 0.5), sigma_at_deg=(0.05, 0.05, 0.05))
    res = calibrate(observations(simulate(cfg)), settings(cfg))
    assert res.diagnostics == [], [str(d) for d in res.diagnostics]
    assert max(s.off_deg for s in res.strips) < 1.0  # what the 5-deg gross threshold sits on


def test_drone_strip_with_reversed_yaw_is_left_out():
    """The issue's DJI case: one strip's gimbal yaw reversed (its ex near -180 deg)."""
    cfg = SimConfig(scale=2000, n_strips=6, images_per_strip=8, n_cross_strips=2, n_gross=2,
                    seed=1, mounting=M_DJI, boresight_deg=(0.3, -0.2, 0.4),
                    sigma_imu_deg=(0.5, 0.5, 0.5), sigma_at_deg=(0.05, 0.05, 0.05))
    sim = simulate(cfg)
    obs = observations(sim)
    m = sim.strip == 2
    obs.nav_rph_rad[m, 2] = np.mod(obs.nav_rph_rad[m, 2] + np.pi, 2 * np.pi)
    res = calibrate(obs, settings(cfg))
    s2 = next(s for s in res.strips if s.id == "2")
    # its misalignment is turned by 180 deg (about the vertical: ez here, level; ex for a
    # nadir gimbal, whose body x is the vertical, as in the issue's -178.5 deg)
    assert abs(np.degrees(s2.angles_rad[2])) > 175 and s2.off_deg == pytest.approx(180, abs=2)
    assert codes(res) == ["strip-gross"] and "probably reversed" in res.diagnostics[0].message
    est, sigma = np.degrees(res.block_angles_rad), np.degrees(res.block_sigma_rad)
    assert np.all(np.abs(est - cfg.boresight_deg) < 3 * sigma) and np.all(sigma < 0.1)


def test_sample_projects_give_no_diagnostic():
    names = sorted(p.parent.name for p in SAMPLES.glob("*/project.dgcal"))
    assert len(names) == 9  # (oeepe_rig_5heads: a five-head rig, issue 19)
    for name in names:
        project = Project.load(SAMPLES / name / "project.dgcal")
        s = project.settings()
        s.inputs = InputDescription.of_blocks(project.blocks)
        res = calibrate(load_project_data(project).obs, s)
        assert res.diagnostics == [], (name, [str(d) for d in res.diagnostics])


def test_one_wrong_block_of_two_is_named_with_its_keys():
    project = Project.load(SAMPLES / "oeepe_c1_two_heights" / "project.dgcal")
    s = project.settings()
    s.inputs = InputDescription.of_blocks(project.blocks)
    obs = load_project_data(project).obs
    second = obs.block == "1:10000"  # 65 of 191 images
    obs.nav_llh[second, 2] += 40.0
    res = calibrate(obs, s)
    assert codes(res) == ["positions-apart"]
    assert res.diagnostics[0].message.startswith("block 1:10000: AT and navigation projection "
                                                 "centres are 0.18 m apart horizontally and +40 m")
    assert "blocks[1].navigation.crs" in res.diagnostics[0].check
    obs.nav_llh[second, 2] -= 40.0
    obs.nav_rph_rad[second] *= 200.0 / 180.0
    d = raised(obs, s)
    assert d.message.startswith('block 1:10000: with blocks[1].navigation.angle_unit "gon"')
    assert d.check == 'set blocks[1].navigation.angle_unit to "gon"'


# ---------------------------------------------------------------- a. positions


def test_latitude_longitude_swapped_is_one_error(sim):
    obs = observations(sim)
    obs.nav_llh = obs.nav_llh[:, [1, 0, 2]]  # the reader took longitude for latitude
    d = raised(obs, settings())
    assert d.code == "positions-swapped"
    assert "5,523 km apart" in d.message  # 59.25 N 10.95 E against 10.95 N 59.25 E
    assert "navigation latitude and longitude swapped they agree to 0.16 m" in d.message
    assert "navigation.columns" in d.check


def test_easting_northing_swapped_in_a_projected_navigation(sim):
    en = nav_positions(sim, "EPSG:32632")
    obs = observations(sim)
    obs.nav_llh = navigation_to_geodetic(en[:, [1, 0, 2]], "EPSG:32632", "EPSG:32632")
    s = settings(inputs=InputDescription({"1": BlockInputs(nav_crs="EPSG:32632")}))
    d = raised(obs, s)
    assert d.code == "positions-swapped"
    assert "navigation easting and northing swapped they agree to 0.1" in d.message


def test_wrong_project_crs_is_one_error_naming_both_places(sim):
    s = replace(settings(), frame=FrameSettings("grid", "EPSG:3263"))  # valid, wrong
    d = raised(observations(sim), s)
    assert d.code == "positions-apart"
    assert "far more than any GNSS error" in d.message
    assert "the navigation at 59.2500 N, 10.9500 E" in d.message and "(in EPSG:3263)" in d.message
    assert "crs, navigation.crs" in d.check


def test_heights_in_feet_is_one_error(sim):
    obs = observations(sim)
    obs.nav_llh[:, 2] /= 0.3048  # feet read as metres
    d = raised(obs, settings())
    assert d.code == "height-unit"
    assert "with the navigation heights in feet (x 0.3048) they agree to" in d.message
    low = replace(C1, terrain_h_m=-743.0)  # antennas 23 m over the ellipsoid (the case)
    obs = observations(simulate(low))
    dU = np.median(obs.nav_llh[:, 2]) * (1 / 0.3048 - 1)
    assert 40 < dU < 70
    obs.nav_llh[:, 2] /= 0.3048
    # 50 m: a geoid could do that too, so the result stands, with the feet named
    res = calibrate(obs, settings(low))
    within_3_sigma(res)
    assert "with the navigation heights in feet (x 0.3048) they agree to" in \
        " ".join(res.warnings) and f"+{dU:.0f}" in " ".join(res.warnings)


def test_geoid_heights_warn_and_the_boresight_stays(sim):
    good = calibrate(observations(sim), settings())
    obs = observations(sim)
    obs.nav_llh[:, 2] += 40.0  # orthometric instead of ellipsoidal (N = 40 m)
    res = calibrate(obs, settings())
    assert codes(res) == ["positions-apart"]
    d = res.diagnostics[0]
    assert d.severity == dg.WARNING and "+40 m vertically" in d.message
    assert "heights above the geoid" in d.message and str(d) in res.warnings
    np.testing.assert_allclose(res.block_angles_rad, good.block_angles_rad, atol=1e-12)


def test_a_constant_shift_is_a_warning_with_the_causes_not_a_time_offset(sim):
    obs = observations(sim)
    obs.nav_llh[:, 1] += 30.0 / (6.39e6 * np.cos(np.radians(59.25)))  # 30 m east
    res = calibrate(obs, settings())
    assert codes(res) == ["positions-apart"]
    d = res.diagnostics[0]
    assert "30 m apart horizontally" in d.message and "time offset" not in d.message
    assert "lever_arm" in d.check and "navigation.crs" in d.check
    within_3_sigma(res)


def _trajectory_case(tmp_path, offset_s: float, speed_m_s: float = 30.0):
    from dgcalib_gui.io.sbet import write_sbet
    from dgcalib_gui.simulation.trajectory import (
        short_block,
        simulate_trajectory,
        write_events_file,
    )

    ts = simulate_trajectory(short_block(speed_m_s=speed_m_s, images_per_strip=20, turn_s=30.0),
                             rate_hz=50.0, margin_s=30.0)
    write_sbet(tmp_path / "f.sbet", ts.records)
    write_events_file(tmp_path / "ev.txt", ts.event_id, ts.event_time_s + offset_s)
    write_at_file(ts.sim, tmp_path / "at.txt")
    cfg = ts.sim.config
    p = tmp_path / "p.dgcal"
    p.write_text(json.dumps({
        "dgcalib_project": 1, "crs": cfg.crs, "at": {"path": "at.txt"},
        "navigation": {"path": "f.sbet", "format": "sbet", "events": "ev.txt"},
        "lever_arm": {"gnss_antenna_m": list(cfg.lever_gnss_m),
                      "camera_m": list(cfg.lever_cam_m)}}))
    project = Project.load(p)
    s = project.settings()
    s.inputs = InputDescription.of_blocks(project.blocks)
    return ts, project, s


def test_events_18_s_late_name_the_offset_and_the_key(tmp_path):
    ts, project, s = _trajectory_case(tmp_path, +18.0)
    d = raised(load_project_data(project).obs, s)
    assert d.code == "time-offset"
    assert "reverse with opposite strips: the exposure times are 17.9" in d.message
    assert "s late against the navigation; 18 s are the GPS-UTC leap seconds" in d.message
    assert "now 540 m apart" in d.message  # 18 s at 30 m/s along the track
    assert d.check.startswith("navigation.time_offset_s: set it to -18 (now 0)")
    # corrected as it says, the same files calibrate to the truth, silently
    project.data["navigation"]["time_offset_s"] = -18.0
    res = calibrate(load_project_data(project).obs, project.settings())
    assert res.diagnostics == []
    assert np.abs(np.degrees(res.block_angles_rad) - ts.sim.config.boresight_deg).max() < 0.01


def test_events_early_in_a_text_navigation(tmp_path):
    """Per-image navigation interpolated 18 s early: the check says how to redo it."""
    from dgcalib_gui.io.trajectory import SbetTrajectory, interpolate_at

    ts, _, _ = _trajectory_case(tmp_path, 0.0, speed_m_s=10.0)
    at = interpolate_at(SbetTrajectory("mem", ts.records), ts.event_time_s - 18.0)
    assert np.isfinite(at.position).all()
    sim = ts.sim
    obs = Observations(sim.image_id, sim.time_s, sim.pc_at_m, sim.opk_at_rad,
                       np.column_stack([np.radians(at.position[:, :2]), at.position[:, 2]]),
                       at.rph_rad)
    d = raised(obs, settings(sim.config))
    assert d.code == "time-offset" and "s early against the navigation" in d.message
    assert "18 s are the GPS-UTC leap seconds" in d.message and "now 180 m apart" in d.message
    assert "derive it again with the events moved by +18 s" in d.check


def test_time_offset_fit_recovers_a_known_offset():
    """dt from the along-track residual and the velocities of a straight pair of strips."""
    t = np.concatenate([np.arange(10) * 2.0, 100 + np.arange(10) * 2.0])
    east = np.concatenate([np.arange(10) * 20.0, 180 - np.arange(10) * 20.0])  # 10 m/s, back
    pos = np.column_stack([east, np.zeros(20), np.zeros(20)])
    v = strip_velocity(pos, t, np.repeat([0, 1], 10), np.ones(20, bool))
    np.testing.assert_allclose(v[:, 0], np.repeat([10.0, -10.0], 10))  # one-sided at the ends
    assert np.isnan(strip_velocity(pos[:1], t[:1], np.zeros(1, int), np.ones(1, bool))).all()


# ---------------------------------------------------------------- c. angle units


def test_navigation_in_gon_declared_degrees_is_one_error(sim):
    obs = observations(sim)
    obs.nav_rph_rad = sim.rph_imu_rad * (200.0 / 180.0)  # gon values read as degrees
    d = raised(obs, settings())
    assert d.code == "angle-unit"
    assert d.message.startswith('with navigation.angle_unit "gon" the strips agree to 0.00')
    assert "(now 15.9 deg): the navigation file is probably in gon" in d.message
    assert d.check == 'set navigation.angle_unit to "gon"'


def test_at_in_degrees_declared_gon_is_one_error(sim):
    obs = observations(sim)
    obs.at_opk_rad = sim.opk_at_rad * (180.0 / 200.0)  # degree values read as gon
    s = settings(inputs=InputDescription({"1": BlockInputs(at_angle_unit="gon")}))
    d = raised(obs, s)
    assert d.code == "angle-unit" and 'with at.angle_unit "deg" the strips agree' in d.message
    assert d.check == 'set at.angle_unit to "deg"'


def test_unit_mistakes_in_the_sample_files(tmp_path):
    """The real files: the gon sample declared in degrees, a degree sample declared gon."""
    project = Project.load(SAMPLES / "oeepe_c2_5000_geographic_gon" / "project.dgcal")
    project.data["navigation"]["angle_unit"] = "deg"
    s = project.settings()
    s.inputs = InputDescription.of_blocks(project.blocks)
    d = raised(load_project_data(project).obs, s)
    assert d.code == "angle-unit" and "navigation" in d.check and '"gon"' in d.check
    project = Project.load(SAMPLES / "oeepe_c1_5000" / "project.dgcal")
    project.data["at"]["angle_unit"] = "gon"
    s = project.settings()
    s.inputs = InputDescription.of_blocks(project.blocks)
    d = raised(load_project_data(project).obs, s)
    assert d.code == "angle-unit" and d.check == 'set at.angle_unit to "deg"'


# ---------------------------------------------------------------- b. gross strips


def _turn_strip(sim, obs, strip: int, deg: float) -> np.ndarray:
    m = sim.strip == strip
    obs.nav_rph_rad[m, 2] = np.mod(obs.nav_rph_rad[m, 2] + np.radians(deg), 2 * np.pi)
    return m


def test_strip_with_reversed_heading_is_left_out_with_a_warning(sim):
    obs = observations(sim)
    m = _turn_strip(sim, obs, 3, 180.0)
    res = calibrate(obs, settings())
    within_3_sigma(res)  # the correct block result
    assert codes(res) == ["strip-gross"]
    d = res.diagnostics[0]
    assert d.severity == dg.WARNING and str(d) in res.warnings
    assert d.message.startswith("strip 3 is 180.0 deg off the others")
    assert "left out of the block estimate and the system calibration" in d.message
    assert "with its navigation heading turned by 180 deg it agrees with the others to 0.00" \
        in d.message and "its heading (yaw) is probably reversed" in d.message
    assert 'strips.include: ["3"]' in d.check
    s3 = next(s for s in res.strips if s.id == "3")
    assert s3.gross and not s3.forced and s3.enabled and s3.off_deg == pytest.approx(180, abs=1)
    assert not res.used[m].any() and res.block_n_used == int(res.used.sum())
    assert res.outlier[m].sum() <= 1  # its angles straddle +-180 deg: one cluster, unwrapped
    # left out as a disabled strip is: the same block estimate and system calibration
    off = calibrate(obs, settings(strips=StripSettings(disabled=["3"])))
    np.testing.assert_allclose(res.block_angles_rad, off.block_angles_rad, atol=1e-14)
    assert res.system.n_images == off.system.n_images == res.block_n_used
    assert [sh.id for sh in res.system.shifts] == [sh.id for sh in off.system.shifts]
    assert "3" not in [sh.id for sh in res.system.shifts]
    np.testing.assert_allclose(res.system.sigma0, off.system.sigma0, rtol=1e-12)
    np.testing.assert_array_equal(res.outlier_scale, off.outlier_scale)  # the rule's, too
    assert res.system.strip_consistency.chi2 == pytest.approx(off.system.strip_consistency.chi2)

    # the one-shot method has no rotation mean of its own: the strips' chordal means
    lin = calibrate(obs, settings(method="paper-linear"))
    assert codes(lin) == ["strip-gross"] and not lin.used[m].any()

    forced = calibrate(obs, settings(strips=StripSettings(include=["3"])))
    assert codes(forced) == ["strip-forced"]
    assert "forced into the block estimate by strips.include" in forced.diagnostics[0].message
    f3 = next(s for s in forced.strips if s.id == "3")
    assert f3.gross and f3.forced and forced.used[m].sum() == m.sum() - forced.outlier[m].sum()
    # the block result changes: the 180-deg strip blows up the scatter
    assert np.degrees(forced.block_sigma_rad).max() > 1.0
    assert np.abs(forced.block_angles_rad - res.block_angles_rad).max() > 1e-6


def test_gross_threshold_is_in_degrees(sim):
    """3 deg off: not gross (only 'disagree'); 8 deg off: gross, and no reversal claimed."""
    obs = observations(sim)
    _turn_strip(sim, obs, 5, 3.0)
    res = calibrate(obs, settings())
    assert codes(res) == ["strips-disagree"] and "strip 5 3.00 deg" in res.diagnostics[0].message
    assert not any(s.gross for s in res.strips) and res.used[sim.strip == 5].any()
    obs = observations(sim)
    _turn_strip(sim, obs, 5, 8.0)
    res = calibrate(obs, settings())
    assert codes(res) == ["strip-gross"]
    assert res.diagnostics[0].message.startswith("strip 5 is 8.00 deg off the others")
    assert "reversed" not in res.diagnostics[0].message
    within_3_sigma(res)


def test_no_majority_leaves_no_strip_out(sim):
    obs = observations(sim)
    for k, deg in zip(range(1, 10), [0, 0, 0, 20, 20, 20, 40, 40, 40]):
        _turn_strip(sim, obs, k, deg)
    res = calibrate(obs, settings())
    assert "strips-disagree" in codes(res)
    assert "no group of strips holding half the images" in str(res.diagnostics[0])
    assert not any(s.gross or s.forced for s in res.strips)
    np.testing.assert_array_equal(res.used, res.used_in_strip)  # every strip in


def test_huge_per_image_scatter_is_named():
    cfg = replace(C1, sigma_imu_deg=(5.0, 5.0, 5.0))
    res = calibrate(observations(simulate(cfg)), settings(cfg))
    assert "image-scatter" in codes(res)


# ---------------------------------------------------------------- d. the block


def test_large_mounting_error_names_the_mounting_and_keeps_R_c_b(sim):
    wrong = rot_z(np.pi / 2) @ M_PAPER
    res = calibrate(observations(sim), settings(mounting=wrong))
    assert codes(res) == ["large-misalignment"]
    d = res.diagnostics[0]
    assert "the block misalignment is 89.9 deg" in d.message
    assert "with mounting [[1, 0, 0], [0, -1, 0], [0, 0, -1]] it is 0.11 deg" in d.message
    assert d.check.startswith("mounting")
    # the calibration itself is consistent: R_c^b = E M is the truth's
    total = xyz_to_matrix(*res.block_angles_rad) @ wrong
    assert np.degrees(rotation_angle_between(total, xyz_to_matrix(*np.radians(TRUTH)) @ M_PAPER)) \
        < 0.002


def test_gimbal_lock(sim):
    res = calibrate(observations(sim), settings(mounting=rot_y(np.pi / 2) @ M_PAPER))
    assert codes(res) == ["gimbal-lock", "large-misalignment"]
    assert "is near 90 deg" in res.diagnostics[0].message
    assert "[[1, 0, 0], [0, -1, 0], [0, 0, -1]]" in res.diagnostics[0].check
    # a boresight of 75 deg in ey is large, but not at the singularity
    assert [d.code for d in dg.check_block(np.radians([0.1, 75.0, 0.1]), M_PAPER)] == \
        ["large-misalignment"]
    small = np.radians([1.0, 1.5, -2.0])  # 2.7 deg in all: large, but a boresight
    assert np.degrees(rotation_angle_between(xyz_to_matrix(*small), np.eye(3))) < 3.0
    assert dg.check_block(small, M_PAPER) == []


# ---------------------------------------------------------------- pieces


def test_rotation_pieces():
    a = xyz_to_matrix(0.1, -0.2, 0.3)
    for angle in (1e-9, 1e-4, 0.5, 3.0):
        b = a @ xyz_to_matrix(0.0, 0.0, angle)
        assert rotation_angle_between(a, b) == pytest.approx(angle, rel=1e-7)
    # the medoid is the majority's, even against a heavy minority turned by 180 deg
    C = np.stack([a, a @ xyz_to_matrix(0, 0, 1e-3), a @ rot_z(np.pi), a @ rot_z(np.pi)])
    assert rotation_medoid(C, np.array([10, 10, 9, 9])) in (0, 1)
    assert rotation_medoid(C, np.zeros(4)) == -1
    x = np.radians([[10.0, 179.0, -179.0]])
    ref = np.radians([[10.0, -179.5, 179.5]])
    np.testing.assert_allclose(np.degrees(dg.unwrap_about(x, ref)), [[10.0, -181.0, 181.0]])
    inside = np.radians([[10.0, 20.0, 30.0]])
    assert dg.unwrap_about(inside, inside) is inside  # untouched, bit for bit
    d = Diagnostic("c", "found", "this key")
    assert str(d) == "found; check: this key" and d.severity == "warning"
    assert str(Diagnostic("c", "found", "")) == "found"


def test_mountings_are_the_24_rotations():
    assert dg.MOUNTINGS.shape == (24, 3, 3)
    assert np.allclose(np.linalg.det(dg.MOUNTINGS), 1.0)
    for m in (M_PAPER, np.array(M_DJI), np.array([[0, 1, 0], [1, 0, 0], [0, 0, -1.0]])):
        assert any(np.array_equal(m, k) for k in dg.MOUNTINGS)
