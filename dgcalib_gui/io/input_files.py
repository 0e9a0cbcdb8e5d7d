"""Opening inputs: regular files only, of a size the readers can hold.

Every reader calls :func:`regular_file` before it opens a file, so a FIFO (which
would block the read forever), a folder, a device (``/dev/zero`` never ends) or a
file larger than the documented limits is one clear line instead of a hang or a
MemoryError.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from ..errors import InputError

#: Largest text input (AT, navigation, events, trajectory text): 1 GiB, about
#: fifteen million images; the readers need a few times the file size in memory
#: (and a text input holds at most ``text_table.MAX_LINES`` lines).
MAX_TEXT_BYTES = 1 << 30
#: Largest project or calibration file (JSON): 256 MiB.
MAX_JSON_BYTES = 256 << 20


def node_kind(mode: int) -> str:
    """What a file-system node that is not a regular file is, for messages."""
    for test, name in ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


def regular_file(path: str | os.PathLike, what: str = "file",
                 max_bytes: int | None = MAX_TEXT_BYTES, where: str = "") -> os.stat_result:
    """``os.stat`` of an input that is a regular file within ``max_bytes``.

    Parameters
    ----------
    path : path-like
    what : str
        What the file is, for the messages (``"project file"``).
    max_bytes : int or None
        Size limit; None for none (memory-mapped binary files).
    where : str
        Which key names it, for the messages (``"at.path in P.dgcal"``).

    Raises
    ------
    InputError
        ``FILE: WHAT not found``, ``FILE: is a FIFO (named pipe), not a WHAT``,
        ``FILE: 2.0 GiB is more than WHAT can be (at most 1.0 GiB)``, ...
    """
    named = f" ({where})" if where else ""
    try:
        st = os.stat(path)  # follows links; never opens the file
    except FileNotFoundError:
        raise InputError(path, f"{what} not found{named}") from None
    except (OSError, ValueError) as exc:
        raise InputError(path, f"cannot read the {what}{named}: "
                         f"{getattr(exc, 'strerror', None) or exc}") from None
    if not stat.S_ISREG(st.st_mode):
        wanted = "a regular file" if what == "file" else f"a {what} (a regular file)"
        raise InputError(path, f"is {node_kind(st.st_mode)}, not {wanted}{named}")
    if max_bytes is not None and st.st_size > max_bytes:
        raise InputError(path, f"{_size(st.st_size)} is more than a {what} can be here (at "
                         f"most {_size(max_bytes)}){named}; is it the right file?")
    return st


def _size(n: int) -> str:
    for unit, scale in (("GiB", 1 << 30), ("MiB", 1 << 20), ("kiB", 1 << 10)):
        if n >= scale:
            return f"{n / scale:.1f} {unit}"
    return f"{n} bytes"


def read_bytes(path: str | os.PathLike, what: str, max_bytes: int = MAX_JSON_BYTES) -> bytes:
    """The bytes of a small input after :func:`regular_file`."""
    regular_file(path, what, max_bytes)
    try:
        return Path(path).read_bytes()
    except OSError as exc:
        raise InputError(path, f"cannot read: {exc.strerror or exc}") from None


def decode_utf8(path: str | os.PathLike, data: bytes) -> str:
    """UTF-8 text, a byte-order mark dropped; :class:`InputError` otherwise."""
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(path, f"not a UTF-8 text file ({exc.reason})") from None


def read_text(path: str | os.PathLike, what: str, max_bytes: int = MAX_JSON_BYTES) -> str:
    """The UTF-8 text (a BOM dropped) of a small input after :func:`regular_file`."""
    return decode_utf8(path, read_bytes(path, what, max_bytes))
