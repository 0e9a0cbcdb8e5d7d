"""The five-head rig sample (issue 19): generated identically, and it finds its truth.

The truth is the generator's (``sample_projects/make_rig_sample.py``: the heads of
``simulation/rig.py``, the lever-arm errors ``DL_M``, the AT gross errors), the
calibration goes through the project reader like a user's.
"""

import hashlib
import importlib.util
import sys

import numpy as np
import pytest
from conftest import SAMPLES

from dgcalib_gui.core.calibration import calibrate
from dgcalib_gui.io.loader import load_project_data
from dgcalib_gui.io.project import Project


@pytest.fixture(scope="module")
def gen():
    spec = importlib.util.spec_from_file_location("make_rig_sample",
                                                  SAMPLES / "make_rig_sample.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("make_rig_sample", mod)
    spec.loader.exec_module(mod)
    return mod


def test_generator_writes_the_committed_files(gen, tmp_path):
    gen.main([str(tmp_path)])
    out = tmp_path / gen.NAME
    names = sorted(p.name for p in out.iterdir())
    assert names == ["README.md", "at_B.txt", "at_F.txt", "at_L.txt", "at_N.txt", "at_R.txt",
                     "gnss_imu.txt", "project.dgcal"]
    for name in names:
        assert hashlib.sha256((out / name).read_bytes()).digest() == hashlib.sha256(
            (SAMPLES / gen.NAME / name).read_bytes()).digest(), name


def test_rig_sample_finds_its_truth(gen):
    project = Project.load(SAMPLES / gen.NAME / "project.dgcal")
    res = calibrate(load_project_data(project).obs, project.settings())
    heads = gen.CONFIG.heads
    assert [c.id for c in res.cameras] == [h.id for h in heads] and res.rig.reference == "N"
    assert res.diagnostics == []
    for k, (h, cr) in enumerate(zip(heads, res.cameras)):
        sig = np.degrees(cr.sigma_rad)
        assert np.all(np.abs(np.degrees(cr.angles_rad) - h.boresight_deg) < 3 * sig), h.id
        assert np.all(sig < 0.001)
        rel = res.rig.heads[k]
        if k:
            assert np.all(np.abs(np.degrees(rel.angles_rad) - gen_truth_rel(h, heads[0]))
                          < 3 * np.degrees(rel.sigma_rad)), h.id
            for j, p in enumerate(cr.lever_arm):
                assert p.determinable and abs(p.value - gen.DL_M[h.id][j]) < 3 * p.sigma
    # the planted AT gross errors are found in their own head's images only
    flagged = set(res.image_id[res.outlier].tolist())
    exposure = [i.split("_")[1] for i in res.image_id[res.camera == "N"]]
    planted = {f"{hid}_{exposure[k]}" for hid, k, _ in gen.AT_GROSS}
    assert planted <= flagged and len(flagged) <= 3 * len(planted)
    # one exposure's IMU attitude is off by 0.016 deg in pitch (a 3.2-sigma draw of the
    # simulated IMU noise): flagged in three heads at once, and named as an exposure
    (note,) = res.rig.notes
    assert note.startswith("1 exposure(s) are outliers in two or more heads: t = 301464.286 s")
    assert "3 heads, N, F, B" in note and note in res.warnings


def gen_truth_rel(head, ref) -> np.ndarray:
    from dgcalib_gui.core.rotations import matrix_to_xyz, xyz_to_matrix

    E_r = xyz_to_matrix(*np.radians(ref.boresight_deg))
    E_c = xyz_to_matrix(*np.radians(head.boresight_deg))
    return np.degrees(matrix_to_xyz(E_r.T @ E_c))
