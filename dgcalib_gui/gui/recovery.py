"""A recovery copy of unsaved project changes: ``PROJECT.dgcal.recovery``.

Every change of the project in the window (a strip or image switched, the
settings) rewrites the sidecar beside the project file, atomically
(:mod:`dgcalib_gui.io.atomic`). A normal save or a discard removes it. When the
project is opened and a sidecar is there, the window crashed (or was killed)
with unsaved changes: :meth:`RecoveryFile.ask_restore` offers them; declined,
the sidecar is removed.

The sidecar is JSON, ``{"dgcalib_recovery": 1, "project_path": ..., "project":
{...}, "source_sha256": ..., "written": ..., "holder": {...}}``: the project
dictionary as the window held it; the SHA-256 of the project file the edits were
made on; when; and who wrote it (host, process id and start time, window). It
is validated like a project file when restored, and never executed. Projects
not saved yet have no folder and get no sidecar.

When the project is opened and a sidecar is there:

- it names another path (a copied project folder carries the original's): it is
  ignored, kept, and the log says so;
- its writer is alive (another window of this or another dgcalib process holds
  the project with unsaved changes): the window says so
  (:meth:`RecoveryFile.notify_open_elsewhere`) and leaves the sidecar alone;
- the file changed since the edits were made (its hash differs): the conflict is
  shown with the keys that differ (:meth:`RecoveryFile.ask_conflict`: keep the
  file, or restore the edits over it);
- otherwise the window crashed: :meth:`RecoveryFile.ask_restore`.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import socket
import uuid
import weakref
from pathlib import Path

import shiboken6
from PySide6.QtWidgets import QMessageBox, QWidget

from ..errors import InputError
from ..io import strict_json
from ..io.atomic import atomic_write_text
from ..io.input_files import read_text
from ..io.project import Project

RECOVERY_SUFFIX = ".recovery"
RECOVERY_VERSION = 1
MAX_DIFF_LINES = 30

#: The live recovery keepers of this process, by window token.
_LIVE: weakref.WeakValueDictionary[str, RecoveryFile] = weakref.WeakValueDictionary()


def _process_start(pid: int) -> str | None:
    """The start time of a process (Linux ``/proc``), to tell a reused pid; None elsewhere."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii", errors="replace") as f:
            return f.read().rsplit(")", 1)[1].split()[19]
    except (OSError, IndexError):
        return None


def _holder() -> dict:
    return {"host": socket.gethostname(), "pid": os.getpid(),
            "started": _process_start(os.getpid())}


def _same_file(a: str | os.PathLike, b: str | os.PathLike) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.abspath(a) == os.path.abspath(b)


def diff_lines(file_data: dict, recovered: dict, prefix: str = "") -> list[str]:
    """``key.path: in the file X, in the recovered edits Y`` for every key that differs."""
    out: list[str] = []
    for key in list(dict.fromkeys(list(file_data) + list(recovered))):
        a, b = file_data.get(key, _ABSENT), recovered.get(key, _ABSENT)
        path = f"{prefix}{key}"
        if a == b:
            continue
        if isinstance(a, dict) and isinstance(b, dict):
            out += diff_lines(a, b, path + ".")
            continue
        out.append(f"{path}: in the file {_shown(a)}, in the recovered edits {_shown(b)}")
    return out


_ABSENT = object()


def _shown(v) -> str:
    if v is _ABSENT:
        return "(absent)"
    text = json.dumps(v, ensure_ascii=False)
    return text if len(text) <= 60 else text[:57] + "..."


def recovery_path(project_path: str | os.PathLike) -> Path:
    """``x.dgcal`` -> ``x.dgcal.recovery`` beside it."""
    p = Path(project_path)
    return p.with_name(p.name + RECOVERY_SUFFIX)


def read_recovery(project_path: str | os.PathLike) -> Project | None:
    """The recovered project of ``project_path``, or None (no sidecar, or one not usable).

    Raises
    ------
    InputError
        When the sidecar exists but is not a valid recovery file (named in the
        message); the caller decides whether to drop it.
    """
    found = read_recovery_file(project_path)
    return None if found is None else found[0]


def read_recovery_file(project_path: str | os.PathLike) -> tuple[Project, dict] | None:
    """The recovered project and the sidecar's other entries, or None (no sidecar)."""
    side = recovery_path(project_path)
    if not side.exists():
        return None
    # as strict as a project file: a regular file of bounded size, standard JSON
    content = strict_json.loads(read_text(side, "recovery file"), side)
    if not (isinstance(content, dict) and content.get("dgcalib_recovery") == RECOVERY_VERSION
            and isinstance(content.get("project"), dict)):
        raise InputError(side, "not a dgcalib recovery file")
    project = Project(content["project"], side)  # errors name the sidecar
    project.validate()
    project.path = Path(project_path)
    return project, {k: v for k, v in content.items() if k != "project"}


class RecoveryFile:
    """Keeps the sidecar of the window's project up to date.

    Parameters
    ----------
    parent : QWidget
        The window (parent of the dialog).
    """

    def __init__(self, parent: QWidget) -> None:
        self.parent = parent
        self.last_error: str | None = None
        self.token = uuid.uuid4().hex
        _LIVE[self.token] = self

    def holds(self, project_path: str | os.PathLike) -> bool:
        """Whether this keeper's window is alive with unsaved changes of ``project_path``."""
        window = self.parent
        if window is None or not shiboken6.isValid(window):
            return False
        project = getattr(window, "project", None)
        return (project is not None and project.path is not None and window.isVisible()
                and window.isWindowModified() and _same_file(project.path, project_path))

    @classmethod
    def notify_open_elsewhere(cls, parent: QWidget, project_path: Path, where: str) -> None:
        """Say that another window holds the project with unsaved changes (patchable)."""
        QMessageBox.information(
            parent, "Project open elsewhere",
            f"{project_path.name} is open in {where} with unsaved changes.\n\nThis window "
            "shows the file as last saved; save or close the other window first, or the "
            "two will hold different versions.")

    @classmethod
    def ask_conflict(cls, parent: QWidget, project_path: Path, side: Path,
                     differences: list[str]) -> str:
        """``"keep"`` the file or ``"restore"`` the edits over it (patchable)."""
        box = QMessageBox(QMessageBox.Icon.Warning, "Recovered changes and a changed file",
                          f"{project_path.name} has unsaved changes from a session that did "
                          f"not end normally (kept in {side.name}), but the file changed on "
                          "disk since they were made.\n\nKeep the file as it is now, or "
                          "restore the recovered changes over it? (Show Details compares "
                          "them.)", parent=parent)
        box.setDetailedText("\n".join(differences))
        keep = box.addButton("Keep the File", QMessageBox.ButtonRole.RejectRole)
        box.addButton("Restore the Changes", QMessageBox.ButtonRole.AcceptRole)
        box.setDefaultButton(keep)
        box.exec()
        return "keep" if box.clickedButton() is keep else "restore"

    def _holder_elsewhere(self, meta: dict, project_path: Path) -> str | None:
        """Who else holds the project with unsaved changes, or None."""
        holder = meta.get("holder")
        if not isinstance(holder, dict) or holder.get("host") != socket.gethostname():
            return None
        pid = holder.get("pid")
        if not isinstance(pid, int):
            return None
        token = holder.get("window")
        if pid == os.getpid():
            other = _LIVE.get(token) if isinstance(token, str) else None
            if other is not None and other is not self and other.holds(project_path):
                return "another window of this session"
            return None
        started = _process_start(pid)
        if started is None or started != holder.get("started"):
            return None  # gone (a crash), or its pid reused by another program
        return f"another dgcalib window (process {pid})"

    @classmethod
    def ask_restore(cls, parent: QWidget, project_path: Path, side: Path) -> bool:
        """True to restore the unsaved changes found in ``side`` (patchable)."""
        answer = QMessageBox.question(
            parent, "Recover unsaved changes",
            f"{project_path.name} has unsaved changes from a session that did not end "
            f"normally (kept in {side.name}).\n\nRestore them? (No discards them.)",
            QMessageBox.StandardButton.Yes | QMessageBox.StandardButton.No,
            QMessageBox.StandardButton.Yes)
        return answer == QMessageBox.StandardButton.Yes

    def update(self, project: Project | None) -> bool:
        """Write the sidecar of ``project``; False (and ``last_error``) when it fails."""
        if project is None or project.path is None:
            return False
        content = {"dgcalib_recovery": RECOVERY_VERSION, "project_path": str(project.path),
                   "project": project.data, "source_sha256": project.source_sha256,
                   "written": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
                   "holder": {**_holder(), "window": self.token}}
        try:
            atomic_write_text(recovery_path(project.path),
                              json.dumps(content, indent=1, ensure_ascii=False) + "\n")
        except (InputError, TypeError, ValueError) as exc:
            self.last_error = str(exc)
            return False
        self.last_error = None
        return True

    def remove(self, project_path: str | os.PathLike | None) -> None:
        """Remove the sidecar (after a save or a discard)."""
        if project_path is None:
            return
        try:
            recovery_path(project_path).unlink()
        except FileNotFoundError:
            pass
        except OSError as exc:
            self.last_error = f"{recovery_path(project_path)}: cannot remove: {exc.strerror}"

    def offer(self, project: Project) -> tuple[Project, bool]:
        """The project to open: the recovered one when the user says so.

        Returns
        -------
        (Project, bool)
            The project, and True when it was restored from the sidecar (it then
            has unsaved changes).
        """
        if project.path is None:
            return project, False
        side = recovery_path(project.path)
        try:
            found = read_recovery_file(project.path)
        except InputError as exc:
            self.last_error = f"recovery file ignored: {exc}"
            return project, False
        if found is None:
            return project, False
        recovered, meta = found
        named = meta.get("project_path")
        if isinstance(named, str) and not _same_file(named, project.path):
            self.last_error = (f"recovery file ignored: {side} holds unsaved changes of "
                               f"{named}, not of this file (a copied project folder?); "
                               "it is left as it is")
            return project, False
        elsewhere = self._holder_elsewhere(meta, project.path)
        if elsewhere is not None:
            self.notify_open_elsewhere(self.parent, project.path, elsewhere)
            return project, False
        if recovered.data == project.data:
            self.remove(project.path)
            return project, False
        base = meta.get("source_sha256")
        if isinstance(base, str) and project.source_sha256 not in (None, base):
            differences = diff_lines(project.data, recovered.data)
            if len(differences) > MAX_DIFF_LINES:
                differences = differences[:MAX_DIFF_LINES] + [
                    f"... and {len(differences) - MAX_DIFF_LINES} more"]
            if self.ask_conflict(self.parent, project.path, side, differences) == "keep":
                self.remove(project.path)
                return project, False
            recovered.source_sha256 = project.source_sha256  # edits over the file as now
            return recovered, True
        if self.ask_restore(self.parent, project.path, side):
            recovered.source_sha256 = project.source_sha256
            return recovered, True
        self.remove(project.path)
        return project, False
