"""User preferences kept with QSettings (window layout, recent files) and the samples."""

from __future__ import annotations

import os
from pathlib import Path

from PySide6.QtCore import QSettings

import dgcalib_gui

from ..io.project import PROJECT_SUFFIX

ORGANIZATION = "dgcalib"
APPLICATION = "dgcalib-gui"
MAX_RECENT = 10
#: Environment variable: a folder for the preferences instead of the user's own
#: (the test suite sets it, so a test run never touches the user's recent files).
SETTINGS_DIR_ENV = "DGCALIB_SETTINGS_DIR"


def app_settings() -> QSettings:
    """The user's preferences (window geometry, recent files); INI format.

    With ``$DGCALIB_SETTINGS_DIR`` set, the file ``dgcalib-gui.ini`` in that folder
    (the test suite's own scope); tests may also point ``QSettings.setPath``.
    """
    folder = os.environ.get(SETTINGS_DIR_ENV)
    if folder:
        return QSettings(os.path.join(folder, f"{APPLICATION}.ini"), QSettings.Format.IniFormat)
    return QSettings(QSettings.Format.IniFormat, QSettings.Scope.UserScope, ORGANIZATION,
                     APPLICATION)


def sample_projects() -> list[Path]:
    """``sample_projects/*/project.dgcal`` beside the package (a source checkout)."""
    folder = Path(dgcalib_gui.__file__).resolve().parents[1] / "sample_projects"
    return sorted(folder.glob(f"*/project{PROJECT_SUFFIX}"))


def recent_files() -> list[str]:
    value = app_settings().value("recent_files", [])
    if isinstance(value, str):
        value = [value]
    return [str(v) for v in (value or [])]


def add_recent(path: str | Path) -> None:
    path = str(Path(path).resolve())
    files = [path] + [f for f in recent_files() if f != path]
    app_settings().setValue("recent_files", files[:MAX_RECENT])
