"""Each sample project's calibration finds the truth its README states."""

import re

import numpy as np
import pytest
from conftest import SAMPLES

from dgcalib_gui.core.calibration import calibrate
from dgcalib_gui.io.loader import load_project_data
from dgcalib_gui.io.project import Project

NAMES = sorted(p.parent.name for p in SAMPLES.glob("*/project.dgcal")
               if (p.parent / "at_eo.txt").exists())


def truth(readme: str):
    m = re.search(r"boresight ex, ey, ez: ([-\d.]+), ([-\d.]+), ([-\d.]+) deg", readme)
    boresight = np.array([float(x) for x in m.groups()])
    gross = re.findall(r"^\| (\d{5}) \| \w+ \|", readme, re.M)
    shifts = {
        sid: np.array([float(x) for x in v.split(",")])
        for sid, v in re.findall(r"^\| (\d\d) \| \w+ \|.*\| ([-+\d., ]+) \|$", readme, re.M)
    }
    noise = {
        key: np.array([float(x) for x in v.split(",")])
        for key, v in re.findall(r"^- (AT projection centre|navigation position): ([\d., ]+) m",
                                 readme, re.M)
    }
    sigma_pc = (np.hypot(noise["AT projection centre"], noise["navigation position"])
                if len(noise) == 2 else None)
    return boresight, gross, shifts, sigma_pc


def test_all_samples_are_found():
    assert {"oeepe_c1_5000", "oeepe_c1_10000", "oeepe_c2_5000", "oeepe_c2_10000",
            "oeepe_c1_5000_ltp", "oeepe_c2_5000_geographic_gon"} <= set(NAMES)


@pytest.mark.parametrize("name", NAMES)
def test_sample_finds_its_truth(name):
    project = Project.load(SAMPLES / name / "project.dgcal")
    boresight, gross, shifts, sigma_pc = truth((SAMPLES / name / "README.md").read_text())
    data = load_project_data(project)
    res = calibrate(data.obs, project.settings())
    est = np.degrees(res.block_angles_rad)
    sigma = np.degrees(res.block_sigma_rad)
    assert np.all(np.abs(est - boresight) < 3 * sigma), (est, boresight, sigma)
    assert np.all(sigma < 0.002)  # realistic precision, not a vacuous 3 sigma
    assert res.diagnostics == []  # good data: no plausibility finding
    flagged = set(res.image_id[res.outlier].tolist())
    assert set(gross) <= flagged  # every planted gross error is found
    assert len(flagged - set(gross)) <= 0.02 * len(res.image_id)
    # per strip, the mean residual PC_nav - PC_AT is the planted GNSS shift, within
    # 4.5 standard errors of the stated noise (about 180 such checks over the samples)
    if sigma_pc is None:
        return
    assert len(res.strips) == len(shifts)
    for s, (sid, shift) in zip(res.strips, sorted(shifts.items())):
        se = sigma_pc / np.sqrt(s.n_used)
        assert np.all(np.abs(s.pc_mean_m - shift) < 4.5 * se), (sid, s.pc_mean_m, shift)


def test_grid_and_ltp_samples_agree():
    out = {}
    for name in ("oeepe_c1_5000", "oeepe_c1_5000_ltp"):
        project = Project.load(SAMPLES / name / "project.dgcal")
        res = calibrate(load_project_data(project).obs, project.settings())
        out[name] = np.degrees(res.block_angles_rad)
    # same flight; the AT files differ only by their rounding (6 decimals, 0.1 mm)
    np.testing.assert_allclose(out["oeepe_c1_5000"], out["oeepe_c1_5000_ltp"], atol=2e-5)


def test_every_file_a_sample_reads_is_tracked():
    """A sample's input left out by sample_projects/.gitignore would be missing from a
    clean clone (CI, a user's checkout) although every test here passes."""
    import shutil
    import subprocess

    if shutil.which("git") is None or not (SAMPLES.parent / ".git").exists():
        pytest.skip("not a git checkout")
    projects = sorted(SAMPLES.glob("*/*.dgcal"))
    assert len(projects) >= 10
    paths = sorted({str(p.resolve().relative_to(SAMPLES.parent.resolve()))
                    for project in projects
                    for p, _ in Project.load(project).input_files()})
    tracked = set(subprocess.run(["git", "ls-files", "--", *paths], cwd=SAMPLES.parent,
                                 capture_output=True, text=True, check=True).stdout.split())
    assert [p for p in paths if p not in tracked] == []
