"""A camera rig's project keys, each image's camera and every bad input (issue 19, io).

The rig is tests/rig_io_data.py's: three heads (nadir, 45 deg forward and backward
obliques) listed in the project as 1, 3, 2; image ids ``HEAD_ID``.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest

from dgcalib_gui.errors import InputError
from dgcalib_gui.io.loader import load_project_data
from dgcalib_gui.io.project import Project
from tests.rig_io_data import FORWARD, NADIR, PROJECT_ORDER, write_rig


@pytest.fixture(scope="module")
def rigs(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("rig")
    return {a: write_rig(root / a, a) for a in ("column", "files", "pattern")}


def _data(path: Path) -> dict:
    return json.loads(path.read_text(encoding="utf-8"))


def _error(data: dict, path: Path, load: bool = False) -> str:
    """The one line a project (validated, or ``load``: also read) is refused with."""
    with pytest.raises(InputError) as info:
        project = Project(copy.deepcopy(data), path)
        project.validate()
        if load:
            load_project_data(project)
    text = str(info.value)
    assert "\n" not in text
    return text


def test_the_three_assignments_give_the_same_cameras(rigs):
    loaded = {a: load_project_data(Project.load(p)) for a, p in rigs.items()}
    ids = loaded["column"].obs.image_id
    # independent: each id starts with its head's id (rig_io_data writes them so)
    expected = np.array([i.split("_")[0] for i in ids.tolist()])
    assert set(expected.tolist()) == {"1", "2", "3"}
    for a, d in loaded.items():
        assert d.obs.camera is not None, a
        assert np.array_equal(d.obs.image_id, ids), a
        assert np.array_equal(d.obs.camera, expected), a
        assert d.obs.camera.dtype.kind == "U", a
        # project order, not the AT's or sorted order
        assert d.report.cameras == [(c, 37) for c in PROJECT_ORDER], a
        assert "cameras: 3 (1 37 images, 3 37 images, 2 37 images)" in d.report.lines(), a
    files = loaded["files"].report
    assert [(c, p.name, n) for c, p, n in files.at_files] == [
        ("1", "at_1.txt", 37), ("2", "at_2.txt", 37), ("3", "at_3.txt", 37)]
    assert files.lines()[0].startswith("AT: 3 files (111 images): camera 1 ")


def test_settings_of_a_rig(rigs):
    pytest.importorskip("dgcalib_gui.core.rig")
    data = _data(rigs["column"])
    data["reference_camera"] = "2"
    data["cameras"][1]["enabled"] = False  # camera 3
    data["cameras"][0]["focal_length_mm"] = 120.0
    s = Project(data, rigs["column"]).settings()
    assert [c.id for c in s.cameras] == list(PROJECT_ORDER)
    assert s.reference_camera == "2"
    assert s.disabled_cameras == ["3"]
    one = s.cameras[0]
    assert np.array_equal(one.mounting, NADIR) and one.focal_length_mm == 120.0
    assert one.lever_camera_m == (0.05, -0.02, 0.25)
    two = s.cameras[2]
    assert np.allclose(two.mounting, FORWARD) and two.focal_length_mm is None
    # the reference camera's as the top-level ones
    assert np.allclose(s.mounting, FORWARD) and s.lever_camera_m == (0.25, 0.0, 0.20)
    # a project without cameras: none
    data.pop("cameras"), data.pop("reference_camera")
    data["at"].pop("columns")
    plain = Project(data, rigs["column"]).settings()
    assert plain.cameras == [] and plain.reference_camera is None


def test_one_camera_listed_takes_every_image(rigs, tmp_path):
    data = _data(rigs["pattern"])
    data["at"]["path"] = str(rigs["pattern"].parent / "at.txt")
    data["navigation"]["path"] = str(rigs["pattern"].parent / "nav.txt")
    data["at"].pop("camera_pattern")
    data["cameras"] = data["cameras"][:1]
    path = tmp_path / "one.dgcal"
    path.write_text(json.dumps(data), encoding="utf-8")
    d = load_project_data(Project.load(path))
    assert len(d.obs) == 111 and set(d.obs.camera.tolist()) == {"1"}


def test_set_camera_enabled(rigs):
    project = Project.load(rigs["column"])
    assert project.set_camera_enabled("3", False) is True
    assert project.data["cameras"][1]["enabled"] is False
    assert project.set_camera_enabled("3", False) is False
    assert project.set_camera_enabled("3", True) is True
    assert "enabled" not in project.data["cameras"][1]
    project.validate()
    with pytest.raises(KeyError):
        project.set_camera_enabled("9", False)


def test_files_are_inputs_and_follow_save_as(rigs, tmp_path):
    project = Project.load(rigs["files"])
    names = {p.name: what for p, what in project.input_files()}
    assert names["at_2.txt"] == "at.files[1].path of project.dgcal"
    project.save(tmp_path / "elsewhere" / "moved.dgcal") if (tmp_path / "elsewhere").mkdir() \
        is None else None
    moved = Project.load(tmp_path / "elsewhere" / "moved.dgcal")
    assert [p.resolve() for _, p, _ in moved.blocks[0].at_paths] == [
        (rigs["files"].parent / f"at_{c}.txt").resolve() for c in "123"]


# ------------------------------------------------------------------ bad keys

KEY_CASES = [
    ("unknown key", lambda d: d["cameras"][0].update(mountig=NADIR.tolist()),
     "cameras[0].mountig: unknown key; did you mean mounting?"),
    ("mounting missing", lambda d: d["cameras"][1].pop("mounting"),
     "cameras[1].mounting: missing (its nominal mounting `M` (a rotation, as `mounting`))"),
    ("mounting no matrix", lambda d: d["cameras"][2].update(mounting=[1, 0, 0]),
     "cameras[2].mounting: expected a 3x3 matrix (three rows of three numbers), got a list "
     "[1, 0, 0]"),
    ("not a rotation", lambda d: d["cameras"][2].update(
        mounting=[[1, 0, 0], [0, 0.70710678, -0.70710678], [0, 0.8, 0.6]]),
     "cameras[2].mounting: camera '2': not a rotation (rows must be orthonormal with "
     "determinant +1): [[1.0, 0.0, 0.0], [0.0, 0.70710678, -0.70710678], [0.0, 0.8, 0.6]]"),
    ("a reflection", lambda d: d["cameras"][1].update(mounting=np.eye(3).tolist()
                                                      and [[1, 0, 0], [0, 1, 0], [0, 0, -1]]),
     "cameras[1].mounting: camera '3': not a rotation (rows must be orthonormal with "
     "determinant +1): [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]"),
    ("id twice", lambda d: d["cameras"][2].update(id="1"),
     "cameras[2].id: camera '1' is listed twice (also cameras[0]); give each camera once"),
    ("id with slash", lambda d: d["cameras"][0].update(id="a/b"),
     "cameras[0].id: 'a/b': a camera id cannot hold '/'"),
    ("id a number", lambda d: d["cameras"][0].update(id=1),
     "cameras[0].id: expected a camera id (text), got a number 1"),
    ("lever arm of 2", lambda d: d["cameras"][0].update(lever_arm_m=[0, 1]),
     "cameras[0].lever_arm_m: expected a list of 3 numbers (m), got 2 value(s) [0, 1]"),
    ("focal length 0", lambda d: d["cameras"][0].update(focal_length_mm=0),
     "cameras[0].focal_length_mm: expected a positive number (mm), got 0"),
    ("enabled text", lambda d: d["cameras"][0].update(enabled="no"),
     "cameras[0].enabled: expected true or false, got text 'no'"),
    ("no cameras", lambda d: d.update(cameras=[]),
     "cameras: expected at least one camera (or leave the key out: one camera)"),
    ("top-level mounting", lambda d: d.update(mounting=NADIR.tolist()),
     "mounting: not used when cameras is given; give each camera's own (cameras[].mounting)"),
    ("top-level camera lever", lambda d: d["lever_arm"].update(camera_m=[0, 0, 0]),
     "lever_arm.camera_m: not used when cameras is given; give each camera's own "
     "(cameras[].lever_arm_m)"),
    ("top-level focal", lambda d: d.update(camera={"focal_length_mm": 153.0}),
     "camera.focal_length_mm: not used when cameras is given; give each camera's own "
     "(cameras[].focal_length_mm)"),
    ("unknown reference", lambda d: d.update(reference_camera="9"),
     "reference_camera: '9' is not a camera of cameras (known: 1, 3, 2)"),
    ("reference misspelt key", lambda d: d.update(refrence_camera="1"),
     "refrence_camera: unknown key; did you mean reference_camera?"),
    ("no assignment", lambda d: d["at"].pop("columns"),
     "at: a rig of 3 cameras needs each image's camera: at.columns.camera, at.files or "
     "at.camera_pattern (docs/camera-rigs.md)"),
    ("two assignments", lambda d: d["at"].update(camera_pattern=r"(?P<camera>\d)_\d+"),
     "at.camera_pattern: not used with at.columns.camera; give each image's camera one way "
     "(docs/camera-rigs.md)"),
    ("pattern without group", lambda d: (d["at"].pop("columns"),
                                         d["at"].update(camera_pattern=r"(\d)_\d+")),
     r"at.camera_pattern: '(\\d)_\\d+' has no named group camera; write it as "
     "(?P<camera>...) around the camera id"),
    ("pattern not a regex", lambda d: (d["at"].pop("columns"),
                                       d["at"].update(camera_pattern="(?P<camera>[")),
     "at.camera_pattern: not a regular expression: unterminated character set at "
     "position 11"),
    ("camera column misspelt", lambda d: d["at"].update(columns={"camra": 7}),
     "at.columns.camra: unknown role; did you mean camera?"),
    ("files and path", lambda d: d["at"].update(files=[{"camera": "1", "path": "at.txt"}]),
     "at.files: not used with at.path; give the AT either as one file (path) or as one file "
     "per camera (files)"),
    ("neither files nor path", lambda d: d["at"].pop("path"),
     "at.path: missing (AT exterior orientation file, relative to the project file; or "
     "files, one per camera)"),
    ("file of an unknown camera", lambda d: (d["at"].pop("path"), d["at"].pop("columns"),
                                             d["at"].update(files=[
                                                 {"camera": "1", "path": "at.txt"},
                                                 {"camera": "7", "path": "at.txt"}])),
     "at.files[1].camera: '7' is not a camera of cameras (known: 1, 3, 2)"),
    ("file entry key", lambda d: (d["at"].pop("path"), d["at"].update(files=[
        {"camera": "1", "file": "at.txt"}])),
     "at.files[0].file: unknown key; known keys here: camera, path"),
]


@pytest.mark.parametrize("change, message", [c[1:] for c in KEY_CASES],
                         ids=[c[0] for c in KEY_CASES])
def test_bad_rig_keys(rigs, change, message):
    path = rigs["column"]
    data = _data(path)
    change(data)
    assert _error(data, path) == f"{path}: {message}"


PLAIN_CASES = [
    ("camera column", lambda d: d["at"].update(columns={"camera": 7}),
     "at.columns.camera: a camera per image needs cameras (the rig's heads: [{\"id\", "
     "\"mounting\", ...}], docs/camera-rigs.md)"),
    ("files", lambda d: (d["at"].pop("path"),
                         d["at"].update(files=[{"camera": "1", "path": "at.txt"}])),
     "at.files: a camera per image needs cameras (the rig's heads: [{\"id\", \"mounting\", "
     "...}], docs/camera-rigs.md)"),
    ("pattern", lambda d: d["at"].update(camera_pattern="(?P<camera>.)_.*"),
     "at.camera_pattern: a camera per image needs cameras (the rig's heads: [{\"id\", "
     "\"mounting\", ...}], docs/camera-rigs.md)"),
    ("reference", lambda d: d.update(reference_camera="1"),
     "reference_camera: only used with cameras (the rig's heads, docs/camera-rigs.md)"),
]


@pytest.mark.parametrize("change, message", [c[1:] for c in PLAIN_CASES],
                         ids=[c[0] for c in PLAIN_CASES])
def test_rig_keys_without_cameras(rigs, change, message):
    path = rigs["column"]
    data = _data(path)
    data.pop("cameras")
    data["at"].pop("columns")
    Project(copy.deepcopy(data), path).validate()  # one camera: as today
    change(data)
    assert _error(data, path) == f"{path}: {message}"


# ------------------------------------------------- bad input found when read


def _rewrite(path: Path, old: str, new: str) -> None:
    text = path.read_text(encoding="utf-8")
    assert old in text
    path.write_text(text.replace(old, new, 1), encoding="utf-8")


def _copy_rig(src: Path, dst: Path) -> Path:
    dst.mkdir()
    for f in src.parent.iterdir():
        (dst / f.name).write_bytes(f.read_bytes())
    return dst / src.name


def _line_of(path: Path, start: str) -> int:
    lines = path.read_text(encoding="utf-8").splitlines()
    return next(i for i, t in enumerate(lines, 1) if t.startswith(start))


def test_camera_column_value_not_a_camera(rigs, tmp_path):
    project = _copy_rig(rigs["column"], tmp_path / "r")
    at = project.parent / "at.txt"
    # a camera written "1.0" is not camera "1" (text, compared as written)
    row = _line_of(at, "1_01003 ")
    lines = at.read_text(encoding="utf-8").splitlines(keepends=True)
    lines[row - 1] = lines[row - 1].rstrip("\n")[:-1] + "1.0\n"
    at.write_text("".join(lines), encoding="utf-8")
    assert _error(_data(project), project, load=True) == (
        f"{at}:{row}: image '1_01003': camera '1.0' (at.columns.camera) is not a camera of "
        "cameras (known: 1, 3, 2)")


def test_camera_column_by_header_name_and_full_mapping(rigs, tmp_path):
    project = _copy_rig(rigs["column"], tmp_path / "r")
    data = _data(project)
    data["at"]["columns"] = {"image_id": "image_id", "x": "X", "y": "Y", "z": "Z",
                             "omega": "omega", "phi": "phi", "kappa": "kappa",
                             "camera": "camera"}
    project.write_text(json.dumps(data), encoding="utf-8")
    d = load_project_data(Project.load(project))
    assert np.array_equal(d.obs.camera, [i.split("_")[0] for i in d.obs.image_id.tolist()])


def test_image_in_two_files(rigs, tmp_path):
    project = _copy_rig(rigs["files"], tmp_path / "r")
    at1, at3 = project.parent / "at_1.txt", project.parent / "at_3.txt"
    row1 = _line_of(at1, "1_01005 ")
    copied = at1.read_text(encoding="utf-8").splitlines()[row1 - 1]
    at3.write_text(at3.read_text(encoding="utf-8") + copied + "\n", encoding="utf-8")
    row3 = len(at3.read_text(encoding="utf-8").splitlines())
    assert _error(_data(project), project, load=True) == (
        f"{at3}:{row3}: image '1_01005' is also in {at1} line {row1} (camera '1'); an image "
        "belongs to one camera (at.files[2])")


def test_pattern_must_match_the_whole_id(rigs, tmp_path):
    project = _copy_rig(rigs["pattern"], tmp_path / "r")
    at = project.parent / "at.txt"
    # 'X2_01004': a search for the pattern would find camera 2 in it; the whole id
    # does not match
    _rewrite(at, "\n2_01004 ", "\nX2_01004 ")
    _rewrite(project.parent / "nav.txt", "\n2_01004 ", "\nX2_01004 ")
    row = _line_of(at, "X2_01004 ")
    assert _error(_data(project), project, load=True) == (
        f"{at}:{row}: image 'X2_01004': at.camera_pattern '(?P<camera>\\\\d)_\\\\d+' does not "
        "match the whole id (1 of 111 ids not matched); every image needs its camera")


def test_pattern_matching_no_image(rigs):
    path = rigs["pattern"]
    data = _data(path)
    data["at"]["camera_pattern"] = r"(?P<camera>\d)-\d+"
    at = path.parent / "at.txt"
    assert _error(data, path, load=True) == (
        f"{at}: at.camera_pattern '(?P<camera>\\\\d)-\\\\d+' matches no image id (e.g. "
        "'1_01001'); it must match the whole id (its group camera the camera id)")


def test_pattern_group_not_a_camera(rigs):
    path = rigs["pattern"]
    data = _data(path)
    data["cameras"] = [c for c in data["cameras"] if c["id"] != "2"]
    at = path.parent / "at.txt"
    row = _line_of(at, "2_")
    first = at.read_text(encoding="utf-8").splitlines()[row - 1].split()[0]
    assert _error(data, path, load=True) == (
        f"{at}:{row}: image {first!r}: camera '2' (at.camera_pattern) is not a camera of "
        "cameras (known: 1, 3)")


def test_file_camera_error_names_its_own_file(rigs, tmp_path):
    """A joined record's problem names its own file and line, not the first file's."""
    project = _copy_rig(rigs["files"], tmp_path / "r")
    data = _data(project)
    data["at"]["files"][2] = {"camera": "3", "path": "at_2.txt"}  # 2's images twice
    with pytest.raises(InputError) as info:
        load_project_data(Project(data, project))
    at2 = project.parent / "at_2.txt"
    assert str(info.value).startswith(f"{at2}:2: image '2_01001' is also in {at2} line 2 ")
