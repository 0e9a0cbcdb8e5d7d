"""What the window tells the user in its message bar, and where its file dialogs start.

- :func:`show_written`: an export's files, every one, with "Open folder" (and
  "Open file" for a single file); the folder is remembered for that kind.
- :func:`show_run_warnings`: one message summarising a run's warnings and
  diagnostics ("2 warnings: <first> … Show all"), replaced by the next run's.
- :func:`show_problem`: an error that needs no decision (an export that could not
  be written, a file that cannot be compared), with "Show log".
- :func:`show_reloaded`, :func:`show_missing`: files changed on disk, inputs missing.
- :func:`last_folder`, :func:`remember_folder`, :func:`suggest_path`: the last
  folder per kind of file (QSettings ``last_folder/<kind>``), instead of every
  dialog starting in the project folder.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TYPE_CHECKING

from PySide6.QtCore import QUrl
from PySide6.QtGui import QDesktopServices
from PySide6.QtWidgets import QMessageBox, QWidget

from . import message_bar as mb
from .preferences import app_settings

if TYPE_CHECKING:
    from .main_window import MainWindow

#: The kinds of file whose last folder is remembered (QSettings ``last_folder/<kind>``).
FOLDER_KINDS = ("project", "calibration", "report", "eo", "plots", "compare")
#: Longest first warning shown in the bar (the rest in its tooltip and the log).
FIRST_WARNING_CHARS = 160
RUN_KEY, DISK_KEY, MISSING_KEY = "run-warnings", "disk", "missing"


# ---- folders ------------------------------------------------------------------
def _key(kind: str) -> str:
    if kind not in FOLDER_KINDS:
        raise ValueError(f"folder kind {kind!r}: use one of {', '.join(FOLDER_KINDS)}")
    return f"last_folder/{kind}"


def last_folder(kind: str) -> Path | None:
    """The folder last used for ``kind`` (None when none, or it is gone)."""
    value = app_settings().value(_key(kind))
    if not value:
        return None
    folder = Path(str(value))
    return folder if folder.is_dir() else None


def remember_folder(kind: str, path: str | Path) -> None:
    """Remember the folder of ``path`` (a file, or a folder) for ``kind``."""
    p = Path(path).absolute()
    app_settings().setValue(_key(kind), str(p if p.is_dir() else p.parent))


def start_folder(w: MainWindow, kind: str, *fallback_kinds: str) -> Path:
    """Where a dialog for ``kind`` starts: its last folder, else the project's, else cwd."""
    for k in (kind, *fallback_kinds):
        folder = last_folder(k)
        if folder is not None:
            return folder
    project = w.project
    if project is not None and project.path is not None:
        return Path(project.path).absolute().parent
    return Path.cwd()


def suggest_path(w: MainWindow, kind: str, name: str) -> str:
    """``name`` in :func:`start_folder` (the file dialog's suggestion)."""
    return str(start_folder(w, kind) / name)


# ---- links -----------------------------------------------------------------------
def open_path(path: str | Path) -> bool:
    """Open a file or folder with the desktop's application (QDesktopServices)."""
    return bool(QDesktopServices.openUrl(QUrl.fromLocalFile(str(Path(path).absolute()))))


def open_or_say(w: MainWindow, path: str | Path) -> bool:
    """:func:`open_path`, and a warning in the bar when no application opened it."""
    if open_path(path):
        return True
    show_notice(w, "Could not open", f"{Path(path).absolute()}: the desktop has no "
                "application for it (no file manager?); open it yourself")
    return False


def show_log(w: MainWindow) -> None:
    w.log_dock.show()
    w.log_dock.raise_()
    w.log.verticalScrollBar().setValue(w.log.verticalScrollBar().maximum())


def show_all_warnings(w: MainWindow) -> None:
    """The diagnostics box of the results dock (when there are any) and the log."""
    show_log(w)
    if w.results.diagnostics:
        w.results_dock.show()
        w.results_dock.raise_()
        w.results.diagnostics_text.setFocus()


# ---- messages ----------------------------------------------------------------------
def show_written(w: MainWindow, what: str, files: Iterable[str | Path], kind: str,
                 note: str = "") -> mb.Message:
    """An export wrote ``files``: every one in the bar and the log; remember the folder."""
    files = [Path(f).absolute() for f in files]
    for f in files:
        w.log.log(f"written: {f}")
    folders = list(dict.fromkeys(f.parent for f in files))
    if folders:
        remember_folder(kind, folders[0])
    names = ", ".join(f.name if f.parent == folders[0] else str(f) for f in files)
    where = f" in {folders[0]}" if folders else ""
    text = f"{len(files)} file{'s' if len(files) != 1 else ''} written{where}: {names}"
    links: list[tuple[str, Callable[[], object]]] = []
    if len(files) == 1:
        links.append(("Open file", lambda f=files[0]: open_or_say(w, f)))
    if folders:
        links.append(("Open folder", lambda d=folders[0]: open_or_say(w, d)))
    detail = "\n".join(str(f) for f in files) + (f"\n{note}" if note else "")
    return w.message_bar.success(text + (f" ({note})" if note else ""), title=what,
                                 links=links, detail=detail, key=export_key(kind))


def export_key(kind: str) -> str:
    """The bar's key of an export's message: a success replaces the failure before it."""
    return f"export:{kind}"


def show_problem(w: MainWindow, title: str, text: str, key: str | None = None) -> mb.Message:
    """An error the user need not decide on: the bar (critical) and the log."""
    w.log.log(f"{title}: {text}", "error")
    return w.message_bar.critical(text, title=title, links=[("Show log", lambda: show_log(w))],
                                  key=key)


def show_notice(w: MainWindow, title: str, text: str) -> mb.Message:
    """Something that could not be done for a reason the user can remove (a warning)."""
    return w.message_bar.warning(text, title=title)


def run_warnings(out) -> list[str]:
    """A run's warnings, each once: the diagnostics first, then reading and run warnings."""
    result = out.result
    found: list[str] = []
    if result is not None:
        found += [str(d) for d in getattr(result, "diagnostics", None) or []]
    found += list(out.data.report.warnings) + list(out.warnings)
    if result is not None:
        found += list(result.warnings)
    return list(dict.fromkeys(found))


def show_run_warnings(w: MainWindow, out) -> mb.Message | None:
    """One bar message for a run's warnings (none: the previous run's is removed)."""
    found = run_warnings(out)
    if not found:
        w.message_bar.remove_key(RUN_KEY)
        return None
    first = found[0]
    if len(first) > FIRST_WARNING_CHARS:
        cut = first[:FIRST_WARNING_CHARS - 1]  # at a space: never inside a number
        first = (cut.rsplit(" ", 1)[0] if " " in cut else cut).rstrip(" ,;:") + "…"
    n = len(found)
    text = f"{n} warning{'s' if n != 1 else ''}: {first}" + (" …" if n > 1 else "")
    return w.message_bar.warning(
        text, title="Calibration" if out.result is not None else "Reading the files",
        links=[("Show all", lambda: show_all_warnings(w))], key=RUN_KEY,
        detail="\n".join(f"• {x}" for x in found))


def show_reloaded(w: MainWindow, paths: list[str], reloaded: bool) -> mb.Message:
    """Files changed on disk: reloaded (info) or not (warning: the view is stale)."""
    names = ", ".join(Path(p).name for p in paths)
    if reloaded:
        return w.message_bar.info(f"reloaded {names}", title="Changed on disk", key=DISK_KEY,
                                  detail="\n".join(paths))
    return w.message_bar.warning(f"{names} changed; not reloaded: the results shown are "
                                 "of the old files", title="Changed on disk", key=DISK_KEY,
                                 detail="\n".join(paths))


def show_missing(w: MainWindow, missing: list, relocate: Callable[[], object]) -> None:
    """Missing input files (critical, with "Relocate…"); none: the message goes."""
    if not missing:
        w.message_bar.remove_key(MISSING_KEY)
        return
    w.message_bar.critical(
        f"{len(missing)} input file(s) missing: " + ", ".join(str(m.path) for m in missing),
        title="Cannot read the project", key=MISSING_KEY,
        links=[("Relocate…", relocate)])


# ---- a question before writing files the user did not name -------------------------
def ask_replace(parent: QWidget, paths: list[Path]) -> bool:
    """True to replace ``paths`` (the file the user chose and those written beside it:
    the file dialog does not ask, the policy's refusals come first)."""
    names = "\n".join(str(p) for p in paths)
    answer = QMessageBox.question(
        parent, "Replace files?",
        f"These files exist already and would be written:\n{names}\n\nReplace them?",
        QMessageBox.StandardButton.Yes | QMessageBox.StandardButton.Cancel,
        QMessageBox.StandardButton.Cancel)
    return answer == QMessageBox.StandardButton.Yes
