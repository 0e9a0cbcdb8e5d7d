"""Gross strips in the calibration file (issue 12): ``gross``, ``forced``, ``off_deg``.

A simulated block (the paper's company-1 boresight, 7 strips and 2 cross strips)
written as a project, one strip's navigation heading reversed by 180 deg in the
file: ``dgcalib calibrate`` writes that strip ``gross: true`` with ``off_deg`` near
180 and the others ``false`` and small; the file reads back through
``read_calibration``; the report marks the strip. Forced in by ``strips.include``,
the strip is ``forced`` (and still gross). Older files without the keys still read.
"""

import copy
import json
import re

import numpy as np
import pytest

from dgcalib_gui.cli import main
from dgcalib_gui.errors import InputError
from dgcalib_gui.io.calibration_file import read_calibration
from dgcalib_gui.io.calibration_schema import validate_calibration
from dgcalib_gui.simulation.block import SimConfig, simulate, write_at_file, write_nav_file

CFG = SimConfig(seed=7)
REVERSED = 3  # the strip whose heading is turned by 180 deg


def reverse_heading(path, image_ids) -> None:
    """Turn the heading (last column) of these images' rows by 180 deg, as a reader sees it."""
    ids = set(image_ids)
    lines = path.read_text().splitlines()
    for i, line in enumerate(lines):
        fields = line.split()
        if fields and fields[0] in ids:
            fields[-1] = f"{(float(fields[-1]) + 180.0) % 360.0:.6f}"
            lines[i] = " ".join(fields)
    path.write_text("\n".join(lines) + "\n")


@pytest.fixture(scope="module")
def block(tmp_path_factory):
    """(folder, project path, ids of the reversed strip's images)."""
    folder = tmp_path_factory.mktemp("gross")
    sim = simulate(CFG)
    write_at_file(sim, folder / "at.txt")
    write_nav_file(sim, folder / "nav.txt")
    reversed_ids = sim.image_id[sim.strip == REVERSED].tolist()
    assert 10 < len(reversed_ids) < sim.n_images / 4
    reverse_heading(folder / "nav.txt", reversed_ids)
    project = {"dgcalib_project": 1, "crs": CFG.crs,
               "at": {"path": "at.txt"}, "navigation": {"path": "nav.txt"},
               "mounting": [list(r) for r in CFG.mounting],
               "lever_arm": {"camera_m": list(CFG.lever_cam_m),
                             "gnss_antenna_m": list(CFG.lever_gnss_m)}}
    path = folder / "p.dgcal"
    path.write_text(json.dumps(project))
    return folder, path, reversed_ids


def calibrate_to_file(block, name: str, include=None) -> dict:
    folder, path, _ = block
    if include is not None:
        project = json.loads(path.read_text())
        project["strips"] = {"include": include}
        path = folder / f"{name}.dgcal"
        path.write_text(json.dumps(project))
    out = folder / f"{name}.json"
    assert main(["calibrate", str(path), "-o", str(out)]) == 0
    return read_calibration(out)   # validated: the new keys are known


def strip_state_cells(html: str) -> dict[str, str]:
    """Strip id -> the strip table's "on" cell (its HTML)."""
    table = re.search(r'<table id="strip-table">.*?</table>', html, re.S).group(0)
    rows = re.findall(r"<tr><td>([^<]*)</td><td>[^<]*</td><td>(.*?)</td>", table)
    return dict(rows)


def test_reversed_strip_is_gross_in_the_file_and_marked_in_the_report(block, capsys):
    folder, project, reversed_ids = block
    calib = calibrate_to_file(block, "c")
    strips = {s["id"]: s for s in calib["strips"]}
    assert set(strips) == {str(i) for i in range(1, CFG.n_strips + CFG.n_cross_strips + 1)}
    bad = strips[str(REVERSED)]
    assert bad["gross"] is True and bad["forced"] is False and bad["enabled"] is True
    assert bad["off_deg"] == pytest.approx(180.0, abs=1.0)
    for sid, s in strips.items():
        if sid != str(REVERSED):
            assert s["gross"] is False and s["forced"] is False, sid
            assert 0.0 <= s["off_deg"] < 0.05, (sid, s["off_deg"])   # within their noise
    # left out: none of its images is used, the block estimate is the truth's
    used = {im["id"] for im in calib["images"] if im["used"]}
    assert not used & set(reversed_ids) and calib["boresight"]["n_images"] == len(used)
    b, s = calib["boresight"], calib["boresight"]["sigma_deg"]
    for j, key in enumerate(("ex_deg", "ey_deg", "ez_deg")):
        assert abs(b[key] - CFG.boresight_deg[j]) < 3 * s[j] + 1e-4, key
    assert [d["code"] for d in calib["diagnostics"]] == ["strip-gross"]

    report = folder / "r.html"
    assert main(["report", str(project), "--calibration", str(folder / "c.json"),
                 "-o", str(report)]) == 0
    cells = strip_state_cells(report.read_text())
    assert set(cells) == set(strips)
    assert cells[str(REVERSED)] == \
        f'<span class="bad" title="{bad["off_deg"]:.1f} deg off the other strips">gross</span>'
    assert all(c == "yes" for sid, c in cells.items() if sid != str(REVERSED))
    capsys.readouterr()


def test_forced_strip_is_gross_and_forced(block, capsys):
    folder, project, _ = block
    calib = calibrate_to_file(block, "forced", include=[str(REVERSED)])
    strips = {s["id"]: s for s in calib["strips"]}
    bad = strips[str(REVERSED)]
    assert bad["gross"] is True and bad["forced"] is True
    assert bad["off_deg"] == pytest.approx(180.0, abs=1.0)
    assert not any(s["forced"] or s["gross"] for sid, s in strips.items() if sid != str(REVERSED))
    report = folder / "rf.html"
    assert main(["report", str(project), "--calibration", str(folder / "forced.json"),
                 "-o", str(report)]) == 0
    assert strip_state_cells(report.read_text())[str(REVERSED)].endswith('strips">forced</span>')
    capsys.readouterr()


def test_older_files_without_the_keys_read_and_the_keys_are_checked(block):
    folder = block[0]
    calib = json.loads((folder / "c.json").read_text())
    old = copy.deepcopy(calib)
    for s in old["strips"]:
        for key in ("gross", "forced", "off_deg"):
            del s[key]
    (folder / "old.json").write_text(json.dumps(old))
    assert read_calibration(folder / "old.json") == old
    unknown = copy.deepcopy(calib)
    unknown["strips"][0]["off_deg"] = None   # no image used
    validate_calibration(unknown)
    i = next(k for k, s in enumerate(calib["strips"]) if not s["gross"])
    for key, value, message in (
            ("off_deg", 181.0, f"strips[{i}].off_deg: expected a number >= 0 <= 180 (deg), "
                               "got 181.0"),
            ("off_deg", -1, f"strips[{i}].off_deg: expected a number >= 0 <= 180 (deg), "
                            "got -1"),
            ("gross", "no", f"strips[{i}].gross: expected true or false, got text 'no'"),
            ("forced", True, f"strips[{i}].gross: false, but forced is true (a strip forced "
                             "into the block estimate is a gross one)"),
            ("grosss", True, f"strips[{i}].grosss: unknown key; did you mean gross?")):
        bad = copy.deepcopy(calib)
        bad["strips"][i][key] = value
        with pytest.raises(InputError) as err:
            validate_calibration(bad, "c.json")
        assert str(err.value) == f"c.json: {message}"


def test_nan_off_deg_is_written_as_null(tmp_path):
    """A strip with no image used has no angle from the others: null, not NaN."""
    from dataclasses import replace

    from dgcalib_gui.core.calibration import CalibrationSettings, calibrate
    from dgcalib_gui.core.frames import ecef_to_geodetic
    from dgcalib_gui.core.geometry import FrameSettings, Observations
    from dgcalib_gui.io.calibration_file import calibration_to_dict, write_calibration

    sim = simulate(replace(CFG, n_strips=3, n_cross_strips=0, images_per_strip=8))
    obs = Observations(sim.image_id, sim.time_s, sim.pc_at_m, sim.opk_at_rad,
                       ecef_to_geodetic(sim.nav_ecef_m), sim.rph_imu_rad)
    settings = CalibrationSettings(frame=FrameSettings("grid", CFG.crs),
                                   mounting=np.array(CFG.mounting, float),
                                   lever_gnss_m=CFG.lever_gnss_m, lever_camera_m=CFG.lever_cam_m)
    settings.strips.disabled = ["2"]
    res = calibrate(obs, settings)
    assert not np.isfinite(next(s for s in res.strips if s.id == "2").off_deg)
    write_calibration(tmp_path / "c.json", calibration_to_dict(res, settings, "sim"))
    back = read_calibration(tmp_path / "c.json")
    two = next(s for s in back["strips"] if s["id"] == "2")
    assert two["off_deg"] is None and two["gross"] is False and two["enabled"] is False
    assert all(isinstance(s["off_deg"], float) for s in back["strips"] if s["id"] != "2")
