"""Strict JSON for dgcalib's input files (the project file, a calibration file).

:func:`loads` reads JSON as the standard says, where Python's :func:`json.loads`
is lenient: ``NaN``, ``Infinity`` and ``-Infinity`` are refused (with their line),
and so is a key given twice in one object (Python would keep only the last). A
float literal beyond range (``1e400``) reads as an infinity and an integer literal
stays an ``int``: the schema refuses them with their key path
(:mod:`.schema_nodes`). Every problem is one :class:`~dgcalib_gui.errors.InputError`.
"""

from __future__ import annotations

import json
import os
import re
from typing import Any

from ..errors import InputError


class _Refused(ValueError):
    """What the parse hooks raise (a message without the file)."""


def _no_constant(name: str):
    raise _Refused(f"{name} is not a JSON number (write null for an unknown value)")


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict:
    out = dict(pairs)
    if len(out) != len(pairs):
        seen: set = set()
        key = next(k for k, _ in pairs if k in seen or seen.add(k))
        raise _Refused(f"key {key!r} is given twice in one object (JSON would keep only the "
                       "last)")
    return out


_STRING = re.compile(r'"(?:[^"\\\n]|\\.)*"')
_CONSTANT = re.compile(r"(?<![\w.])(-?Infinity|NaN)\b")
_BIG_INTEGER = re.compile(r"(?<![\w.])-?\d{4301,}")


def _line_of(pattern: re.Pattern, text: str) -> int | None:
    """The line of the first match of ``pattern`` outside the strings of ``text``
    (only when a parse failed: the strings are blanked out first)."""
    masked = _STRING.sub(lambda m: " " * len(m.group()), text)
    m = pattern.search(masked)
    return masked.count("\n", 0, m.start()) + 1 if m else None


def loads(text: str, path: str | os.PathLike | None = None) -> Any:
    """Parse strict JSON (module docstring).

    Raises
    ------
    InputError
        ``path`` and, where known, the line (and column of a syntax error).
    """
    try:
        return json.loads(text, parse_constant=_no_constant, object_pairs_hook=_unique_keys)
    except json.JSONDecodeError as exc:
        raise InputError(path, f"not valid JSON: {exc.msg}", exc.lineno, exc.colno) from None
    except _Refused as exc:
        line = _line_of(_CONSTANT, text) if "JSON number" in str(exc) else None
        raise InputError(path, f"not valid JSON: {exc}", line) from None
    except ValueError as exc:  # an integer literal of more than 4300 digits
        digits = re.search(r"has (\d+) digits", str(exc))
        raise InputError(path, "not valid JSON: an integer literal " + (
            f"of {digits.group(1)} digits " if digits else "") + "is beyond the range of a "
            "number", _line_of(_BIG_INTEGER, text)) from None
    except RecursionError:
        raise InputError(path, "not valid JSON: nested too deeply") from None
