"""JSON text a person can read and diff: ``json.dumps(obj, indent=2, ensure_ascii=False)``
with short lists of numbers on one line (the project file's layout).

The text is that of ``json.dumps(obj, indent=2, ensure_ascii=False)`` -- the same key
order, separators, escaping, and every scalar (number, string, bool, null) written by
``json`` itself, so that a float reads back as the same float -- except for one thing:
a list whose items are all numbers, bools or nulls, or all short strings, is written
on one line, ``[1.0, 0.0, 0.0]``, when that whole line (its indent, its key and a
comma after it, if any) fits in :data:`WIDTH` characters (``len``, not display
columns). A list that does not fit, holds a long string, mixes numbers and strings
or holds a list or an object is written one item a line, as before (``width=0``:
exactly ``json.dumps``). A matrix (a list of such lists) thus comes out one row a
line::

    "mounting": [
      [1.0, 0.0, 0.0],
      [0.0, -1.0, 0.0],
      [0.0, 0.0, -1.0]
    ]

``json.loads`` of the text equals ``json.loads`` of ``json.dumps(obj, indent=2)``.
No Qt here: the command line and the GUI both write project files with it.
"""

from __future__ import annotations

import json
from typing import Any

#: The widest line a short list is put on (characters, the indent included).
WIDTH = 88
#: A string of a one-line list is short when its JSON text (quotes included) is at
#: most this long (e.g. strip and image ids; not paths or notes).
SHORT_STRING = 32
INDENT = 2

#: What ``json.dumps(v, ensure_ascii=False)`` calls (``dumps`` makes one of these per
#: call); without indent, the encoder of a list of scalars is json's C encoder.
_ENCODER = json.JSONEncoder(ensure_ascii=False)
_SCALARS = (int, float, type(None))  # bool is an int


def dumps(obj: Any, width: int = WIDTH) -> str:
    """``json.dumps(obj, indent=2, ensure_ascii=False)``, short lists on one line.

    Raises what ``json.dumps`` raises: TypeError for a value JSON cannot hold,
    ValueError for a circular reference.
    """
    parts: list[str] = []
    _write(obj, 0, 0, 0, width, parts, set())
    return "".join(parts)


def _inline(value: list | tuple) -> str | None:
    """The one-line text of a list of scalars (or of short strings), else None."""
    if all(isinstance(v, _SCALARS) for v in value):
        return _ENCODER.encode(value)
    if all(isinstance(v, str) and len(_ENCODER.encode(v)) <= SHORT_STRING for v in value):
        return _ENCODER.encode(value)
    return None


def _write(value: Any, level: int, used: int, tail: int, width: int, out: list[str],
           seen: set[int]) -> None:
    """Append the text of ``value`` at nesting ``level``; ``used``: the characters
    before it on its line (indent and key), ``tail``: after it (1: a comma)."""
    if isinstance(value, str) or not isinstance(value, (dict, list, tuple)):
        out.append(_ENCODER.encode(value))  # a scalar (TypeError as json.dumps)
        return
    if not value:
        out.append("{}" if isinstance(value, dict) else "[]")
        return
    if id(value) in seen:
        raise ValueError("Circular reference detected")
    pad = " " * (INDENT * level)
    inner = " " * (INDENT * (level + 1))
    if isinstance(value, dict):
        seen.add(id(value))
        out.append("{")
        last = len(value) - 1
        for i, (key, item) in enumerate(value.items()):
            out.append("\n" if i == 0 else ",\n")
            head = f"{inner}{_key(key)}: "
            out.append(head)
            _write(item, level + 1, len(head), int(i < last), width, out, seen)
        out.append(f"\n{pad}}}")
        seen.discard(id(value))
        return
    # the line of the list: what is before it, the list, and a comma after it (n items
    # take at least 3n characters, with n - 1 ", " and the brackets: a long list is
    # not encoded twice)
    line = _inline(value) if used + 3 * len(value) + tail <= width else None
    if line is not None and used + len(line) + tail <= width:
        out.append(line)
        return
    seen.add(id(value))
    out.append("[")
    last = len(value) - 1
    for i, item in enumerate(value):
        out.append("\n" if i == 0 else ",\n")
        out.append(inner)
        _write(item, level + 1, len(inner), int(i < last), width, out, seen)
    out.append(f"\n{pad}]")
    seen.discard(id(value))


def _key(key: Any) -> str:
    """A dict key as ``json.dumps`` writes it: a str as is; an int, float, bool or
    None as its JSON text in quotes; anything else TypeError (``skipkeys`` False)."""
    if isinstance(key, str):
        return _ENCODER.encode(key)
    return _ENCODER.encode({key: 0})[1:-4]  # '{"1.5": 0}' -> '"1.5"'
