"""The project file: defaults, validation, notes, atomic save (every key: test_schema.py)."""

import json
import os
import stat

import numpy as np
import pytest
from conftest import SAMPLES

from dgcalib_gui.errors import InputError
from dgcalib_gui.io.atomic import atomic_write_text
from dgcalib_gui.io.project import Project

MINIMAL = {"dgcalib_project": 1, "crs": "EPSG:32632", "at": {"path": "at.txt"},
           "navigation": {"path": "nav.txt"}}


def make(tmp_path, **changes):
    d = json.loads(json.dumps(MINIMAL))
    for key, value in changes.items():
        section, _, sub = key.partition("__")
        if sub:
            d.setdefault(section, {})[sub] = value
        else:
            d[section] = value
    p = tmp_path / "p.dgcal"
    p.write_text(json.dumps(d))
    return p


def test_defaults(tmp_path):
    s = Project.load(make(tmp_path)).settings()
    assert s.method == "iterated" and s.k == 3.0 and s.frame.frame == "grid"
    np.testing.assert_array_equal(s.mounting, np.diag([1.0, -1.0, -1.0]))
    assert s.strips.mode == "auto" and s.strips.max_gap_s == 30 and s.strips.max_turn_deg == 30
    assert s.lever_gnss_m == (0.0, 0.0, 0.0) and s.exclude == [] and s.include == []
    p = Project.load(make(tmp_path))
    assert p.navigation["crs"] == "EPSG:32632"  # defaults to the project crs
    assert p.at_path == tmp_path / "at.txt"


@pytest.mark.parametrize("changes, message", [
    ({"dgcalib_project": 2}, "project format version 2 is newer"),
    ({"crs": "EPSG:999999"}, "crs: unknown CRS 'EPSG:999999'"),
    ({"crs": "EPSG:4326"}, "frame 'grid' needs a projected CRS; EPSG:4326 is geographic"),
    ({"at__frame": "ltp"}, "at.ltp_origin: frame 'ltp' needs an origin"),
    ({"at__frame": "local"}, "at.frame: 'local' is not one of grid, ltp"),
    ({"at__angle_unit": "grad"}, "at.angle_unit: 'grad' is not one of deg, gon, rad"),
    ({"mounting": [[1, 0, 0], [0, 1, 0], [0, 0, -1]]}, "mounting: not a rotation"),
    ({"mounting": [[1, 0], [0, 1]]}, "mounting: expected a 3x3 matrix"),
    ({"method": "magic"}, "method: 'magic' is not one of iterated, paper-linear"),
    ({"outliers": {"k": -1}}, "outliers.k: expected a positive number"),
    ({"strips": {"mode": "column"}}, "strips.column: mode 'column' needs the column"),
    ({"lever_arm": {"camera_m": [0, 0]}}, "lever_arm.camera_m: expected a list of 3 numbers"),
])
def test_refused_with_a_clear_line(tmp_path, changes, message):
    p = make(tmp_path, **changes)
    with pytest.raises(InputError) as err:
        Project.load(p)
    assert str(err.value).startswith(f"{p}: ")
    assert message in str(err.value)


def test_json_syntax_error_has_line_and_column(tmp_path):
    p = tmp_path / "bad.dgcal"
    p.write_text('{"dgcalib_project": 1,\n "crs": "EPSG:32632",\n "at": {"path": "a"\n}')
    with pytest.raises(InputError) as err:
        Project.load(p)
    assert err.value.line == 4 and str(err.value).startswith(f"{p}:4:")


def test_notes_survive_and_save_is_atomic(tmp_path):
    d = dict(MINIMAL, notes="flown 2001-05-04\nsee the log book")
    p = tmp_path / "p.dgcal"
    p.write_text(json.dumps(d))
    project = Project.load(p)
    project.set_strip_enabled("3", False)
    project.set_image_override("00012", "exclude")
    project.save()
    back = json.loads(p.read_text())
    assert back["notes"] == "flown 2001-05-04\nsee the log book"
    Project.load(p)  # what was saved is valid
    assert back["strips"]["disabled"] == ["3"] and back["images"]["exclude"] == ["00012"]
    assert sorted(os.listdir(tmp_path)) == ["p.dgcal"]  # no temporary file left
    project.set_image_override("00012", "include")
    assert project.images["exclude"] == [] and project.images["include"] == ["00012"]
    assert project.image_override("00012") == "include"
    assert project.image_override("12") is None  # ids are strings


@pytest.mark.skipif(os.geteuid() == 0, reason="root ignores folder permissions")
def test_failed_write_keeps_the_old_file(tmp_path):
    p = tmp_path / "ro" / "p.dgcal"
    p.parent.mkdir()
    p.write_text("old")
    p.parent.chmod(stat.S_IRUSR | stat.S_IXUSR)
    try:
        with pytest.raises(InputError, match="cannot write"):
            atomic_write_text(p, "new")
    finally:
        p.parent.chmod(stat.S_IRWXU)
    assert p.read_text() == "old"


def test_failed_write_keeps_the_old_file_on_replace_error(tmp_path, monkeypatch):
    p = tmp_path / "p.dgcal"
    p.write_text("old")

    def fail(*args):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(InputError, match="No space left on device; the old file is unchanged"):
        atomic_write_text(p, "new")
    assert p.read_text() == "old"
    assert sorted(os.listdir(tmp_path)) == ["p.dgcal"]


def test_save_as_elsewhere_keeps_inputs(tmp_path):
    src = SAMPLES / "oeepe_c1_5000" / "project.dgcal"
    project = Project.load(src)
    target = tmp_path / "sub" / "copy.dgcal"
    target.parent.mkdir()
    project.save(target)
    again = Project.load(target)
    assert again.at_path.resolve() == (SAMPLES / "oeepe_c1_5000" / "at_eo.txt").resolve()


def test_settings_carry_forced_strips_and_what_the_inputs_claim(tmp_path):
    p = make(tmp_path, strips={"include": ["3"], "disabled": ["4"]},
             at={"path": "at.txt", "angle_unit": "gon"},
             navigation={"path": "t.sbet", "format": "sbet", "events": "ev.txt",
                         "time_offset_s": 18.0})
    s = Project.load(p).settings()
    assert s.strips.include == ["3"] and s.strips.disabled == ["4"]
    block = s.inputs.for_block("1")
    assert (block.at_angle_unit, block.nav_angle_unit, block.nav_format) == ("gon", None, "sbet")
    assert block.nav_crs == "EPSG:4979" and block.time_offset_s == 18.0
