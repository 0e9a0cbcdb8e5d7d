"""The data files of the application (icons, desktop entry, AppStream), as package data.

They live in the repository's top-level ``resources/`` folder, which ``pyproject.toml``
maps onto the package ``dgcalib_gui.resources`` (``[tool.setuptools.package-dir]``), so
that a wheel installs them inside ``dgcalib_gui/resources/`` and an editable install
(``pip install -e .``) finds them through setuptools' import hook. A source checkout
run with ``PYTHONPATH=.`` has no such package on the path: :func:`resources` then
registers the checkout's folder under the same name, so that the files are read
through :mod:`importlib.resources` in every case, always from the tree this
``dgcalib_gui`` was imported from (never from another checkout's editable install).

No Qt here: the GUI's icon loader (``gui/icons.py``) builds on this module.
"""

from __future__ import annotations

import difflib
import importlib.util
import sys
from importlib import resources as _ir
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # importlib.resources.abc from Python 3.11; importlib.abc goes in 3.14
    from importlib.resources.abc import Traversable

#: The reverse-DNS id of the application (AppStream id, desktop file and icon name).
APP_ID = "io.github.dgcalib.dgcalib"
#: The package the data files are installed as.
PACKAGE = "dgcalib_gui.resources"
#: The desktop entry, the AppStream metadata, the MIME type and the application icon.
DESKTOP_FILE = f"{APP_ID}.desktop"
METAINFO_FILE = f"{APP_ID}.metainfo.xml"
MIME_FILE = f"{APP_ID}.mime.xml"
APP_ICON_FILE = f"{APP_ID}.svg"
ICON_FOLDER = "icons"


def _checkout_folder() -> Path | None:
    """``resources/`` beside this package when it is a source checkout, else None."""
    folder = Path(__file__).resolve().parent.parent / "resources"
    # The desktop file's name is the mark: a stray top-level 'resources' folder that
    # another distribution put into site-packages is not ours.
    if (folder / "__init__.py").is_file() and (folder / DESKTOP_FILE).is_file():
        return folder
    return None


def _register(folder: Path) -> None:
    """Import ``folder`` as the package :data:`PACKAGE` (a checkout run from its tree)."""
    current = sys.modules.get(PACKAGE)
    if current is not None and Path(current.__file__).resolve().parent == folder:
        return
    spec = importlib.util.spec_from_file_location(
        PACKAGE, folder / "__init__.py", submodule_search_locations=[str(folder)])
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    sys.modules[PACKAGE] = module
    parent = sys.modules["dgcalib_gui"]
    parent.resources = module


def resources() -> Traversable:
    """The folder of the data files, through :func:`importlib.resources.files`.

    Returns
    -------
    importlib.abc.Traversable
        ``dgcalib_gui/resources/`` of an installed wheel, or ``resources/`` of the
        source tree this package was imported from (checkout or editable install).
    """
    folder = _checkout_folder()
    if folder is not None:
        _register(folder)
    return _ir.files(PACKAGE)


def resource(name: str) -> Traversable:
    """The data file ``name`` (a path relative to the folder, e.g. ``"icons/open.svg"``).

    Raises
    ------
    FileNotFoundError
        When there is no such file, naming the folder and the nearest known names.
    """
    root = resources()
    item = root.joinpath(*name.split("/"))
    if not item.is_file():
        parent = root.joinpath(*name.split("/")[:-1]) if "/" in name else root
        known = sorted(p.name for p in parent.iterdir()) if parent.is_dir() else []
        near = difflib.get_close_matches(name.rsplit("/", 1)[-1], known, n=3)
        hint = f"; nearest: {', '.join(near)}" if near else ""
        raise FileNotFoundError(f"{PACKAGE}: no data file {name!r} in {root}{hint}")
    return item


def icon_names() -> list[str]:
    """The names of the action icons (``icons/NAME.svg``), sorted."""
    folder = resources().joinpath(ICON_FOLDER)
    return sorted(p.name[:-4] for p in folder.iterdir() if p.name.endswith(".svg"))
