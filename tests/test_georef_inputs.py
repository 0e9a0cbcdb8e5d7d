"""georef with a boresight-only certificate, another project's calibration, refused options
(issue 12), against simulated truth.

The block is noise free (no GNSS shifts), so the truth of every projection centre and
camera attitude is known: a certificate with the true boresight and the project's
lever arms must reproduce it to the file rounding (1e-4 m, 2e-6 deg); without lever
arms the heights are off by the 2.05 m between antenna and camera.
"""

import copy
import json

import numpy as np
import pytest
from conftest import sample_project

from dgcalib_gui.cli import main
from dgcalib_gui.core.calibration import calibrate
from dgcalib_gui.core.frames import ecef_to_geodetic
from dgcalib_gui.core.georef import NavigationInput, georef
from dgcalib_gui.io.at_readers import read_at
from dgcalib_gui.io.calibration_file import calibration_to_dict
from dgcalib_gui.io.eo_export import calibration_for_project, check_project, georef_project
from dgcalib_gui.io.loader import load_project_data
from dgcalib_gui.io.project import Project
from dgcalib_gui.simulation.block import SimConfig, simulate, write_at_file, write_nav_file

LEVER_CAM = (0.05, -0.02, 0.25)
LEVER_GNSS = (-0.30, 0.10, -1.80)      # the camera 2.05 m below the antenna (body z down)
TURNED = ((-1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, -1.0))   # camera turned 180 deg
CFG = SimConfig(n_strips=3, images_per_strip=6, n_cross_strips=0, lever_cam_m=LEVER_CAM,
                lever_gnss_m=LEVER_GNSS, seed=5).noise_free()


def certificate(cfg=CFG, **extra) -> dict:
    b = cfg.boresight_deg
    return {"dgcalib_calibration": 1,
            "boresight": {"ex_deg": b[0], "ey_deg": b[1], "ez_deg": b[2]}, **extra}


def make_project(folder, cfg=CFG, lever=True, mounting=None, **extra):
    """The simulated block's files and a project reading them; (project path, sim)."""
    folder.mkdir(parents=True, exist_ok=True)
    sim = simulate(cfg)
    write_at_file(sim, folder / "at.txt")
    write_nav_file(sim, folder / "nav.txt")
    data = {"dgcalib_project": 1, "name": "sim", "crs": cfg.crs,
            "at": {"path": "at.txt"}, "navigation": {"path": "nav.txt"}, **extra}
    if lever:
        data["lever_arm"] = {"camera_m": list(cfg.lever_cam_m),
                             "gnss_antenna_m": list(cfg.lever_gnss_m)}
    if mounting is not None:
        data["mounting"] = [list(r) for r in mounting]
    path = folder / "p.dgcal"
    path.write_text(json.dumps(data))
    return path, sim


def run_cli(capsys, project, calib: dict, tmp_path, *options):
    """``dgcalib georef`` of ``calib``; (exit code, stdout, stderr, EO read back)."""
    cpath = tmp_path / "calib.json"
    cpath.write_text(json.dumps(calib))
    out = tmp_path / "eo.txt"
    if out.exists():
        out.unlink()
    code = main(["georef", str(project), "--calibration", str(cpath), "-o", str(out),
                 *options])
    captured = capsys.readouterr()
    eo = read_at(out) if code == 0 else None
    return code, captured.out, captured.err, eo


def errors(eo, sim):
    """Georef minus truth: (N, 3) positions (m) and wrapped omega, phi, kappa (deg)."""
    index = {i: k for k, i in enumerate(sim.image_id.tolist())}
    order = np.array([index[i] for i in eo.image_id.tolist()])
    d_xyz = eo.xyz_m - sim.pc_at_true_m[order]
    d_opk = np.degrees(np.angle(np.exp(1j * (eo.opk_rad - sim.opk_true_rad[order]))))
    return d_xyz, d_opk


def test_certificate_takes_the_project_lever_arms(tmp_path, capsys):
    project, sim = make_project(tmp_path / "p")
    code, out, _, eo = run_cli(capsys, project, certificate(), tmp_path)
    assert code == 0 and len(eo.image_id) == sim.n_images == 18
    d_xyz, d_opk = errors(eo, sim)
    assert np.abs(d_xyz).max() < 2e-4 and np.abs(d_opk).max() < 2e-6
    assert ("warning: the calibration file gives no lever_arm.camera_m or "
            "lever_arm.gnss_antenna_m: the project's are applied (camera_m [0.05, -0.02, "
            "0.25], gnss_antenna_m [-0.3, 0.1, -1.8] m)") in out
    assert "warning: the calibration file gives no mounting: the project's (default) " \
           "mounting [[1, 0, 0], [0, -1, 0], [0, 0, -1]] is applied" in out
    # the check against the project's AT says the same
    assert "georef check: 18 images" in out


def test_without_any_lever_arm_the_heights_are_off_by_the_antenna_offset(tmp_path, capsys):
    project, sim = make_project(tmp_path / "p", lever=False)
    code, out, _, eo = run_cli(capsys, project, certificate(), tmp_path)
    assert code == 0
    d_xyz, _ = errors(eo, sim)
    # PC = antenna: 2.05 m too high (cos of the tilt, <= 2 deg, and the horizontal arm)
    assert np.abs(d_xyz[:, 2] - 2.05).max() < 0.03
    assert abs(d_xyz[:, 2].mean() - 2.05) < 0.01
    assert "warning: neither the calibration file nor the project gives " \
           "lever_arm.camera_m or lever_arm.gnss_antenna_m: zero applied" in out


def test_the_calibration_lever_arm_wins_and_the_difference_is_named(tmp_path, capsys):
    project, sim = make_project(tmp_path / "p")
    longer = [LEVER_CAM[0], LEVER_CAM[1], LEVER_CAM[2] + 0.1]   # camera 0.1 m lower
    calib = certificate(lever_arm={"camera_m": longer})
    code, out, _, eo = run_cli(capsys, project, calib, tmp_path)
    assert code == 0
    d_xyz, _ = errors(eo, sim)
    assert np.abs(d_xyz[:, 2] + 0.1).max() < 2e-3    # the file's arm: 0.1 m lower
    assert "the calibration's lever_arm.camera_m [0.05, -0.02, 0.35] differs from the " \
           "project's [0.05, -0.02, 0.25] by up to 0.100 m: the calibration's is applied" in out
    # the antenna arm it does not give is the project's (else the error would be 1.9 m)
    assert "gives no lever_arm.gnss_antenna_m: the project's are applied " \
           "(gnss_antenna_m [-0.3, 0.1, -1.8] m)" in out
    assert "lever_arm.camera_m or" not in out


@pytest.mark.parametrize("where", ["project", "calibration"])
def test_mounting_from_where_it_is_given(tmp_path, capsys, where):
    cfg = SimConfig(n_strips=2, images_per_strip=5, n_cross_strips=0, mounting=TURNED,
                    lever_cam_m=LEVER_CAM, lever_gnss_m=LEVER_GNSS, seed=6).noise_free()
    turned = [list(r) for r in TURNED]
    if where == "project":
        project, sim = make_project(tmp_path / "p", cfg, mounting=TURNED)
        calib = certificate(cfg)
        expected = "gives no mounting: the project's mounting [[-1, 0, 0], [0, 1, 0], " \
                   "[0, 0, -1]] is applied"
    else:  # the project (default mounting) is wrong; the calibration's wins
        project, sim = make_project(tmp_path / "p", cfg)
        calib = certificate(cfg, mounting=turned)
        expected = "the calibration's mounting [[-1, 0, 0], [0, 1, 0], [0, 0, -1]] differs " \
                   "from the project's [[1, 0, 0], [0, -1, 0], [0, 0, -1]]: the " \
                   "calibration's is applied"
    code, out, _, eo = run_cli(capsys, project, calib, tmp_path)
    assert code == 0 and expected in out
    d_xyz, d_opk = errors(eo, sim)
    assert np.abs(d_opk).max() < 2e-6 and np.abs(d_xyz).max() < 2e-4
    if where == "calibration":   # the default in its place would turn kappa by 180 deg
        _, _, _, wrong = run_cli(capsys, project, certificate(cfg), tmp_path)
        assert np.abs(errors(wrong, sim)[1][:, 2]).min() > 179.0


def test_boresight_sigma_is_propagated_in_degrees(tmp_path):
    project, _ = make_project(tmp_path / "p")
    calib = certificate()
    calib["boresight"]["sigma_deg"] = [0.01, 0.02, 0.03]
    run = georef_project(Project.load(project), calib, sigma_position_m=1e-9,
                         sigma_attitude_deg=1e-9)
    # east-west strips, near nadir: ex -> omega, ey -> phi, ez -> kappa
    sig = np.degrees(run.eo.sigma_opk_rad)
    np.testing.assert_allclose(sig, np.tile([0.01, 0.02, 0.03], (len(sig), 1)), rtol=0.05)
    calib["boresight"]["sigma_deg"] = [None, None, None]
    run = georef_project(Project.load(project), calib, sigma_position_m=1e-9,
                         sigma_attitude_deg=1e-9)
    assert "boresight sigma unknown: not propagated (the accuracies leave it out)" in \
        run.eo.notes
    assert np.degrees(run.eo.sigma_opk_rad).max() < 1e-6
    # notes only about what was not resolved: the mounting and lever arms came from the
    # project, so georef has nothing to add about them
    assert not any("mounting" in n or "lever_arm" in n for n in run.eo.notes)


def test_a_calibration_of_another_project_or_camera_is_warned(tmp_path):
    path, _ = make_project(tmp_path / "p", camera={"focal_length_mm": 153.0})
    project = Project.load(path)
    _, warnings = calibration_for_project(project, certificate(
        project="Other block", crs="EPSG:25832", camera={"focal_length_mm": 120.0},
        lever_arm={"camera_m": list(LEVER_CAM), "gnss_antenna_m": list(LEVER_GNSS)},
        mounting=[[1, 0, 0], [0, -1, 0], [0, 0, -1]]))
    assert warnings == [
        "the calibration is of project 'Other block', this is 'sim': check that it belongs "
        "to this aircraft and camera",
        "the calibration was computed in CRS EPSG:25832, the project is in EPSG:32632: "
        "check that it belongs to this project",
        "the calibration's camera.focal_length_mm 120 differs from the project's 153: a "
        "calibration of another camera?"]
    # the same CRS spelt otherwise, the same project: nothing to say
    _, none = calibration_for_project(project, certificate(
        project="sim", crs="epsg:32632", camera={"focal_length_mm": 153.0},
        lever_arm={"camera_m": list(LEVER_CAM), "gnss_antenna_m": list(LEVER_GNSS)},
        mounting=[[1, 0, 0], [0, -1, 0], [0, 0, -1]]))
    assert none == []


def test_its_own_calibration_gives_no_warning_and_the_check_carries_them(tmp_path):
    path, _ = make_project(tmp_path / "p", camera={"focal_length_mm": 153.0})
    project = Project.load(path)
    data = load_project_data(project)
    own = calibration_to_dict(calibrate(data.obs, project.settings()), project.settings(),
                              project.name)
    assert own["camera"] == {"focal_length_mm": 153.0}
    assert calibration_for_project(project, own)[1] == []
    run = georef_project(project, own)
    assert run.warnings == [] and run.check.warnings == []
    check = check_project(project, certificate())
    assert len(check.warnings) == 2 and "lever_arm" in check.warnings[0]
    assert check.n == 18 and check.rms_xyz_m.max() < 2e-4


def test_options_it_would_ignore_are_refused(tmp_path, capsys):
    project, _ = make_project(tmp_path / "p")
    nav = str(tmp_path / "p" / "nav.txt")
    calib = certificate()
    for options, expected in (
            (["--navigation", nav, "--events", nav],
             "--events: the project's navigation format 'text' has one record per image; "
             "events files are only read with the trajectory formats (sbet, "
             "trajectory-text)"),
            (["--events", nav], "--events: only used with --navigation, one events file per "
                                "navigation file"),
            (["--ltp-origin", "59.25", "10.95", "0"],
             "--ltp-origin: only used with --frame ltp")):
        code, _, err, _ = run_cli(capsys, project, calib, tmp_path, *options)
        assert code == 2 and not (tmp_path / "eo.txt").exists()
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: ") and expected in lines[0]
    code, out, _, eo = run_cli(capsys, project, calib, tmp_path, "--frame", "ltp",
                               "--ltp-origin", "59.25", "10.95", "0")
    assert code == 0 and len(eo.image_id) == 18
    code, _, _, eo = run_cli(capsys, project, calib, tmp_path, "--navigation", nav)
    assert code == 0 and len(eo.image_id) == 18


def test_trajectory_navigation_needs_one_events_file_each(tmp_path, capsys):
    sbet = sample_project("oeepe_sbet")
    traj, events = str(sbet.parent / "trajectory.sbet"), str(sbet.parent / "events.txt")
    calib = certificate()
    for options, expected in (
            (["--navigation", traj, "--navigation", traj, "--events", events],
             "--events: 1 events file(s) for 2 --navigation file(s) of format 'sbet': give "
             "one per navigation file, in the same order"),
            (["--navigation", traj], "--events: 0 events file(s) for 1 --navigation")):
        code, _, err, _ = run_cli(capsys, sbet, calib, tmp_path, *options)
        assert code == 2 and expected in err, err


def test_georef_project_refuses_a_bad_calibration_dict(tmp_path):
    path, _ = make_project(tmp_path / "p")
    bad = copy.deepcopy(certificate())
    bad["lever_arm"] = {"camera": [0, 0, 1]}
    from dgcalib_gui.errors import InputError

    with pytest.raises(InputError, match=r"^c.json: lever_arm.camera: unknown key; did you "
                                         r"mean camera_m\?$"):
        georef_project(Project.load(path), bad, source="c.json")


def test_core_georef_of_a_bare_certificate_says_what_it_assumed():
    sim = simulate(CFG)
    nav = NavigationInput(sim.image_id, ecef_to_geodetic(sim.nav_ecef_m), sim.rph_imu_rad)
    eo = georef(nav, certificate(), crs=CFG.crs)
    assert "the calibration gives no lever_arm.camera_m or gnss_antenna_m: zero applied " \
           "(georef of a project takes the project's)" in eo.notes
    assert "the calibration gives no mounting: the default diag(1, -1, -1) applied (georef " \
           "of a project takes the project's)" in eo.notes
    # zero lever arms: the projection centre is the antenna, 2.05 m above the camera
    d_z = eo.xyz_m[:, 2] - sim.pc_at_true_m[:, 2]
    assert np.abs(d_z - 2.05).max() < 0.03
