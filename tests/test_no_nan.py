"""No NaN or infinity in any output (issue 12): unknown values are null or left out.

The calibration file is strict JSON (``json.loads`` refusing the NaN/Infinity
constants), also with a per-image NaN residual, an infinite time and non-finite
system values; the exterior-orientation exports leave images without a finite
orientation out, with a counted note; a degenerate calibration (one image per strip:
no sigmas, no outlier scale, shifts without values) is written in every output and
the bytes are scanned.
"""

import json
import math
import re
from dataclasses import replace

import numpy as np
import pytest

from dgcalib_gui.cli import main
from dgcalib_gui.core.calibration import CalibrationSettings, calibrate
from dgcalib_gui.core.diagnostics import Diagnostic
from dgcalib_gui.core.frames import ecef_to_geodetic
from dgcalib_gui.core.geometry import FrameSettings, Observations
from dgcalib_gui.core.georef import NavigationInput, georef, georef_check
from dgcalib_gui.core.system import Parameter, SystemSettings
from dgcalib_gui.io.calibration_file import (
    ImageRecords,
    calibration_to_dict,
    read_calibration,
    write_calibration,
)
from dgcalib_gui.io.eo_export import EO_FORMATS, eo_text
from dgcalib_gui.simulation.block import SimConfig, simulate, write_at_file, write_nav_file

NONFINITE = re.compile(rb"(?i)(?<![a-z])(nan|inf|infinity)(?![a-z])")
CFG = SimConfig(n_strips=3, images_per_strip=6, n_cross_strips=0, n_gross=0, seed=8)


def strict(text: str):
    def refuse(name):
        raise AssertionError(f"{name} in strict JSON")
    return json.loads(text, parse_constant=refuse)


@pytest.fixture(scope="module")
def block():
    sim = simulate(CFG)
    obs = Observations(sim.image_id, sim.time_s, sim.pc_at_m, sim.opk_at_rad,
                       ecef_to_geodetic(sim.nav_ecef_m), sim.rph_imu_rad,
                       block=np.full(sim.n_images, "1"))
    settings = CalibrationSettings(
        frame=FrameSettings("grid", CFG.crs), lever_gnss_m=CFG.lever_gnss_m,
        lever_camera_m=CFG.lever_cam_m,
        system=SystemSettings(shift="strip", lever_arm=True, dc=False))
    return sim, obs, settings


def test_calibration_file_is_strict_json_with_unknown_values_null(block, tmp_path):
    _, obs, settings = block
    res = calibrate(obs, settings)
    for name in ("pc_residual_m", "angles_rad", "time_s", "outlier_scale"):  # not the inputs
        setattr(res, name, getattr(res, name).copy())
    res.pc_residual_m[2] = np.nan            # an image with bad geometry
    res.angles_rad[4, 1] = np.inf
    res.time_s[3] = np.inf                    # an infinite time
    res.time_s[5] = np.nan
    res.strips[0].sigma_rad[:] = np.nan
    res.strips[1].heading_deg = np.nan
    res.outlier_scale[:] = np.nan
    sy = res.system
    res.system = replace(sy, sigma0=math.nan, lever_arm=[
        Parameter(math.nan, math.nan, True), Parameter(0.01, math.inf, True),
        Parameter(None, None, False, "not determinable: one heading")])
    res.diagnostics = [Diagnostic("strip-gross", "strip 2 is 180 deg off", "its yaw")]
    content = calibration_to_dict(res, settings, "sim")
    path = tmp_path / "c.json"
    write_calibration(path, content)
    data = path.read_bytes()
    assert not NONFINITE.search(data)
    back = strict(data.decode())
    im = back["images"]
    assert im[2]["pc_residual_m"] == [None, None, None]
    assert im[2]["angles_deg"] == [round(math.degrees(a), 9) for a in res.angles_rad[2]]
    assert im[4]["angles_deg"][1] is None and im[4]["angles_deg"][0] is not None
    assert im[3]["time"] is None and im[5]["time"] is None
    assert im[6]["time"] == res.time_s[6]
    assert back["strips"][0]["sigma_deg"] == [None] * 3
    assert back["strips"][1]["heading_deg"] is None
    assert back["outliers"]["scale_deg"] == [None] * 3
    lever = back["system"]["lever_arm_correction_m"]
    assert lever["value"] == [None, 0.01, None] and lever["sigma"] == [None, None, None]
    assert lever["determinable"] == [False, True, False]   # no value: not determinable
    assert back["system"]["sigma0"] is None
    # diagnostics after warnings, as plain objects
    keys = list(back)
    assert keys.index("diagnostics") == keys.index("warnings") + 1
    assert back["diagnostics"] == [{"code": "strip-gross", "message": "strip 2 is 180 deg off",
                                    "check": "its yaw", "severity": "warning"}]
    # the column-wise writer and the list of dicts give the same bytes
    as_list = dict(content, images=content["images"].to_list())
    assert isinstance(content["images"], ImageRecords)
    write_calibration(tmp_path / "list.json", as_list)
    assert (tmp_path / "list.json").read_bytes() == data
    # and the file is accepted as an input
    assert read_calibration(path)["images"][2]["pc_residual_m"] == [None] * 3


def test_no_diagnostics_attribute_gives_an_empty_list(block):
    _, obs, settings = block
    res = calibrate(obs, settings)
    if hasattr(res, "diagnostics"):
        object.__setattr__(res, "diagnostics", [])
    content = calibration_to_dict(res, settings, "sim")
    assert content["diagnostics"] == []


def test_a_nan_that_slips_into_any_section_is_written_as_null(block, tmp_path):
    _, obs, settings = block
    content = calibration_to_dict(calibrate(obs, settings), settings, "sim",
                                  extra={"x_extra": {"a": [1.0, math.nan], "b": math.inf}})
    path = tmp_path / "c.json"
    write_calibration(path, content)
    assert strict(path.read_text())["x_extra"] == {"a": [1.0, None], "b": None}


def test_eo_exports_leave_unknown_images_out_with_a_note(block):
    sim, _, settings = block
    calib = calibration_to_dict(calibrate(block[1], settings), settings, "sim")
    llh = ecef_to_geodetic(sim.nav_ecef_m)
    llh[2, 2] = np.nan                       # one image's navigation is unknown
    rph = sim.rph_imu_rad.copy()
    rph[7, 0] = np.inf
    nav = NavigationInput(sim.image_id, llh, rph, sim.time_s)
    with np.errstate(invalid="ignore"):
        eo = georef(nav, calib, crs=CFG.crs)
    note = ("2 of 18 image(s) have no finite exterior orientation or accuracy (e.g. "
            f"{sim.image_id[2]}, {sim.image_id[7]}): left out of the exported files; check "
            "their navigation")
    assert note in eo.notes
    assert eo.finite.sum() == 16
    for fmt in EO_FORMATS:
        text = eo_text(eo, fmt)
        assert not NONFINITE.search(text.encode()), fmt
        rows = [re.split("[ ,]", line)[0] for line in text.splitlines()
                if not line.startswith("#")][1 if fmt in ("pix4d", "csv") else 0:]
        assert rows == [i for k, i in enumerate(sim.image_id.tolist()) if k not in (2, 7)]
        if fmt != "pix4d":   # the formats with comments say so in the file
            assert note in text
    # the check compares the finite ones only
    check = georef_check(eo, sim.image_id, sim.pc_at_m, sim.opk_at_rad)
    assert check.n == 16 and np.isfinite(check.rms_xyz_m).all()
    assert not any("nan" in line for line in check.lines())
    # nothing finite: nothing written, and the check says why
    llh[:, 0] = np.nan
    with np.errstate(invalid="ignore"):
        none = georef(NavigationInput(sim.image_id, llh, rph, sim.time_s), calib, crs=CFG.crs)
    for fmt in EO_FORMATS:
        with pytest.raises(ValueError, match="no image has a finite exterior orientation"):
            eo_text(none, fmt)
    empty = georef_check(none, sim.image_id, sim.pc_at_m, sim.opk_at_rad)
    assert empty.n == 0 and empty.lines() == [
        "georef check: no image with a finite exterior orientation in both the navigation "
        "and the AT (frame grid)"]


@pytest.fixture(scope="module")
def degenerate(tmp_path_factory):
    """A project of two strips of one image each: no sigma, no outlier scale, no shift."""
    folder = tmp_path_factory.mktemp("degenerate")
    cfg = SimConfig(n_strips=2, images_per_strip=1, n_cross_strips=0, n_gross=0, seed=2)
    sim = simulate(cfg)
    write_at_file(sim, folder / "at.txt")
    write_nav_file(sim, folder / "nav.txt")
    (folder / "p.dgcal").write_text(json.dumps({
        "dgcalib_project": 1, "crs": cfg.crs, "at": {"path": "at.txt"},
        "navigation": {"path": "nav.txt"},
        "lever_arm": {"camera_m": list(cfg.lever_cam_m),
                      "gnss_antenna_m": list(cfg.lever_gnss_m)}}))
    return folder


def test_every_output_of_a_degenerate_calibration(degenerate, tmp_path, capsys):
    project = str(degenerate / "p.dgcal")
    calib = tmp_path / "c.json"
    assert main(["calibrate", project, "-o", str(calib)]) == 0
    content = strict(calib.read_text())
    assert content["strips"][0]["sigma_deg"] == [None] * 3   # unknown: null, not NaN
    assert content["strips"][0]["pc_std_m"] == [None] * 3
    assert content["outliers"]["scale_deg"] == [None] * 3
    outputs = [calib]
    for fmt in EO_FORMATS:
        out = tmp_path / f"eo.{fmt}"
        assert main(["georef", project, "--calibration", str(calib), "-o", str(out),
                     "--format", fmt, "--apply-shifts"]) == 0
        outputs.append(out)
    report = tmp_path / "r.html"
    assert main(["report", project, "--calibration", str(calib), "-o", str(report)]) == 0
    outputs.append(report)
    capsys.readouterr()
    for path in outputs:
        found = NONFINITE.search(path.read_bytes())
        assert found is None, (path.name, found)
    rows = [s for s in (tmp_path / "eo.opk").read_text().splitlines() if not s.startswith("#")]
    assert len(rows) == 2
    assert main(["compare", str(calib), str(calib)]) == 0
    out = capsys.readouterr().out
    assert not NONFINITE.search(out.encode()), out


def test_calibrate_summary_prints_no_nan(degenerate, tmp_path, capsys):
    assert main(["calibrate", str(degenerate / "p.dgcal"), "-o", str(tmp_path / "c.json")]) == 0
    out = capsys.readouterr().out
    assert not NONFINITE.search(out.encode()), out
