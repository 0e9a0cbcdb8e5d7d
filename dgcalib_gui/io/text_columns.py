"""Columns of a text table by role: the ``columns`` mapping, names to indices, unique ids.

A reader knows its roles (``image_id``, ``x``, ``heading``, ...) and their default
positions; the user's ``columns`` mapping gives each role a header name (matched
exactly, then ignoring case) or a 0-based index. Every problem is one
:class:`~dgcalib_gui.errors.InputError` line.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from dgcalib_gui.errors import InputError

if TYPE_CHECKING:  # text_table imports this module (and re-exports its functions)
    from dgcalib_gui.io.text_table import TextTable

_MAX_SHOWN = 40


def shown_text(text: str) -> str:
    """``text`` stripped, shortened to 40 characters and in single quotes, for messages."""
    text = text.strip()
    if len(text) > _MAX_SHOWN:
        text = text[: _MAX_SHOWN - 3] + "..."
    return f"'{text}'"


def resolve_column(table: TextTable, role: str, spec: int | str, check_range: bool = True) -> int:
    """The 0-based field index of a column given by header name or index.

    Parameters
    ----------
    table : TextTable
    role : str
        What the column is (``'heading'``), for the messages.
    spec : int or str
        A 0-based index, or a header name (matched exactly, then ignoring case).
    check_range : bool
        Refuse an index beyond the header and the first row (False for default
        positions: a short row is then reported by line).

    Returns
    -------
    int

    Raises
    ------
    InputError
        When the name is not in the header (the message lists the header's names),
        the file has no header, or the index is out of range.
    """
    path = table.path
    if isinstance(spec, (int, np.integer)) and not isinstance(spec, bool):
        index = int(spec)
        width = max(len(table.header or ()), len(table.fields_of(0)))
        if index < 0 or (check_range and index >= width):
            raise InputError(
                path,
                f"column index {index} for {role} is out of range: the file has {width}"
                f" columns (0-based indices 0 to {width - 1})",
            )
        return index
    if not isinstance(spec, str):
        raise InputError(
            path, f"column for {role} must be a header name or a 0-based index, not {spec!r}"
        )
    if table.header is None:
        raise InputError(
            path, f"column {spec!r} for {role} is a header name, but the file has no header line"
        )
    if spec in table.header:
        return table.header.index(spec)
    folded = spec.casefold()
    matches = [i for i, name in enumerate(table.header) if name.casefold() == folded]
    if len(matches) == 1:
        return matches[0]
    names = ", ".join(repr(name) for name in table.header)
    if matches:
        raise InputError(
            path,
            f"column {spec!r} for {role} matches several header names ignoring case: {names}",
            line=table.header_line,
        )
    raise InputError(
        path,
        f"no column named {spec!r} (for {role}) in the header; the header has: {names}",
        line=table.header_line,
    )


def id_keys(ids: np.ndarray) -> np.ndarray | None:
    """uint64 keys that compare and sort as the ids do, or None.

    For a 1-D str array of at most 8 characters per id, every character below
    U+0100: the characters as big-endian bytes, NUL-padded (numpy pads str
    values with NUL too, so the order and the equality are those of the ids).
    Sorting the keys is several times faster than sorting the strings.
    """
    width = ids.dtype.itemsize // 4
    if ids.ndim != 1 or ids.dtype != np.dtype(f"<U{max(width, 1)}") or not 0 < width <= 8:
        return None
    points = np.ascontiguousarray(ids).view("<u4").reshape(len(ids), width)
    if points.size and points.max() > 255:
        return None
    packed = np.zeros((len(ids), 8), np.uint8)
    packed[:, :width] = points
    return packed.view(">u8").reshape(-1).astype(np.uint64)


def check_unique_ids(path: str, ids: np.ndarray, line: np.ndarray, what: str = "image id") -> None:
    """Refuse repeated ids.

    One repeated id gives ``FILE:LINE: duplicate image id '01002' (first on line 7)``
    (LINE is its second occurrence); several give
    ``FILE: 3 duplicate image ids: '01002' (lines 7, 9), ...`` (at most 10 listed,
    in the order their repeats occur in the file).

    Parameters
    ----------
    path : str
    ids : (N,) ndarray of str
    line : (N,) ndarray of int
        Line number of each id.
    what : str
        The noun used in the message.
    """
    if len(ids) < 2:
        return
    keys = id_keys(ids)
    ordered = np.sort(ids if keys is None else keys)
    if not (ordered[1:] == ordered[:-1]).any():
        return
    order = np.argsort(ids, kind="stable")  # keeps file order within each id
    sorted_ids = ids[order]
    starts = np.flatnonzero(np.r_[True, sorted_ids[1:] != sorted_ids[:-1]])
    counts = np.diff(np.r_[starts, len(ids)])
    dup = np.flatnonzero(counts > 1)
    dup = dup[np.argsort(line[order[starts[dup] + 1]], kind="stable")]  # by first repeat

    def lines_of(group: int) -> np.ndarray:
        return line[order[starts[group] : starts[group] + counts[group]]]

    def key_of(group: int) -> str:
        return shown_text(str(sorted_ids[starts[group]]))

    if len(dup) == 1:
        lines = lines_of(dup[0])
        extra = f", {len(lines)} times in all" if len(lines) > 2 else ""
        message = f"duplicate {what} {key_of(dup[0])} (first on line {lines[0]}{extra})"
        raise InputError(path, message, line=lines[1])
    parts = []
    for group in dup[:10]:
        lines = lines_of(group)
        shown = ", ".join(str(n) for n in lines[:5]) + (", ..." if len(lines) > 5 else "")
        parts.append(f"{key_of(group)} (lines {shown})")
    more = f", and {len(dup) - 10} more" if len(dup) > 10 else ""
    raise InputError(path, f"{len(dup)} duplicate {what}s: {', '.join(parts)}{more}")


def column_specs(
    path: str,
    columns: Mapping[str, int | str] | None,
    defaults: Mapping[str, int],
    required: Sequence[str],
    optional: Sequence[str] = (),
    aliases: Mapping[str, str] | None = None,
) -> dict[str, int | str]:
    """Check a ``columns`` mapping against the roles a reader knows.

    Parameters
    ----------
    path : str
        The file, for the messages.
    columns : mapping or None
        Role to header name or 0-based index, as given by the user. None: the
        ``defaults`` are used.
    defaults : mapping of str to int
        Default position of each role.
    required, optional : sequence of str
        The roles that must be / may be in ``columns``.
    aliases : mapping of str to str, optional
        Other accepted spellings of a role (``'x'`` for ``'easting'``).

    Returns
    -------
    dict of str to (int or str)

    Raises
    ------
    InputError
        On an unknown role, a role given twice (through an alias) or a missing
        required role.
    """
    if columns is None:
        return dict(defaults)
    if not isinstance(columns, Mapping):
        raise InputError(path, f"columns: expected a mapping of role to column, not {columns!r}")
    aliases = aliases or {}
    known = list(required) + list(optional)
    specs: dict[str, int | str] = {}
    for key, spec in columns.items():
        role = aliases.get(key, key)
        if role not in known:
            raise InputError(
                path,
                f"columns: unknown role {key!r}; known roles: {', '.join(known + list(aliases))}",
            )
        if role in specs:
            raise InputError(path, f"columns: {role} is given twice ({key!r} is an alias)")
        specs[role] = spec
    missing = [role for role in required if role not in specs]
    if missing:
        raise InputError(path, f"columns: no column given for {', '.join(missing)}")
    return specs


def resolve_columns(
    table: TextTable, specs: Mapping[str, int | str], check_range: bool = True
) -> dict[str, int]:
    """:func:`resolve_column` for every role of ``specs``."""
    return {role: resolve_column(table, role, spec, check_range) for role, spec in specs.items()}


def header_needed(specs: Mapping[str, int | str]) -> bool | None:
    """True when a column is given by name (the file must have a header), else None."""
    return True if any(isinstance(spec, str) for spec in specs.values()) else None
