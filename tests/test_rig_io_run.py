"""A rig through the command line (issue 19, io): calibrate, info, compare, georef, report;
and one-camera calibration files byte for byte as before.

The rig is tests/rig_io_data.py's (heads 1 nadir, 2 forward, 3 backward oblique, listed
1, 3, 2). The second flight B is the same rig with head 3's ez 0.05 deg larger.
"""

from __future__ import annotations

import hashlib
import json
import re
from dataclasses import replace

import numpy as np
import pytest
from pyproj import CRS, Proj, Transformer

from dgcalib_gui.cli import main
from dgcalib_gui.core.calibration import calibrate
from dgcalib_gui.core.frames import NED_TO_ENU
from dgcalib_gui.core.rotations import matrix_to_xyz, xyz_to_matrix
from dgcalib_gui.io.calibration_file import read_calibration
from dgcalib_gui.io.loader import load_project_data
from dgcalib_gui.io.project import Project
from tests.conftest import sample_project
from tests.rig_io_data import HEADS, PROJECT_ORDER, simulate, write_rig

EZ_CHANGE_DEG = 0.05


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """Both flights calibrated through the CLI; A's engine result in memory."""
    root = tmp_path_factory.mktemp("rigrun")
    a = write_rig(root / "a", "files", system={"lever_arm": True})
    changed = replace(HEADS[2], boresight_deg=(HEADS[2].boresight_deg[0],
                                               HEADS[2].boresight_deg[1],
                                               HEADS[2].boresight_deg[2] + EZ_CHANGE_DEG))
    b = write_rig(root / "b", "column", sim=simulate(heads=(HEADS[0], HEADS[1], changed),
                                                      seed=8), system={"lever_arm": True},
                  reference_camera="1")
    data = json.loads(b.read_text())  # B lists its heads in another order: 2, 3, 1
    data["cameras"] = data["cameras"][::-1]
    b.write_text(json.dumps(data))
    out = {}
    for name, project in (("a", a), ("b", b)):
        path = project.parent / "cal.json"
        assert main(["calibrate", str(project), "-o", str(path)]) == 0
        out[name] = (project, path)
    project = Project.load(a)
    data = load_project_data(project)
    out["engine"] = calibrate(data.obs, project.settings())
    out["obs"] = data.obs
    return out


def test_calibrate_writes_each_head_as_the_engine_found_it(run, capsys):
    calib = read_calibration(run["a"][1])  # read back: every key checked
    result = run["engine"]
    cams = calib["cameras"]
    assert [c["id"] for c in cams] == list(PROJECT_ORDER)
    by_id = {c.id: c for c in result.cameras}
    truth = {h.id: h for h in HEADS}
    for c in cams:
        engine = by_id[c["id"]]
        b = c["boresight"]
        got = [b["ex_deg"], b["ey_deg"], b["ez_deg"]]
        assert got == [round(float(v), 9) for v in np.degrees(engine.angles_rad)]
        assert b["sigma_deg"] == [round(float(v), 9) for v in np.degrees(engine.sigma_rad)]
        assert (c["n_images"], c["n_used"], b["n_images"]) == (37, engine.n_used, 37)
        assert np.allclose(c["mounting"], truth[c["id"]].mounting, atol=1e-15)
        assert c["lever_arm"]["camera_m"] == list(truth[c["id"]].lever_cam_m)
        # each head's own boresight, near its simulated truth (so heads are not swapped)
        assert np.allclose(got, truth[c["id"]].boresight_deg, atol=0.005), c["id"]
        assert [s["id"] for s in c["strips"]] == [s.id for s in engine.strips]
        corr = c["lever_arm_correction_m"]
        assert corr["value"] == [None if p.value is None else round(p.value, 6)
                                 for p in engine.lever_arm]
    rig = calib["rig"]
    assert rig["reference"] == "1"
    for h, e in zip(rig["relative"], result.rig.heads):
        assert h["camera"] == e.camera
        assert h["angles_deg"] == [round(float(v), 9) for v in np.degrees(e.angles_rad)]
    # the top level is the reference head's, and every image names its head
    assert calib["boresight"]["ex_deg"] == cams[0]["boresight"]["ex_deg"]
    assert calib["mounting"] == cams[0]["mounting"]
    images = {im["id"]: im["camera"] for im in calib["images"]}
    assert images == dict(zip(run["obs"].image_id.tolist(), run["obs"].camera.tolist()))
    assert all(im.startswith(f"{cam}_") for im, cam in images.items())


def test_info_and_summary_name_the_heads(run, capsys):
    assert main(["info", str(run["a"][0])]) == 0
    out = capsys.readouterr().out
    assert "cameras: 3 (1 37 images, 3 37 images, 2 37 images)" in out
    assert "AT: 3 files (111 images): camera 1 " in out
    assert main(["calibrate", str(run["a"][0]), "-o", str(run["a"][1].with_name("c2.json"))]) \
        == 0
    out = capsys.readouterr().out
    assert ("cameras (3; the boresight and strip angles above are camera 1's, the reference; "
            "their image counts and the shifts are of all heads), degrees:") in out
    rows = [line.split()[0] for line in out.splitlines()
            if re.match(r"  [123] +y +37 ", line)]
    assert rows == list(PROJECT_ORDER)
    assert "rig check: each head relative to camera 1" in out


def test_compare_names_the_changed_head(run, capsys):
    a, b = run["a"][1], run["b"][1]
    assert main(["compare", str(a), str(b), "--k", "5"]) == 0
    out = capsys.readouterr().out
    assert out.strip().splitlines()[-1] == ("2 significant difference(s): camera 3 ez, "
                                            "camera 3 rig c")
    ca, cb = read_calibration(a), read_calibration(b)
    assert [c["id"] for c in cb["cameras"]] == ["2", "3", "1"]
    # the relative rotation's change composed by hand: D_A^T D_B
    da = {h["camera"]: h["angles_deg"] for h in ca["rig"]["relative"]}
    db = {h["camera"]: h["angles_deg"] for h in cb["rig"]["relative"]}
    change = np.degrees(matrix_to_xyz(xyz_to_matrix(*np.radians(da["3"])).T
                                      @ xyz_to_matrix(*np.radians(db["3"]))))
    row = next(line for line in out.splitlines() if line.startswith("  camera 3 rig c "))
    assert float(row.split()[9]) == pytest.approx(change[2], abs=1.5e-6)
    sigma = float(row.split()[10])
    assert abs(change[2] - EZ_CHANGE_DEG) < 3 * sigma + 1e-4
    # the boresight row of head 3: B - A of the files' values
    row = next(line for line in out.splitlines() if line.startswith("  camera 3 ez "))
    ez = {n: next(c for c in f["cameras"] if c["id"] == "3")["boresight"]["ez_deg"]
          for n, f in (("a", ca), ("b", cb))}
    assert float(row.split()[8]) == pytest.approx(ez["b"] - ez["a"], abs=1.5e-6)


def test_georef_uses_each_image_s_head(run, tmp_path, capsys):
    project, cal = run["a"]
    out = tmp_path / "eo.txt"
    assert main(["georef", str(project), "--calibration", str(cal), "-o", str(out)]) == 0
    text = capsys.readouterr().out
    rms = float(re.search(r"rotation angle of R_AT\^T R_georef: RMS ([0-9.]+)", text).group(1))
    assert rms < 0.02  # a head swapped or one boresight for all: tenths of a degree
    rows = {line.split()[0]: line.split() for line in out.read_text().splitlines()
            if line and not line.startswith("#")}
    calib = read_calibration(cal)
    nav = {line.split()[0]: [float(v) for v in line.split()[1:]]
           for line in (project.parent / "nav.txt").read_text().splitlines()[1:]}
    # image 2_01005 of the forward oblique, by hand: R_c^grid = Rz(gamma) R_NED->ENU
    # R_b^n(roll, pitch, heading) Rx(ex) Ry(ey) Rz(ez) M, gamma from pyproj
    image = "2_01005"
    _, e, n, _, roll, pitch, heading = nav[image]
    lon, lat = Transformer.from_crs(CRS("EPSG:32632"), CRS("EPSG:4326"),
                                    always_xy=True).transform(e, n)
    gamma = np.radians(Proj("EPSG:32632").get_factors(lon, lat).meridian_convergence)

    def rz(a):
        return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])

    def ry(a):
        return np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])

    def rx(a):
        return np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])

    r, p, h = np.radians([roll, pitch, heading])
    R_b_n = rz(h) @ ry(p) @ rx(r)

    def opk_of(cam_id):
        cam = next(c for c in calib["cameras"] if c["id"] == cam_id)
        b = np.radians([cam["boresight"][k] for k in ("ex_deg", "ey_deg", "ez_deg")])
        R = rz(gamma) @ NED_TO_ENU @ R_b_n @ rx(b[0]) @ ry(b[1]) @ rz(b[2]) @ \
            np.array(cam["mounting"])
        return np.degrees([np.arctan2(-R[1, 2], R[2, 2]), np.arcsin(R[0, 2]),
                           np.arctan2(-R[0, 1], R[0, 0])])

    got = np.array([float(v) for v in rows[image][4:7]])
    assert np.allclose(got, opk_of("2"), atol=2e-6)
    # the other heads' calibrations give other angles: the test tells heads apart
    for other in ("1", "3"):
        assert np.abs(got - opk_of(other)).max() > 10.0
    assert len(rows) == 111

    # its projection centre: PC = P_nav + R_b^e (l_cam - l_gnss - dl) with head 2's lever
    # arm and correction (the heads' lever arms differ by decimetres)
    B, L = np.radians(lat), np.radians(lon)
    R_enu_e = np.array([[-np.sin(L), -np.sin(B) * np.cos(L), np.cos(B) * np.cos(L)],
                        [np.cos(L), -np.sin(B) * np.sin(L), np.cos(B) * np.sin(L)],
                        [0.0, np.cos(B), np.sin(B)]])
    to_ecef = Transformer.from_crs(CRS("EPSG:4979"), CRS("EPSG:4978"), always_xy=True)
    to_grid = Transformer.from_crs(CRS("EPSG:4979"), CRS("EPSG:32632"), always_xy=True)
    p_nav = np.array(to_ecef.transform(lon, lat, nav[image][3]))

    def centre_of(cam_id):
        cam = next(c for c in calib["cameras"] if c["id"] == cam_id)
        corr = cam["lever_arm_correction_m"]
        dl = np.array([v if d else 0.0 for v, d in zip(corr["value"], corr["determinable"])])
        lever = np.array(cam["lever_arm"]["camera_m"]) - np.array(
            calib["lever_arm"]["gnss_antenna_m"]) - dl
        x, y, z = p_nav + R_enu_e @ NED_TO_ENU @ R_b_n @ lever
        lo, la, h_ = Transformer.from_crs(CRS("EPSG:4978"), CRS("EPSG:4979"),
                                          always_xy=True).transform(x, y, z)
        return np.array([*to_grid.transform(lo, la), h_])

    xyz = np.array([float(v) for v in rows[image][1:4]])
    assert np.allclose(xyz, centre_of("2"), atol=2e-3)
    for other in ("1", "3"):
        assert np.abs(xyz - centre_of(other)).max() > 0.05


def test_report_has_a_section_per_head_and_the_rig_table(run, tmp_path):
    project, cal = run["a"]
    out = tmp_path / "r.html"
    assert main(["report", str(project), "--calibration", str(cal), "-o", str(out)]) == 0
    html = out.read_text(encoding="utf-8")
    sections = re.findall(r'<section id="([^"]+)"', html)
    assert sections[sections.index("boresight") + 1:][:2] == ["cameras", "rig"]
    heads = re.findall(r'<div class="camera keep" id="camera-([^"]+)">', html)
    assert heads == list(PROJECT_ORDER)
    calib = read_calibration(cal)
    ez3 = next(c for c in calib["cameras"] if c["id"] == "3")["boresight"]["ez_deg"]
    block = html[html.index('id="camera-3"'):html.index('id="camera-2"')]
    assert f"{ez3:.6f}" in block
    table = html[html.index('id="rig-table"'):]
    rel3 = next(h for h in calib["rig"]["relative"] if h["camera"] == "3")
    assert f"{rel3['angles_deg'][2]:.6f}" in table.split("</table>")[0]


def test_a_rig_project_refuses_a_one_camera_calibration(run, tmp_path, capsys):
    project, cal = run["a"]
    one = json.loads(cal.read_text())
    for key in ("cameras", "rig"):
        one.pop(key)
    for im in one["images"]:
        im.pop("camera")
    path = tmp_path / "one.json"
    path.write_text(json.dumps(one))
    assert main(["georef", str(project), "--calibration", str(path), "-o",
                 str(tmp_path / "eo.txt")]) == 2
    assert capsys.readouterr().err.strip() == (
        f"error: {project}: the project lists cameras (a rig) but the calibration file has "
        "no cameras[]: each head needs its own boresight; calibrate the rig project")


def test_rig_calibration_file_checks(run, tmp_path, capsys):
    calib = json.loads(run["a"][1].read_text())
    cases = [
        (lambda d: d["cameras"][1].update(id="1"),
         "cameras[1].id: camera '1' is listed twice (also cameras[0])"),
        (lambda d: d["rig"].update(reference="7"),
         "rig.reference: '7' is not a camera of cameras (1, 3, 2)"),
        (lambda d: d["images"][4].update(camera="9"),
         "images[4].camera: '9' is not a camera of cameras (1, 3, 2)"),
        (lambda d: d["cameras"][2].update(mounting=[[1, 0, 0], [0, 1, 0], [0, 0, -1]]),
         "cameras[2].mounting: not a rotation (rows must be orthonormal with determinant "
         "+1): [[1, 0, 0], [0, 1, 0], [0, 0, -1]]"),
        (lambda d: d["cameras"][0]["boresight"].update(ex=1.0),
         "cameras[0].boresight.ex: unknown key; did you mean ex_deg?"),
        (lambda d: d["images"][0].update(camera=1),
         "images[0].camera: expected text, got a number 1"),
    ]
    for change, message in cases:
        d = json.loads(json.dumps(calib))
        change(d)
        path = tmp_path / "bad.json"
        path.write_text(json.dumps(d))
        with pytest.raises(Exception) as info:
            read_calibration(path)
        assert str(info.value) == f"{path}: {message}"


# ------------------------------------------------------- one camera, unchanged

#: SHA-256 of sample_projects/oeepe_c2_10000's calibration file without its "created"
#: line, as main wrote it before rigs (commit 52bd9c7: `git -C /work/main archive HEAD`,
#: `dgcalib calibrate sample_projects/oeepe_c2_10000/project.dgcal -o X`,
#: `grep -v '"created"' X | sha256sum`); a change here changes one-camera files.
ONE_CAMERA_SHA256 = "60105991d8d877ccc19e3e1ee89840f70e915501acf34a51a43f6aef709ef75e"
ONE_CAMERA_KEYS = ["dgcalib_calibration", "project", "software", "created", "method", "frame",
                   "crs", "ltp_origin", "definition", "mounting", "lever_arm", "boresight",
                   "outliers", "strips", "blocks", "images", "unmatched", "warnings",
                   "diagnostics", "system"]


def test_one_camera_calibration_file_is_byte_identical(tmp_path):
    out = tmp_path / "c.json"
    assert main(["calibrate", str(sample_project("oeepe_c2_10000")), "-o", str(out)]) == 0
    raw = out.read_bytes()
    kept = b"".join(line for line in raw.splitlines(keepends=True)
                    if b'"created"' not in line)
    assert hashlib.sha256(kept).hexdigest() == ONE_CAMERA_SHA256
    calib = json.loads(raw)
    assert list(calib) == ONE_CAMERA_KEYS
    assert list(calib["images"][0]) == ["id", "strip", "time", "used", "outlier",
                                        "angles_deg", "pc_residual_m"]


def test_a_head_with_too_few_images_is_reported_not_divided_by(tmp_path, capsys):
    """Camera 4 has no image, camera 3 one: no estimate and no sigma, each named (the
    core's notes in the warnings and in cameras[].notes), written as nulls."""
    project = write_rig(tmp_path / "few", "column")
    data = json.loads(project.read_text())
    data["cameras"].append({"id": "4", "mounting": HEADS[0].mounting.tolist()})
    project.write_text(json.dumps(data))
    at = project.parent / "at.txt"
    lines = at.read_text().splitlines(keepends=True)
    at.write_text("".join([t for t in lines if not t.startswith("3_")]
                          + [next(t for t in lines if t.startswith("3_"))]))
    out = tmp_path / "cal.json"
    assert main(["calibrate", str(project), "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "warning: camera 4: no image of this camera in the data: no estimate" in text
    assert "warning: camera 3: only one image is used: its sigma is unknown" in text
    assert "nan" not in text.lower()
    calib = read_calibration(out)
    cams = {c["id"]: c for c in calib["cameras"]}
    assert cams["4"]["boresight"] == {"ex_deg": None, "ey_deg": None, "ez_deg": None,
                                      "sigma_deg": [None, None, None], "n_images": 0}
    assert cams["4"]["notes"] == ["camera 4: no image of this camera in the data: no estimate"]
    assert cams["3"]["n_used"] == 1 and cams["3"]["boresight"]["sigma_deg"] == [None] * 3
    assert None not in [cams["3"]["boresight"][k] for k in ("ex_deg", "ey_deg", "ez_deg")]
    assert b"NaN" not in out.read_bytes()


def test_two_blocks_one_by_pattern_one_by_column(tmp_path, capsys):
    """Each block gives its images' cameras its own way; ids in both blocks are named
    BLOCK/ID by the loader and georef still finds each image's head."""
    a = write_rig(tmp_path / "a", "pattern")
    b = write_rig(tmp_path / "b", "column", sim=simulate(seed=9))
    da, db = json.loads(a.read_text()), json.loads(b.read_text())
    project = {k: v for k, v in da.items() if k not in ("at", "navigation")}
    project["blocks"] = [
        {"id": "A", "at": {**da["at"], "path": "a/at.txt"},
         "navigation": {**da["navigation"], "path": "a/nav.txt"}},
        {"id": "B", "at": {**db["at"], "path": "b/at.txt"},
         "navigation": {**db["navigation"], "path": "b/nav.txt"}}]
    path = tmp_path / "p.dgcal"
    path.write_text(json.dumps(project))
    data = load_project_data(Project.load(path))
    ids = data.obs.image_id.tolist()
    assert data.obs.camera.tolist() == [i.split("/")[-1].split("_")[0] for i in ids]
    assert sum(i.startswith("B/") for i in ids) == 111
    cal = tmp_path / "cal.json"
    assert main(["calibrate", str(path), "-o", str(cal)]) == 0
    assert main(["georef", str(path), "--calibration", str(cal), "-o",
                 str(tmp_path / "eo.txt")]) == 0
    text = capsys.readouterr().out
    rms = float(re.search(r"rotation angle of R_AT\^T R_georef: RMS ([0-9.]+)", text).group(1))
    assert rms < 0.02 and "222 images" in text


def test_georef_of_another_flight_finds_the_heads_by_the_pattern(tmp_path, capsys):
    """--navigation of another flight: no AT lists its images, the pattern gives each
    image's head (as for the project's own, row for row); without a pattern it is
    refused, naming an image."""
    project = write_rig(tmp_path / "p", "pattern")
    cal = tmp_path / "cal.json"
    assert main(["calibrate", str(project), "-o", str(cal)]) == 0
    other = tmp_path / "other_nav.txt"
    other.write_bytes((project.parent / "nav.txt").read_bytes())
    own, new = tmp_path / "own.txt", tmp_path / "new.txt"
    assert main(["georef", str(project), "--calibration", str(cal), "-o", str(own)]) == 0
    assert main(["georef", str(project), "--calibration", str(cal), "--navigation",
                 str(other), "-o", str(new)]) == 0

    def rows(path):
        return [line for line in path.read_text().splitlines() if not line.startswith("#")]
    assert rows(new) == rows(own) and len(rows(new)) == 111
    data = json.loads(project.read_text())  # the same rig by its AT's column: no pattern
    data["at"].pop("camera_pattern")
    data["at"]["columns"] = {"camera": 7}
    project.write_text(json.dumps(data))
    other.write_text(other.read_text().replace("\n1_01001 ", "\n1_09001 "))
    capsys.readouterr()
    assert main(["georef", str(project), "--calibration", str(cal), "--navigation",
                 str(other), "-o", str(new)]) == 2
    assert capsys.readouterr().err.strip() == (
        f"error: {project}: image '1_09001': its camera is not in the project's AT "
        "(at.columns.camera or at.files) (1 of 111 images); give at.camera_pattern to "
        "georeference images the AT does not list")


def test_layers_name_each_image_s_head(run, tmp_path):
    import sqlite3

    project, cal = run["a"]
    out = tmp_path / "rig.gpkg"
    assert main(["layers", str(project), "--calibration", str(cal), "-o", str(out)]) == 0
    with sqlite3.connect(out) as db:
        rows = db.execute("SELECT id, camera FROM images").fetchall()
    assert len(rows) == 111 and all(i.split("_")[0] == c for i, c in rows)
