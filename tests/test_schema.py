"""The strict project schema: every key with a wrong type and with a typo names its key path.

The walk goes over the schema itself (io/schema.py; its value types are
io/schema_nodes.py's), so a key added later is tested by being added; the expected
messages are written here, not taken from the code under test.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

from dgcalib_gui.errors import InputError
from dgcalib_gui.io import schema
from dgcalib_gui.io import schema_nodes as nodes
from dgcalib_gui.io.project import Project

COLUMNS_AT = {"image_id": 0, "x": 1, "y": 2, "z": 3, "omega": 4, "phi": 5, "kappa": 6}
#: Every key present with a valid value (explicit strips, so the list keys are used).
BASE = {
    "dgcalib_project": 1, "name": "n", "notes": "free text", "crs": "EPSG:32632",
    "at": {"path": "at.txt", "format": "opk", "frame": "grid", "angle_unit": "deg",
           "ltp_origin": [59.2, 10.9, 0.0], "columns": COLUMNS_AT, "height_unit": "m"},
    "navigation": {"path": "nav.txt", "format": "text", "crs": "EPSG:32632",
                   "angle_unit": "deg", "columns": {"image_id": 0, "time": 1, "x": 2,
                                                    "y": 3, "z": 4, "roll": 5, "pitch": 6,
                                                    "heading": 7},
                   "height_unit": None, "sigma_position_m": [0.05, 0.1],
                   "sigma_attitude_deg": 0.005},
    "terrain_height_m": 100.0,
    "mounting": [[1, 0, 0], [0, -1, 0], [0, 0, -1]],
    "lever_arm": {"gnss_antenna_m": [0, 0, 1.5], "camera_m": [0, 0, 0.3]},
    "camera": {"focal_length_mm": 153.0},
    "strips": {"mode": "explicit", "max_gap_s": 30, "max_turn_deg": 30, "column": None,
               "list": [{"id": "1", "images": ["a", "b"]}], "disabled": [], "include": []},
    "images": {"exclude": ["a"], "include": ["b"]},
    "outliers": {"k": 3.0},
    "method": "iterated",
    "system": {"shift": "strip", "lever_arm": False, "dc": False, "boresight_drift": True},
}
#: The same with a trajectory (the event keys) in two blocks.
BASE_BLOCKS = {
    "dgcalib_project": 1, "crs": "EPSG:32632",
    "blocks": [
        {"id": "A", "at": {"path": "a.txt"}, "navigation": {"path": "a.txt"},
         "terrain_height_m": 10.0},
        {"id": "B", "at": {"path": "b.txt"},
         "navigation": {"path": "b.sbet", "format": "sbet", "events": "ev.txt",
                        "time_offset_s": 0.1, "time_system": "gps-sow"}},
    ],
}

#: A rig (issue 19): the keys of cameras and at.files are walked on these.
RIG_CAMERAS = [{"id": "N", "mounting": [[1, 0, 0], [0, -1, 0], [0, 0, -1]],
                "lever_arm_m": [0, 0, 0.3], "focal_length_mm": 100.0, "enabled": True}]
BASE_RIG = {"dgcalib_project": 1, "crs": "EPSG:32632",
            "at": {"files": [{"camera": "N", "path": "a.txt"}]},
            "navigation": {"path": "n.txt"}, "cameras": RIG_CAMERAS, "reference_camera": "N"}


def _wrong(node: nodes.Node):
    """A value of the wrong type for ``node``."""
    if isinstance(node, nodes.Nullable):
        return _wrong(node.node)
    if isinstance(node, (nodes.Number, nodes.Integer)):
        return "12"
    if isinstance(node, (nodes.Text, nodes.Choice)):
        return 12
    if isinstance(node, nodes.Boolean):
        return "yes"
    if isinstance(node, (nodes.Section, nodes.MapOf)):
        return [1, 2]
    if isinstance(node, (nodes.ListOf, nodes.Matrix3, nodes.LtpOrigin)):
        return {"a": 1}
    if isinstance(node, nodes.AnyOf):  # (numbers, texts, lists, booleans, choices)
        return {"a": 1} if any(isinstance(n, nodes.Boolean) for n in node.nodes) else True
    raise AssertionError(f"no wrong value for {node!r}")


def _walk(section: nodes.Section, path: tuple = ()):
    """(path parts, Key) of every key; list items of sections at index 0."""
    for key, spec in section.keys.items():
        here = path + (key,)
        yield here, spec
        node = spec.node.node if isinstance(spec.node, nodes.Nullable) else spec.node
        if isinstance(node, nodes.Section):
            yield from _walk(node, here)
        elif isinstance(node, nodes.ListOf) and isinstance(node.item, nodes.Section):
            yield from _walk(node.item, here + (0,))


def _text(parts) -> str:
    out = ""
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else p)
    return out


def _base_for(parts) -> dict:
    rig = parts[0] in ("cameras", "reference_camera") or "files" in parts
    if parts[0] == "blocks":
        d = copy.deepcopy(BASE_BLOCKS)
        if rig:
            d["blocks"][0]["at"] = copy.deepcopy(BASE_RIG["at"])
            d["cameras"] = copy.deepcopy(RIG_CAMERAS)
        return d
    return copy.deepcopy(BASE_RIG if rig else BASE)


def _set(d, parts, value):
    for p in parts[:-1]:
        d = d[p]
    d[parts[-1]] = value


def _rename(d, parts, new):
    for p in parts[:-1]:
        d = d[p]
    d[new] = d.pop(parts[-1]) if parts[-1] in d else 1


def _typo(key: str) -> str:
    if key == "cameras":  # (its last letter dropped is the key camera)
        return "camers"
    return key.upper() if len(key) <= 3 else key[:-1]


KEYS = [(parts, spec) for parts, spec in _walk(schema.project_schema())
        if parts not in (("blocks",),)]


def _load(d, tmp_path: Path):
    p = tmp_path / "p.dgcal"
    p.write_text(json.dumps(d))
    return Project.load(p), p


@pytest.mark.parametrize("base", [BASE, BASE_BLOCKS, BASE_RIG], ids=["single", "blocks",
                                                                      "rig"])
def test_bases_are_valid(base, tmp_path):
    _load(base, tmp_path)


def test_walk_covers_every_documented_key():
    walked = {_text(p).replace("[0]", "[]") for p, _ in KEYS} | {"blocks"}
    documented = {row[0] for row in schema.reference_rows(schema.project_schema())}
    assert walked == documented and len(walked) > 50


@pytest.mark.parametrize("parts", [p for p, _ in KEYS], ids=[_text(p) for p, _ in KEYS])
def test_wrong_type_names_the_key_path(parts, tmp_path):
    spec = dict(KEYS)[parts]
    d = _base_for(parts)
    _set(d, parts, _wrong(spec.node))
    with pytest.raises(InputError) as err:
        _load(d, tmp_path)
    message = str(err.value)
    assert f": {_text(parts)}: " in message, message
    assert any(w in message for w in ("expected ", "is not one of"))
    assert "\n" not in message


@pytest.mark.parametrize("parts", [p for p, _ in KEYS], ids=[_text(p) for p, _ in KEYS])
def test_typo_names_the_key_path_and_the_key_meant(parts, tmp_path):
    d = _base_for(parts)
    typo = _typo(str(parts[-1]))
    _rename(d, parts, typo)
    with pytest.raises(InputError) as err:
        _load(d, tmp_path)
    message = str(err.value)
    assert f": {_text(parts[:-1] + (typo,))}: unknown key; did you mean {parts[-1]}?" in message


@pytest.mark.parametrize("changes, message", [
    # the issue's cases: each was a silent default
    ({"lever_arm": {"camera": [0, 0, 0]}}, "lever_arm.camera: unknown key; did you mean camera_m?"),
    ({"at": {"path": "a", "angel_unit": "gon"}}, "at.angel_unit: unknown key; did you mean "
                                                 "angle_unit?"),
    ({"at": {"path": "a", "fromat": "pix4d"}}, "at.fromat: unknown key; did you mean format?"),
    ({"methd": "paper-linear"}, "methd: unknown key; did you mean method?"),
    ({"outliers": {"K": 4}}, "outliers.K: unknown key; did you mean k?"),
    ({"strips": {"max_gap": 5}}, "strips.max_gap: unknown key; did you mean max_gap_s?"),
    ({"lever_arm": [0, 0, 0]}, "lever_arm: expected an object {gnss_antenna_m, camera_m}, "
                               "got a list [0, 0, 0]"),
    ({"outliers": [3]}, "outliers: expected an object {k}, got a list [3]"),
    ({"strips": None}, "strips: expected an object {mode, "),
    ({"images": {"exclude": [["01001"]]}}, "images.exclude[0]: expected an image id (text), "
                                           "got a list [\"01001\"]"),
    ({"images": {"exclude": [1001]}}, "images.exclude[0]: expected an image id (text), got a "
                                      "number 1001 (write it in quotes, \"1001\""),
    ({"strips": {"mode": "explicit", "list": [{"id": "1", "images": ["a"]},
                                              {"id": "1", "images": ["b"]}]}},
     "strips.list[1].id: strip '1' is listed twice (also strips.list[0])"),
    ({"strips": {"mode": "explicit", "list": [{"id": "1", "images": ["a"]},
                                              {"id": "2", "images": ["b", "a"]}]}},
     "strips.list[1].images[1]: image 'a' is also in strip '1'"),
    ({"strips": {"column": "strip"}}, "strips.column: only used with mode 'column' (mode is "
                                      "'auto')"),
    ({"strips": {"disabled": ["3"], "include": ["3"]}}, "strips.include: strip(s) 3 also in "
                                                        "strips.disabled"),
    ({"images": {"exclude": ["a"], "include": ["a"]}}, "images.include: image(s) a also in "
                                                       "images.exclude"),
    # numbers beyond float range, NaN spelt as JSON would not
    ({"outliers": {"k": 10**400}}, "outliers.k: an integer of 401 digits is beyond the range "
                                   "of a number"),
    ({"mounting": [[1, 0, 0], [0, -1, 0], [0, 0, -10**400]]},
     "mounting[2][2]: an integer of 401 digits is beyond the range of a number"),
    ({"strips": {"mode": "column", "column": 10**400}}, "strips.column: expected a header "
     "name or a 0-based column number, got an integer of 401 digits"),
    ({"outliers": {"k": 0}}, "outliers.k: expected a positive number, got 0"),
    ({"strips": {"max_turn_deg": 200}}, "strips.max_turn_deg: expected a number > 0 <= 180 "
                                        "(deg), got 200"),
    ({"at": {"path": "x" * 5000}}, "at.path: a path of 5000 characters is too long"),
    ({"at": {"path": "d/" + "y" * 300}}, "at.path: a file or folder name of 300 characters"),
    ({"at": {"path": "a\0b"}}, "at.path: contains a NUL character"),
    ({"at": {"path": "a", "frame": "ltp", "ltp_origin": [95, 10, 0]}},
     "at.ltp_origin[0]: latitude_deg 95 is not on the ellipsoid (expected -90 .. 90)"),
    ({"at": {"path": "a", "frame": "ltp", "ltp_origin": [59, 10, 1e7]}},
     "at.ltp_origin[2]: height_m 10000000.0 is not on the ellipsoid"),
    ({"at": {"path": "a", "format": "metashape"}}, "at.format: 'metashape' is not one of "
                                                   "opk, metashape-opk, pix4d, opensfm, "
                                                   "odm-shots; did you mean metashape-opk?"),
    ({"at": {"path": "a", "columns": {"omgea": 4}}}, "at.columns.omgea: unknown role; did you "
                                                      "mean omega?"),
    ({"navigation": {"path": "n", "format": "trajectory-text", "events": "e",
                     "columns": {"time": 0, "image_id": 1}}},
     "navigation.columns.image_id: unknown role for format 'trajectory-text'; known: time, "
     "easting, northing, height, roll, pitch, heading, latitude, longitude, x, y, z"),
    ({"navigation": {"path": "n", "format": "trajectory-text", "events": "e",
                     "columns": {"strip": 7}}},
     "navigation.columns.strip: unknown role for format 'trajectory-text'; known: time, "),
    ({"navigation": {"path": "n", "format": "trajectory-text", "events": "e",
                     "columns": {"heding": 7}}},
     "navigation.columns.heding: unknown role; did you mean heading?"),
    ({"navigation": {"path": "n", "format": "sbet", "events": "e", "crs": "EPSG:4979",
                     "columns": {"time": 0}}},
     "navigation.columns: not used with format 'sbet' (the record layout is fixed)"),
    ({"navigation": {"path": "n", "format": "sbet", "events": "e", "crs": "EPSG:4979",
                     "columns": {}}},
     "navigation.columns: not used with format 'sbet' (the record layout is fixed)"),
    ({"navigation": {"path": "n", "columns": {"omega": 5}}},
     "navigation.columns.omega: unknown role; known: image_id, time, easting, northing, "),
    ({"blocks": [{"id": "A", "at": {"path": "a"},
                  "navigation": {"path": "n", "format": "trajectory-text", "events": "e",
                                 "columns": {"image_id": 0}}}]},
     "blocks[0].navigation.columns.image_id: unknown role for format 'trajectory-text'"),
    ({"at": {"path": "a", "columns": {"omega": -1}}}, "at.columns.omega: expected a header "
                                                      "name or a 0-based column number, got a "
                                                      "number -1"),
    ({"navigation": {"path": "n", "sigma_attitude_deg": [0.01, 0.02]}},
     "navigation.sigma_attitude_deg: expected a positive number or a list of 1 or 3"),
    ({"navigation": {"path": "n", "sigma_position_m": -0.1}},
     "navigation.sigma_position_m: expected a positive number or a list of 1 to 3"),
    ({"navigation": {"path": "n", "time_offset_s": 18}},
     "navigation.time_offset_s: only used with format 'sbet' or 'trajectory-text'"),
    ({"navigation": {"path": "n", "format": "sbet", "events": "e", "angle_unit": "deg"}},
     "navigation.angle_unit: not used with format 'sbet' (its angles are radians)"),
    ({"k": 4}, "k: unknown key here; did you mean outliers.k?"),
    ({"focal_length_mm": 120}, "focal_length_mm: unknown key here; did you mean "
                               "camera.focal_length_mm?"),
    ({"dgcalib_project": "1"}, "dgcalib_project: expected the format version, an integer >= 1, "
                               "got text '1'"),
    ({"dgcalib_project": 0}, "dgcalib_project: expected the format version, an integer >= 1, "
                             "got a number 0"),
    ({"blocks": [{"id": "A", "at": {"path": "a"}, "navigation": {"path": "n"}}]},
     "at: not used when blocks is given"),
])
def test_issue_cases_refused_naming_the_key(changes, message, tmp_path):
    d = {"dgcalib_project": 1, "crs": "EPSG:32632", "at": {"path": "at.txt"},
         "navigation": {"path": "nav.txt"}}
    d.update(changes)
    with pytest.raises(InputError) as err:
        _load(d, tmp_path)
    assert message in str(err.value)
    assert str(err.value).startswith(str(tmp_path / "p.dgcal") + ": ")


@pytest.mark.parametrize("text, where, message", [
    ('{"dgcalib_project": 1,\n "outliers": {"k": NaN}}', ":2", "NaN is not a JSON number "
     "(write null for an unknown value)"),
    ('{"dgcalib_project": 1, "name": "NaN, Infinity",\n\n "outliers": {"k": -Infinity}}', ":3",
     "-Infinity is not a JSON number (write null for an unknown value)"),
    ('{"dgcalib_project": 1, "outliers": {"k": 3, "k": 4}}', "", "key 'k' is given twice in "
     "one object (JSON would keep only the last)"),
    ('{"dgcalib_project": 1,\n "k": ' + "1" * 5000 + "}", ":2", "an integer literal of 5000 "
     "digits is beyond the range of a number"),
], ids=["nan", "infinity", "duplicate", "huge-integer"])
def test_json_that_python_would_accept_silently(text, where, message, tmp_path):
    with pytest.raises(InputError) as err:
        Project.from_json(text, tmp_path / "p.dgcal")
    assert str(err.value) == f"{tmp_path / 'p.dgcal'}{where}: not valid JSON: {message}"


def test_a_format_added_to_the_table_is_validated_by_being_added(monkeypatch):
    """The project schema takes formats, their columns roles and height units from
    io/formats.py: a new navigation format without a time column is a value of
    navigation.format, takes its own roles only, and is in the key reference."""
    from dgcalib_gui.io import formats

    new = formats.Format(
        "gnss-only", formats.NAVIGATION, "per-image positions and attitude, no time",
        "dgcalib_gui.io.navigation_readers:read_navigation",
        {formats.PROJECTED: ("image_id", "easting", "northing", "height", "roll", "pitch",
                             "heading")}, "as text", "image_id E N h r p y")
    monkeypatch.setitem(formats.FORMATS, new.name, new)
    monkeypatch.setattr(formats, "NAVIGATION_FORMATS", (*formats.NAVIGATION_FORMATS, new.name))
    monkeypatch.setattr(schema, "_SCHEMA", [])

    def validate(navigation):
        d = {"dgcalib_project": 1, "crs": "EPSG:32632", "at": {"path": "a"},
             "navigation": {"path": "n", **navigation}}
        Project(d, "p.dgcal").validate()

    validate({"format": "gnss-only", "columns": {"image_id": 0, "easting": 1, "heading": 6}})
    with pytest.raises(InputError) as err:
        validate({"format": "gnss-only", "columns": {"image_id": 0, "time": 1}})
    assert str(err.value) == ("p.dgcal: navigation.columns.time: unknown role for format "
                              "'gnss-only'; known: image_id, easting, northing, height, roll, "
                              "pitch, heading")
    with pytest.raises(InputError, match="navigation.format: 'gnss' is not one of text, "
                                         "dji-images, metashape-reference, sbet, "
                                         "trajectory-text, odm-images-json, gnss-only; did you "
                                         "mean gnss-only"):
        validate({"format": "gnss"})
    assert "`gnss-only`: `image_id easting northing height roll pitch heading`" in \
        schema.reference_markdown()
    monkeypatch.setattr(formats, "HEIGHT_UNITS", {**formats.HEIGHT_UNITS, "dm": None})
    monkeypatch.setattr(schema, "_SCHEMA", [])
    validate({"height_unit": "dm"})


def test_huge_float_literal_is_refused(tmp_path):
    text = json.dumps({"dgcalib_project": 1, "crs": "EPSG:32632", "at": {"path": "a"},
                       "navigation": {"path": "n"}}).replace('"crs"', '"terrain_height_m": '
                                                             '1e400, "crs"')
    with pytest.raises(InputError, match="terrain_height_m: Infinity is beyond the range"):
        Project.from_json(text, tmp_path / "p.dgcal")


def test_nan_in_a_project_built_in_memory_is_named_as_such():
    d = {"dgcalib_project": 1, "crs": "EPSG:32632", "at": {"path": "a"},
         "navigation": {"path": "n"}, "terrain_height_m": float("nan")}
    with pytest.raises(InputError) as err:
        Project(d, "p.dgcal").validate()
    assert str(err.value) == "p.dgcal: terrain_height_m: NaN is not a number (write null for " \
                             "an unknown value)"


def test_defaults_come_from_the_schema():
    from dgcalib_gui.io.project import DEFAULTS

    assert DEFAULTS["outliers"] == {"k": 3.0} and DEFAULTS["method"] == "iterated"
    assert DEFAULTS["strips"]["include"] == [] and DEFAULTS["at"]["height_unit"] is None
    assert "path" not in DEFAULTS["at"]  # required, no default


def test_reference_in_docs_is_the_schemas():
    doc = (Path(__file__).parents[1] / "docs" / "project-file.md").read_text()
    assert schema.reference_markdown() in doc, (
        "docs/project-file.md is stale: python -m dgcalib_gui.io.schema prints the table")


NOT_NULL = [(p, s) for p, s in KEYS if not isinstance(s.node, nodes.Nullable)]


@pytest.mark.parametrize("parts", [p for p, _ in NOT_NULL], ids=[_text(p) for p, _ in NOT_NULL])
def test_null_is_not_a_default(parts, tmp_path):
    """A key that is not nullable refuses null (it does not fall back to its default)."""
    d = _base_for(parts)
    _set(d, parts, None)
    with pytest.raises(InputError) as err:
        _load(d, tmp_path)
    assert f": {_text(parts)}: " in str(err.value)
