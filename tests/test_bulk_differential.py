"""Differential tests of the bulk (numpy) text-table path.

Random tables (every separator, blanks, line ends, byte-order mark, comment,
blank and header lines, ids of every length, numbers in every textual form,
short and long rows) are read through the public API twice: on the bulk path
and with ``text_table.BULK = False`` (the general path: ``str.split``,
``numpy.loadtxt``, per-field Python). Both must give the same tables, columns,
records and one-line errors, bit for bit (so ``-0.0`` keeps its sign). The
tables are also read by :func:`spec_read`, a plain-Python reading of the text
rules in the module docstring of :mod:`dgcalib_gui.io.text_table` (numbers as
``float()`` of the token, refusing ``_`` as ``numpy.loadtxt`` does), which both
paths must agree with.

The committed example counts keep the file near 10 s; ``DGCALIB_BULK_EXAMPLES=3000``
hunts longer (every read option and reader per table, fresh random inputs on each run).
Not modelled by the text rules here (both paths are still compared): quoted fields,
UTF-16 and bytes that are not UTF-8, and NUL characters (numpy str arrays drop
trailing NULs, so ``'a\\x00'`` is read as ``'a'``).
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, currently_in_test_context, event, given, settings
from hypothesis import strategies as st

from dgcalib_gui.errors import InputError
from dgcalib_gui.io import text_table as tt
from dgcalib_gui.io.at_readers import read_at
from dgcalib_gui.io.navigation_readers import read_navigation

_HUNT = int(os.environ.get("DGCALIB_BULK_EXAMPLES", "0"))
SETTINGS = settings(
    max_examples=_HUNT or 20,  # (DGCALIB_BULK_EXAMPLES=2000 for a deep hunt)
    deadline=None,
    derandomize=not _HUNT,
    database=None,
    suppress_health_check=list(HealthCheck),
)
_WORK = Path(tempfile.mkdtemp(prefix="dgcalib-bulkdiff-"))

# ------------------------------------------------------------------ the texts

SIGN = st.sampled_from(["", "", "", "-", "+"])
DIGITS = "0123456789"


def _decimal(sign: str, a: str, b: str, dot: bool) -> str:
    return sign + a + ("." + b if dot else b)


DECIMAL = st.one_of(
    st.builds(_decimal, SIGN, st.text(DIGITS, min_size=1, max_size=12),
              st.text(DIGITS, max_size=12), st.booleans()),
    st.builds(_decimal, SIGN, st.text(DIGITS, max_size=12),
              st.text(DIGITS, min_size=1, max_size=12), st.just(True)),
)
EXPONENT = st.builds(lambda m, e, s, x: m + e + s + x, DECIMAL, st.sampled_from("eE"),
                     st.sampled_from(["", "-", "+"]), st.text(DIGITS, min_size=1, max_size=4))


def _near_2_53(delta: int, dot: int, sign: str, zeros: int) -> str:
    digits = "0" * zeros + str(2**53 + delta)
    dot = min(dot, len(digits))
    text = digits[: len(digits) - dot] + "." + digits[len(digits) - dot :] if dot else digits
    return sign + text


#: Decimal literals (the bulk path converts them, or steps aside for long ones).
LITERALS = [
    "0", "-0", "+0", "-0.0", "-.0", "-0.", "0.", ".0", ".5", "5.", "+.5", "-5.",
    "00012.5000", "-000", "0000000000000000", "00000000000000000", "9999999999999999",
    "9007199254740992", "9007199254740993", "-9007199254740993", "900719925474099.3",
    "0.9007199254740993", "1234567890123456", "12345678901234567", "1234567890.1234567",
    "123456789012345.6", "0.0000000000000001", "0.00000000000000001",
    "1e5", "1E+05", "-1.5e-3", ".5e1", "5.e2", "1e-400", "1e999", "-1e999", "4.9e-324",
    "2.4703282292062328e-324", "1.7976931348623157e308", "1.7976931348623159e308",
    "-0e0", "0e-0", "1e0000000000000000000005",
    "0." + "1" * 30, "1" * 40, "1" * 63 + ".", "1" * 64 + ".5", "9" * 70,
]
#: Texts that are not decimal literals (some are numbers to float() or loadtxt).
OTHERS = [
    "nan", "NaN", "-nan", "inf", "-inf", "+inf", "Infinity", "infinity", "-Infinity",
    "1_000", "1_0.5", "0x10", "0X1A", "0b1", "1d5", "1e", "e5", "+e5", "1e5e5", "1e+-5",
    "1.5.e3", "1e5.0", "+-1", "--1", "1+2", "1-", ".", "-.", "+.", ".e5", "-", "+", "1..2",
    "1.2.3", "1,5", "1#5", "a",
]
NON_ASCII = ["١٢٣", "１", "5\u00a0", "\u2212" + "5"]

LITERAL = st.one_of(
    st.integers(-(10**20), 10**20).map(str),
    st.builds(lambda s, z, i: s + "0" * z + str(i), SIGN, st.integers(0, 18),
              st.integers(0, 10**9)),
    DECIMAL,
    EXPONENT,
    st.floats(allow_nan=False, allow_infinity=False).map(repr),
    st.floats(allow_nan=False, allow_infinity=False).map(lambda v: f"{v:.17g}"),
    st.floats(-1e9, 1e9).map(lambda v: f"{v:.4f}"),
    st.floats(-400, 400).map(lambda v: f"{v:.6f}"),
    st.floats(0, 1e-300).map(repr),
    st.builds(_near_2_53, st.integers(-3, 3), st.integers(0, 18), SIGN, st.integers(0, 2)),
    st.sampled_from(LITERALS),
)
PLAIN = st.one_of(  # what the SWAR parser takes (mostly)
    st.integers(-(10**15), 10**15).map(str),
    st.builds(_decimal, SIGN, st.text(DIGITS, min_size=1, max_size=8),
              st.text(DIGITS, max_size=7), st.booleans()),
    st.floats(-1e9, 1e9).map(lambda v: f"{v:.4f}"),
    st.floats(-400, 400).map(lambda v: f"{v:.6f}"),
    st.builds(_near_2_53, st.integers(-3, 3), st.integers(0, 16), SIGN, st.just(0)),
    st.sampled_from(LITERALS[:28]),
)
#: Per table: which numbers it holds.
NUMBER_MENUS = {
    "plain": PLAIN,
    "literals": st.one_of(PLAIN, PLAIN, PLAIN, LITERAL),
    "mixed": st.one_of(PLAIN, LITERAL, LITERAL, st.sampled_from(OTHERS)),
    "exotic": st.one_of(PLAIN, LITERAL, st.sampled_from(OTHERS), st.sampled_from(NON_ASCII)),
}


def _fixed(k: int, scale: float, v: float) -> str:
    return f"{v * scale:.{k}f}"


ID_ALPHABET = "abcXYZ0189._-"
ASCII_ID = st.one_of(
    st.text(ID_ALPHABET, min_size=1, max_size=8),
    st.text(ID_ALPHABET, min_size=13, max_size=20),  # around the 16-byte gathers
    st.text(ID_ALPHABET, min_size=1, max_size=40),
    st.integers(0, 10**8).map(lambda i: f"{i:07d}"),
    st.sampled_from(["IMG_0001.JPG", "a#b", "x" * 15, "x" * 16, "x" * 17, "1", "-0", "1e5",
                     "nan", "5.", "0x1", "1_0", "a=b", "~", "{}", "a\\b"]),
)
ID_MENUS = {
    "ascii": ASCII_ID,
    "exotic": st.one_of(ASCII_ID, st.sampled_from(["Zdjęcie_2", "é", "１", "a\u00a0b", "ß"]),
                        st.text(min_size=1, max_size=6).filter(
                            lambda t: t.split() == [t] and "\x00" not in t)),
}

BLANK_RUN = st.sampled_from([" ", " ", "  ", "\t", " \t", "\t ", "   ", " " * 257])
EXTRA_LINE = st.sampled_from(["", "", "  ", "\t", " \t ", "# note", "#", "# a b  c", "#x;y;z",
                              "# p,q,r", "  # indented", "\t# tab", "#\tt"])


@dataclass
class Table:
    data: bytes
    n_cols: int


@st.composite
def tables(draw, max_rows: int = 6, max_cols: int = 10) -> Table:
    n_cols = draw(st.integers(1, max_cols))
    sep = draw(st.sampled_from(["space", "space", "blanks", "\t", ";", ","]))
    n_rows = draw(st.integers(1, max_rows))
    menu = draw(st.sampled_from(["plain", "plain", "literals", "literals", "mixed", "exotic"]))
    number = NUMBER_MENUS[menu]
    id_text = ID_MENUS["exotic" if menu == "exotic" else "ascii"]
    # Each numeric column: fixed decimals (one place for every dot), or any text.
    kinds = []
    for _ in range(n_cols - 1):
        if draw(st.booleans()):
            scale = draw(st.sampled_from([1.0, 1e3, 1e6, 1e-3]))
            kinds.append(("fixed", draw(st.integers(0, 9)), scale))
        else:
            kinds.append(("any",))
    rows = []
    for _ in range(n_rows):
        fields = [draw(id_text)]
        for kind in kinds:
            if kind[0] == "fixed" and draw(st.integers(0, 9)) > 0:
                fields.append(_fixed(kind[1], kind[2], draw(st.floats(-1e4, 1e4))))
            else:
                fields.append(draw(number))
        cut = draw(st.integers(0, 12))  # a short row (or a long one) now and then
        if cut == 0 and len(fields) > 1:
            fields = fields[: draw(st.integers(1, len(fields) - 1))]
        elif cut == 1:
            fields += [draw(number) for _ in range(draw(st.integers(1, 3)))]
        if sep in ("\t", ";", ",") and draw(st.integers(0, 15)) == 0:
            fields[draw(st.integers(0, len(fields) - 1))] = draw(st.sampled_from(["", " ", "\t"]))
        rows.append(fields)
    lines: list[str] = []
    names = ["id", "t", "x", "y", "z", "r", "p", "h", "s", "u", "v", "w", "q"] + [
        f"n{i}" for i in range(13, max_cols + 1)]
    head = draw(st.integers(0, 5))
    if head == 1:
        lines.append("# " + " ".join(names[:n_cols]))
    elif head == 2:
        lines.append("# " + ", ".join(names[:n_cols]))
    if head in (3, 4) or (head == 2 and draw(st.booleans())):
        lines.append(("\t" if sep == "\t" else ";" if sep == ";" else "," if sep == "," else " ")
                     .join(names[:n_cols]))
    for fields in rows:
        if sep == "space":
            row = " ".join(fields)
        elif sep == "blanks":
            row = "".join(f + draw(BLANK_RUN) for f in fields[:-1]) + fields[-1]
        else:
            pad = draw(st.sampled_from(["", "", "", " ", "\t", "  "]))
            row = (pad + sep + pad).join(fields) if pad != "\t" or sep != "\t" else sep.join(fields)
        if draw(st.integers(0, 5)) == 0:
            row = draw(BLANK_RUN) + row
        if draw(st.integers(0, 5)) == 0:
            row += draw(BLANK_RUN)
        if sep in ("\t", ";", ",") and draw(st.integers(0, 12)) == 0:
            row = sep + row if draw(st.booleans()) else row + sep
        while draw(st.integers(0, 5)) == 0:
            lines.append(draw(EXTRA_LINE))
        lines.append(row)
    if draw(st.integers(0, 3)) == 0:
        lines = [draw(EXTRA_LINE) for _ in range(draw(st.integers(1, 3)))] + lines
    if draw(st.integers(0, 3)) == 0:
        lines += [draw(EXTRA_LINE) for _ in range(draw(st.integers(1, 3)))]
    ends = ["\n", "\r\n", "mixed"] + (["\r"] if menu == "exotic" else [])
    end = draw(st.sampled_from(ends))
    if end == "mixed":
        line_ends = ["\n", "\r\n"] + (["\r"] if menu == "exotic" else [])
        text = "".join(s + draw(st.sampled_from(line_ends)) for s in lines)
    else:
        text = end.join(lines) + (end if draw(st.booleans()) else "")
    if draw(st.integers(0, 6)) == 0:
        text = "\ufeff" + text
    if menu == "exotic" and draw(st.booleans()):  # a quote (the general path)
        i = draw(st.integers(0, len(text)))
        text = text[:i] + draw(st.sampled_from(["'", '"'])) + text[i:]
    data = text.encode("utf-8")
    if menu == "exotic" and data and draw(st.integers(0, 3)) == 0:  # one byte changed
        i = draw(st.integers(0, len(data) - 1))
        data = data[:i] + bytes([draw(st.integers(0, 255))]) + data[i + 1 :]
    return Table(data, n_cols)


@st.composite
def big_tables(draw) -> Table:
    """Many rows (blocks of rows, the share of numbers not converted by the SWAR path)."""
    base = draw(tables(max_rows=4))
    text = base.data.decode("utf-8", "replace").replace("\ufeff", "")
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    data = [s for s in lines if s.strip() and not s.lstrip().startswith("#")]
    if not data:
        return base
    reps = draw(st.integers(17, 40))
    every = draw(st.sampled_from([0, 5, 37]))  # a comment or blank line after every few rows
    out = [s for s in lines if s not in data][:2]
    for k in range(reps * len(data)):
        out.append(data[k % len(data)])
        if every and k % every == every - 1:
            out.append(["# c d", "", "  "][k % 3])
    end = draw(st.sampled_from(["\n", "\r\n"]))
    return Table(end.join(out).encode("utf-8"), base.n_cols)


# --------------------------------------------------------- what the API gives


def write(name: str, data: bytes) -> Path:
    path = _WORK / name
    path.write_bytes(data)
    return path


def array_outcome(value) -> tuple:
    if isinstance(value, np.ndarray):
        return (value.dtype.str, value.shape, value.tobytes())
    return ("value", repr(value))


def attempt(f: Callable[..., object], *args):
    try:
        return ("ok", f(*args))
    except InputError as err:
        return ("error", str(err))


READ_OPTIONS = [
    dict(numeric_positions=range(1, 7)),
    dict(numeric_positions=[1], header=False),
    dict(header=True),
    dict(numeric_positions=range(1, 4), header_in_comment=True),
    dict(numeric_positions=range(1, 12)),
]


def column_requests(n_cols: int) -> list[tuple]:
    """The columns asked of every table: (kind, args)."""
    out: list[tuple] = []
    for i in range(n_cols + 1):
        out.append(("str", i, False, None))
        out.append(("str", i, True, None))
    out.append(("str", 0, False, n_cols + 1))
    out.append(("str", 1, True, n_cols))
    for i in range(1, n_cols + 1):
        out.append(("float", ((f"c{i}", i),), None))
    if n_cols > 2:
        numeric = tuple((f"c{i}", i) for i in range(1, n_cols))
        out.append(("float", numeric, None))
        out.append(("float", numeric[::-1], n_cols + 1))
        out.append(("float", (("a", 2), ("b", 1), ("c", 2)), None))
        out.append(("try", tuple(range(1, n_cols)), None))
    out.append(("float", (("x", 0),), None))
    return out


def request(table: tt.TextTable, req: tuple):
    kind = req[0]
    if kind == "str":
        _, index, allow_empty, needed = req
        return tt.str_column(table, index, "id", needed=needed, allow_empty=allow_empty)
    if kind == "float":
        _, columns, needed = req
        return tt.float_columns(table, dict(columns), needed=needed)
    return tt.try_float_columns(table, list(req[1]))


def table_outcome(path: Path, n_cols: int, kw: dict) -> tuple:
    try:
        t = tt.read_table(path, **kw)
    except InputError as err:
        return ("error", str(err))
    columns = []
    for req in column_requests(n_cols):
        got = attempt(request, t, req)
        columns.append((req, got[0], array_outcome(got[1]) if got[0] == "ok" else got[1]))
    return (
        "ok", t.header, t.header_line, array_outcome(t.line), t.separator, t.quote,
        [t.line_text(r) for r in range(len(t))], [t.fields_of(r) for r in range(len(t))],
        columns, t.lines, t.rows(),
    )


def record_outcome(read: Callable[[], object]) -> tuple:
    try:
        result = read()
    except InputError as err:
        return ("error", str(err))
    return ("ok", [(k, array_outcome(v)) for k, v in sorted(vars(result).items())])


def readers(path: Path) -> list[Callable[[], object]]:
    return [
        lambda: read_at(path),
        lambda: read_at(path, format="pix4d"),
        lambda: read_at(path, format="metashape-opk"),
        lambda: read_navigation(path),
        lambda: read_navigation(path, strip_column=1),
        lambda: read_navigation(path, columns={"image_id": 0, "easting": 2, "northing": 3,
                                               "height": 4, "roll": 5, "pitch": 6,
                                               "heading": 7, "strip": 8}),
        lambda: read_navigation(path, geographic=True),
        lambda: read_at(path, columns={"image_id": "ID", "x": "x", "y": "Y", "z": "z",
                                       "omega": "r", "phi": "p", "kappa": "h"}),
        lambda: read_navigation(path, columns={"image_id": "id", "easting": "x", "northing": "y",
                                               "height": "z", "roll": "r", "pitch": "p",
                                               "heading": "h", "time": "t"}),
    ]


def on_general_path(f: Callable[..., object], *args):
    assert tt.BULK
    tt.BULK = False
    try:
        return f(*args)
    finally:
        tt.BULK = True


def bulk_taken(path: Path, n_cols: int) -> str:
    """Which path reads the table and its numbers (for the statistics)."""
    try:
        t = tt.read_table(path, numeric_positions=range(1, 7))
    except InputError:
        return "general path (error)"
    if t._bulk is None:
        return "general path"
    if n_cols > 1 and tt._bulk_floats(t, list(range(1, n_cols))) is not None:
        return "bulk path, bulk numbers"
    return "bulk path"


def check_table(table: Table, chunk: int | None = None, options: Sequence[int] | None = None,
                read_with: Sequence[int] | None = None) -> None:
    """Both paths and the text rules agree on ``table`` (``options``: indices of the
    READ_OPTIONS to use, all by default; ``read_with``: of the readers, all by default)."""
    path = write("t.txt", table.data)
    if currently_in_test_context():
        event(bulk_taken(path, table.n_cols))
    default = tt._CHUNK
    if chunk is not None:
        tt._CHUNK = chunk
    try:
        for kw in (READ_OPTIONS if options is None else [READ_OPTIONS[i] for i in options]):
            fast = table_outcome(path, table.n_cols, kw)
            slow = on_general_path(table_outcome, path, table.n_cols, kw)
            assert_same(fast, slow, kw)
            spec = spec_outcome(table.data, str(path), table.n_cols, kw)
            if spec is not None:
                assert_same_as_spec(fast, spec, kw)
        all_readers = readers(path)
        for i in range(len(all_readers)) if read_with is None else read_with:
            fast = record_outcome(all_readers[i])
            slow = on_general_path(record_outcome, all_readers[i])
            assert fast == slow, i
    finally:
        tt._CHUNK = default


def assert_same(fast: tuple, slow: tuple, kw: dict) -> None:
    if fast[0] == "error" or slow[0] == "error":
        assert fast == slow, kw
        return
    assert fast[:8] == slow[:8], kw
    for a, b in zip(fast[8], slow[8]):
        assert a == b, (kw, a[0])
    assert fast[9:] == slow[9:], kw


# ------------------------------------------------------ the text rules, by hand


def spec_number(text: str) -> float | None:
    """``float()`` of a token; None when not a number as ``numpy.loadtxt`` says (``1_000``)."""
    if "_" in text:
        return None
    try:
        return float(text)
    except ValueError:
        return None


def spec_split(line: str, sep: str) -> list[str]:
    return line.split() if sep == " " else line.split(sep)


def spec_separator(sample: Sequence[str], min_fields: int) -> str:
    """Tab, semicolon or comma when every sampled line has it (the first giving enough
    fields), else blanks; a candidate giving too few fields only when blanks do too."""
    candidates = [sep for sep in "\t;," if all(sep in s for s in sample)]

    def enough(sep: str) -> bool:
        return max(len(spec_split(s, sep)) for s in sample) >= min_fields

    for sep in candidates:
        if enough(sep):
            return sep
    if candidates and not enough(" "):
        return candidates[0]
    return " "


def shown(text: str) -> str:
    text = text.strip()
    return f"'{text[:37]}...'" if len(text) > 40 else f"'{text}'"


@dataclass
class SpecTable:
    header: list[str] | None
    header_line: int | None
    line: list[int]
    separator: str
    lines: list[str]


def spec_read(data: bytes, path: str, numeric_positions=(), header=None,
              header_in_comment=False) -> SpecTable | str | None:
    """A table read by the text rules: the table, an error message, or None (not modelled)."""
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        return None
    if "'" in text or '"' in text or data.startswith((b"\xff\xfe", b"\xfe\xff")):
        return None  # quotes, UTF-16: not modelled
    if "\x00" in text:  # numpy str arrays drop trailing NULs ('a\x00' is read as 'a')
        return None
    text = text.replace("\r\n", "\n").replace("\r", "\n")
    raw = text.split("\n")
    if raw and raw[-1] == "":
        raw.pop()
    stripped = [s.strip() for s in raw]
    keep = [i for i, s in enumerate(stripped) if s and not s.startswith("#")]
    if not keep:
        return f"{path}: no data rows"
    sample = [stripped[i] for i in keep[:50]]
    sep = spec_separator(sample, max(numeric_positions, default=-1) + 1)
    lines = [raw[i] if sep == "\t" else stripped[i] for i in keep]
    line = [i + 1 for i in keep]
    if header_in_comment:
        for i in range(keep[0] - 1, -1, -1):
            if stripped[i].startswith("#"):
                names_text = stripped[i].lstrip("#").strip()
                if names_text:
                    names = [n.strip() for n in
                             spec_split(names_text, spec_separator([names_text], 0))]
                    return SpecTable(names, i + 1, line, sep, lines)
                break
    first = spec_split(lines[0], sep)
    if header is None:
        present = [p for p in numeric_positions if 0 <= p < len(first)]
        header = bool(present) and all(spec_number(first[p]) is None for p in present)
    if not header:
        return SpecTable(None, None, line, sep, lines)
    if len(lines) == 1:
        return f"{path}: no data rows"
    return SpecTable([n.strip() for n in first], line[0], line[1:], sep, lines[1:])


def spec_floats(t: SpecTable, path: str, columns: dict[str, int], needed: int | None):
    needed = max(needed or 0, max(columns.values()) + 1)
    order = sorted(columns.items(), key=lambda item: item[1])
    out = []
    for ln, s in zip(t.line, t.lines):
        fields = spec_split(s, t.separator)
        if len(fields) < needed:
            raise InputError(path, f"expected at least {needed} fields, found {len(fields)}",
                             line=ln)
        for role, index in order:
            if spec_number(fields[index]) is None:
                raise InputError(path, f"{role} is not a number: {shown(fields[index])}",
                                 line=ln, column=index + 1)
        out.append([spec_number(fields[index]) for index in columns.values()])
    for ln, s in zip(t.line, t.lines):
        fields = spec_split(s, t.separator)
        bad = [(index, role) for role, index in columns.items()
               if not math.isfinite(spec_number(fields[index]))]
        if bad:
            index, role = min(bad, key=lambda item: item[0])
            raise InputError(path, f"{role} is not finite: {shown(fields[index])}",
                             line=ln, column=index + 1)
    return np.array(out, dtype=np.float64).reshape(len(t.lines), len(columns))


def spec_str(t: SpecTable, path: str, index: int, role: str, needed: int | None,
             allow_empty: bool):
    needed = max(needed or 0, index + 1)
    rows = [spec_split(s, t.separator) for s in t.lines]
    if any(len(fields) <= index for fields in rows):
        for ln, fields in zip(t.line, rows):
            if len(fields) < needed:
                raise InputError(path, f"expected at least {needed} fields, found {len(fields)}",
                                 line=ln)
    values = [fields[index].strip() for fields in rows]
    if not allow_empty and "" in values:
        r = values.index("")
        raise InputError(path, f"{role} is empty", line=t.line[r], column=index + 1)
    return values


def spec_outcome(data: bytes, path: str, n_cols: int, kw: dict) -> tuple | None:
    t = spec_read(data, path, **kw)
    if t is None:
        return None
    if isinstance(t, str):
        return ("error", t)
    columns = []
    for req in column_requests(n_cols):
        if req[0] == "str":
            _, index, allow_empty, needed = req
            got = attempt(spec_str, t, path, index, "id", needed, allow_empty)
        elif req[0] == "float" and req[2] is None:  # (loadtxt does not check ``needed``)
            got = attempt(spec_floats, t, path, dict(req[1]), None)
        else:
            continue
        columns.append((req, got))
    return ("ok", t.header, t.header_line, t.line, t.separator, t.lines, columns)


def assert_same_as_spec(fast: tuple, spec: tuple, kw: dict) -> None:
    if spec[0] == "error" or fast[0] == "error":
        assert fast == spec, kw
        return
    _, header, header_line, line, separator, lines, columns = spec
    assert (fast[1], fast[2], fast[4], fast[5]) == (header, header_line, separator, None), kw
    assert fast[3] == ("<i8", (len(line),), np.array(line, np.int64).tobytes()), kw
    assert fast[9] == lines, kw
    got = {req: (kind, value) for req, kind, value in fast[8]}
    for req, (kind, value) in columns:
        if kind == "error":
            assert got[req] == ("error", value), (kw, req)
        elif req[0] == "str":
            expected = np.array(value, dtype=str)
            assert got[req] == ("ok", array_outcome(expected)), (kw, req)
        else:
            assert got[req] == ("ok", array_outcome(value)), (kw, req)


# ------------------------------------------------------------------- the tests


def some(n: int, k: int) -> st.SearchStrategy:
    """k of range(n) (all of them when hunting)."""
    if _HUNT:
        return st.just(None)
    return st.lists(st.integers(0, n - 1), min_size=k, max_size=k, unique=True)


N_READERS = len(readers(Path("x")))


@SETTINGS
@given(tables(), st.sampled_from([None, None, 1, 2, 3]), some(len(READ_OPTIONS), 2),
       some(N_READERS, 2))
def test_random_tables_bulk_as_general_and_spec(
    table: Table, chunk: int | None, options: list[int] | None, read_with: list[int] | None
) -> None:
    check_table(table, chunk, options, read_with)


@settings(SETTINGS, max_examples=(_HUNT // 4) or 8)
@given(big_tables(), st.sampled_from([None, 7, 64]), some(len(READ_OPTIONS), 2),
       some(N_READERS, 1))
def test_many_rows_bulk_as_general_and_spec(
    table: Table, chunk: int | None, options: list[int] | None, read_with: list[int] | None
) -> None:
    check_table(table, chunk, options, read_with)


SOUP = list(DIGITS * 3 + ".-+eE") + [" "] * 6 + ["\t"] * 2 + [";", ",", "\n", "\n", "\n", "\r\n",
                                                            "#", "a", "_", "x"]


@settings(SETTINGS, max_examples=(_HUNT // 2) or 60)
@given(st.lists(st.sampled_from(SOUP), min_size=1, max_size=300).map("".join), st.integers(1, 9),
       st.sampled_from([None, 1, 2, 3]), some(len(READ_OPTIONS), 2), some(N_READERS, 1))
def test_byte_soup_bulk_as_general_and_spec(
    text: str, n_cols: int, chunk: int | None, options: list[int] | None,
    read_with: list[int] | None
) -> None:
    """Unstructured files of the bytes that matter (digits, signs, blanks, separators, ends)."""
    check_table(Table(text.encode("ascii"), n_cols), chunk, options, read_with)


#: Files at the edges of the bulk path's tricks (16-byte gathers, 256 blanks stepped over,
#: one dot place per column, the 2**53 mantissa, single spaces, rows between comments).
EDGES = [
    ";;;\n;;;\n", "a;;;\nb;1;2\n", ",,\n,,\n", "\t\t1\n\t\t2\n", "x\t\t\n y\t1\t\n",
    "a;" + " " * 256 + "1.5" + " " * 256 + ";2\n", "a;" + " " * 257 + "1.5;2\n",
    " " * 256 + "a 1\n" + " " * 257 + "b 2\n",
    "abcdefghijklmnop;1;2\nabcdefghijklmno;1;2\n", "abcdefghijklmnop\r\nabcdefghijklmno\r\n",
    "abcdefghijklmnop 1 2\r\nabcdefghijklmno 3 4\r\n", "abcdefghijklmno\t1\r\nabcdefghijklmnopq\t2",
    " ".join(str(i) for i in range(40)) + "\n" + " ".join(str(-i) for i in range(40)),
    "a -1234567890123456 -0.000000000000001\nb +1234567890123456 +.000000000000001\n",
    "5", "5\r\n", "\t1\t2\n\t3\t4\n", "id\tx\ty\n\t1\t2\n\t3\t4\n",
    "a 1\n#\n#\nb 2\n\n\nc 3", "a\t1 \t 2\nb \t 3\t4", "a,1.5 ,\t2\nb , 3.25,4",
    "a 1.5 2.5\nb 1.5 2.5\nc 1.5 25.", "a 1.5\nb 15\n", "a 0.5\nb .5\nc 5.\n",
    "a " + "1" * 16 + "\nb " + "2" * 17 + "\n", "a 9007199254740993\nb 900719925474099.3\n",
    "a 9007199254740992.\nb .9007199254740992\nc 0009007199254740992\n",
    "a 1e5\n" + "b 2\n" * 100, "a 1e5\n" * 70 + "b 2\n" * 200, "\ufeffa 1 2\n",
    "\ufeff\r\na 1 2\r\n", "\ufeff# id x y\r\na 1 2\r\n", "id x y\n", "# id, x, y\na 1 2\n",
    "a 1 2\n# x y\nb 1 2\n", "a  1\nb 2\n", "a 1 \nb 2\n", " a 1\nb 2\n", "a\t1\nb 2\n",
    "a 1\n\tb 2\n", "a 1\r\n" * 3, "a -0\nb -0.0\nc -0e0\nd 0e-5\ne -.0\n",
    "a 1e999\nb 1\n", "a 1e-999\nb -1e-999\nc 5e-324\nd 2.4703282292062327e-324\n",
    "a 1 # 2\nb 1 #\n", "a 1;2\nb 3;4\n", "a,1;2\nb,3;4\n", "a;1,5;2\nb;3,25;4\n",
]


@pytest.mark.parametrize("index", range(len(EDGES)))
def test_edge_files_bulk_as_general_and_spec(index: int) -> None:
    for chunk in (None, 1):
        check_table(Table(EDGES[index].encode("utf-8"), 8), chunk, (0, 2, 3), (3,))


def test_the_bulk_path_is_really_compared() -> None:
    """Plain tables of the generators are read in bulk (numbers and ids from the bytes)."""
    rows = [" ".join([f"IMG_{i:04d}", f"{i * 0.25:.4f}", str(-i), f"{i / 7:.6f}"])
            for i in range(50)]
    for sep in (" ", "\t", ";", ","):
        path = write("plain.txt", ("\r\n".join(rows).replace(" ", sep) + "\r\n").encode())
        table = tt.read_table(path, numeric_positions=[1, 2, 3])
        assert table._bulk is not None
        assert tt._bulk_floats(table, [1, 2, 3]) is not None
        assert tt._bulk_strings(table, 0, False) is not None
        check_table(Table(path.read_bytes(), 4))
