"""The icons of the application, drawn for it (``resources/icons/*.svg``).

Every icon is an SVG on a 24 x 24 grid, stroked 2 units wide with round caps and
joins, in a mid-tone slate (#718096) that keeps a contrast of at least 3.4:1 on
white, on light grey and on the dark window colours of dark themes; the accents
(run green #2e9a42, cancel/clear red #e04848, export arrow and pencil blue
#1c7ed6) are mid-tones too. Closed bodies carry the stroke colour at 18 % opacity.
docs/desktop-integration.md describes the style for whoever draws the next one.

The files are read through :func:`dgcalib_gui.resource_files.resources`
(``importlib.resources``), so an installed wheel has them.
"""

from __future__ import annotations

import atexit
import difflib
from contextlib import ExitStack
from functools import lru_cache
from importlib import resources as _ir

from PySide6.QtGui import QIcon

from ..resource_files import APP_ICON_FILE, ICON_FOLDER, icon_names, resource


class UnknownIconError(LookupError):
    """There is no icon of that name in ``resources/icons``."""


#: as_file gives the file itself when it is on disk (a wheel, a checkout) and a
#: temporary copy for a zipped install; the SVG icon engine reads the file again for
#: each new size, so the copies are kept until the interpreter exits.
_FILES = ExitStack()
atexit.register(_FILES.close)


def _load(item) -> QIcon:
    return QIcon(str(_FILES.enter_context(_ir.as_file(item))))


@lru_cache(maxsize=None)
def icon(name: str) -> QIcon:
    """The icon ``resources/icons/<name>.svg``.

    Parameters
    ----------
    name : str
        The file name without ``.svg`` (``"open"``, ``"run"``, ``"export_eo"`` ...).

    Raises
    ------
    UnknownIconError
        When there is no such icon: the message lists the nearest names.
    """
    known = icon_names()
    if name not in known:
        near = difflib.get_close_matches(name, known, n=3) or known
        raise UnknownIconError(f"no icon {name!r} in dgcalib_gui.resources/{ICON_FOLDER}; "
                               f"known icons near it: {', '.join(near)}")
    return _load(resource(f"{ICON_FOLDER}/{name}.svg"))


@lru_cache(maxsize=None)
def app_icon() -> QIcon:
    """The application's icon (a camera frustum over an IMU axis triad)."""
    return _load(resource(APP_ICON_FILE))
