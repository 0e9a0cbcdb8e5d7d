"""The bulk (numpy) path of the text readers against the general path (issue 7).

``text_table.BULK = False`` reads every file the general way (str lines,
``numpy.loadtxt``, per-line splits). Every reader must give the same records,
bit for bit, or the same one-line error, on either path; and the bulk path must
really be taken on the plain files it is meant for.
"""

from __future__ import annotations

import math
import os
import re
import tempfile
from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from dgcalib_gui.core.stats import median_columns
from dgcalib_gui.errors import InputError
from dgcalib_gui.io import checks
from dgcalib_gui.io import text_table as tt
from dgcalib_gui.io.at_readers import read_at
from dgcalib_gui.io.loader import match
from dgcalib_gui.io.navigation_readers import read_navigation
from dgcalib_gui.io.text_columns import check_unique_ids, id_keys
from dgcalib_gui.io.trajectory import read_events, read_trajectory_text

#: ``DGCALIB_FAST_EXAMPLES=3000`` hunts longer, with fresh random inputs on each run; the
#: suite's fixed examples keep it within its time (``bench/README.md``).
_HUNT = int(os.environ.get("DGCALIB_FAST_EXAMPLES", "0"))
SETTINGS = settings(
    max_examples=_HUNT or 30,  # (DGCALIB_FAST_EXAMPLES=2000 for a deep hunt)
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
    derandomize=not _HUNT,
    database=None,
)
_WORK = Path(tempfile.mkdtemp(prefix="dgcalib-bulk-"))


def write(name: str, data: bytes | str) -> Path:
    path = _WORK / name
    path.write_bytes(data if isinstance(data, bytes) else data.encode("utf-8"))
    return path


def outcome(read: Callable[[], object]) -> tuple:
    """What a reader gives: every attribute (arrays as dtype, shape, bytes), or the error."""
    try:
        result = read()
    except InputError as err:
        return ("error", str(err))
    out = []
    for key, value in sorted(vars(result).items()):
        if isinstance(value, np.ndarray):
            out.append((key, value.dtype.str, value.shape, value.tobytes()))
        else:
            out.append((key, repr(value)))
    return ("ok", out)


def both(read: Callable[[], object]) -> tuple[tuple, tuple]:
    """(bulk outcome, general outcome)."""
    assert tt.BULK
    fast = outcome(read)
    tt.BULK = False
    try:
        slow = outcome(read)
    finally:
        tt.BULK = True
    return fast, slow


def table_outcome(path: Path, **kw) -> tuple:
    try:
        t = tt.read_table(path, **kw)
    except InputError as err:
        return ("error", str(err))
    columns = []
    for index in range(4):
        for allow_empty in (False, True):
            try:
                c = tt.str_column(t, index, "c", allow_empty=allow_empty)
                columns.append((c.dtype.str, c.tobytes()))
            except InputError as err:
                columns.append(str(err))
        try:
            c = tt.float_columns(t, {"a": index, "b": index + 1})
            columns.append(c.tobytes())
        except InputError as err:
            columns.append(str(err))
    return (
        "ok",
        columns,
        t.header,
        t.header_line,
        t.line.dtype.str,
        t.line.tolist(),
        t.separator,
        t.quote,
        [t.fields_of(r) for r in range(len(t))],
        [t.line_text(r) for r in range(len(t))],
        t.lines,
        t.rows(),
    )


def same_table(path: Path, **kw) -> tt.TextTable | None:
    fast = table_outcome(path, **kw)
    tt.BULK = False
    try:
        slow = table_outcome(path, **kw)
    finally:
        tt.BULK = True
    assert fast == slow
    return None


def readers(path: Path) -> list[Callable[[], object]]:
    return [
        lambda: read_at(path),
        lambda: read_at(path, format="pix4d"),
        lambda: read_at(path, format="metashape-opk"),
        lambda: read_at(path, columns={"image_id": 0, "x": 1, "y": 2, "z": 3, "omega": 4,
                                       "phi": 5, "kappa": 6}),
        lambda: read_navigation(path),
        lambda: read_navigation(path, strip_column=1),
        lambda: read_navigation(path, columns={"image_id": 0, "easting": 2, "northing": 3,
                                               "height": 4, "roll": 5, "pitch": 6,
                                               "heading": 7, "strip": 8}),
        lambda: read_trajectory_text(path),
        lambda: read_events(path),
        lambda: read_events(path, strip_column=2),
    ]


def assert_same_everywhere(path: Path) -> None:
    same_table(path, numeric_positions=range(1, 7))
    same_table(path, numeric_positions=[1], header=False)
    same_table(path, header=True)
    same_table(path, numeric_positions=range(1, 7), header_in_comment=True)
    for read in readers(path):
        fast, slow = both(read)
        assert fast == slow


# ------------------------------------------------------------------ examples

NAV_ROWS = [
    "0001001 300000.0000 588438.3161 6553816.9937 868.8313 0.645113 0.307114 91.989150",
    "0001002 300006.5714 588897.0699 6553820.1602 866.9284 -0.586549 0.663135 91.978917",
    "0001003 300013.1429 589357.5016 6553816.7271 866.4038 1.024525 -0.958901 192.019399",
]

TRICKY = {
    "plain": "\n".join(NAV_ROWS) + "\n",
    "comment header": "# image_id time X Y Z roll pitch heading\n" + "\n".join(NAV_ROWS) + "\n",
    "header": "id t x y z r p h\n" + "\n".join(NAV_ROWS),
    "crlf": "\r\n".join(["# c", *NAV_ROWS]) + "\r\n",
    "crlf no final": "\r\n".join(NAV_ROWS),
    "lone cr": "\r".join(NAV_ROWS) + "\r",
    "mixed cr": NAV_ROWS[0] + "\r\n" + NAV_ROWS[1] + "\r" + NAV_ROWS[2] + "\n",
    "bom": "\ufeff" + "\n".join(NAV_ROWS),
    "bom only": "\ufeff",
    "bom blank": "\ufeff\n",
    "bom comment": "\ufeff# c\n" + "\n".join(NAV_ROWS),
    "bom crlf": "\ufeff" + "\r\n".join(NAV_ROWS),
    "one byte": "5",
    "two bytes": "5\n",
    "utf-16": "\n".join(NAV_ROWS).encode("utf-16"),
    "leading blanks": "\n".join("   \t " + r for r in NAV_ROWS),
    "trailing blanks": "\n".join(r + " \t  " for r in NAV_ROWS),
    "blank lines": "\n\n  \n" + "\n \t\n".join(NAV_ROWS) + "\n\n\n",
    "indented comments": "  # one\n" + NAV_ROWS[0] + "\n\t# two\n" + "\n".join(NAV_ROWS[1:]),
    "tabs": "\n".join(r.replace(" ", "\t") for r in NAV_ROWS),
    "tabs and spaces": "\n".join(r.replace(" ", " \t ") for r in NAV_ROWS),
    "tab trailing empty": "\n".join(r.replace(" ", "\t") + "\t" for r in NAV_ROWS),
    "tabs crlf": "\r\n".join(r.replace(" ", "\t") for r in NAV_ROWS) + "\r\n",
    "tab trailing empty crlf": "\r\n".join(r.replace(" ", "\t") + "\t" for r in NAV_ROWS),
    "tab header crlf": "\r\n".join(["id\tt\tx\ty\tz\tr\tp\th"]
                                    + [r.replace(" ", "\t") for r in NAV_ROWS]),
    "tab empty id": "\n".join("\t" + r.split(" ", 1)[1].replace(" ", "\t") for r in NAV_ROWS),
    "tab blank id": "\n".join("  \t" + r.split(" ", 1)[1].replace(" ", "\t") for r in NAV_ROWS),
    "tab spaced id": "\n".join(" " + r.replace(" ", " \t", 1).replace(" ", "\t")
                                for r in NAV_ROWS),
    "semicolon empty id": "\n".join(";" + r.split(" ", 1)[1].replace(" ", ";") for r in NAV_ROWS),
    "semicolon id blanks": "\n".join(r.replace(" ", " x y ;", 1).replace(" ", ";")
                                      for r in NAV_ROWS),
    "comma long and empty ids": "\n".join(
        [",".join(["", *NAV_ROWS[0].split()[1:]]),
         ",".join(["ID_" + "9" * 30, *NAV_ROWS[1].split()[1:]]),
         NAV_ROWS[2].replace(" ", ",")]),
    "comma ids of 16": "\n".join(r.replace("0001", "ABCDEFGHIJ0001", 1).replace(" ", ",")
                                  for r in NAV_ROWS),
    "semicolon crlf": "\r\n".join(r.replace(" ", ";") for r in NAV_ROWS) + "\r\n",
    "tab blanks in fields": "\n".join(r.replace(" ", " \t  ") for r in NAV_ROWS),
    "semicolon": "\n".join(r.replace(" ", ";") for r in NAV_ROWS),
    "semicolon blanks": "\n".join("  " + r.replace(" ", " ; ") + " " for r in NAV_ROWS),
    "comma": "\n".join(r.replace(" ", ",") for r in NAV_ROWS),
    "comma blank id": " ,".join(["", ""]) + "\n".join(r.replace(" ", ",") for r in NAV_ROWS),
    "comma empty field": "\n".join(r.replace(" ", ",", 3).replace(" ", ",,", 1).replace(" ", ",")
                                   for r in NAV_ROWS),
    "comma trailing": "\n".join(r.replace(" ", ",") + "," for r in NAV_ROWS),
    "non-ascii id": "\n".join(NAV_ROWS).replace("0001002", "Zdjęcie_2"),
    "nbsp": "\n".join(NAV_ROWS).replace(" 300006", "\u00a0300006"),
    "quoted id": "\n".join(NAV_ROWS).replace("0001002", '"0001 002"'),
    "single quoted": "\n".join(NAV_ROWS).replace("0001002", "'0001002'"),
    "quote in comment": "# it's\n" + "\n".join(NAV_ROWS),
    "hash in data": "\n".join(NAV_ROWS).replace("0001002", "A#2"),
    "short row": "\n".join(NAV_ROWS[:2] + [NAV_ROWS[2].rsplit(" ", 2)[0]]),
    "long row": "\n".join(NAV_ROWS[:2] + [NAV_ROWS[2] + " 7 8 9"]),
    "duplicate": "\n".join(NAV_ROWS + [NAV_ROWS[0]]),
    "exponent": "\n".join(NAV_ROWS).replace("868.8313", "8.688313e2"),
    "repr floats": "\n".join(NAV_ROWS).replace("868.8313", "868.83130000000005"),
    "huge exponent": "\n".join(NAV_ROWS).replace("868.8313", "1e999"),
    "tiny exponent": "\n".join(NAV_ROWS).replace("868.8313", "1e-999"),
    "nan": "\n".join(NAV_ROWS).replace("868.8313", "nan"),
    "inf": "\n".join(NAV_ROWS).replace("0.645113", "-inf"),
    "underscore": "\n".join(NAV_ROWS).replace("868.8313", "868_8313"),
    "two dots": "\n".join(NAV_ROWS).replace("868.8313", "868.83.13"),
    "dot alone": "\n".join(NAV_ROWS).replace("868.8313", "."),
    "sign alone": "\n".join(NAV_ROWS).replace("868.8313", "-"),
    "plus": "\n".join(NAV_ROWS).replace("868.8313", "+868.8313"),
    "double sign": "\n".join(NAV_ROWS).replace("868.8313", "--868.8313"),
    "trailing dot": "\n".join(NAV_ROWS).replace("868.8313", "868."),
    "leading dot": "\n".join(NAV_ROWS).replace("0.645113", ".645113").replace("-0.5", "-.5"),
    "integers": "\n".join(NAV_ROWS).replace(".", ""),
    "zero": "\n".join(NAV_ROWS).replace("0.645113", "-0.000000"),
    "leading zeros": "\n".join(NAV_ROWS).replace("868.8313", "0000868.8313"),
    "16 chars": "\n".join(NAV_ROWS).replace("868.8313", "868.831312345678"),
    "17 chars": "\n".join(NAV_ROWS).replace("868.8313", "868.8313123456789"),
    "2**53": "\n".join(NAV_ROWS).replace("868.8313", "9007199254740992"),
    "2**53+1": "\n".join(NAV_ROWS).replace("868.8313", "9007199254740993"),
    "mantissa 2**53+1": "\n".join(NAV_ROWS).replace("868.8313", "900719925.4740993"),
    "many digits": "\n".join(NAV_ROWS).replace("868.8313", "0." + "1" * 30),
    "letters": "\n".join(NAV_ROWS).replace("868.8313", "868.8x13"),
    "slash": "\n".join(NAV_ROWS).replace("868.8313", "/868.8313"),
    "nul": "\n".join(NAV_ROWS).replace("868.8313", "868.8\x003"),
    "form feed": "\n".join(NAV_ROWS).replace(" 868.8313", "\x0c868.8313"),
    "del": "\n".join(NAV_ROWS).replace("0001002", "00\x7f1002"),
    "vertical tab": "\n".join(NAV_ROWS).replace(" 868", "\x0b868"),
    "x1c": "\n".join(NAV_ROWS).replace(" 868", "\x1c868"),
    "moving dot": "\n".join(NAV_ROWS).replace("91.978917", "919.78917"),
    "id only": "\n".join(r.split()[0] for r in NAV_ROWS),
    "one row": NAV_ROWS[0],
    "empty": "",
    "only comments": "# a\n# b\n",
    "only header": "id t x y z r p h\n",
    "comment between": NAV_ROWS[0] + "\n# between\n" + "\n".join(NAV_ROWS[1:]),
    "blank between": NAV_ROWS[0] + "\n\n   \n" + "\n".join(NAV_ROWS[1:]),
    "latitude": "\n".join(NAV_ROWS).replace("588438.3161", "59.123456789").replace(
        "6553816.9937", "10.98765432101"),
    "long id": "\n".join(NAV_ROWS).replace("0001002", "IMG_" + "x" * 300),
    "ids of two lengths": "\n".join(NAV_ROWS).replace("0001002", "12"),
}


@pytest.fixture(params=[None, 1, 2] if _HUNT else [None, 1])
def block_rows(request, monkeypatch) -> None:
    """The bulk path with its default block of rows, and with blocks of one row (every
    row a block boundary; DGCALIB_FAST_EXAMPLES hunts with blocks of 2 as well)."""
    if request.param is not None:
        monkeypatch.setattr(tt, "_CHUNK", request.param)


@pytest.mark.parametrize("name", sorted(TRICKY))
def test_tricky_files_same_on_both_paths(name: str, block_rows: None) -> None:
    assert_same_everywhere(write(f"tricky_{abs(hash(name))}.txt", TRICKY[name]))


@pytest.mark.parametrize("name", ["plain", "comment header", "header", "crlf", "bom",
                                  "leading blanks", "tabs", "semicolon blanks", "comma",
                                  "blank lines", "comment between", "hash in data",
                                  "trailing dot", "leading dot", "plus", "zero",
                                  "integers", "moving dot", "ids of two lengths",
                                  "exponent", "repr floats", "16 chars", "17 chars",
                                  "mantissa 2**53+1", "many digits", "latitude"])
def test_bulk_path_is_taken(name: str) -> None:
    path = write(f"taken_{abs(hash(name))}.txt", TRICKY[name])
    table = tt.read_table(path, numeric_positions=range(1, 8))
    assert table._bulk is not None
    assert tt._bulk_floats(table, list(range(1, 8))) is not None
    assert tt._bulk_strings(table, 0, False) is not None
    if name in ("integers", "mantissa 2**53+1"):  # read in bulk, then refused: no real file
        with pytest.raises(InputError, match="is beyond"):  # has such heights and angles
            read_navigation(path)
    else:
        read_navigation(path)
    nav = tt.read_table(path, numeric_positions=range(1, 8))
    tt.float_columns(nav, {f"c{i}": i for i in range(1, 8)})
    tt.str_column(nav, 0, "image_id")
    assert nav._lines is None  # no Python lines were made


@pytest.mark.parametrize("name", ["quoted id", "non-ascii id", "lone cr", "nul", "form feed",
                                  "empty", "only comments", "del", "quote in comment"])
def test_bulk_path_steps_aside(name: str) -> None:
    path = write(f"aside_{abs(hash(name))}.txt", TRICKY[name])
    data = path.read_bytes()
    buf = np.zeros(len(data) + 2 * tt._PAD, np.uint8)
    buf[tt._PAD : tt._PAD + len(data)] = np.frombuffer(data, np.uint8)
    assert tt._read_bulk(str(path), buf, len(data), range(1, 8), None, False) is None
    assert buf[tt._PAD : tt._PAD + len(data)].tobytes() == data  # left as read


def test_benchmark_like_file_is_read_in_bulk(tmp_path: Path) -> None:
    rng = np.random.default_rng(7)
    n = 5000
    ids = [f"{i:07d}" for i in range(1001, 1001 + n)]
    cols = [rng.uniform(-1, 1, n) * s for s in (1e6, 1e5, 1e6, 1e3, 5, 5, 360)]
    rows = [" ".join([ids[i]] + [f"{c[i]:.4f}" if j < 4 else f"{c[i]:.6f}"
                                 for j, c in enumerate(cols)]) for i in range(n)]
    path = write("bench_like.txt", "# image_id time X Y Z roll pitch heading\n"
                 + "\n".join(rows) + "\n")
    fast, slow = both(lambda: read_navigation(path))
    assert fast == slow and fast[0] == "ok"
    table = tt.read_table(path, numeric_positions=range(1, 8))
    ref = np.array([[float(x) for x in r.split()[1:]] for r in rows])
    got = tt._bulk_floats(table, list(range(1, 8)))
    assert got is not None and got.tobytes() == ref.tobytes()


# ----------------------------------------------------------------- the numbers


def bulk_numbers(texts: list[str], convert=None) -> np.ndarray | None:
    """_bulk_numbers (or ``convert``) of these fields, one per line of a bulk buffer."""
    data = "\n".join(texts).encode("ascii")
    u = np.full(len(data) + 2 * tt._PAD, tt._BLANK, np.uint8)
    u[tt._PAD : -tt._PAD] = np.frombuffer(data, np.uint8)
    lengths = np.array([len(t) for t in texts])
    s = tt._PAD + np.concatenate(([0], np.cumsum(lengths + 1)[:-1]))
    return (convert or tt._bulk_numbers)(u, s, s + lengths)


def plain_reference(texts: list[str]) -> np.ndarray | None:
    """float() of each, None when one is not a plain decimal the SWAR path takes."""
    out = []
    for t in texts:
        body = t[1:] if t[:1] in "+-" else t
        if not body or len(body) > 16 or body.count(".") > 1 or body == ".":
            return None
        if not all(c.isdigit() and c.isascii() or c == "." for c in body):
            return None
        if int(body.replace(".", "")) > 2**53:
            return None
        out.append(float(t))
    return np.array(out)


LITERAL = re.compile(r"[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?")


def reference(texts: list[str]) -> np.ndarray | None:
    """float() of each, None when one is not a decimal literal the bulk path takes."""
    if any(len(t) > tt._CAST_WIDTH or not LITERAL.fullmatch(t) for t in texts):
        return None
    return np.array([float(t) for t in texts])


DECIMAL = st.builds(
    lambda sign, a, b, dot: sign + a + ("." + b if dot else b),
    st.sampled_from(["", "", "-", "+"]),
    st.text("0123456789", max_size=10),
    st.text("0123456789", max_size=10),
    st.booleans(),
)
EXPONENT = st.builds(lambda m, e, sign, x: m + e + sign + x, DECIMAL, st.sampled_from("eE"),
                     st.sampled_from(["", "-", "+"]), st.text("0123456789", max_size=4))
FIELD = st.one_of(DECIMAL, EXPONENT, st.text("0123456789.+-eE_x/ ", min_size=1, max_size=18))


@SETTINGS
@given(st.lists(DECIMAL, min_size=1, max_size=40))
@example(["0.1", "-0.0", "9007199254740992", "900719925474099.2", ".5", "5.", "+7"])
@example(["123456789012345.6", "0.0000000000000001", "1234567890123456"])
@example(["1.5", "2.25", "-3.125"])  # one place for the dot
def test_plain_numbers_are_float(texts: list[str]) -> None:
    assert_same_bits(bulk_numbers(texts, tt._plain_numbers), plain_reference(texts))


def assert_same_bits(got, expected) -> None:
    """The numbers are the reference's, bit for bit (or both refuse: None)."""
    if expected is None:
        assert got is None
    else:
        assert got is not None and got.tobytes() == expected.tobytes()


@SETTINGS
@given(st.lists(st.one_of(DECIMAL, EXPONENT), min_size=1, max_size=40))
@example(["1e5", "1E+05", "-1.5e-3", ".5e1", "5.e2", "+7", "1e-400", "1e999", "-0"])
@example(["0.12345678901234567890123", "12345678901234567890", "4.9406564584124654e-324"])
@example(["588438.63250000002", "6553817.268100001", "-0.30290100000000003"])  # repr() floats
def test_bulk_numbers_are_float(texts: list[str]) -> None:
    assert_same_bits(bulk_numbers(texts), reference(texts))


@SETTINGS
@given(st.lists(FIELD, min_size=1, max_size=20))
@example(["1_0"])
@example(["nan"])
@example(["e5"])
@example(["1e"])
@example(["+e5"])
@example(["1e5e5"])
@example(["1e+-5"])
@example(["1.5.e3"])
@example(["1e5.0"])
@example(["+-1"])
@example(["1+2"])
@example(["0x10"])
@example(["."])
@example(["-."])
@example([".e5"])
def test_bulk_numbers_refuse_what_they_do_not_take(texts: list[str]) -> None:
    texts = [t for t in texts if t.strip() == t and " " not in t and t]
    if not texts:
        return
    assert_same_bits(bulk_numbers(texts), reference(texts))


def test_bulk_numbers_near_two_to_the_53() -> None:
    for text in ["9007199254740991", "9007199254740992", "9007199254740993", "9999999999999999",
                 "0.9007199254740993", "90071992547409.92", "-9007199254740992"]:
        plain = bulk_numbers([text], tt._plain_numbers)
        assert (plain is None) == (plain_reference([text]) is None), text
        got = bulk_numbers([text])
        assert got is not None and got[0] == float(text)
        assert math.copysign(1, got[0]) == math.copysign(1, float(text))


def test_numbers_as_loadtxt_reads_them() -> None:
    rng = np.random.default_rng(11)
    values = rng.normal(size=3000) * 10.0 ** rng.integers(-30, 30, 3000)
    texts = ([repr(float(v)) for v in values] + [f"{v:.17g}" for v in values]
             + [f"{v:.3e}" for v in values])
    expected = np.loadtxt(texts, ndmin=1)
    got = bulk_numbers(texts, tt._cast_numbers)
    assert got is not None and got.tobytes() == expected.tobytes()
    assert bulk_numbers(texts) is None  # mostly not plain: loadtxt is faster
    mixed = [f"{v:.6f}" for v in rng.normal(size=5000) * 100] + texts[:200]
    got = bulk_numbers(mixed)  # a few not plain: converted beside the plain ones
    assert got is not None and got.tobytes() == np.loadtxt(mixed, ndmin=1).tobytes()


# ---------------------------------------------------------- random whole files

BLANKS = st.sampled_from([" ", "  ", "\t", " \t", "   "])
ID = st.one_of(
    st.text("abcXYZ_0123456789-.", min_size=1, max_size=12),
    st.text("abcXYZ_0123456789-.", min_size=1, max_size=12),
    st.sampled_from(["0001", "01", "1", "IMG_0001.JPG", "Zdjęcie", "a#b", "\"q\"", "'q'",
                     "x y", "é", "１"]),
)
NUMBER = st.one_of(
    st.floats(-1e7, 1e7, allow_nan=False).map(lambda v: f"{v:.4f}"),
    st.floats(-400, 400, allow_nan=False).map(lambda v: f"{v:.6f}"),
    st.floats(-1e7, 1e7, allow_nan=False).map(repr),
    st.integers(-10**6, 10**6).map(str),
    st.sampled_from(["nan", "inf", "1e5", "-0", "+.5", "5.", ".", "-", "", "1_0", "0x1",
                     "1.2.3", "00012.5000", "1234567890.1234567"]),
)


@st.composite
def text_file(draw) -> bytes:
    n_rows = draw(st.integers(1, 6))
    n_cols = draw(st.integers(1, 10))
    sep = draw(st.sampled_from(["ws", "\t", ";", ","]))
    end = draw(st.sampled_from(["\n", "\r\n", "\r"]))
    lines = []
    if draw(st.booleans()):
        lines.append("# " + " ".join(["id", "t", "x", "y", "z", "r", "p", "h", "s"][:n_cols]))
    if draw(st.booleans()):
        names = ["id", "t", "x", "y", "z", "r", "p", "h", "s"][:n_cols]
        lines.append((" " if sep == "ws" else sep).join(names))
    for _ in range(n_rows):
        fields = [draw(ID)] + [draw(NUMBER) for _ in range(n_cols - 1)]
        if sep == "ws":
            row = draw(BLANKS).join(fields)
        else:
            pad = draw(st.sampled_from(["", "", " ", "\t"]))
            row = (pad + sep + pad).join(fields)
        if draw(st.integers(0, 4)) == 0:
            row = draw(BLANKS) + row
        if draw(st.integers(0, 4)) == 0:
            row = row + draw(BLANKS)
        lines.append(row)
        if draw(st.integers(0, 6)) == 0:
            lines.append(draw(st.sampled_from(["", "  ", "# note", "\t# x"])))
    text = end.join(lines) + (end if draw(st.booleans()) else "")
    if draw(st.integers(0, 8)) == 0:
        text = "\ufeff" + text
    data = text.encode("utf-8")
    if draw(st.integers(0, 5)) == 0 and data:  # one byte changed
        i = draw(st.integers(0, len(data) - 1))
        data = data[:i] + bytes([draw(st.integers(0, 255))]) + data[i + 1 :]
    return data


@SETTINGS
@given(text_file())
def test_random_files_same_on_both_paths(data: bytes) -> None:
    assert_same_everywhere(write("random.txt", data))


@settings(SETTINGS, max_examples=_HUNT or 25)
@given(text_file(), st.integers(1, 3))
def test_random_files_same_in_small_blocks(data: bytes, rows: int) -> None:
    default = tt._CHUNK
    tt._CHUNK = rows
    try:
        assert_same_everywhere(write("random_blocks.txt", data))
    finally:
        tt._CHUNK = default


# ------------------------------------------------------------ ids and matching


def test_unique_ids_by_keys() -> None:
    ids = np.array(["0001", "0002", "A", "0001 ", "b"])
    check_unique_ids("f", ids, np.arange(1, 6))  # '0001' and '0001 ' differ
    with pytest.raises(InputError, match=r"f:6: duplicate image id '0002' \(first on line 2\)"):
        check_unique_ids("f", np.r_[ids, ["0002"]], np.arange(1, 7))
    long_ids = np.array(["IMG_%08d.JPG" % i for i in range(20)] + ["IMG_00000003.JPG"])
    with pytest.raises(InputError, match="duplicate image id 'IMG_00000003.JPG'"):
        check_unique_ids("f", long_ids, np.arange(1, 22))
    check_unique_ids("f", np.array(["é", "e", "ę"]), np.arange(1, 4))
    with pytest.raises(InputError, match="duplicate image id 'ę'"):
        check_unique_ids("f", np.array(["é", "ę", "ę"]), np.arange(1, 4))


@SETTINGS
@given(st.lists(st.text(st.sampled_from(list("ab\x01 Z09é\xffę#")), min_size=1, max_size=10),
                min_size=1, max_size=40))
def test_id_keys_order_and_compare_as_the_ids(texts: list[str]) -> None:
    ids = np.array(texts)
    keys = id_keys(ids)
    if ids.dtype.itemsize // 4 > 8 or max(map(ord, "".join(texts))) > 255:
        assert keys is None
        return
    assert keys is not None and keys.dtype == np.uint64
    assert (np.argsort(ids, kind="stable") == np.argsort(keys, kind="stable")).all()
    assert ((ids[:, None] == ids[None, :]) == (keys[:, None] == keys[None, :])).all()


@SETTINGS
@given(st.sets(st.text("abc012", min_size=1, max_size=9), min_size=1, max_size=30),
       st.sets(st.text("abc012", min_size=1, max_size=9), min_size=1, max_size=30),
       st.randoms(use_true_random=False))
def test_match_by_keys_as_by_strings(a: set[str], b: set[str], rnd) -> None:
    a, b = sorted(a), sorted(b)
    rnd.shuffle(a)
    rnd.shuffle(b)
    at = SimpleNamespace(image_id=np.array(a))
    nav = SimpleNamespace(image_id=np.array(b))
    got = match(at, nav)
    _, ia, inav = np.intersect1d(at.image_id, nav.image_id, assume_unique=True,
                                 return_indices=True)
    order = np.argsort(ia, kind="stable")
    assert got[0].tolist() == ia[order].tolist() and got[1].tolist() == inav[order].tolist()
    assert got[2] == [x for x in a if x not in b] and got[3] == [x for x in b if x not in a]


@SETTINGS
@given(st.integers(1, 60), st.integers(0, 2**32 - 1))
def test_column_medians_are_numpys(n: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    values = rng.normal(size=(n, 2)) * 10.0 ** rng.integers(-3, 3)
    values[rng.random(values.shape) < 0.3] = 1.25
    assert median_columns(values).tobytes() == np.median(values, axis=0).tobytes()


@SETTINGS
@given(st.lists(st.one_of(st.floats(-1e4, 1e4), st.sampled_from(
    [0.0, -0.0, 180.0, -180.0, 360.0, 200.0, -200.0, 400.0, math.pi, -math.pi, 2 * math.pi,
     1e-300, 5e-324, np.nextafter(180.0, 0), np.nextafter(-180.0, 0), np.nextafter(180.0, 360)])),
    min_size=1, max_size=30), st.sampled_from(["deg", "gon", "rad"]))
def test_wrapped_is_the_mod_formula(values: list[float], unit: str) -> None:
    v = np.array(values)
    full = checks._FULL_TURN[unit]
    expected = -(np.mod(-v + full / 2.0, full) - full / 2.0)
    assert checks._wrapped(v, unit).tobytes() == expected.tobytes()


# ------------------------------------------------- the loader's threads keep the order


def broken_copy(tmp_path: Path, at: bool, nav: bool, disjoint: bool = False) -> Path:
    from conftest import SAMPLES

    src = SAMPLES / "oeepe_c1_5000"
    for name in ("project.dgcal", "at_eo.txt", "gnss_imu.txt"):
        (tmp_path / name).write_bytes((src / name).read_bytes())
    for name, bad in (("at_eo.txt", at), ("gnss_imu.txt", nav)):
        lines = (tmp_path / name).read_text().splitlines(keepends=True)
        if bad:
            lines[5] = lines[5].replace(".", "x", 1)
        if disjoint and name == "gnss_imu.txt":
            lines = [("N" + s) if s.strip() and not s.startswith("#") else s for s in lines]
        (tmp_path / name).write_text("".join(lines))
    return tmp_path / "project.dgcal"


@pytest.mark.parametrize(("at", "nav", "expected"), [
    (True, True, "at_eo.txt:6:"), (True, False, "at_eo.txt:6:"), (False, True, "gnss_imu.txt:6:"),
])
def test_loader_errors_in_file_order(tmp_path: Path, at: bool, nav: bool, expected: str) -> None:
    from dgcalib_gui.io.loader import load_project_data
    from dgcalib_gui.io.project import Project

    with pytest.raises(InputError, match=expected):
        load_project_data(Project.load(broken_copy(tmp_path, at, nav)))


def test_loader_no_common_id(tmp_path: Path) -> None:
    from dgcalib_gui.io.loader import load_project_data
    from dgcalib_gui.io.project import Project

    with pytest.raises(InputError, match="no image id is in both"):
        load_project_data(Project.load(broken_copy(tmp_path, False, False, disjoint=True)))


def test_loader_same_in_threads_and_serially(monkeypatch) -> None:
    from conftest import SAMPLES

    from dgcalib_gui.io.loader import load_project_data
    from dgcalib_gui.io.project import Project

    def snapshot() -> tuple:
        data = load_project_data(Project.load(SAMPLES / "oeepe_c1_5000" / "project.dgcal"))
        arrays = [(k, v.tobytes()) for k, v in sorted(vars(data.obs).items())
                  if isinstance(v, np.ndarray)]
        return arrays, data.report.lines(), data.report.warnings

    threaded = snapshot()
    monkeypatch.setenv("DGCALIB_THREADS", "1")
    assert snapshot() == threaded


@SETTINGS
@given(st.lists(FIELD, min_size=1, max_size=30))
def test_plain_numbers_per_token(texts: list[str]) -> None:
    texts = [t for t in texts if t.strip() == t and " " not in t and t]
    if not texts:
        return
    values, plain = bulk_numbers(texts, lambda u, s, e: tt._plain_numbers(u, s, e, per_token=True))
    for t, v, p in zip(texts, values, plain):
        expected = plain_reference([t])
        assert p == (expected is not None), t
        if p:
            assert v.tobytes() == expected.tobytes()
