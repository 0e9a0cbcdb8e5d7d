"""The `dgcalib` command line: exit codes, the table, the calibration file."""

import json
import shutil
import subprocess
import sys

import pytest
from conftest import SAMPLES

from dgcalib_gui.cli import main

SAMPLE = SAMPLES / "oeepe_c1_5000" / "project.dgcal"


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "dgcalib_gui.cli", *map(str, args)],
                          capture_output=True, text=True)


@pytest.fixture
def sample_copy(tmp_path):
    dst = tmp_path / "proj"
    shutil.copytree(SAMPLE.parent, dst)
    return dst / "project.dgcal"


def test_calibrate_prints_table_and_writes_file(tmp_path):
    out = tmp_path / "calib.json"
    r = run_cli("calibrate", SAMPLE, "-o", out)
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    lines = r.stdout.splitlines()
    block = next(line for line in lines if line.strip().startswith("block"))
    calib = json.loads(out.read_text())
    b = calib["boresight"]
    assert block.split()[1:4] == [f"{b['ex_deg']:.6f}", f"{b['ey_deg']:.6f}",
                                  f"{b['ez_deg']:.6f}"]
    head = next(i for i, line in enumerate(lines) if line.split()[:2] == ["strip", "on"])
    end = lines.index("", head)
    strip_rows = lines[head + 1:end]
    assert len(strip_rows) == len(calib["strips"]) == 9
    assert "outliers" in r.stdout and "unmatched" in r.stdout
    # the keys of the calibration file (issue 2)
    for key in ("dgcalib_calibration", "project", "software", "method", "frame", "definition",
                "mounting", "boresight", "strips", "images", "unmatched"):
        assert key in calib
    assert calib["software"] == "dgcalib_gui 0.1.0"
    assert calib["definition"] == "R_c^b = Rx(ex) Ry(ey) Rz(ez) M"
    assert set(b) >= {"ex_deg", "ey_deg", "ez_deg", "sigma_deg", "n_images"}
    assert set(calib["strips"][0]) >= {"id", "enabled", "n_images", "n_used", "ex_deg", "ey_deg",
                                      "ez_deg", "sigma_deg", "pc_mean_m", "pc_std_m"}
    img = calib["images"][0]
    assert set(img) >= {"id", "strip", "time", "used", "outlier", "angles_deg", "pc_residual_m"}
    assert img["id"] == "01001"  # ids stay strings with their zeros
    assert calib["unmatched"] == {"at_only": [], "navigation_only": []}
    assert b["n_images"] == sum(i["used"] for i in calib["images"])


def test_options_exclude_strip_method_k(tmp_path):
    out = tmp_path / "c.json"
    assert main(["calibrate", str(SAMPLE), "-o", str(out), "--exclude-strip", "2",
                 "--method", "paper-linear", "--k", "4"]) == 0
    c = json.loads(out.read_text())
    assert c["method"] == "paper-linear" and c["outliers"]["k"] == 4.0
    s2 = next(s for s in c["strips"] if s["id"] == "2")
    assert not s2["enabled"]
    assert c["boresight"]["n_images"] == sum(
        i["used"] for i in c["images"]) == sum(s["n_used"] for s in c["strips"] if s["enabled"])


def test_default_output_beside_project(sample_copy):
    assert main(["calibrate", str(sample_copy)]) == 0
    assert (sample_copy.parent / "project.calibration.json").is_file()


def test_info(capsys):
    assert main(["info", str(SAMPLE)]) == 0
    out = capsys.readouterr().out
    assert "matched: 126 images" in out and "strips (auto): 9" in out
    assert "frame: grid; crs: EPSG:32632" in out


def test_missing_project_is_one_line_exit_2(tmp_path):
    r = run_cli("calibrate", tmp_path / "nope.dgcal")
    assert r.returncode == 2
    assert r.stderr.strip().splitlines() == [f"error: {tmp_path / 'nope.dgcal'}: project file "
                                             "not found"]


def test_bad_number_names_file_and_line_and_leaves_no_output(sample_copy, tmp_path):
    at = sample_copy.parent / "at_eo.txt"
    lines = at.read_text().splitlines()
    n = next(i for i, line in enumerate(lines) if not line.startswith("#")) + 3
    fields = lines[n].split()
    fields[4] = "abc"
    lines[n] = " ".join(fields)
    at.write_text("\n".join(lines) + "\n")
    out = tmp_path / "c.json"
    r = run_cli("calibrate", sample_copy, "-o", out)
    assert r.returncode == 2
    msg = r.stderr.strip().splitlines()
    assert len(msg) == 1 and "Traceback" not in r.stderr
    assert msg[0].startswith(f"error: {at}:{n + 1}:")
    assert "omega" in msg[0] and "'abc'" in msg[0]
    assert not out.exists()


def test_bad_project_key_exit_2(sample_copy):
    d = json.loads(sample_copy.read_text())
    d["mounting"] = [[1, 0, 0], [0, 1, 0], [0, 0, -1]]
    sample_copy.write_text(json.dumps(d))
    r = run_cli("info", sample_copy)
    assert r.returncode == 2
    assert r.stderr.startswith(f"error: {sample_copy}: mounting: not a rotation")


def test_info_of_a_trajectory_project_names_the_trajectory_as_the_navigation(capsys):
    sbet = SAMPLES / "oeepe_sbet" / "project.dgcal"
    assert main(["info", str(sbet)]) == 0
    out = capsys.readouterr().out
    nav = next(line for line in out.splitlines() if line.startswith("navigation: ")
               and "records" not in line and "crs" not in line)
    assert "sbet trajectory" in nav and "trajectory.sbet interpolated at the events of" in nav
    assert nav.rstrip().endswith("events.txt (45 images, geographic)")
