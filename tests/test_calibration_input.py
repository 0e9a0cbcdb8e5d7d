"""Calibration files given as inputs are checked like project files (issue 12).

Every key of a complete calibration file (the two-heights sample with system
calibration, plus diagnostics) is walked with a wrong type and a typo: the one-line
message names the file and the key path. Versions, numbers beyond float range,
NaN literals, duplicate keys, ranges and the minimal certificate file; the CLI
commands that read calibration files (compare, report, georef) exit 2 with that line.
"""

import copy
import json
import re

import pytest
from conftest import sample_project

from dgcalib_gui.cli import main
from dgcalib_gui.core.calibration import calibrate
from dgcalib_gui.core.diagnostics import Diagnostic
from dgcalib_gui.errors import InputError
from dgcalib_gui.io.calibration_file import (
    FORMAT_VERSION,
    calibration_to_dict,
    read_calibration,
    write_calibration,
)
from dgcalib_gui.io.calibration_schema import validate_calibration
from dgcalib_gui.io.compare import compare
from dgcalib_gui.io.loader import load_project_data
from dgcalib_gui.io.project import Project

CERTIFICATE = {"dgcalib_calibration": 1,
               "boresight": {"ex_deg": 0.0927, "ey_deg": -0.0087, "ez_deg": 0.0597}}


@pytest.fixture(scope="module")
def full(tmp_path_factory) -> dict:
    """A calibration file with every section (system calibration, blocks, drift,
    diagnostics), as read back from disk."""
    project = Project.load(sample_project("oeepe_c1_two_heights"))
    data = load_project_data(project)
    result = calibrate(data.obs, project.settings())
    result.diagnostics = [Diagnostic("strip-gross", "strip 3 is 180 deg off", "its heading")]
    path = tmp_path_factory.mktemp("full") / "c.json"
    write_calibration(path, calibration_to_dict(result, project.settings(), project.name,
                                                (["x1"], ["y1"])))
    return json.loads(path.read_text())


def error_of(tmp_path, content, name="c.json", raw: str | None = None) -> str:
    path = tmp_path / name
    path.write_text(raw if raw is not None else json.dumps(content))
    with pytest.raises(InputError) as exc:
        read_calibration(path)
    text = str(exc.value)
    assert "\n" not in text and text.startswith(f"{path}: ")
    return text[len(f"{path}: "):]


def walk(value, path=""):
    """(key path, parent, key) of every object key; the first element of lists of objects."""
    if isinstance(value, dict):
        for key in list(value):
            p = f"{path}.{key}" if path else key
            yield p, value, key
            yield from walk(value[key], p)
    elif isinstance(value, list) and value and isinstance(value[0], dict):
        yield from walk(value[0], f"{path}[0]")


def wrong_type(value):
    if isinstance(value, str):
        return 7
    if value is None:
        return [[]]
    return "text"


def test_everything_the_writer_writes_is_read_back(full, tmp_path):
    path = tmp_path / "c.json"
    path.write_text(json.dumps(full))
    assert read_calibration(path) == full
    keys = {p for p, _, _ in walk(full)}
    # the walk below covers every section
    for k in ("system.lever_arm_correction_m.determinable", "system.dc_mm.value",
              "system.shifts[0].drift_m_per_h", "system.boresight_drift[0].significant",
              "system.strip_consistency.p_value", "blocks[0].mean_height_above_ground_m",
              "images[0].pc_residual_m", "diagnostics[0].severity", "camera.focal_length_mm",
              "unmatched.at_only", "outliers.scale_m", "strips[0].heading_deg",
              "strips[0].gross", "strips[0].forced", "strips[0].off_deg"):
        assert k in keys, k


def test_every_key_with_a_wrong_type_or_a_typo_is_named(full, tmp_path):
    full = dict(full, images=full["images"][:4])   # a short file: 200 copies of it
    paths = [p for p, _, _ in walk(full)]
    assert len(paths) > 90
    text = json.dumps(full)
    for i, path in enumerate(paths):
        bad = json.loads(text)   # a deep copy, fast
        parent, key = next((par, k) for p, par, k in walk(bad) if p == path)
        parent[key] = wrong_type(parent[key])
        msg = error_of(tmp_path, bad, f"t{i}.json")
        assert msg.startswith(path) and ("expected" in msg or "is not" in msg), (path, msg)
        typo = json.loads(text)
        parent, key = next((par, k) for p, par, k in walk(typo) if p == path)
        parent[key + "x"] = parent.pop(key)
        msg = error_of(tmp_path, typo, f"u{i}.json")
        if path == "dgcalib_calibration":
            assert "did you mean dgcalib_calibration?" in msg
        else:
            assert msg == f"{path}x: unknown key; did you mean {key}?", msg


@pytest.mark.parametrize("version, expected", [
    ("1", "dgcalib_calibration: expected the format version, an integer >= 1, got text '1'"),
    (0, "dgcalib_calibration: expected the format version, an integer >= 1, got a number 0"),
    (-3, "an integer >= 1, got a number -3"),
    (True, "dgcalib_calibration: expected the format version, an integer >= 1, got true or "
           "false true"),
    (1.0, "got a number 1.0"),
    (None, "dgcalib_calibration: expected the format version, an integer >= 1, got null"),
    (FORMAT_VERSION + 1, f"calibration format version {FORMAT_VERSION + 1} is newer than "
                         f"this software reads (up to {FORMAT_VERSION}); update dgcalib"),
])
def test_versions(tmp_path, version, expected):
    content = dict(CERTIFICATE, dgcalib_calibration=version)
    assert expected in error_of(tmp_path, content)
    assert "newer" not in error_of(tmp_path, content) or version == FORMAT_VERSION + 1


def test_not_a_calibration_file(tmp_path):
    assert error_of(tmp_path, {"boresight": {}}).startswith(
        "not a dgcalib calibration file: key 'dgcalib_calibration' is missing")
    assert error_of(tmp_path, {"dgcalib_project": 1, "crs": "EPSG:32632"}) == \
        "this is a project file, not a calibration file"
    assert error_of(tmp_path, [1, 2]) == \
        "not a dgcalib calibration file (expected a JSON object, got a list)"
    assert "did you mean dgcalib_calibration?" in error_of(
        tmp_path, {"dgcalib_calibraton": 1, "boresight": CERTIFICATE["boresight"]})


def test_the_minimal_certificate_and_its_required_keys(tmp_path):
    path = tmp_path / "cert.json"
    path.write_text(json.dumps(CERTIFICATE))
    assert read_calibration(path) == CERTIFICATE
    no_ez = {"dgcalib_calibration": 1, "boresight": {"ex_deg": 0.1, "ey_deg": 0.2}}
    assert error_of(tmp_path, no_ez) == \
        "boresight.ez_deg: missing (boresight needs ex_deg, ey_deg, ez_deg)"
    assert error_of(tmp_path, {"dgcalib_calibration": 1}) == \
        "boresight: missing (a calibration file needs dgcalib_calibration, boresight)"
    full_cert = dict(CERTIFICATE, project="DMC II 230 s/n 42", crs="EPSG:25832",
                     notes=["certificate 2024-117", "Leica"],
                     mounting=[[1, 0, 0], [0, -1, 0], [0, 0, -1]],
                     lever_arm={"camera_m": [0.1, 0, 0.2]},
                     camera={"focal_length_mm": 92.0},
                     boresight=dict(CERTIFICATE["boresight"], sigma_deg=[0.001, 0.001, None]))
    path.write_text(json.dumps(full_cert))
    assert read_calibration(path) == full_cert


@pytest.mark.parametrize("edit, expected", [
    (lambda c: c["boresight"].update(sigma_deg=[0.1]),
     "boresight.sigma_deg: expected a list of 3 numbers >= 0 (deg) or nulls, got 1 value(s) "
     "[0.1]"),
    (lambda c: c["boresight"].update(sigma_deg=[0.1, -0.1, 0.1]),
     "boresight.sigma_deg[1]: expected a number >= 0 (deg), got -0.1"),
    (lambda c: c["boresight"].update(ex_deg="0.1"),
     "boresight.ex_deg: expected a number >= -360 <= 360 (deg), got text '0.1'"),
    (lambda c: c["boresight"].update(ey_deg=400),
     "boresight.ey_deg: expected a number >= -360 <= 360 (deg), got 400"),
    (lambda c: c["boresight"].update(ez_deg=None), "boresight.ez_deg: expected a number"),
    (lambda c: c.update(lever_arm=[0, 0, 0]),
     "lever_arm: expected an object {gnss_antenna_m, camera_m}, got a list [0, 0, 0]"),
    (lambda c: c.update(lever_arm={"camera": [0, 0, 1]}),
     "lever_arm.camera: unknown key; did you mean camera_m?"),
    (lambda c: c.update(lever_arm={"camera_m": [0, None, 1]}),
     "lever_arm.camera_m[1]: expected a number (m), got null"),
    (lambda c: c.update(boresigth={}), "boresigth: unknown key; did you mean boresight?"),
    (lambda c: c.update(mounting=[[1, 0, 0], [0, 1, 0], [0, 0, 1.5]]),
     "mounting: not a rotation (rows must be orthonormal with determinant +1)"),
    (lambda c: c.update(mounting=[[1, 0, 0], [0, 1, 0]]),
     "mounting: expected a 3x3 rotation matrix"),
    (lambda c: c.update(ltp_origin=[91, 10, 0]),
     "ltp_origin[0]: latitude_deg 91 is not on the ellipsoid (expected -90 .. 90)"),
    (lambda c: c.update(ltp_origin=[59, 10, 1e6]),
     "ltp_origin[2]: height_m 1000000.0 is not on the ellipsoid (expected -11000 .. 100000)"),
    (lambda c: c.update(ltp_origin=[59, -200]),
     "ltp_origin[1]: longitude_deg -200 is not on the ellipsoid (expected -180 .. 360)"),
    (lambda c: c.update(crs="EPSG:99999999"), "crs: unknown CRS 'EPSG:99999999'"),
    (lambda c: c.update(frame="utm"), "frame: 'utm' is not one of grid, ltp"),
    (lambda c: c.update(frame="Grid"), "frame: 'Grid' is not one of grid, ltp; did you mean "
                                       "grid?"),
    (lambda c: c.update(definition="R_c^b = Rz(ez) Ry(ey) Rx(ex) M"),
     "definition: 'R_c^b = Rz(ez) Ry(ey) Rx(ex) M' is not the convention this software "
     "applies, 'R_c^b = Rx(ex) Ry(ey) Rz(ez) M': convert the angles"),
    (lambda c: c.update(camera={"focal_length_mm": 0}),
     "camera.focal_length_mm: expected a positive number (mm), got 0"),
    (lambda c: c.update(system={"dc_mm": {"value": None, "sigma": None,
                                          "determinable": True}}),
     "system.dc_mm.value: null, but determinable is true"),
    (lambda c: c.update(system={"lever_arm_correction_m": {
        "value": [0.1, None, 0.0], "sigma": [0.01, None, 0.01],
        "determinable": [True, True, False]}}),
     "system.lever_arm_correction_m.value[1]: null, but determinable[1] is true"),
    (lambda c: c.update(system={"shift_model": "strips"}),
     "system.shift_model: 'strips' is not one of none, common, block, strip, strip-drift; "
     "did you mean strip?"),
    (lambda c: c.update(system={"strip_consistency": {"dof": 4, "p_value": None}}),
     "system.strip_consistency.p_value: null, but dof is 4"),
    (lambda c: c.update(strips=[{"id": "1", "n_images": 3}]),
     "strips[0].n_used: missing (strips[0] needs id, n_images, n_used)"),
    (lambda c: c.update(strips=[{"id": "1", "n_images": 3.0, "n_used": 3}]),
     "strips[0].n_images: expected an integer >= 0, got a number 3.0"),
    (lambda c: c.update(notes={"a": 1}), "notes: expected text or a list of texts"),
])
def test_values_are_checked_with_their_key_path(tmp_path, edit, expected):
    content = copy.deepcopy(CERTIFICATE)
    edit(content)
    assert error_of(tmp_path, content).startswith(expected)


@pytest.mark.parametrize("edit, expected", [
    # texts as the project's: not blank, no NUL
    (lambda c: c.update(project=""), "project: expected text, got an empty text"),
    (lambda c: c.update(warnings=["ok", "  "]), "warnings[1]: expected text, got an empty text"),
    (lambda c: c.update(warnings=["a\0b"]), "warnings[0]: contains a NUL character"),
    (lambda c: c.update(notes="a\0b"), "notes: contains a NUL character"),
    (lambda c: c.update(notes=["x", "a\0b"]), "notes[1]: contains a NUL character"),
    (lambda c: c.update(crs=""), "crs: expected a CRS such as \"EPSG:32632\", got an empty text"),
    (lambda c: c.update(strips=[{"id": "", "n_images": 3, "n_used": 3}]),
     "strips[0].id: expected text, got an empty text"),
    (lambda c: c.update(diagnostics=[{"code": "x", "message": ""}]),
     "diagnostics[0].message: expected text, got an empty text"),
    # JSON has no tuples (a content built in memory)
    (lambda c: c.update(ltp_origin=(59.0, 10.0, 0.0)),
     "ltp_origin: expected [latitude_deg, longitude_deg, height_m], got tuple [59.0, 10.0, 0.0]"),
    (lambda c: c["boresight"].update(sigma_deg=(0.1, 0.1, 0.1)),
     "boresight.sigma_deg: expected a list of 3 numbers >= 0 (deg) or nulls, got tuple "
     "[0.1, 0.1, 0.1]"),
    # a key of another section is named there, as in the project file
    (lambda c: c.update(sigma0=1.0), "sigma0: unknown key here; did you mean system.sigma0?"),
    (lambda c: c.update(rule="x"), "rule: unknown key here; did you mean outliers.rule?"),
])
def test_texts_lists_and_keys_elsewhere_as_in_the_project(tmp_path, edit, expected):
    content = copy.deepcopy(CERTIFICATE)
    edit(content)
    with pytest.raises(InputError) as exc:
        validate_calibration(content, "c.json")
    assert str(exc.value) == f"c.json: {expected}"


def test_empty_texts_this_software_writes_for_none_are_read(full, tmp_path):
    """Files of format version 1 hold "" for none in these keys (a strip without images
    has no block, an image in no strip, a determinable quantity's reason)."""
    content = copy.deepcopy(full)
    content["strips"][0]["block"] = ""
    content["images"][2]["strip"] = ""
    content["diagnostics"] = [{"code": "c", "message": "m", "check": "", "severity": "warning"}]
    assert content["system"]["dc_mm"]["reason"] == ""  # as the writer writes it
    path = tmp_path / "c.json"
    path.write_text(json.dumps(content))
    assert read_calibration(path) == content
    for key, value, expected in (("id", "", "images[2].id: expected text, got an empty text"),
                                 ("id", "a\0", "images[2].id: contains a NUL character"),
                                 ("strip", "s\0", "images[2].strip: contains a NUL character")):
        bad = copy.deepcopy(content)
        bad["images"][2][key] = value   # the whole-column check lets none of them through
        assert error_of(tmp_path, bad) == expected


def test_images_are_checked_column_wise_and_named_per_record(full, tmp_path):
    for i, (key, value, expected) in enumerate([
            ("angles_deg", [0.1, 0.2], "images[3].angles_deg: expected a list of 3 numbers "
                                       "(deg) or nulls, got 2 value(s) [0.1, 0.2]"),
            ("id", 5, "images[3].id: expected text, got a number 5"),
            ("used", 1, "images[3].used: expected true or false, got a number 1"),
            ("time", "12:00", "images[3].time: expected a number (s), got text '12:00'"),
            ("strip", None, None), ("time", None, None), ("pc_residual_m", [None] * 3, None),
            ("pc_residual_m", ["BIG", 0, 0], "images[3].pc_residual_m[0]: Infinity is "
                                             "beyond the range of a number")]):
        content = copy.deepcopy(full)
        content["images"][3][key] = value
        text = json.dumps(content).replace('"BIG"', "1e400")
        if expected is None:  # unknown values are allowed
            path = tmp_path / f"ok{i}.json"
            path.write_text(text)
            assert read_calibration(path)["images"][3][key] == value
        else:
            assert error_of(tmp_path, None, f"i{i}.json", raw=text) == expected


def test_numbers_beyond_float_range_and_nan_literals(tmp_path):
    text = json.dumps(CERTIFICATE, indent=1)
    huge = text.replace("0.0927", "1" + "0" * 400)
    assert error_of(tmp_path, None, raw=huge) == \
        "boresight.ex_deg: an integer of 401 digits is beyond the range of a number"
    assert error_of(tmp_path, None, raw=text.replace("0.0927", "1e400")) == \
        "boresight.ex_deg: Infinity is beyond the range of a number"
    mount = json.dumps(dict(CERTIFICATE, mounting=[[1, 0, 0], [0, -1, 0], [0, 0, -10**400]]))
    assert error_of(tmp_path, None, raw=mount) == \
        "mounting[2][2]: an integer of 401 digits is beyond the range of a number"
    n = json.dumps(dict(CERTIFICATE, boresight=dict(CERTIFICATE["boresight"],
                                                    n_images=10**400)))
    assert error_of(tmp_path, None, raw=n) == \
        "boresight.n_images: an integer of 401 digits is beyond the range of a number"
    nines = text.replace("0.0927", "9" * 400)  # just below a power of ten: 400 digits, not 401
    assert error_of(tmp_path, None, raw=nines) == \
        "boresight.ex_deg: an integer of 400 digits is beyond the range of a number"
    path = tmp_path / "long.json"
    path.write_text(text.replace("0.0927", "1" + "0" * 5000))
    line = 1 + text[:text.index("0.0927")].count("\n")
    with pytest.raises(InputError) as exc:
        read_calibration(path)
    assert str(exc.value) == f"{path}:{line}: not valid JSON: an integer literal of 5001 " \
                             "digits is beyond the range of a number"
    path = tmp_path / "nan.json"
    path.write_text(text.replace("-0.0087", "NaN"))
    with pytest.raises(InputError) as exc:
        read_calibration(path)
    line = 1 + text[:text.index("-0.0087")].count("\n")
    assert str(exc.value) == f"{path}:{line}: not valid JSON: NaN is not a JSON number " \
                             "(write null for an unknown value)"
    path.write_text(text.replace("0.0597", "-Infinity"))
    with pytest.raises(InputError, match=r":6: not valid JSON: -Infinity is not a JSON number"):
        read_calibration(path)
    dup = text.replace('"ey_deg"', '"ex_deg"')
    assert error_of(tmp_path, None, raw=dup) == \
        "not valid JSON: key 'ex_deg' is given twice in one object (JSON would keep only the " \
        "last)"
    path.write_text("{\n 1: 2}")
    with pytest.raises(InputError, match=r"nan.json:2:2: not valid JSON: Expecting property"):
        read_calibration(path)


def test_in_memory_contents_are_checked_too(full):
    bad = copy.deepcopy(full)
    bad["boresight"]["sigma_deg"] = [0.1]
    with pytest.raises(InputError, match=r"^A: boresight.sigma_deg: expected a list of 3 "
                                         r"numbers >= 0 \(deg\) or nulls, got 1 value"):
        compare(bad, full)
    nan = copy.deepcopy(full)
    nan["boresight"]["ex_deg"] = float("nan")
    with pytest.raises(InputError, match="boresight.ex_deg: NaN is not a number"):
        validate_calibration(nan)
    with pytest.raises(ValueError, match="--k: expected a positive finite number"):
        compare(full, full, k=0)
    with pytest.raises(ValueError, match="--alpha: expected a level between 0 and 1"):
        compare(full, full, alpha=1.5)


def test_cli_commands_that_read_calibration_files_exit_2(full, tmp_path, capsys):
    bad = copy.deepcopy(full)
    bad["boresight"]["sigma_deg"] = [0.1]
    bad_path, good_path = tmp_path / "bad.json", tmp_path / "good.json"
    bad_path.write_text(json.dumps(bad))
    good_path.write_text(json.dumps(full))
    line = f"error: {bad_path}: boresight.sigma_deg: expected a list of 3 numbers >= 0 (deg) " \
           "or nulls, got 1 value(s) [0.1]"
    project = str(sample_project("oeepe_c1_two_heights"))
    for argv in (["compare", str(good_path), str(bad_path)],
                 ["compare", str(bad_path), str(good_path), "--k", "3"],
                 ["report", project, "--calibration", str(bad_path), "-o",
                  str(tmp_path / "r.html")],
                 ["georef", project, "--calibration", str(bad_path), "-o",
                  str(tmp_path / "eo.txt")]):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert err == [line], argv
    assert not (tmp_path / "r.html").exists() and not (tmp_path / "eo.txt").exists()
    version = dict(CERTIFICATE, dgcalib_calibration="1")
    bad_path.write_text(json.dumps(version))
    assert main(["compare", str(good_path), str(bad_path)]) == 2
    err = capsys.readouterr().err
    assert "dgcalib_calibration: expected the format version" in err and "newer" not in err


def test_compare_with_a_certificate_lists_missing_lever_arms(full, tmp_path, capsys):
    cert = tmp_path / "cert.json"
    cert.write_text(json.dumps(dict(CERTIFICATE, boresight=dict(
        CERTIFICATE["boresight"], sigma_deg=[0.001, 0.001, 0.001]))))
    good = tmp_path / "good.json"
    good.write_text(json.dumps(full))
    assert main(["compare", str(good), str(cert)]) == 0
    out = capsys.readouterr().out
    ex = next(s for s in out.splitlines() if "boresight ex" in s)
    d = 0.0927 - full["boresight"]["ex_deg"]
    assert f"{d:+.6f}" in ex
    lever = [s for s in out.splitlines() if s.strip().startswith("lever arm")]
    assert len(lever) == 3 and all("no lever arms in B" in s for s in lever)
    assert re.search(r"lever arm x \[m\]\s+[-+]\d", lever[0])   # A's value is shown
