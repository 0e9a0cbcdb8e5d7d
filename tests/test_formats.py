"""The table of formats (dgcalib_gui.io.formats) and what reads it.

Table-driven: every text format and variant of the table is written with the
first accepted header name of each role and read back by its reader; every swap
of two columns' header names is refused with one line, and the ``columns``
mapping the message proposes reads the swapped file into the same values. A
format added to the table gets these tests by being added.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dgcalib_gui.errors import InputError
from dgcalib_gui.io import formats, sbet
from dgcalib_gui.io.at_readers import read_at
from dgcalib_gui.io.navigation_readers import read_navigation
from dgcalib_gui.io.trajectory import read_events, read_trajectory_text

REPO = Path(__file__).resolve().parents[1]

#: Two rows of values per role (in the file's units).
VALUES = {
    "image_id": ("IMG_1", "IMG_2"), "time": ("300000.5", "300001.5"),
    "x": ("500000.25", "500100.5"), "y": ("6600000.75", "6600010.25"), "z": ("900.5", "901.25"),
    "omega": ("1.5", "-0.25"), "phi": ("-2.25", "0.75"), "kappa": ("91.5", "271.25"),
    "easting": ("500000.25", "500100.5"), "northing": ("6600000.75", "6600010.25"),
    "latitude": ("59.25", "59.2625"), "longitude": ("10.95", "10.9625"),
    "height": ("900.5", "901.25"), "roll": ("0.5", "-0.75"), "pitch": ("-1.25", "1.5"),
    "heading": ("359.5", "179.25"), "strip": ("s1", "s2"),
}
TEXT_CASES = [(f.name, v) for f in formats.FORMATS.values() if f.layouts for v in f.variants]


def read(name: str, variant: str, path: Path, columns=None):
    """The reader of the format, called as the loader calls it."""
    kind = formats.get(name).kind
    geographic = variant == formats.GEOGRAPHIC
    if kind == formats.AT:
        return read_at(path, format=name, columns=columns)
    if name == "trajectory-text":
        return read_trajectory_text(path, columns=columns, geographic=geographic)
    if kind == formats.NAVIGATION:
        return read_navigation(path, format=name, columns=columns, geographic=geographic)
    assert kind == formats.EVENTS and columns is None
    return read_events(path)


def numbers(rec) -> np.ndarray:
    """Every number a reader gave, as one array (to compare two readings)."""
    parts = [np.asarray(v, float).ravel() for k, v in sorted(vars(rec).items())
             if isinstance(v, np.ndarray) and v.dtype.kind == "f"]
    return np.concatenate(parts)


def write_table(path: Path, names: list[str], roles: tuple[str, ...]) -> Path:
    rows = [" ".join(VALUES[r][k] for r in roles) for k in range(2)]
    path.write_text(" ".join(names) + "\n" + "\n".join(rows) + "\n")
    return path


# ------------------------------------------------------------------ the table


def test_kinds_and_constants():
    assert formats.AT_FORMATS == ("opk", "metashape-opk", "pix4d", "opensfm", "odm-shots")
    assert formats.PER_IMAGE_NAVIGATION_FORMATS == ("text", "dji-images", "metashape-reference",
                                                    "odm-images-json")
    assert formats.TRAJECTORY_FORMATS == ("sbet", "trajectory-text")
    assert formats.NAVIGATION_FORMATS == ("text", "dji-images", "metashape-reference", "sbet",
                                          "trajectory-text", "odm-images-json")
    assert formats.EVENTS_FORMATS == ("events",)
    assert {f.kind for f in formats.FORMATS.values()} <= set(formats.KINDS)
    for f in formats.FORMATS.values():
        assert f.description and "\n" not in f.description
        assert formats.description(f.name) == f.description
        assert callable(formats.reader(f.name))
        for roles in f.layouts.values():
            assert set(roles) <= set(formats.ROLES) and len(set(roles)) == len(roles)
    with pytest.raises(KeyError, match="known formats: opk"):
        formats.get("bingo")


def test_columns_roles_for_the_project_validation():
    assert formats.column_roles("opk") == ("image_id", "x", "y", "z", "omega", "phi", "kappa",
                                           "camera")
    assert set(formats.column_roles("text")) == {
        "image_id", "time", "easting", "northing", "latitude", "longitude", "height", "roll",
        "pitch", "heading", "strip", "x", "y", "z"}
    assert formats.required_roles("text", geographic=True) == (
        "image_id", "latitude", "longitude", "height", "roll", "pitch", "heading")
    assert formats.required_roles("trajectory-text") == (
        "time", "easting", "northing", "height", "roll", "pitch", "heading")
    assert formats.column_roles("sbet") == ()


def test_sbet_record_layout_comes_from_the_table():
    assert sbet.SBET_FIELDS == tuple(n for n, _ in formats.get("sbet").binary)
    assert len(sbet.SBET_FIELDS) == 17 and sbet.SBET_DTYPE.itemsize == 136
    assert sbet.SBET_FIELDS[9:11] == ("platform_heading", "wander_angle")


def test_height_units():
    assert formats.HEIGHT_UNITS["us-ft"].metres == pytest.approx(0.3048006096012192, abs=1e-16)
    assert formats.HEIGHT_UNITS["ft"].metres == 0.3048
    assert formats.height_unit(None) is formats.METRE
    with pytest.raises(ValueError, match="known units: m, ft, us-ft"):
        formats.height_unit("yd")


@pytest.mark.parametrize(("name", "expected"), [
    ("Omega_(deg)", ("omega", "deg")), ("X/Easting", ("x/easting", None)),
    ("#Label", ("label", None)), ("Z (ft)", ("z", "ft")), ("lat_deg", ("lat", "deg")),
    ("image_id", ("imageid", None)), ("Error_(m)", ("error", "m")), ("'kappa'", ("kappa", None)),
    ("time_s", ("time", "s")), ("heading [rad]", ("heading", "rad")), ("x_est", ("xest", None)),
    ("GimbalYawDegree", ("gimbalyawdegree", None)), ("Cameras (2)", ("cameras", None)),
])
def test_normalise(name, expected):
    assert formats.normalise(name) == expected


def test_no_name_fits_two_roles_of_one_layout():
    """Else a swap of those two columns would be read silently."""
    allowed = {frozenset({"height", "heading"}): {"h"},
               frozenset({"latitude", "longitude"}): {"x", "y"}}
    for f in formats.FORMATS.values():
        for roles in f.layouts.values():
            for i, a in enumerate(roles):
                for b in roles[i + 1:]:
                    na = {formats.normalise(h)[0] for h in formats.ROLES[a].headers}
                    nb = {formats.normalise(h)[0] for h in formats.ROLES[b].headers}
                    assert na & nb <= allowed.get(frozenset({a, b}), set()), (f.name, a, b)


def test_module_imports_neither_numpy_nor_pyproj():
    code = ("import sys, dgcalib_gui.io.formats\n"
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'numpy', 'pyproj'}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "[]"


def test_docs_formats_md_is_generated_from_the_table():
    committed = (REPO / "docs" / "formats.md").read_text(encoding="utf-8")
    assert committed == formats.markdown()
    out = subprocess.run([sys.executable, "-m", "dgcalib_gui.io.formats"], capture_output=True,
                         text=True, check=True, cwd=REPO)
    assert out.stdout == committed
    for f in formats.FORMATS.values():
        assert f"## `{f.name}` ({f.kind})" in committed and f.description in committed


# --------------------------------------------------- every format, every variant


@pytest.mark.parametrize("name", [f.name for f in formats.FORMATS.values() if f.layouts])
def test_example_of_the_table_is_read_by_its_reader(tmp_path, name):
    fmt = formats.get(name)
    geographic = "latitude" in fmt.example.splitlines()[0]
    path = tmp_path / "example.txt"
    path.write_text(fmt.example + "\n")
    rec = read(name, fmt.variant_of(geographic), path)
    assert len(rec.time_s if hasattr(rec, "time_s") else rec.image_id) >= 1


@pytest.mark.parametrize(("name", "variant"), TEXT_CASES)
def test_canonical_header_reads_and_every_swap_is_refused(tmp_path, name, variant):
    fmt = formats.get(name)
    roles = fmt.layout(variant)
    names = [formats.ROLES[r].headers[0] for r in roles]
    good = read(name, variant, write_table(tmp_path / "good.txt", names, roles))
    ref = numbers(good)
    for i in range(len(roles)):
        for j in range(i + 1, len(roles)):
            swapped = list(names)
            swapped[i], swapped[j] = swapped[j], swapped[i]
            order = list(roles)
            order[i], order[j] = order[j], order[i]  # the values move with their names
            path = write_table(tmp_path / f"swap_{i}_{j}.txt", swapped, tuple(order))
            with pytest.raises(InputError) as exc:
                read(name, variant, path)
            text = str(exc.value)
            # (one-letter names are not refused outside AT files: one of the pair may be)
            assert "\n" not in text and text.startswith((f"{path}:1: header names ",
                                                         f"{path}:1: header name "))
            assert f"{names[j]} {names[i]}" in text or f"{names[i]}" in text
            found = re.search(r"columns (\{.*?\}) reads it", text)
            if fmt.kind != formats.EVENTS:
                assert found, text
            if found:  # the mapping the message proposes reads the file right
                mapping = json.loads(found.group(1))
                got = read(name, variant, path, columns=mapping)
                np.testing.assert_array_equal(numbers(got), ref)


def test_the_project_validation_accepts_the_table_s_formats_and_roles():
    from dgcalib_gui.io.project import Project

    def validate(at=None, navigation=None):
        d = {"dgcalib_project": 1, "crs": "EPSG:32632",
             "at": {"path": "at.txt", **(at or {})},
             "navigation": {"path": "nav.txt", **(navigation or {})}}
        Project(d).validate()

    for name in formats.AT_FORMATS:
        if formats.get(name).fixed:  # JSON files: no columns; opensfm states its frame
            validate(at={"format": name, "frame": "grid"})
            continue
        validate(at={"format": name, "columns": {r: i for i, r in  # camera: a rig's
                                                 enumerate(formats.column_roles(name))
                                                 if r != "camera"}})
    for name in formats.NAVIGATION_FORMATS:
        nav = {"format": name}
        if name in formats.TRAJECTORY_FORMATS:
            nav["events"] = "events.txt"
        if name == "sbet" or formats.get(name).json_fields:
            nav["crs"] = "EPSG:4979"
        validate(navigation=nav)
    validate(navigation={"columns": {r: i for i, r in enumerate(formats.column_roles("text"))
                                     if r not in ("x", "y", "z", "latitude", "longitude")}})
    for key in formats.HEIGHT_UNITS:
        validate(at={"height_unit": key}, navigation={"height_unit": key})
    with pytest.raises(InputError, match="at.format"):
        validate(at={"format": "bingo"})
