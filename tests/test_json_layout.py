"""The project file's JSON layout (json_layout.py): json.dumps(indent=2) but short
number lists on one line and a matrix one row a line; the same values read back."""

import json
import math

import pytest
from conftest import SAMPLES
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dgcalib_gui.io import json_layout
from dgcalib_gui.io.project import Project

MINIMAL = {"dgcalib_project": 1, "crs": "EPSG:32632", "at": {"path": "at.txt"},
           "navigation": {"path": "nav.txt"}}
#: a rotation whose text is long (45 degrees about y, the rig sample's forward head)
MOUNTING = [[0.7071067811865476, 0, -0.7071067811865475], [0, -1, 0],
            [-0.7071067811865475, 0, -0.7071067811865476]]


def exact(text: str):
    """The JSON of ``text`` with nothing left to equality's leniency: the key order
    (pairs), int vs float (1 == 1.0), the sign of zero (-0.0 == 0.0), NaN."""
    return json.loads(text, object_pairs_hook=lambda pairs: ("object", pairs),
                      parse_float=lambda s: ("float", float(s).hex()),
                      parse_int=lambda s: ("int", int(s)),
                      parse_constant=lambda s: ("constant", s))


# ---- random structures --------------------------------------------------------
EDGE_FLOATS = st.sampled_from([0.1, 1e-17, -0.0, 0.0, 5e-324, 1.7976931348623157e308,
                               0.7071067811865476, 1 / 3, -2.5e-9, 123456789.12345679])
NUMBERS = (st.integers(min_value=-2**80, max_value=2**80) | st.floats() | EDGE_FLOATS
           | st.booleans() | st.none())
SHORT_TEXT = st.text(max_size=6)  # ids: unicode, quotes, control characters
SCALARS = NUMBERS | st.text(max_size=40)
LEAF_LISTS = (st.lists(NUMBERS, max_size=8) | st.lists(SHORT_TEXT, max_size=8)
              | st.lists(NUMBERS, min_size=25, max_size=40))
MATRICES = st.lists(st.lists(NUMBERS, min_size=3, max_size=3), min_size=1, max_size=4)
VALUES = st.recursive(
    SCALARS | LEAF_LISTS | MATRICES,
    lambda inner: st.lists(inner, max_size=4)
    | st.dictionaries(st.text(max_size=8), inner, max_size=5), max_leaves=12)
FAST = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@FAST
@given(VALUES)
def test_the_same_json_as_json_dumps(obj):
    text = json_layout.dumps(obj)
    plain = json.dumps(obj, indent=2, ensure_ascii=False)
    assert exact(text) == exact(json.dumps(obj, indent=2))
    # with no room for a one-line list, byte for byte json.dumps (indent=2,
    # ensure_ascii=False): the layout changes only the lists it puts on one line
    assert json_layout.dumps(obj, width=0) == plain
    before = set(plain.splitlines())
    for line in text.splitlines():
        if line not in before:  # a list put on one line
            assert len(line) <= json_layout.WIDTH, line


def test_edge_values_written_as_json_writes_them():
    obj = {"f": [0.1, 1e-17, -0.0, 1e308, 5e-324, math.inf, -math.inf, math.nan],
           "i": [2**64 + 1, -(2**70), True, False, None],
           "s": ["é", "日本", "a\"b", "\\", "\n\t\x00", "\u2028", "💡"],
           "keys": {7: "int", 2.5: "float", True: "bool", None: "null", "ü": "str"},
           "empty": [[], {}, [[]], {"a": {}}], "tuple": (1, 2)}
    text = json_layout.dumps(obj)
    assert text.splitlines()[1:3] == [
        '  "f": [0.1, 1e-17, -0.0, 1e+308, 5e-324, Infinity, -Infinity, NaN],',
        '  "i": [18446744073709551617, -1180591620717411303424, true, false, null],']
    assert '  "s": ["é", "日本", "a\\"b", "\\\\", "\\n\\t\\u0000", "\u2028", "💡"],' in text
    assert '    "7": "int",\n    "2.5": "float",\n    "true": "bool",\n    "null": "null",' in text
    assert exact(text) == exact(json.dumps(obj, indent=2))
    assert json_layout.dumps(obj, width=0) == json.dumps(obj, indent=2, ensure_ascii=False)


def test_what_json_dumps_refuses_is_refused():
    with pytest.raises(TypeError):
        json_layout.dumps({"a": [1, object()]})
    with pytest.raises(TypeError):
        json_layout.dumps({(1, 2): 0})
    loop: list = [1]
    loop.append(loop)
    with pytest.raises(ValueError, match="Circular"):
        json_layout.dumps({"a": loop})


def test_matrix_one_row_a_line():
    text = json_layout.dumps({"mounting": MOUNTING, "n": 1})
    assert text == """{
  "mounting": [
    [0.7071067811865476, 0, -0.7071067811865475],
    [0, -1, 0],
    [-0.7071067811865475, 0, -0.7071067811865476]
  ],
  "n": 1
}"""
    # a small matrix too, though it would fit on one line
    assert json_layout.dumps([[1, 0, 0], [0, -1, 0], [0, 0, -1]]) == \
        "[\n  [1, 0, 0],\n  [0, -1, 0],\n  [0, 0, -1]\n]"


def test_long_list_one_item_a_line():
    numbers = [i + 0.5 for i in range(40)]
    text = json_layout.dumps({"values": numbers})
    assert text == json.dumps({"values": numbers}, indent=2)  # as before: 40 lines
    assert max(len(line) for line in text.splitlines()) < 20
    long_ids = ["image_%030d" % i for i in range(3)]  # long strings: not squeezed either
    assert json_layout.dumps(long_ids) == json.dumps(long_ids, indent=2)


def test_the_width_is_the_whole_line():
    # '  "k": [' + items + ']' + ',' : 88 characters exactly fits, 89 does not
    def line(n_chars: int, comma: bool) -> dict:
        width_of_items = n_chars - len('  "k": []') - comma
        ones = (width_of_items - 10) // 3  # "1, " each, then one number of 10-12 digits
        items = [1] * ones + [int("9" * (width_of_items - 3 * ones))]
        return {"k": items, "z": 0} if comma else {"k": items}

    for comma in (False, True):
        fits = json_layout.dumps(line(88, comma)).splitlines()[1]
        assert len(fits) == 88 and fits.startswith('  "k": [1, 1, ')
        assert json_layout.dumps(line(89, comma)).splitlines()[1] == '  "k": ['


def test_short_lists_of_strings_and_numbers_on_one_line():
    obj = {"disabled": ["3", "7", "12"], "lever": [0.05, -0.02, 0.25],
           "mixed": [1, "a"], "paths": ["/data/flight/at_eo_final_version.txt"]}
    assert json_layout.dumps(obj).splitlines() == [
        "{",
        '  "disabled": ["3", "7", "12"],',
        '  "lever": [0.05, -0.02, 0.25],',
        '  "mixed": [', "    1,", '    "a"', "  ],",  # neither numbers nor strings
        '  "paths": [', '    "/data/flight/at_eo_final_version.txt"', "  ]",  # long
        "}"]


# ---- the project file ----------------------------------------------------------
def _project(tmp_path, **extra) -> Project:
    p = tmp_path / "p.dgcal"
    p.write_text(json.dumps(dict(MINIMAL, **extra), indent=2), encoding="utf-8")
    return Project.load(p)


def test_saved_project_has_the_matrix_as_three_lines(tmp_path):
    project = _project(tmp_path, mounting=MOUNTING,
                       lever_arm={"gnss_antenna_m": [-0.3, 0.1, -1.55]})
    for strip in ("3", "12", "7"):
        project.set_strip_enabled(strip, False)
    project.save()
    lines = (tmp_path / "p.dgcal").read_text(encoding="utf-8").splitlines()
    i = lines.index('  "mounting": [')
    assert lines[i:i + 5] == ['  "mounting": [',
                              "    [0.7071067811865476, 0, -0.7071067811865475],",
                              "    [0, -1, 0],",
                              "    [-0.7071067811865475, 0, -0.7071067811865476]",
                              "  ],"]
    assert '    "gnss_antenna_m": [-0.3, 0.1, -1.55]' in lines
    assert '    "disabled": ["3", "12", "7"]' in lines


def test_a_sample_saved_has_its_matrix_as_three_lines(tmp_path):
    project = Project.load(SAMPLES / "oeepe_c1_5000" / "project.dgcal")  # one line there
    project.save(tmp_path / "p.dgcal")
    text = (tmp_path / "p.dgcal").read_text(encoding="utf-8")
    assert """
  "mounting": [
    [1, 0, 0],
    [0, -1, 0],
    [0, 0, -1]
  ],
  "lever_arm": {
    "gnss_antenna_m": [-0.3, 0.1, -1.55],
    "camera_m": [0.05, -0.02, 0.25]
  },
""" in text
    assert exact(text) == exact(json.dumps(project.data))


def test_saved_project_keeps_a_long_list_one_id_a_line(tmp_path):
    project = _project(tmp_path)
    ids = [f"{i:05d}" for i in range(40)]
    for image in ids:
        project.set_image_override(image, "exclude")
    project.save()
    lines = (tmp_path / "p.dgcal").read_text(encoding="utf-8").splitlines()
    assert max(len(line) for line in lines) <= json_layout.WIDTH
    i = lines.index('    "exclude": [')
    assert lines[i + 1:i + 41] == [f'      "{x}",' for x in ids[:-1]] + [f'      "{ids[-1]}"']


def test_project_saved_then_loaded_is_the_same(tmp_path):
    project = _project(tmp_path, name="Flug 2001 – Nord/Süd", mounting=MOUNTING,
                       lever_arm={"gnss_antenna_m": [-0.3, 0.1, -1.55],
                                  "camera_m": [1e-17, -0.0, 0.1]},
                       notes="ü\nline two", outliers={"k": 3.0})
    project.set_strip_enabled("3", False)
    project.set_image_override("00012", "include")
    project.save()
    path = tmp_path / "p.dgcal"
    text = path.read_text(encoding="utf-8")
    again = Project.load(path)
    assert exact(json.dumps(again.data)) == exact(json.dumps(project.data))
    assert again.to_json() == text  # saving again changes nothing
    assert again.source_sha256 == project.source_sha256
    assert "Süd" in text and "–" in text  # ensure_ascii=False, as before
