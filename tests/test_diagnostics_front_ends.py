"""The diagnostics in every front end: CLI (exit 2 or warnings), summary, calibration file, report.

Projects written in the test from a simulation (``write_at_file``,
``write_nav_file``): one with a strip whose heading is reversed (a warning, the
strip left out and marked), one with latitude and longitude swapped (one error
line, exit 2, no calibration file).
"""

import json
from dataclasses import replace

import numpy as np
import pytest

from dgcalib_gui.cli import main
from dgcalib_gui.core.calibration import calibrate
from dgcalib_gui.io.calibration_file import calibration_to_dict
from dgcalib_gui.io.loader import load_project_data
from dgcalib_gui.io.project import Project
from dgcalib_gui.io.report import report_html
from dgcalib_gui.io.summary import summary_lines
from dgcalib_gui.simulation.block import SimConfig, simulate, write_at_file, write_nav_file

C1 = SimConfig(n_gross=3, seed=7)


def write_project(folder, nav_crs="EPSG:32632", reverse_strip=None, swap_latlon=False):
    sim = simulate(C1)
    if reverse_strip is not None:
        rph = sim.rph_imu_rad.copy()
        m = sim.strip == reverse_strip
        rph[m, 2] = np.mod(rph[m, 2] + np.pi, 2 * np.pi)
        sim = replace(sim, rph_imu_rad=rph)
    write_at_file(sim, folder / "at.txt")
    write_nav_file(sim, folder / "nav.txt", crs=nav_crs)
    if swap_latlon:  # the columns in the other order than the format's
        rows = [line.split() for line in (folder / "nav.txt").read_text().splitlines()[1:]]
        (folder / "nav.txt").write_text("".join(
            " ".join(r[:2] + [r[3], r[2]] + r[4:]) + "\n" for r in rows))
    p = folder / "p.dgcal"
    p.write_text(json.dumps({
        "dgcalib_project": 1, "name": "diagnostics", "crs": C1.crs,
        "at": {"path": "at.txt"}, "navigation": {"path": "nav.txt", "crs": nav_crs},
        "lever_arm": {"gnss_antenna_m": list(C1.lever_gnss_m), "camera_m": list(C1.lever_cam_m)}}))
    return p


@pytest.fixture(scope="module")
def reversed_project(tmp_path_factory):
    return write_project(tmp_path_factory.mktemp("rev"), reverse_strip=3)


def test_cli_swapped_latlon_is_one_error_line_and_no_file(tmp_path, capsys):
    p = write_project(tmp_path, nav_crs="EPSG:4979", swap_latlon=True)
    out = tmp_path / "c.json"
    assert main(["calibrate", str(p), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ")
    assert "with the navigation latitude and longitude swapped they agree to" in err[0]
    assert "navigation.columns" in err[0] and "Traceback" not in err[0]
    assert not out.exists()


def test_cli_reversed_strip_warns_and_marks_it(reversed_project, tmp_path, capsys):
    out = tmp_path / "c.json"
    assert main(["calibrate", str(reversed_project), "-o", str(out)]) == 0
    text = capsys.readouterr().out
    lines = text.splitlines()
    warns = [w for w in lines if w.startswith("warning: strip 3 is 180.0 deg off the others")]
    assert len(warns) == 1 and "heading (yaw) is probably reversed" in warns[0]
    assert "; check: strip 3's navigation headings" in warns[0]
    head = next(i for i, line in enumerate(lines) if line.split()[:2] == ["strip", "on"])
    rows = {r.split()[0]: r.split() for r in lines[head + 1:lines.index("", head)]}
    assert rows["3"][1] == "gross" and rows["2"][1] == "y" and len(rows) == 9
    assert "  gross: strip 3 180.0 deg off the others, left out of the block estimate" in lines
    calib = json.loads(out.read_text())
    assert [d["code"] for d in calib["diagnostics"]] == ["strip-gross"]
    assert calib["diagnostics"][0]["severity"] == "warning"
    assert warns[0][len("warning: "):] in calib["warnings"]
    # for pipelines: --strict exits 3 on the warning, the calibration still written
    out.unlink()
    assert main(["calibrate", str(reversed_project), "-o", str(out), "--strict"]) == 3
    assert out.exists() and "strict: 1 warning(s)" in capsys.readouterr().err


def test_summary_forced_strip(reversed_project):
    project = Project.load(reversed_project)
    s = project.settings()
    s.strips.include = ["3"]
    res = calibrate(load_project_data(project).obs, s)
    lines = summary_lines(res)
    row = next(r for r in lines if r.split()[:1] == ["3"])
    assert row.split()[1] == "forced"
    assert any("strip 3 180.0 deg off the others, forced in (strips.include)" in r for r in lines)
    assert any(r.startswith("warning: strip 3 is 180.0 deg off") for r in lines)


def test_report_lists_diagnostics_with_their_check(reversed_project):
    project = Project.load(reversed_project)
    res = calibrate(load_project_data(project).obs, project.settings())
    calib = calibration_to_dict(res, project.settings(), project.name, ([], []))
    html = report_html(calib, project, [], ["a loader warning"], now="now")
    warnings = html[html.index('<section id="warnings">'):html.index('<section id="software">')]
    assert 'id="diagnostics-table"' in warnings and "<code>strip-gross</code>" in warnings
    d = res.diagnostics[0]
    assert warnings.count("strip 3 is 180.0 deg off the others") == 1  # once, not twice
    assert "strip 3&#x27;s navigation headings" in warnings  # the check, escaped
    assert "a loader warning" in warnings and "Other warnings" in warnings
    # the strip table marks the gross strip (from the file's strip entry)
    for s in calib["strips"]:
        s.update(gross=s["id"] == "3", forced=False, off_deg=180.0 if s["id"] == "3" else 0.1)
    html = report_html(calib, project, [], now="now")
    strips = html[html.index('<section id="strips">'):html.index('<section id="system">')]
    assert 'title="180.0 deg off the other strips">gross</span>' in strips
    assert strips.count(">gross<") == 1
    # no diagnostics, no warnings: "None."
    calib.update(diagnostics=[], warnings=[])
    html = report_html(calib, project, [], now="now")
    assert "<h2>Warnings</h2>\n<p>None.</p>" in html
    assert d.code == "strip-gross"
