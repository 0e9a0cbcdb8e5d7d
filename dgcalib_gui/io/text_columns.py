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
from dgcalib_gui.io import formats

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


# ------------------------------------------------------------- header check

def _known(name: str) -> frozenset[str] | None:
    return formats.roles_named(name)


def _candidate_header(
    table: TextTable, roles: Mapping[str, int], explicit: bool
) -> tuple[list[str], int | None, bool] | None:
    """(names, line, from_comment) to check, or None (no header: nothing to check).

    A header line (or the comment header of a format that reads one) always; else,
    for the default layout only, the last ``#`` line before the data when it has
    a name for every role's column and names the table knows at half of them.
    """
    if table.header is not None:
        return table.header, table.header_line, False
    comment = getattr(table, "comment", None)
    if explicit or comment is None:
        return None
    line, names = comment
    if len(names) <= max(roles.values(), default=0):
        return None
    known = sum(_known(names[i]) is not None for i in roles.values())
    if known < max(2, (len(roles) + 1) // 2):
        return None
    return names, line, True


def _subsequence(signature: Sequence[Sequence[str]], names: Sequence[str]) -> bool:
    it = iter(names)
    return all(any(n in alts for n in it) for alts in signature)


def _fits(fmt: formats.Format, variant: str, header: Sequence[str]) -> bool:
    """The default layout of ``fmt`` reads ``header`` with every required role named."""
    roles = fmt.layout(variant)
    if len(header) < len(roles):
        return False
    for i, role in enumerate(roles):
        got = _known(header[i])
        if role in fmt.optional:
            if got is not None and role not in got:
                return False
        elif got is None or role not in got:
            return False
    return True


def _mapping(fmt: formats.Format, variant: str, header: Sequence[str]) -> dict | None:
    """A ``columns`` mapping of ``fmt`` from the header names, or None."""
    out: dict[str, int | str] = {}
    taken: set[int] = set()
    for role in fmt.layout(variant):
        found = [(len(got), i) for i, h in enumerate(header)
                 if (got := _known(h)) is not None and role in got and i not in taken]
        if not found:
            if role in fmt.optional:
                continue
            return None
        best = min(found)
        if sum(1 for f in found if f[0] == best[0]) > 1:
            return None  # two columns fit the role as well: no guess
        i = best[1]
        taken.add(i)
        name = header[i]
        out[role] = name if name and header.count(name) == 1 else i
    default = {r: i for i, r in enumerate(fmt.layout(variant))}
    if all(isinstance(v, str) and header.index(v) == default.get(r) for r, v in out.items()):
        return None  # the default layout already reads it so
    return out


def _contradiction(
    fmt: formats.Format,
    variant: str,
    header: Sequence[str],
    bad: list[tuple[str, int, str, frozenset[str]]],
    explicit: bool,
    key: str,
    crs: str | None,
) -> str:
    """The one-line message for header names that contradict their roles."""
    names = " ".join(name for _, _, name, _ in bad)
    roles = " ".join(role for role, _, _, _ in bad)
    label = f"{key}.format '{fmt.name}'" if fmt.kind != formats.EVENTS else "an events file"
    cols = ("column " if len(bad) == 1 else "columns ") + ", ".join(
        str(col + 1) for _, col, _, _ in bad)
    plural = "s" if len(bad) > 1 else ""
    if explicit:
        head = f"{key}.columns maps {roles} to header name{plural} {names} ({cols})"
    else:
        head = f"header name{plural} {names} ({cols}) where {label} reads {roles}"
    norm = [formats.normalise(h)[0] for h in header]
    looks, fixes = "", []
    for lk in formats.LOOKALIKES:
        if fmt.kind in lk.kinds and _subsequence(lk.signature, norm):
            looks = lk.looks
            fixes.append(lk.advice)
            break
    crs_text = f" {crs}" if crs else ""
    in_layout = set(fmt.layout(variant))

    def all_are(expected: set[str], found: str) -> bool:
        """Every bad column expects a role of ``expected`` groups and holds a name of
        roles of the group ``found`` only."""
        def groups(got: frozenset[str]) -> set[str]:
            return {formats.ROLES[r].group for r in got}

        return all(formats.ROLES[role].group in expected and found in groups(got)
                   and formats.ROLES[role].group not in groups(got)
                   for role, _, _, got in bad)

    if not looks:
        if all(not got for _, _, _, got in bad):
            looks = "; ".join(f"{name} is {formats.other_name_text(name)}"
                              for _, _, name, _ in bad)
        elif all_are({"opk"}, "attitude"):
            looks = ("the angles are yaw/pitch/roll or roll/pitch/heading (a navigation "
                     "attitude or a reference export), not omega/phi/kappa")
            fixes.append("export omega, phi, kappa of the cameras from the AT software")
        elif fmt.kind == formats.AT and all_are({formats.PROJECTED}, formats.GEOGRAPHIC):
            looks = ("the positions are geographic (latitude/longitude in degrees), not "
                     "projected X, Y")
            fixes.append("export the AT in the project's projected CRS (at.frame 'grid')")
        elif all_are({formats.PROJECTED}, formats.GEOGRAPHIC) and \
                formats.GEOGRAPHIC in fmt.layouts:
            looks = f"the positions are latitude/longitude but navigation.crs{crs_text} is " \
                    "projected"
            fixes.append("set navigation.crs to the file's geographic CRS (e.g. EPSG:4979)")
        elif all_are({formats.GEOGRAPHIC}, formats.PROJECTED) and \
                formats.PROJECTED in fmt.layouts:
            looks = f"the positions are easting/northing but navigation.crs{crs_text} is " \
                    "geographic"
            fixes.append("set navigation.crs to the file's projected CRS")
        elif all_are({"attitude"}, "opk"):
            looks = ("omega/phi/kappa are the camera angles of an AT file, not the "
                     "navigation's roll/pitch/heading")
            fixes.append("is it the AT file (at.path)?")
        elif all(got & in_layout for _, _, _, got in bad):
            looks = f"the columns are in another order than {label} reads them"
        else:
            looks = f"the columns are not those of {label}"
    variants = [variant] + [v for v in fmt.variants if v != variant]
    if fmt.kind == formats.EVENTS:
        variants = []  # (no columns mapping for events files)
        fixes.append("write the events file as '" + " ".join(fmt.layout()) + "' rows")
    for v in variants:
        mapping = _mapping(fmt, v, header)
        if mapping is None or (v != variant and _fits(fmt, v, header)):
            continue  # (a variant whose default layout fits: the CRS advice above says it)
        import json

        where = f" with a {v} navigation.crs" if v != variant else ""
        fixes.append(f"{key}.columns {json.dumps(mapping)} reads it{where}")
        break
    for other_fmt in formats.FORMATS.values():
        if other_fmt.name == fmt.name:
            continue
        if other_fmt.kind == formats.EVENTS and len(header) > 3:
            continue  # (id and time begin most navigation files)
        for v in other_fmt.variants:
            if other_fmt.layouts and _fits(other_fmt, v, header):
                side = "at" if other_fmt.kind == formats.AT else "navigation"
                if other_fmt.kind == formats.EVENTS:
                    side = "navigation.events"
                    what = "an events file"
                else:
                    what = f"{side}.format '{other_fmt.name}'"
                    what += f" with a {v} navigation.crs" if v else ""
                if other_fmt.kind != fmt.kind:
                    fixes.append(f"its columns are those of {what}: is it that file?")
                break
        if len(fixes) >= 3:
            break
    if not fixes:
        roles_text = ", ".join(formats.column_roles(fmt.name))
        fixes.append(f"map the columns with {key}.columns (roles: {roles_text})")
    return f"{head}: {looks}; " + "; or ".join(fixes)


_ANGLE_GROUPS = ("opk", "attitude")


def _unit_problem(
    role: str, name: str, col: int, unit: str, key: str, angle_unit: str | None,
    height_unit: formats.HeightUnit | None, height_why: str | None,
) -> str | None:
    group = formats.ROLES[role].group
    said = f"header name {name!r} (column {col + 1}) says {unit}"
    if group in _ANGLE_GROUPS and unit in ("deg", "rad", "gon") and angle_unit is not None \
            and unit != angle_unit:
        return (f"{said} but {key}.angle_unit is '{angle_unit}'; set {key}.angle_unit to "
                f"'{unit}' if the header is right")
    if group == formats.GEOGRAPHIC and unit in ("rad", "gon"):
        return f"{said}, but {role} is read in degrees; convert the file to degrees"
    if group == "height" and height_unit is not None and unit in ("m", "ft", "us-ft"):
        if (unit == "m") != (height_unit.metres == 1.0):
            why = f" ({height_why})" if height_why else ""
            return (f"{said} but the heights are read in {height_unit.name}{why}; set "
                    f"{key}.height_unit to '{unit}' if the header is right")
    return None


_POSITION_ROLES = {"x", "y", "z", "easting", "northing", "latitude", "longitude", "height"}
_ATTITUDE_ROLES = {"omega", "phi", "kappa", "roll", "pitch", "heading"}


def _group(role: str) -> str:
    """``position``, ``attitude`` or the role itself (ids, times, strips)."""
    if role in _POSITION_ROLES:
        return "position"
    return "attitude" if role in _ATTITUDE_ROLES else role


def check_header(
    table: TextTable,
    format_name: str,
    index: Mapping[str, int],
    *,
    variant: str = "",
    explicit: bool = False,
    key: str = "at",
    angle_unit: str | None = None,
    height_unit: formats.HeightUnit | None = None,
    height_why: str | None = None,
    crs: str | None = None,
) -> None:
    """Refuse header names that contradict the roles of their columns.

    Looks at the header line (or the comment header, see
    :func:`_candidate_header`) only: the cost does not grow with the file.

    Parameters
    ----------
    table : TextTable
    format_name : str
        The declared format (a name of :data:`dgcalib_gui.io.formats.FORMATS`).
    index : mapping of str to int
        Each role read and its 0-based column.
    variant : str
        ``'projected'`` or ``'geographic'`` for navigation formats.
    explicit : bool
        The columns come from the user's ``columns`` mapping.
    key : str
        The project section for the messages (``'at'``, ``'navigation'``).
    angle_unit, height_unit, height_why : optional
        The declared units, checked against units in the names (``omega_rad``,
        ``Z (ft)``); ``height_why`` says where the height unit comes from.
    crs : str, optional
        The CRS of the positions, for the messages.

    Raises
    ------
    InputError
        ``FILE:LINE: header names ... where ... reads ...: what the file looks
        like; which format or columns mapping reads it``.
    """
    found = _candidate_header(table, index, explicit)
    if found is None:
        return
    header, line, _ = found
    fmt = formats.get(format_name)
    bad = []
    for role, col in index.items():
        if role not in formats.ROLES or col >= len(header):
            continue
        name = header[col]
        got = _known(name)
        if got is None or role in got:
            continue
        # one letter is ambiguous between a position and an attitude (Y for yaw or
        # longitude, H for heading or height): such a name is not refused there, nor
        # any one letter in an explicit mapping; within a group (x, y swapped) it is
        if len(formats.normalise(name)[0]) == 1 and (
                explicit or all(_group(r) != _group(role) for r in got)):
            continue
        bad.append((role, col, name, got))
    if bad:
        message = _contradiction(fmt, variant, header, bad, explicit, key, crs)
        raise InputError(table.path, message, line=line)
    for role, col in index.items():
        if role not in formats.ROLES or col >= len(header):
            continue
        unit = formats.normalise(header[col])[1]
        if unit is None:
            continue
        problem = _unit_problem(role, header[col], col, unit, key, angle_unit, height_unit,
                                height_why)
        if problem:
            raise InputError(table.path, problem, line=line)


def check_limits(table: TextTable, values: np.ndarray, columns: Mapping[str, int]) -> None:
    """Refuse values beyond the table's limit of their role (no Earth position has them).

    ``values`` (N, K) holds the columns ``columns`` (role to 0-based index) in that
    order; roles without a limit are not checked. One vectorised comparison.
    """
    limits = np.array([formats.ROLES[r].limit if r in formats.ROLES and
                       formats.ROLES[r].limit is not None else np.inf for r in columns])
    if not values.size or np.isinf(limits).all():
        return
    over = np.abs(values) > limits
    if not over.any():
        return
    r = int(np.flatnonzero(over.any(axis=1))[0])
    j = int(np.flatnonzero(over[r])[0])
    role, index = list(columns.items())[j]
    unit = formats.ROLES[role].unit
    raise InputError(
        table.path,
        f"{role} {values[r, j]:.6g} is beyond +-{limits[j]:g} ({unit}): no real file "
        f"has it; check the column order and the unit",
        line=table.line[r],
        column=index + 1,
    )
