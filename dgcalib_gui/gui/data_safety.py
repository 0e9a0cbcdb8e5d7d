"""The main window's data safety: recovery sidecar, files changed on disk, missing inputs.

One object per window (``window.safety``) joins :mod:`.recovery` and
:mod:`.file_watch` to the window through a handful of calls the window makes:
:meth:`DataSafety.opening` (offer a recovery copy), :meth:`DataSafety.project_set`
(watch the files, handle missing inputs), :meth:`DataSafety.edited` (update the
recovery copy), :meth:`DataSafety.saved` and :meth:`DataSafety.discarded`
(remove it). It uses only the window's public methods.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from PySide6.QtCore import QObject, Slot
from PySide6.QtWidgets import QMessageBox, QPushButton, QWidget

from ..errors import InputError
from ..io.project import Project
from . import feedback
from . import use_calibration as use_mod
from .file_watch import (
    ProjectFileWatcher,
    RelocateDialog,
    apply_relocations,
    missing_inputs,
    watched_files,
)
from .recovery import RecoveryFile

if TYPE_CHECKING:
    from .main_window import MainWindow


class DataSafety(QObject):
    """Keeps a window's unsaved work and its view of the files on disk safe."""

    def __init__(self, window: MainWindow) -> None:
        super().__init__(window)
        self.window = window
        self.recovery = RecoveryFile(window)
        self.watcher = ProjectFileWatcher(self)
        self.watcher.changed.connect(self._on_changed_on_disk)
        self.missing: list = []
        self.relocate_button = QPushButton("Relocate missing files…")
        self.relocate_button.setVisible(False)
        self.relocate_button.clicked.connect(self.relocate)
        window.statusBar().addPermanentWidget(self.relocate_button)

    # ---- patchable dialog ------------------------------------------------------
    @classmethod
    def ask_reload(cls, parent: QWidget, paths: list[str], unsaved: bool) -> bool:
        """True to reload after ``paths`` changed on disk (patchable)."""
        names = "\n".join(paths)
        extra = "\n\nYour unsaved changes to the project will be lost." if unsaved else ""
        answer = QMessageBox.question(
            parent, "Files changed on disk",
            f"These files changed on disk:\n{names}\n\nReload them?{extra}",
            QMessageBox.StandardButton.Yes | QMessageBox.StandardButton.No,
            QMessageBox.StandardButton.Yes)
        return answer == QMessageBox.StandardButton.Yes

    # ---- calls from the window ---------------------------------------------------
    def opening(self, project: Project) -> tuple[Project, bool]:
        """The project to open (the recovery copy when accepted), and whether it was."""
        project, restored = self.recovery.offer(project)
        self._log_recovery_error()
        if restored:
            self.window.log.log(f"restored unsaved changes of {project.path}", "warning")
        return project, restored

    def project_set(self, project: Project) -> bool:
        """Watch the files of a newly shown project; True when inputs are missing.

        Missing inputs are listed in the log, the relocation dialog is offered,
        and while some are still missing the window does not read the files.
        """
        self.watcher.watch(watched_files(project))
        self.missing = missing_inputs(project)
        if self.missing and self._relocate_missing():
            self.window.setWindowModified(True)
            self.edited()
            self.watcher.watch(watched_files(project))
        self._show_missing()
        return bool(self.missing)

    def edited(self) -> None:
        """The project changed in the window: rewrite the recovery copy."""
        if not self.recovery.update(self.window.project):
            self._log_recovery_error()

    def saved(self, old_path: Path | None) -> None:
        """After a normal save (also Save As: the old sidecar goes too)."""
        project = self.window.project
        for p in {old_path, project.path if project is not None else None}:
            self.recovery.remove(p)
        self._log_recovery_error()
        if project is not None:
            self.watcher.watch(watched_files(project))

    def discarded(self) -> None:
        """The user discarded the unsaved changes."""
        if self.window.project is not None:
            self.recovery.remove(self.window.project.path)

    # ---- missing inputs ----------------------------------------------------------
    def _relocate_missing(self) -> bool:
        window = self.window
        for m in self.missing:
            window.log.log(f"missing input file: {m.key}: {m.path}", "error")
        chosen = RelocateDialog.relocate(window, self.missing)
        changed = window.undo.record(  # one undoable command (undo.py)
            "relocation", lambda: apply_relocations(window.project, self.missing, chosen),
            lambda keys: "Relocate " + ", ".join(keys))
        for key in changed:
            window.log.log(f"relocated {key}: {chosen[key]}")
        self.missing = missing_inputs(window.project)
        return bool(changed)

    def _show_missing(self) -> None:
        self.relocate_button.setVisible(bool(self.missing))
        feedback.show_missing(self.window, self.missing, self.relocate)
        if self.missing:
            self.window.statusBar().showMessage(
                f"{len(self.missing)} input file(s) missing: "
                + ", ".join(m.key for m in self.missing))

    @Slot()
    def relocate(self) -> None:
        """The status-bar button: pick the missing files again, then read the project."""
        window = self.window
        if window.project is None:
            return
        self.missing = missing_inputs(window.project)
        if not self.missing or not self._relocate_missing():
            self._show_missing()
            return
        self.edited()
        if self.missing:
            window.setWindowModified(True)
            self._show_missing()
            return
        window.set_project(window.project)
        window.setWindowModified(True)

    # ---- files changed on disk -----------------------------------------------------
    @Slot(list)
    def _on_changed_on_disk(self, paths: list[str]) -> None:
        window = self.window
        project = window.project
        if project is None:
            return
        for p in paths:
            window.log.log(f"changed on disk: {p}", "warning")
        window.statusBar().showMessage("Changed on disk: " + ", ".join(Path(p).name
                                                                       for p in paths), 10000)
        project_file = str(project.path.absolute()) if project.path is not None else None
        reload_project = project_file in paths
        unsaved = window.isWindowModified()
        if not self.ask_reload(window, paths, unsaved and reload_project):
            feedback.show_reloaded(window, paths, reloaded=False)
            return
        if reload_project:
            try:
                fresh = Project.load(project.path)
            except InputError as exc:
                window.show_input_error(exc)
                return
            self.recovery.remove(project.path)
            compared = window.compare_path  # compared again with the new result
            window.set_project(fresh, run_calibration=window.output is not None
                               and window.output.result is not None)
            feedback.show_reloaded(window, paths, reloaded=True)
            use_mod.keep_compare(window, compared)
            return
        # an input file: read the data again, keeping the project as edited
        run = window.output is not None and window.output.result is not None
        compared = window.compare_path
        window.set_project(project, run_calibration=run)
        window.setWindowModified(unsaved)
        feedback.show_reloaded(window, paths, reloaded=True)
        use_mod.keep_compare(window, compared)

    def _log_recovery_error(self) -> None:
        if self.recovery.last_error:
            self.window.log.log(self.recovery.last_error, "warning")
            self.recovery.last_error = None
