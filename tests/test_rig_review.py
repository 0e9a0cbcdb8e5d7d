"""Review of issue 19 as a new user: small regressions found by trying the rig."""

from __future__ import annotations

import json
import re
import warnings
from pathlib import Path

import numpy as np
import pytest
from conftest import SAMPLES

from dgcalib_gui.core.calibration import CalibrationSettings, calibrate
from dgcalib_gui.core.geometry import FrameSettings
from dgcalib_gui.core.rig import CameraSettings
from dgcalib_gui.core.rotations import is_rotation
from dgcalib_gui.core.system import SystemSettings
from dgcalib_gui.simulation.block import SimConfig
from dgcalib_gui.simulation.rig import RigConfig, rig_observations, simulate_rig

ROOT = Path(__file__).resolve().parents[1]
CFG = RigConfig(SimConfig(n_strips=3, images_per_strip=8, n_cross_strips=0, n_gross=0, seed=7))


@pytest.fixture(scope="module")
def sim():
    return simulate_rig(CFG)


def test_a_camera_without_images_is_warned_once(sim):
    cams = [CameraSettings(h.id, h.mounting, h.lever_cam_m) for h in sim.heads]
    cams.append(CameraSettings("X", sim.heads[0].mounting))  # listed, but no image
    st = CalibrationSettings(frame=FrameSettings("grid", CFG.block.crs),
                             lever_gnss_m=CFG.block.lever_gnss_m, cameras=cams,
                             system=SystemSettings(shift="strip", lever_arm=True, dc=False))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = calibrate(rig_observations(sim), st)
    hits = [w for w in res.warnings if "camera X" in w and "no image" in w]
    assert len(hits) == 1, res.warnings


def test_the_docs_rig_example_is_a_valid_project_whose_forward_head_is_ry45_nadir():
    text = (ROOT / "docs" / "camera-rigs.md").read_text(encoding="utf-8")
    block = re.search(r"## The project\s+```json\n(.*?)```", text, re.S).group(1)
    cams = {c["id"]: np.array(c["mounting"], float) for c in json.loads(block)["cameras"]}
    for cid, M in cams.items():
        assert is_rotation(M), cid  # a user copying the example must not be refused
    t = np.radians(45.0)
    ry = np.array([[np.cos(t), 0, np.sin(t)], [0, 1, 0], [-np.sin(t), 0, np.cos(t)]])
    np.testing.assert_allclose(cams["F"], ry @ cams["N"], atol=1e-6)  # as the text says


def _rot_y_deg(d: float) -> np.ndarray:
    t = np.radians(d)
    return np.array([[np.cos(t), 0, np.sin(t)], [0, 1, 0], [-np.sin(t), 0, np.cos(t)]])


def _rig_file(m_f: np.ndarray, turn_deg: float) -> dict:
    """Two heads: N (reference, nadir) and F; F's calibrated R_c^b fixed (the true head
    turned by ``turn_deg`` about body y), its nominal ``m_f``: boresight and D follow."""
    from dgcalib_gui.core.rotations import matrix_to_xyz

    m_n = np.diag([1.0, -1.0, -1.0])
    r_f = _rot_y_deg(45.0 + turn_deg) @ m_n  # the calibrated head
    e_f = r_f @ m_f.T
    ex, ey, ez = np.degrees(matrix_to_xyz(e_f))
    bore = {"ex_deg": ex, "ey_deg": ey, "ez_deg": ez, "sigma_deg": [1e-4] * 3, "n_images": 9}
    zero = {"ex_deg": 0.0, "ey_deg": 0.0, "ez_deg": 0.0, "sigma_deg": [1e-4] * 3,
            "n_images": 9}
    rel = m_n.T @ r_f
    return {"cameras": [{"id": "N", "mounting": m_n.tolist(), "boresight": zero},
                        {"id": "F", "mounting": m_f.tolist(), "boresight": bore}],
            "rig": {"reference": "N", "relative": [
                {"camera": "N", "rotation": np.eye(3).tolist(), "angles_deg": [0.0] * 3,
                 "sigma_deg": [0.0] * 3},
                {"camera": "F", "rotation": rel.tolist(),
                 "angles_deg": list(np.degrees(matrix_to_xyz(m_n @ rel @ m_f.T))),
                 "sigma_deg": [1e-4] * 3}]}}


@pytest.mark.parametrize("turn_deg", [0.0, 0.03])
def test_compare_names_the_real_rig_change_when_a_nominal_mounting_changed(turn_deg):
    from dgcalib_gui.io.compare import Comparison
    from dgcalib_gui.io.compare_rig import rig_rows

    m_f = _rot_y_deg(45.0) @ np.diag([1.0, -1.0, -1.0])
    a = _rig_file(m_f, 0.0)
    b = _rig_file(_rot_y_deg(0.05) @ m_f, turn_deg)  # B's nominal turned 0.05 deg
    out = Comparison("A", "B", 2.576, "test")
    rig_rows(out, a, b, 2.576)
    rows = {r.name: r for r in out.rows}
    # the deviation rows see the nominal's change too (as documented) ...
    assert rows["camera F rig b"].diff == pytest.approx(turn_deg - 0.05, abs=1e-9)
    # ... and a note gives what the head itself did, relative to the reference
    note = [n for n in out.notes if n.startswith("camera F: its rig rows")]
    assert len(note) == 1, out.notes
    assert float(re.search(r"changed by ([\d.]+) deg", note[0]).group(1)) == \
        pytest.approx(turn_deg, abs=2e-6)


def test_report_of_a_rig_whose_navigation_has_records_without_an_at_image(tmp_path, capsys):
    """A navigation line without an AT image (an image dropped from the AT) is a warning
    for calibrate; the report's georef check (AT images only) must not refuse it."""
    from rig_io_data import simulate, write_rig

    from dgcalib_gui.cli import main

    path = write_rig(tmp_path / "rig", "files", simulate())
    at3 = tmp_path / "rig" / "at_3.txt"
    lines = at3.read_text(encoding="utf-8").splitlines(keepends=True)
    at3.write_text("".join(lines[:-1]), encoding="utf-8")  # head 3 lost its last image
    calib = tmp_path / "c.json"
    assert main(["calibrate", str(path), "-o", str(calib)]) == 0
    capsys.readouterr()
    assert main(["report", str(path), "--calibration", str(calib),
                 "-o", str(tmp_path / "r.html")]) == 0
    out = capsys.readouterr().out
    n_at = json.loads(calib.read_text(encoding="utf-8"))["images"]
    assert f"georef check: {len(n_at)} images" in out


def test_a_mounting_rounded_to_four_digits_is_refused_saying_so(tmp_path):
    """0.7071 for cos 45 deg: refused (1e-6), naming the rounding and the digits to give;
    a matrix that is no rotation at all gets no such hint."""
    import json

    from dgcalib_gui.core.rotations import rounding_hint
    from dgcalib_gui.errors import InputError
    from dgcalib_gui.io.project import Project

    c = 0.7071
    rounded = [[c, 0.0, c], [0.0, -1.0, 0.0], [c, 0.0, -c]]
    assert "0.70710678" in rounding_hint(rounded)
    assert rounding_hint([[1, 0, 0], [0, 1, 0], [0, 0, 2]]) == ""
    assert rounding_hint([[1, 0, 0], [0, 1, 0], [0, 0, -1]]) == ""  # a reflection
    src = json.loads((SAMPLES / "oeepe_c1_5000" / "project.dgcal").read_text())
    src["at"]["path"] = str(SAMPLES / "oeepe_c1_5000" / src["at"]["path"])
    src["navigation"]["path"] = str(SAMPLES / "oeepe_c1_5000" / src["navigation"]["path"])
    src["mounting"] = rounded
    path = tmp_path / "p.dgcal"
    path.write_text(json.dumps(src))
    with pytest.raises(InputError, match=r"mounting: not a rotation .*orthonormal only to "
                                         r"1\.9e-05 .*7 or more digits"):
        Project.load(path)
