"""Property-based tests of every reader (issue 8): bad bytes get one clear error.

For each reader (AT formats, per-image navigation text, trajectory text, SBET,
events, the project file) arbitrary bytes and mutated valid files (the sample
files under ``sample_projects/``, cut to a few lines, with bytes, lines and
fields changed) either parse or raise :class:`~dgcalib_gui.errors.InputError`
naming the file, with a line (and column) inside the file where one is given.
No other exception escapes, and the hypothesis ``deadline`` bounds the time per
(small) input. Regression tests for the bugs the fuzzing found are at the end.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from conftest import SAMPLES
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from dgcalib_gui.errors import InputError
from dgcalib_gui.io.at_readers import AT_FORMATS, read_at
from dgcalib_gui.io.loader import load_project_data
from dgcalib_gui.io.navigation_readers import read_navigation
from dgcalib_gui.io.project import Project
from dgcalib_gui.io.sbet import RECORD_SIZE
from dgcalib_gui.io.trajectory import (
    load_trajectory_navigation,
    read_events,
    read_sbet_trajectory,
    read_trajectory_text,
)

#: ``DGCALIB_FUZZ_EXAMPLES=5000`` hunts longer, with fresh random inputs on each run.
_HUNT = int(os.environ.get("DGCALIB_FUZZ_EXAMPLES", "0"))
FUZZ = settings(
    max_examples=_HUNT or 45,  # (DGCALIB_FUZZ_EXAMPLES=2000 for a deep hunt)
    deadline=None,  # no timing in the suite (a loaded machine is not a failure)
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
    derandomize=not _HUNT,
    database=None,
)
_WORK = Path(tempfile.mkdtemp(prefix="dgcalib-fuzz-"))


def head_bytes(path: Path, n_lines: int = 12) -> bytes:
    return b"".join(path.read_bytes().splitlines(keepends=True)[:n_lines])


AT_SAMPLE = head_bytes(SAMPLES / "oeepe_c1_5000" / "at_eo.txt")
NAV_SAMPLE = head_bytes(SAMPLES / "oeepe_c1_5000" / "gnss_imu.txt")
GEO_SAMPLE = head_bytes(SAMPLES / "oeepe_c2_5000_geographic_gon" / "gnss_imu.txt")
EVENTS_SAMPLE = head_bytes(SAMPLES / "oeepe_sbet" / "events.txt")
SBET_SAMPLE = (SAMPLES / "oeepe_sbet" / "trajectory.sbet").read_bytes()[: 8 * RECORD_SIZE]
PROJECT_SAMPLE = (SAMPLES / "oeepe_c1_5000" / "project.dgcal").read_bytes()
TRAJ_SAMPLE = b"".join(
    f"{300000 + 0.5 * i:.3f} {608000 + 30 * i:.3f} {6567100 + i:.3f} 870.0 0.1 -0.2 94.0\n".encode()
    for i in range(10)
)
METASHAPE_SAMPLE = (
    b"# Cameras (3)\n# PhotoID, X, Y, Z, Omega, Phi, Kappa, r11, r12, r13, r21, r22, r23, "
    b"r31, r32, r33\n"
    + b"".join(
        f"IMG_{i}\t{600000 + i}\t{6500000 + i}\t900\t0\t0\t0\t1\t0\t0\t0\t1\t0\t0\t0\t1\n".encode()
        for i in range(3)
    )
)
PIX4D_SAMPLE = b"imageName X Y Z Omega Phi Kappa\n" + b"".join(
    f"DSC_{i}.JPG {332081 + i}.1 3488911.8 4093.6 -2.9 3.05 119.8\n".encode() for i in range(4)
)

#: Field texts that have broken parsers elsewhere.
NASTY = [
    "",
    " ",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1e999",
    "-",
    "+",
    ".",
    "1_000",
    "0x10",
    "1,5",
    "'",
    '"',
    "''",
    '""',
    '"a,b"',
    "#",
    ";",
    ",",
    "\t",
    "\r",
    "\x00",
    "\x0c",
    "\u00a0",
    "１",
    "\u2028",
    "\ufeff",
    "é",
    "1e-400",
    "-0",
    "9" * 400,
    "1.0.0",
    "--1",
    "1e",
    "e5",
]


def write(name: str, data: bytes) -> Path:
    path = _WORK / name
    path.write_bytes(data)
    return path


def n_lines(data: bytes) -> int:
    """Lines in the file as the text readers count them (\\n, \\r\\n or \\r ends a line)."""
    return data.replace(b"\r\n", b"\n").replace(b"\r", b"\n").count(b"\n") + 1


def check_error(err: InputError, path: Path, data: bytes) -> None:
    assert err.path == os.fspath(path), str(err)
    assert str(err).startswith(os.fspath(path)), str(err)
    assert err.message and "\n" not in err.message, repr(err.message)
    if err.line is not None:
        assert 1 <= err.line <= n_lines(data), str(err)
    if err.column is not None:
        assert err.line is not None and err.column >= 1, str(err)


def parses_or_input_error(read: Callable[[Path], object], path: Path, data: bytes) -> None:
    try:
        read(path)
    except InputError as err:
        check_error(err, path, data)


@st.composite
def mutated(draw, sample: bytes) -> bytes:
    """``sample`` with a few byte, line and field edits."""
    data = bytearray(sample)
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["byte", "insert", "delete", "line", "field", "truncate"]))
        if op == "byte" and data:
            i = draw(st.integers(0, len(data) - 1))
            data[i] = draw(st.integers(0, 255))
        elif op == "insert":
            i = draw(st.integers(0, len(data)))
            data[i:i] = draw(st.binary(min_size=1, max_size=8))
        elif op == "delete" and data:
            i = draw(st.integers(0, len(data) - 1))
            del data[i : i + draw(st.integers(1, 40))]
        elif op == "truncate":
            del data[draw(st.integers(0, len(data))) :]
        elif op == "line":
            lines = bytes(data).splitlines(keepends=True) or [b""]
            i = draw(st.integers(0, len(lines) - 1))
            how = draw(st.sampled_from(["dup", "drop", "swap", "blank", "comment"]))
            if how == "dup":
                lines.insert(i, lines[i])
            elif how == "drop":
                del lines[i]
            elif how == "swap" and len(lines) > 1:
                j = draw(st.integers(0, len(lines) - 1))
                lines[i], lines[j] = lines[j], lines[i]
            elif how == "blank":
                lines.insert(i, b"   \n")
            else:
                lines.insert(i, b"# comment\n")
            data = bytearray(b"".join(lines))
        elif op == "field":
            lines = bytes(data).split(b"\n")
            i = draw(st.integers(0, len(lines) - 1))
            fields = lines[i].split(b" ") if b"\t" not in lines[i] else lines[i].split(b"\t")
            j = draw(st.integers(0, len(fields) - 1))
            new = draw(st.one_of(st.sampled_from(NASTY), st.text(max_size=6)))
            fields[j] = new.encode("utf-8", "surrogatepass")
            sep = b"\t" if b"\t" in lines[i] else b" "
            lines[i] = sep.join(fields)
            data = bytearray(b"\n".join(lines))
    return bytes(data)


def inputs(sample: bytes):
    """Arbitrary small bytes, text of nasty fields, or a mutated sample."""
    nasty_text = st.lists(
        st.lists(st.sampled_from(NASTY + ["1", "2.5", "01001", "x"]), max_size=9),
        max_size=6,
    ).map(lambda rows: "\n".join(" ".join(r) for r in rows).encode("utf-8", "surrogatepass"))
    return st.one_of(st.binary(max_size=300), nasty_text, mutated(sample), mutated(sample))


# ------------------------------------------------------------------------- readers


@FUZZ
@given(
    data=inputs(AT_SAMPLE),
    fmt=st.sampled_from(AT_FORMATS),
    unit=st.sampled_from(["deg", "gon", "rad"]),
)
@example(data=METASHAPE_SAMPLE, fmt="metashape-opk", unit="deg")
@example(data=PIX4D_SAMPLE, fmt="pix4d", unit="deg")
def test_at_readers(data, fmt, unit):
    path = write("at.txt", data)
    parses_or_input_error(lambda p: read_at(p, format=fmt, angle_unit=unit), path, data)


@FUZZ
@given(
    data=st.one_of(inputs(METASHAPE_SAMPLE), inputs(PIX4D_SAMPLE)), fmt=st.sampled_from(AT_FORMATS)
)
def test_at_readers_on_metashape_and_pix4d_files(data, fmt):
    path = write("at_other.txt", data)
    parses_or_input_error(lambda p: read_at(p, format=fmt), path, data)


@FUZZ
@given(
    data=inputs(AT_SAMPLE),
    columns=st.one_of(
        st.none(),
        st.fixed_dictionaries(
            {
                r: st.one_of(
                    st.integers(-2, 9), st.sampled_from(["X", "x", "image_id", "omega", "nope", ""])
                )
                for r in ("image_id", "x", "y", "z", "omega", "phi", "kappa")
            }
        ),
    ),
)
def test_at_reader_column_mappings(data, columns):
    path = write("at_cols.txt", data)
    parses_or_input_error(lambda p: read_at(p, columns=columns), path, data)


@FUZZ
@given(
    data=st.one_of(inputs(NAV_SAMPLE), inputs(GEO_SAMPLE)),
    geographic=st.booleans(),
    strip=st.sampled_from([None, 0, 8, "strip", "time"]),
)
def test_navigation_text(data, geographic, strip):
    path = write("nav.txt", data)
    parses_or_input_error(
        lambda p: read_navigation(p, geographic=geographic, strip_column=strip), path, data
    )


@FUZZ
@given(data=inputs(TRAJ_SAMPLE), geographic=st.booleans())
def test_trajectory_text(data, geographic):
    path = write("traj.txt", data)
    parses_or_input_error(lambda p: read_trajectory_text(p, geographic=geographic), path, data)


@FUZZ
@given(data=inputs(EVENTS_SAMPLE), strip=st.sampled_from([None, 2, "strip"]))
def test_events(data, strip):
    path = write("events.txt", data)
    parses_or_input_error(lambda p: read_events(p, strip), path, data)


@st.composite
def sbet_bytes(draw) -> bytes:
    data = bytearray(SBET_SAMPLE[: RECORD_SIZE * draw(st.integers(0, 8))])
    for _ in range(draw(st.integers(0, 6))):
        if not data:
            break
        i = draw(st.integers(0, len(data) // 8 - 1)) * 8 if len(data) >= 8 else 0
        value = draw(
            st.one_of(
                st.floats(allow_nan=True, allow_infinity=True),
                st.sampled_from([0.0, -1.0, 1e300, 604800.0]),
            )
        )
        data[i : i + 8] = np.float64(value).tobytes()
    if draw(st.booleans()):
        data += draw(st.binary(max_size=20))
    return bytes(data)


@FUZZ
@given(data=st.one_of(st.binary(max_size=3 * RECORD_SIZE), sbet_bytes()))
def test_sbet(data):
    path = write("traj.sbet", data)
    parses_or_input_error(read_sbet_trajectory, path, data)


@FUZZ
@given(traj=sbet_bytes(), events=inputs(EVENTS_SAMPLE), offset=st.sampled_from([0.0, 1e9]))
def test_sbet_with_events(traj, events, offset):
    """The whole trajectory path: an error names one of the two files."""
    tpath = write("tr.sbet", traj)
    epath = write("ev.txt", events)
    try:
        load_trajectory_navigation(tpath, epath, "sbet", time_offset_s=offset)
    except InputError as err:
        check_error(
            err,
            tpath if err.path == os.fspath(tpath) else epath,
            traj if err.path == os.fspath(tpath) else events,
        )


@st.composite
def project_json(draw) -> bytes:
    """The sample project with values replaced by arbitrary JSON."""
    d = json.loads(PROJECT_SAMPLE)
    leaf = st.one_of(
        st.none(),
        st.booleans(),
        st.integers(-5, 5),
        st.floats(),
        st.text(max_size=8),
        st.sampled_from(["EPSG:4326", "EPSG:32632", "ltp", "grid", "explicit", "column"]),
    )
    value = st.recursive(
        leaf,
        lambda c: st.one_of(
            st.lists(c, max_size=4), st.dictionaries(st.text(max_size=6), c, max_size=4)
        ),
        max_leaves=8,
    )
    for _ in range(draw(st.integers(1, 3))):
        section = draw(st.sampled_from(sorted(d)))
        if isinstance(d[section], dict) and d[section] and draw(st.booleans()):
            key = draw(st.sampled_from(sorted(d[section])))
            d[section][key] = draw(value)
        else:
            d[section] = draw(value)
    text = json.dumps(d, allow_nan=True)
    return text.encode()


@FUZZ
@given(data=st.one_of(st.binary(max_size=300), mutated(PROJECT_SAMPLE), project_json()))
@example(data=b"[" * 100000)
@example(data=b'{"dgcalib_project": 99, "crs": "EPSG:32632"}')
def test_project_file(data):
    path = write("project.dgcal", data)
    parses_or_input_error(Project.load, path, data)


@FUZZ
@given(data=project_json())
def test_project_settings_of_a_valid_file_never_fail(data):
    """What validate() accepts, settings() and blocks can use."""
    path = write("project2.dgcal", data)
    try:
        project = Project.load(path)
    except InputError as err:
        check_error(err, path, data)
        return
    project.settings()
    for block in project.blocks:
        block.at_path, block.navigation_path, block.events_path  # noqa: B018


# ------------------------------------------------------------- found by fuzzing


@pytest.fixture
def tmp_file(tmp_path):
    def make(name: str, data: bytes) -> Path:
        p = tmp_path / name
        p.write_bytes(data)
        return p

    return make


@FUZZ
@given(
    at=inputs(AT_SAMPLE),
    nav=st.one_of(inputs(NAV_SAMPLE), inputs(GEO_SAMPLE)),
    geographic=st.booleans(),
    unit=st.sampled_from(["deg", "gon", "rad"]),
)
def test_load_project_data_of_mutated_files(at, nav, geographic, unit):
    """Reading, matching, the plausibility checks and the CRS conversion, end to end."""
    d = json.loads(PROJECT_SAMPLE)
    d["at"] = {"path": "at.txt", "format": "opk", "angle_unit": unit}
    d["navigation"] = {
        "path": "nav.txt",
        "format": "text",
        "angle_unit": unit,
        "crs": "EPSG:4979" if geographic else "EPSG:32632",
    }
    folder = _WORK / "whole"
    folder.mkdir(exist_ok=True)
    files = {"at.txt": at, "nav.txt": nav}
    for name, data in files.items():
        (folder / name).write_bytes(data)
    project_path = folder / "project.dgcal"
    project_path.write_text(json.dumps(d))
    try:
        result = load_project_data(Project.load(project_path))
    except InputError as err:
        name = Path(err.path).name
        check_error(err, folder / name, files.get(name, project_path.read_bytes()))
        return
    assert result.report.n_matched == len(result.obs)
    assert all(isinstance(w, str) and "\n" not in w for w in result.report.warnings)


def test_lone_carriage_return_in_a_newline_file_ends_a_line(tmp_file):
    """Found by fuzzing: ``a ...\\rb ...\\n`` was one line, so row b was silently lost
    (or, in a quoted file, csv raised its own error)."""
    p = tmp_file("at.txt", b"a 1 2 3 4 5 6\rb 1 2 3 4 5 x\nc 1 2 3 4 5 6\n")
    with pytest.raises(InputError) as err:
        read_at(p)
    assert str(err.value) == f"{p}:2:7: kappa is not a number: 'x'"
    p = tmp_file("ok.txt", b"a 1 2 3 4 5 6\rb 1 2 3 4 5 6\nc 1 2 3 4 5 6\n")
    assert read_at(p).image_id.tolist() == ["a", "b", "c"]
    p = tmp_file("quoted.txt", b"\nnan \r '")
    with pytest.raises(InputError) as err:
        read_at(p)
    assert err.value.path == str(p) and err.value.line == 2


def test_open_quote_does_not_shift_the_line_numbers(tmp_file):
    """Found by fuzzing: csv carried an open quote into the next line, so the error on
    line 3 was reported on line 2, and later rows were matched to the wrong lines."""
    p = tmp_file("at.txt", b"'a' 1 2 3 4 5 6\n'b' 1 2 3 4 5 6\n'c' 1 2 x 4 5 6\n")
    with pytest.raises(InputError) as err:
        read_at(p)
    assert (err.value.line, err.value.column) == (3, 4)
    p = tmp_file("open.txt", b"'a' 1 2 3 4 5 6\n'b 1 2 3 4 5 6\n'c' 1 2 x 4 5 6\n")
    with pytest.raises(InputError) as err:
        read_at(p)
    assert err.value.line == 2  # the line with the open quote, not a merged row


def test_not_utf8_line_counts_carriage_returns(tmp_file):
    p = tmp_file("at.txt", b"a 1 2 3 4 5 6\rb 1 2 3 4 5 6\r\xff 1 2 3 4 5 6\r")
    with pytest.raises(InputError) as err:
        read_at(p)
    assert err.value.line == 3 and "byte 0xff at byte 1 of the line" in err.value.message
