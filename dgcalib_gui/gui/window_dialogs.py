"""The main window's dialogs, each a patchable class method.

Tests replace them (``monkeypatch.setattr(MainWindow, "show_error", ...)``)
instead of clicking; :class:`~dgcalib_gui.gui.main_window.MainWindow` inherits
them.
"""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QFileDialog, QMessageBox, QWidget

from ..io.project import PROJECT_SUFFIX
from . import use_calibration as use_mod
from .about import about_text


class WindowDialogs:
    """Mixin of the main window's modal dialogs (class methods, no state)."""

    @classmethod
    def ask_save_changes(cls, parent: QWidget) -> str:
        """``"save"``, ``"discard"`` or ``"cancel"``."""
        buttons = (QMessageBox.StandardButton.Save | QMessageBox.StandardButton.Discard
                   | QMessageBox.StandardButton.Cancel)
        answer = QMessageBox.question(parent, "Unsaved changes",
                                      "The project has unsaved changes. Save them?", buttons,
                                      QMessageBox.StandardButton.Save)
        return {QMessageBox.StandardButton.Save: "save",
                QMessageBox.StandardButton.Discard: "discard"}.get(answer, "cancel")

    @classmethod
    def show_error(cls, parent: QWidget, title: str, text: str, details: str = "") -> None:
        box = QMessageBox(QMessageBox.Icon.Critical, title, text, QMessageBox.StandardButton.Ok,
                          parent)
        if details:
            box.setDetailedText(details)
        box.exec()

    @classmethod
    def ask_open_path(cls, parent: QWidget, folder: str) -> str:
        path, _ = QFileDialog.getOpenFileName(parent, "Open project", folder,
                                              f"dgcalib projects (*{PROJECT_SUFFIX});;All (*)")
        return path

    @classmethod
    def ask_save_path(cls, parent: QWidget, title: str, suggested: str, filters: str) -> str:
        """A path to write; the dialog does not ask "replace?": the caller refuses an
        input of the project first (io/atomic.py), then asks (``feedback.ask_replace``)."""
        path, _ = QFileDialog.getSaveFileName(parent, title, suggested, filters,
                                              options=QFileDialog.Option.DontConfirmOverwrite)
        return path

    @classmethod
    def ask_eo_options(cls, parent: QWidget, has_shifts: bool,
                       unavailable: dict | None = None) -> dict | None:
        """``{"format", "frame", "apply_shifts"}`` or None when cancelled.

        ``unavailable``: frame -> why it cannot be chosen (greyed out in the dialog).
        """
        return use_mod.EOExportDialog.ask(parent, has_shifts, unavailable)

    @classmethod
    def ask_calibration_path(cls, parent: QWidget, folder: str) -> str:
        path, _ = QFileDialog.getOpenFileName(parent, "Compare with calibration file", folder,
                                              "Calibration (*.json);;All (*)")
        return path

    @classmethod
    def show_comparison(cls, parent: QWidget, title: str, comparison,
                        paths: tuple[str, str]) -> None:
        """The comparison table, beside the window (not modal; one at a time)."""
        from .compare_view import CompareDialog

        old = getattr(parent, "compare_dialog", None)
        geometry = None
        if old is not None:  # (a new result: the table in its place, not taking the focus)
            geometry = old.geometry()
            old.close()
        dialog = CompareDialog(comparison, (comparison.a_name, comparison.b_name), paths,
                               title, parent)
        dialog.setAttribute(Qt.WidgetAttribute.WA_DeleteOnClose)
        parent.compare_dialog = dialog
        dialog.destroyed.connect(  # (this one's: a replaced table is destroyed later)
            lambda *_, d=dialog: getattr(parent, "compare_dialog", None) is d
            and setattr(parent, "compare_dialog", None))
        if geometry is not None:
            dialog.setAttribute(Qt.WidgetAttribute.WA_ShowWithoutActivating)
            dialog.setGeometry(geometry)
        dialog.show()

    @classmethod
    def show_about(cls, parent: QWidget) -> None:
        QMessageBox.about(parent, "About dgcalib", about_text())
