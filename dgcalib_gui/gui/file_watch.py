"""Files on disk while a project is open: changes, and inputs that are missing.

:class:`ProjectFileWatcher` watches the project file and its input files (AT,
navigation or trajectory, events) with a ``QFileSystemWatcher``. A change is
reported once (changes within :data:`SETTLE_MS` are collected) and only when
the file's size or modification time differs from what was last seen, so the
window's own saves (see :meth:`ProjectFileWatcher.refresh`) do not count. Files
replaced by a rename (atomic saves, most editors) are watched again.

:func:`missing_inputs` lists the input files a project points at that do not
exist; :meth:`RelocateDialog.relocate` (patchable) lets the user pick each one
again, and :func:`apply_relocations` writes the choices into the project
(relative to the project folder when they are inside it).
"""

from __future__ import annotations

import glob
import os
from dataclasses import dataclass
from pathlib import Path

from PySide6.QtCore import QFileSystemWatcher, QObject, QTimer, Signal, Slot
from PySide6.QtWidgets import (
    QDialog,
    QDialogButtonBox,
    QFileDialog,
    QLabel,
    QPushButton,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from ..io.loader import IMAGE_FORMATS
from ..io.project import TRAJECTORY_FORMATS, Project

#: Changes arriving within this time are reported together.
SETTLE_MS = 250


def _signature(path: str) -> tuple[int, int] | None:
    try:
        st = os.stat(path)
    except OSError:
        return None
    return st.st_mtime_ns, st.st_size


def watched_files(project: Project) -> list[Path]:
    """The project file and every input file it names (that exist or not)."""
    files = [] if project.path is None else [project.path]
    for block in project.blocks:
        files += [path for _, path, _ in block.at_paths]  # a rig's at.files: every one
        files.append(block.navigation_path)
        if block.events_path is not None:
            files.append(block.events_path)
    return list(dict.fromkeys(Path(os.path.abspath(f)) for f in files))


class ProjectFileWatcher(QObject):
    """Reports changes on disk of the project file and its inputs.

    Signals
    -------
    changed(list)
        Absolute paths (str) whose content changed, after :data:`SETTLE_MS`.
    """

    changed = Signal(list)

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._watcher = QFileSystemWatcher(self)
        self._watcher.fileChanged.connect(self._on_file_changed)
        self._seen: dict[str, tuple[int, int] | None] = {}
        self._pending: set[str] = set()
        self._timer = QTimer(self, singleShot=True, interval=SETTLE_MS)
        self._timer.timeout.connect(self._report)

    def watch(self, paths: list[Path]) -> None:
        """Watch exactly these files (the previous ones are dropped)."""
        self.clear()
        for p in paths:
            key = str(p)
            self._seen[key] = _signature(key)
            if os.path.exists(key):
                self._watcher.addPath(key)

    def clear(self) -> None:
        files = self._watcher.files()
        if files:
            self._watcher.removePaths(files)
        self._seen.clear()
        self._pending.clear()
        self._timer.stop()

    def files(self) -> list[str]:
        return sorted(self._seen)

    def refresh(self, path: str | os.PathLike | None = None) -> None:
        """Take the current state as seen (after the window wrote ``path`` itself)."""
        keys = self._seen if path is None else [os.path.abspath(path)]
        for key in list(keys):
            if key in self._seen or path is not None:
                self._seen[key] = _signature(key)
                self._pending.discard(key)
                self._rewatch(key)

    def _rewatch(self, key: str) -> None:
        if os.path.exists(key) and key not in self._watcher.files():
            self._watcher.addPath(key)

    @Slot(str)
    def _on_file_changed(self, path: str) -> None:
        key = os.path.abspath(path)
        if key not in self._seen:
            return
        self._rewatch(key)  # a file replaced by a rename is no longer watched
        self._pending.add(key)
        self._timer.start()

    @Slot()
    def _report(self) -> None:
        changed = []
        for key in sorted(self._pending):
            self._rewatch(key)
            now = _signature(key)
            if now != self._seen.get(key):
                self._seen[key] = now
                changed.append(key)
        self._pending.clear()
        if changed:
            self.changed.emit(changed)


# ----------------------------------------------------------------- missing inputs


@dataclass
class MissingInput:
    """An input file the project names that is not on disk."""

    key: str           # "navigation.events", "blocks[1].at.path", ...
    section: dict      # the project dictionary section holding it
    field: str         # "path" or "events"
    path: Path         # where it was looked for


def missing_inputs(project: Project) -> list[MissingInput]:
    """The input files of ``project`` that do not exist, in project order."""
    out = []
    for block in project.blocks:
        for name in ("at", "navigation"):
            section = block.raw.get(name)
            if not isinstance(section, dict):
                continue
            fields = ["path"]
            if name == "navigation" and block.navigation["format"] in TRAJECTORY_FORMATS:
                fields.append("events")
            images = name == "navigation" and block.navigation["format"] in IMAGE_FORMATS
            for f in fields:
                value = section.get(f)
                if isinstance(value, str) and value:
                    p = project.resolve(value)
                    if images and f == "path" and (p.is_dir() or glob.glob(str(p))):
                        continue  # a folder or a glob of images (io/dji_images.py)
                    if not p.is_file():
                        out.append(MissingInput(f"{block.prefix}{name}.{f}", section, f, p))
            for i, entry in enumerate(section.get("files") or [] if name == "at" else []):
                value = entry.get("path") if isinstance(entry, dict) else None
                if isinstance(value, str) and value and not project.resolve(value).is_file():
                    out.append(MissingInput(f"{block.prefix}at.files[{i}].path", entry, "path",
                                            project.resolve(value)))  # a rig's AT per head
    return out


def apply_relocations(project: Project, missing: list[MissingInput],
                      chosen: dict[str, str]) -> list[str]:
    """Point the project at the files chosen (key -> path); returns the keys changed."""
    changed = []
    for m in missing:
        new = chosen.get(m.key)
        if not new:
            continue
        new_path = Path(new).resolve()
        value = str(new_path)
        if project.path is not None:
            try:
                rel = os.path.relpath(new_path, project.path.resolve().parent)
                if not rel.startswith(".."):
                    value = rel
            except ValueError:  # another drive
                pass
        m.section[m.field] = value
        changed.append(m.key)
    return changed


class RelocateDialog(QDialog):
    """Lists the missing input files; a button per row picks the file again."""

    def __init__(self, missing: list[MissingInput], parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Missing input files")
        self.missing = missing
        self.chosen: dict[str, str] = {}
        layout = QVBoxLayout(self)
        layout.addWidget(QLabel("These input files of the project are not found. Pick each "
                                "one again, or open the project without them."))
        self.table = QTableWidget(len(missing), 3, self)
        self.table.setHorizontalHeaderLabels(["Key", "Looked for", ""])
        for row, m in enumerate(missing):
            self.table.setItem(row, 0, QTableWidgetItem(m.key))
            self.table.setItem(row, 1, QTableWidgetItem(str(m.path)))
            button = QPushButton("Locate…")
            button.clicked.connect(lambda _=False, r=row: self.pick(r))
            self.table.setCellWidget(row, 2, button)
        self.table.resizeColumnsToContents()
        layout.addWidget(self.table)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok
                                   | QDialogButtonBox.StandardButton.Cancel)
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        layout.addWidget(buttons)

    @classmethod
    def ask_file(cls, parent: QWidget, key: str, looked_for: Path) -> str:
        path, _ = QFileDialog.getOpenFileName(parent, f"Locate {key}", str(looked_for.parent),
                                              f"{looked_for.name};;All (*)")
        return path

    def pick(self, row: int) -> None:
        m = self.missing[row]
        path = self.ask_file(self, m.key, m.path)
        if path:
            self.chosen[m.key] = path
            self.table.setItem(row, 1, QTableWidgetItem(path))

    @classmethod
    def relocate(cls, parent: QWidget, missing: list[MissingInput]) -> dict[str, str]:
        """Key -> new path for the files the user located (patchable); {} on cancel."""
        dialog = cls(missing, parent)
        if dialog.exec() != QDialog.DialogCode.Accepted:
            return {}
        return dict(dialog.chosen)
