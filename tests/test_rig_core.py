"""Camera rigs, core side (issue 19): per-head estimates, shared shifts, the rig check.

Against the truth of a small simulated five-head rig (nadir plus four 45-degree
obliques, :mod:`dgcalib_gui.simulation.rig`): each head's boresight and lever arm,
the relative rotations, a wrong nominal mounting, too few images, disabled heads,
the one-camera equivalence and the georeferencing per head.
"""

import re
import warnings
from dataclasses import replace

import numpy as np
import pytest

from dgcalib_gui.core.calibration import CalibrationSettings, calibrate, geometry_for
from dgcalib_gui.core.geometry import FrameSettings, compute_geometry
from dgcalib_gui.core.georef import CalibrationParameters, NavigationInput
from dgcalib_gui.core.georef_rig import camera_parameters, georef_cameras
from dgcalib_gui.core.rig import CameraSettings, rig_geometry
from dgcalib_gui.core.rotations import matrix_to_xyz, xyz_to_matrix
from dgcalib_gui.core.system import SystemSettings
from dgcalib_gui.simulation.block import SimConfig
from dgcalib_gui.simulation.rig import (
    RigConfig,
    oblique_mounting,
    rig_observations,
    simulate_rig,
)

CFG = RigConfig(SimConfig(n_strips=5, images_per_strip=10, n_cross_strips=2, n_gross=0,
                          seed=3))
#: given minus true lever arm per head; the reference head N is given its true one
#: (a component the shifts absorb is fixed there and the others are relative to it)
DL = {"N": (0.0, 0.0, 0.0), "F": (0.03, -0.02, 0.05), "B": (-0.04, 0.02, -0.03),
      "R": (0.02, 0.03, 0.04), "L": (-0.02, -0.03, 0.02)}


@pytest.fixture(scope="module")
def sim():
    return simulate_rig(CFG)


def settings(sim, shift="strip", mountings=None, **kw) -> CalibrationSettings:
    mountings = mountings or {}
    cams = [CameraSettings(h.id, mountings.get(h.id, h.mounting),
                           tuple(np.add(h.lever_cam_m, DL[h.id]))) for h in sim.heads]
    return CalibrationSettings(frame=FrameSettings("grid", CFG.block.crs),
                               lever_gnss_m=CFG.block.lever_gnss_m, cameras=cams,
                               system=SystemSettings(shift=shift, lever_arm=True, dc=False), **kw)


def quiet_calibrate(obs, st):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no NaN / division warnings anywhere
        return calibrate(obs, st)


@pytest.fixture(scope="module")
def strip_run(sim):
    return quiet_calibrate(rig_observations(sim), settings(sim, "strip"))


def test_each_head_boresight_lever_arm_and_relative_rotation_within_3_sigma(sim, strip_run):
    res = strip_run
    assert [c.id for c in res.cameras] == ["N", "F", "B", "R", "L"]
    # strips are the flight's, shared by the heads: 7 strips, one shift each (not per head)
    assert len(res.strips) == 7 and len(res.system.shifts) == 7
    assert all(s.n_images == 5 * sim.flight.strip_count[i] for i, s in enumerate(res.strips))
    for head, cr in zip(sim.heads, res.cameras):
        assert cr.n_images == cr.n_used == sim.n_exposures
        err = np.degrees(cr.angles_rad) - head.boresight_deg
        sig = np.degrees(cr.sigma_rad)
        assert np.all(np.abs(err) < 3 * sig), (head.id, err, sig)
        assert np.all(sig < 0.002)  # measured, not just within a wide sigma
        # the per-strip boresights of this head (Fig. 5) agree with its truth too
        for s in cr.strips:
            assert np.all(np.abs(np.degrees(s.angles_rad) - head.boresight_deg) < 0.01)
        np.testing.assert_allclose(cr.R_c_b, xyz_to_matrix(*cr.angles_rad) @ head.mounting)
    # lever arms: the reference's are absorbed by the strip shifts, the others relative
    ref = res.cameras[0]
    assert not any(p.determinable for p in ref.lever_arm)
    assert all(p.value is None and "absorbs" in p.reason or "vertical" in p.reason
               for p in ref.lever_arm)
    assert res.system.lever_arm is ref.lever_arm
    assert any("relative to it" in n for n in res.system.notes)
    for head, cr in zip(sim.heads[1:], res.cameras[1:]):
        for j, p in enumerate(cr.lever_arm):
            assert p.determinable, (head.id, j, p)
            assert abs(p.value - DL[head.id][j]) < 3 * p.sigma and p.sigma < 0.02, (head.id, j)
    # the rig check: the reference row is zero, the others the true deviation E_N^T E_h
    rig = res.rig
    assert rig.reference == "N" and [h.camera for h in rig.heads] == ["N", "F", "B", "R", "L"]
    assert np.all(rig.heads[0].angles_rad == 0) and np.all(rig.heads[0].sigma_rad == 0)
    for k, h in enumerate(rig.heads[1:], start=1):
        truth = sim.true_relative_deg(k)
        err = np.degrees(h.angles_rad) - truth
        assert np.all(np.abs(err) < 3 * np.degrees(h.sigma_rad)), (h.camera, err)
        # a transposed relative rotation (E_h^T E_N) is far outside
        assert np.all(np.abs(np.degrees(h.angles_rad) + truth)[np.abs(truth) > 0.02]
                      > 10 * np.degrees(h.sigma_rad)[np.abs(truth) > 0.02])
        np.testing.assert_allclose(h.nominal, sim.heads[0].mounting.T @ sim.heads[k].mounting)
        R_true = (xyz_to_matrix(*np.radians(sim.heads[0].boresight_deg)) @ sim.heads[0].mounting
                  ).T @ xyz_to_matrix(*np.radians(sim.heads[k].boresight_deg)) @ \
            sim.heads[k].mounting
        assert np.degrees(np.abs(matrix_to_xyz(R_true.T @ h.R_rel))).max() < 0.005
        assert h.n_pairs == sim.n_exposures
    # per-image arrays cover all heads, each angle against its own head's mounting
    assert res.camera.shape == (5 * sim.n_exposures,) and res.used.all()
    for c, head in enumerate(sim.heads):
        a = np.degrees(res.angles_rad[res.camera_index == c])
        assert np.all(np.abs(np.median(a, axis=0) - head.boresight_deg) < 0.005)


def test_relative_sigma_matches_the_scatter_of_the_exposures_relative_rotations(strip_run):
    """Independent of the propagation: each exposure's own relative rotation
    ``R_i,N^T R_i,h`` (the navigation attitude cancels in it) scatters by sigma sqrt(n).
    Without the reference's share the propagated sigma would be ~0.7 of it, without
    the heads' shared-navigation covariance ~2.5 times it."""
    res = strip_run
    E = xyz_to_matrix(*res.angles_rad.T)
    ref = E[res.camera_index == 0]
    for k, h in enumerate(res.rig.heads[1:], start=1):
        D = matrix_to_xyz(np.swapaxes(ref, -1, -2) @ E[res.camera_index == k])
        empirical = D.std(axis=0, ddof=1) / np.sqrt(len(D))
        np.testing.assert_allclose(h.sigma_rad, empirical, rtol=0.25)


def test_common_shift_is_shared_and_the_horizontal_lever_arms_of_all_heads_determinable():
    sim = simulate_rig(replace(CFG, common_shift_enu_m=(0.12, -0.08, 0.15)))
    res = quiet_calibrate(rig_observations(sim), settings(sim, "common"))
    (shift,) = res.system.shifts
    assert shift.id == "all"
    np.testing.assert_array_less(np.abs(shift.value_m[:2] - (0.12, -0.08)),
                                 3 * shift.sigma_m[:2])
    for head, cr in zip(sim.heads, res.cameras):
        for j in (0, 1):  # opposite strips separate them from the one shift, for every head
            p = cr.lever_arm[j]
            assert p.determinable and abs(p.value - DL[head.id][j]) < 3 * p.sigma, (head.id, j)
    # dl_z: not separable from the height shift for all heads together: the reference's
    assert not res.cameras[0].lever_arm[2].determinable
    assert "vertical" in res.cameras[0].lever_arm[2].reason
    for head, cr in zip(sim.heads[1:], res.cameras[1:]):
        p = cr.lever_arm[2]
        assert p.determinable and abs(p.value - DL[head.id][2]) < 3 * p.sigma


@pytest.mark.parametrize("wrong", ["nadir", "back"])
def test_a_head_with_the_wrong_nominal_mounting_is_named(sim, wrong):
    """The forward oblique declared nadir, or tilted the wrong way (back)."""
    res = quiet_calibrate(rig_observations(sim),
                          settings(sim, mountings={"F": oblique_mounting(wrong)}))
    flagged = [d for d in res.diagnostics if d.code == "camera-mounting"]
    assert len(flagged) == 1, [str(d) for d in res.diagnostics]
    d = flagged[0]
    assert d.message.startswith("camera F:") and "cameras[1].mounting" in d.check
    angle = float(re.search(r"its misalignment is ([\d.]+) deg", d.message).group(1))
    assert abs(angle - (45 if wrong == "nadir" else 90)) < 0.5
    # about the body y axis (the forward tilt)
    assert re.search(r"body axis \([+-]0\.00, \+1\.00, [+-]0\.00\)", d.message)
    assert any(str(d) == w for w in res.warnings)
    # the other heads are fine, and their estimates are unchanged
    for cr in res.cameras:
        assert (cr.id == "F") == any(x.code == "camera-mounting" for x in cr.diagnostics)
    assert np.degrees(np.abs(res.cameras[0].angles_rad)).max() < 0.2


def test_heads_swapped_hint(sim):
    m = {"F": sim.heads[2].mounting, "B": sim.heads[1].mounting}
    res = quiet_calibrate(rig_observations(sim), settings(sim, mountings=m))
    msgs = [d.message for d in res.diagnostics if d.code == "camera-mounting"]
    assert len(msgs) == 2 and "camera B (cameras[2].mounting) fits" in msgs[0]


def test_one_camera_through_the_rig_path_equals_the_one_camera_path(sim):
    """A rig of one head gives what today's path gives, field by field."""
    obs = rig_observations(sim)
    n = sim.n_exposures
    one = obs.take(np.arange(n))
    head = sim.heads[0]
    plain = CalibrationSettings(frame=FrameSettings("grid", CFG.block.crs),
                                mounting=head.mounting, lever_camera_m=head.lever_cam_m,
                                lever_gnss_m=CFG.block.lever_gnss_m,
                                system=SystemSettings(shift="common", lever_arm=True, dc=False))
    a = calibrate(replace(one, camera=None), plain)
    b = calibrate(one, replace(plain, cameras=[CameraSettings("N", head.mounting,
                                                              head.lever_cam_m)]))
    assert a.cameras == [] and a.rig is None and a.camera is None
    for name in ("angles_rad", "pc_residual_m", "normalised"):
        np.testing.assert_allclose(getattr(b, name), getattr(a, name), rtol=0, atol=1e-9)
    for name in ("outlier", "used", "used_in_strip", "strip", "strip_index"):
        np.testing.assert_array_equal(getattr(b, name), getattr(a, name))
    np.testing.assert_allclose(b.block_angles_rad, a.block_angles_rad, rtol=0, atol=1e-13)
    np.testing.assert_allclose(b.block_sigma_rad, a.block_sigma_rad, rtol=1e-9)
    assert b.block_n_used == a.block_n_used and len(b.strips) == len(a.strips)
    for sa, sb in zip(a.strips, b.strips):
        assert (sa.id, sa.n_images, sa.n_used, sa.state) == (sb.id, sb.n_images, sb.n_used,
                                                             sb.state)
        np.testing.assert_allclose(sb.angles_rad, sa.angles_rad, rtol=0, atol=1e-13)
        np.testing.assert_allclose(sb.pc_mean_m, sa.pc_mean_m, rtol=0, atol=1e-9)
    for pa, pb in zip(a.system.lever_arm, b.system.lever_arm):
        assert pa.determinable == pb.determinable
        if pa.determinable:
            assert abs(pa.value - pb.value) < 1e-9 and abs(pa.sigma - pb.sigma) < 1e-9
    np.testing.assert_allclose(b.system.shifts[0].value_m, a.system.shifts[0].value_m,
                               atol=1e-9)
    assert [d.code for d in a.diagnostics] == [d.code for d in b.diagnostics]


def test_heads_with_too_few_images_are_reported_without_nan_warnings(sim):
    obs = rig_observations(sim)
    cam = obs.camera
    keep = np.ones(len(obs), bool)
    keep[np.flatnonzero(cam == "R")[2:]] = False   # R: 2 images
    keep[np.flatnonzero(cam == "L")[1:]] = False   # L: 1 image
    st = settings(sim)
    st.cameras.append(CameraSettings("X", sim.heads[0].mounting))  # X: none
    res = quiet_calibrate(obs.take(keep), st)
    by = {c.id: c for c in res.cameras}
    assert by["R"].n_images == 2 and by["L"].n_images == 1 and by["X"].n_images == 0
    assert np.isfinite(by["R"].angles_rad).all()
    assert any("only 2 images used" in n and "1 degree(s) of freedom" in n
               for n in by["R"].notes)
    assert not any("degree(s) of freedom" in n for n in by["F"].notes)
    assert np.isfinite(by["L"].angles_rad).all() and np.isnan(by["L"].sigma_rad).all()
    assert any("sigma is unknown" in n for n in by["L"].notes)
    assert np.isnan(by["X"].angles_rad).all() and "no image" in by["X"].notes[0]
    assert not any(p.determinable for p in by["X"].lever_arm)
    rel = {h.camera: h for h in res.rig.heads}
    assert np.isfinite(rel["L"].angles_rad).all() and np.isnan(rel["L"].sigma_rad).all()
    assert np.isnan(rel["X"].angles_rad).all()
    assert np.all(np.abs(np.degrees(by["F"].angles_rad) - sim.heads[1].boresight_deg) < 0.005)


def test_disabled_head_is_shown_but_not_used(sim, strip_run):
    res = quiet_calibrate(rig_observations(sim), settings(sim, disabled_cameras=["B"]))
    b = res.cameras[2]
    assert not b.enabled and b.n_used == sim.n_exposures
    np.testing.assert_allclose(b.angles_rad, strip_run.cameras[2].angles_rad)
    assert not res.used[res.camera_index == 2].any() and res.used[res.camera_index != 2].all()
    assert res.system.n_images == 4 * sim.n_exposures
    assert all(s.n_used == 4 * s.n_images // 5 for s in res.strips)
    assert not res.rig.heads[2].enabled


def test_a_strip_switched_off_for_one_head_only(sim, strip_run):
    """The GUI's Camera > Strip checkbox: strip 2 of head R off, everything else on."""
    res = quiet_calibrate(rig_observations(sim),
                          settings(sim, disabled_camera_strips={"R": ["2"], "Q": ["1"]}))
    r = res.cameras[3]
    assert [s.enabled for s in r.strips] == [s.id != "2" for s in r.strips]
    assert all(s.enabled for c in res.cameras if c.id != "R" for s in c.strips)
    off = (res.camera == "R") & (res.strip == "2")
    assert off.sum() == sim.flight.strip_count[1] and not res.used[off].any()
    assert res.used[~off].all() and res.system.n_images == len(res.used) - off.sum()
    assert r.n_used == sim.n_exposures - off.sum()
    assert not np.array_equal(r.angles_rad, strip_run.cameras[3].angles_rad)
    np.testing.assert_array_equal(res.cameras[1].angles_rad, strip_run.cameras[1].angles_rad)
    assert "disabled_camera_strips: camera(s) not found: Q" in res.warnings


def test_bad_cameras_are_refused(sim):
    obs = rig_observations(sim)
    bad = settings(sim)
    bad.cameras[2] = CameraSettings("B", np.diag([1.0, -1.0, 1.0]))  # a reflection
    with pytest.raises(ValueError, match=r"cameras\[2\] \(id 'B'\): mounting is not a rotation"):
        calibrate(obs, bad)
    with pytest.raises(ValueError, match="camera.*Q.*not in cameras"):
        calibrate(replace(obs, camera=np.where(obs.camera == "L", "Q", obs.camera)),
                  settings(sim))
    with pytest.raises(ValueError, match="reference_camera 'Z'"):
        calibrate(obs, settings(sim, reference_camera="Z"))


def test_one_time_delay_shared_by_the_heads():
    """The events are 15 ms late for every head (one event line): one dt, from the
    heads' velocities head by head; the reference's forward lever arm goes with it."""
    sim = simulate_rig(replace(CFG, common_shift_enu_m=(0.12, -0.08, 0.15),
                               time_delay_s=0.015))
    st = settings(sim, "common")
    st.system.time_delay = "one"
    obs = rig_observations(sim)
    res = quiet_calibrate(obs, st)
    (d,) = res.system.time_delay.delays
    assert d.determinable and abs(d.value_s - 0.015) < 3 * d.sigma_s and d.sigma_s < 0.0005
    assert res.system.time_delay.velocity_source == "neighbouring images"
    assert not res.cameras[0].lever_arm[0].determinable
    assert "time delay" in res.cameras[0].lever_arm[0].reason
    for head, cr in zip(sim.heads[1:], res.cameras[1:]):
        p = cr.lever_arm[0]  # relative to the reference's given (true) one
        assert p.determinable and abs(p.value - DL[head.id][0]) < 3 * p.sigma
    assert not any(x.code == "time-delay" for x in res.diagnostics)
    assert not any("scatter more than their images" in x for x in res.system.notes)
    # per-strip GNSS shifts a common shift does not model: the strip means say so
    per_strip = quiet_calibrate(rig_observations(simulate_rig(replace(CFG, time_delay_s=0.015))),
                                st)
    assert any("scatter more than their images" in x for x in per_strip.system.notes)
    st.system.time_delay = "off"  # not estimated: the diagnostic says so
    assert any(x.code == "time-delay" for x in quiet_calibrate(obs, st).diagnostics)
    # navigation from a trajectory: the second pass re-takes the attitude at t + dt
    st.system.time_delay = "one"
    moved = []

    def reorient(shift_s, rows):
        moved.append(shift_s)
        return obs.nav_rph_rad[rows]
    two = quiet_calibrate(replace(obs, reorient=reorient), st)
    td = two.system.time_delay
    assert moved == [pytest.approx(d.value_s)] and td.attitude_reinterpolated
    np.testing.assert_allclose(td.boresight_change_rad, 0.0, atol=1e-12)


def test_a_geometry_of_one_lever_arm_is_not_taken_for_a_rig(sim, strip_run):
    """The GUI reuses a geometry between runs: one computed with one lever arm for all
    images (``settings.lever_camera_m``) is recomputed; the rig's own is reused."""
    obs = rig_observations(sim)
    st = settings(sim, "strip")
    wrong = compute_geometry(obs, st.frame, st.cameras[0].lever_camera_m, st.lever_gnss_m)
    res = calibrate(obs, st, geometry=wrong)
    for a, b in zip(res.cameras, strip_run.cameras):
        np.testing.assert_array_equal(a.angles_rad, b.angles_rad)
        assert [p.value for p in a.lever_arm] == [p.value for p in b.lever_arm]
    right = geometry_for(obs, st)
    assert rig_geometry(obs, st, geometry=right) is right
    np.testing.assert_array_equal(calibrate(obs, st, geometry=right).pc_residual_m,
                                  strip_run.pc_residual_m)


def test_reference_camera_chosen(sim):
    res = quiet_calibrate(rig_observations(sim), settings(sim, reference_camera="F"))
    assert res.rig.reference == "F"
    np.testing.assert_allclose(res.block_angles_rad, res.cameras[1].angles_rad)
    # the reference's lever-arm components are the ones fixed now
    assert not any(p.determinable for p in res.cameras[1].lever_arm)
    assert all(p.determinable for p in res.cameras[0].lever_arm)


def test_georef_per_head_reproduces_each_heads_true_orientation():
    sim = simulate_rig(replace(CFG, block=replace(CFG.block.noise_free(), n_strips=2,
                                                  n_cross_strips=0)))
    z = (0.0, 0.0, 0.0)  # noise-free block and AT: the AT is the truth
    sim = simulate_rig(replace(CFG, block=replace(sim.flight.config, sigma_at_deg=z,
                                                  sigma_at_pos_m=z)))
    obs = rig_observations(sim)
    base = CalibrationParameters(np.eye(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3),
                                 np.zeros(3), np.zeros(3, bool),
                                 lever_gnss_m=np.asarray(CFG.block.lever_gnss_m))
    per = {h.id: camera_parameters(base, h.mounting, np.radians(h.boresight_deg), z,
                                   h.lever_cam_m) for h in sim.heads}
    order = np.random.default_rng(0).permutation(len(obs))  # any order of the images
    nav = NavigationInput(obs.image_id[order], obs.nav_llh[order], obs.nav_rph_rad[order],
                          obs.time_s[order])
    eo = georef_cameras(nav, obs.camera[order], per, crs=CFG.block.crs,
                        sigma_attitude_deg=0.0, sigma_position_m=0.0)
    np.testing.assert_allclose(eo.xyz_m, obs.at_xyz_m[order], atol=2e-4)
    d = np.degrees(np.abs(((eo.opk_rad - obs.at_opk_rad[order]) + np.pi) % (2 * np.pi) - np.pi))
    # the simulation refers the attitude to the local level at the IMU, the project's
    # convention to the one at each image's centre (0.3 m away: 3e-6 deg); a head
    # georeferenced with another head's mounting or boresight would be 45 deg off
    assert d.max() < 1e-5
    with pytest.raises(ValueError, match="camera L .*has no calibration"):
        georef_cameras(nav, obs.camera[order], {k: v for k, v in per.items() if k != "L"},
                       crs=CFG.block.crs)
