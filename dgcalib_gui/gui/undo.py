"""Undo and redo of every edit of the project (``QUndoStack``).

Every edit (strips and images in or out through the tree's checkboxes, the
plots and the context menus; the settings dialog's accepted changes; input
files relocated) is made through :meth:`ProjectUndo.record`: it copies the
project dictionary, makes the edit as before (the same calls, the same
signals, the same re-run), and pushes a :class:`ProjectEdit` holding the
top-level keys that changed, before and after. Undo and redo write those keys
back and then re-run as the edit did (:meth:`ProjectUndo.after_change`):

- ``"image"``, ``"strip"``, ``"block"``: the tree repaints and announces the
  edit with :attr:`~.project_tree.ProjectTreeModel.edited` (the window restyles
  the plots, updates the recovery copy and re-runs, as for a checkbox);
- ``"settings"``: :meth:`MainWindow.settings_changed` with the changed keys (a
  format or CRS read again, other settings re-run);
- ``"relocation"``: the inputs read again (or, when the restored paths are
  missing, the window shows them missing, as when the project was opened).

A command is never merged with another: each edit is one step. Saving marks
the stack clean; the window's modified mark follows the stack
(:meth:`ProjectUndo.sync_modified`); a project restored from its recovery copy
has no clean state (it differs from its file). Opening another project clears
the stack.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from PySide6.QtCore import QObject, Qt, Slot
from PySide6.QtGui import QKeySequence, QUndoCommand, QUndoStack
from PySide6.QtWidgets import QDockWidget, QMenu, QUndoView

from ..io.project import Project
from .camera_tree import CameraTreeMixin
from .project_tree import ProjectTreeModel

if TYPE_CHECKING:
    from .main_window import MainWindow

#: Steps kept (each holds only the top-level project keys it changed).
UNDO_LIMIT = 500
_ABSENT = object()
_TREE_KINDS = ("image", "strip", "block", "camera")


def _changed_keys(before: dict, after: dict) -> dict[str, Any]:
    """The top-level keys whose values differ; the value before (or ``_ABSENT``)."""
    return {k: before.get(k, _ABSENT) for k in dict.fromkeys([*before, *after])
            if before.get(k, _ABSENT) != after.get(k, _ABSENT)}


class ProjectEdit(QUndoCommand):
    """One edit of the project: its changed top-level keys before and after.

    The edit is made before the command is pushed, so the first :meth:`redo`
    (``QUndoStack.push`` calls it) does nothing.
    """

    def __init__(self, owner: ProjectUndo, project: Project, text: str, kind: str, ident: str,
                 before: dict, after: dict, order: tuple[list, list], keys: set[str]) -> None:
        super().__init__(text)
        self.owner, self.project, self.kind, self.ident = owner, project, kind, ident
        self.before, self.after, self.order, self.keys = before, after, order, keys
        self._pushed = False

    def redo(self) -> None:
        if not self._pushed:
            self._pushed = True
            return
        self.owner.restore(self, self.after, self.order[1])

    def undo(self) -> None:
        self.owner.restore(self, self.before, self.order[0])


class ProjectUndo(QObject):
    """The window's undo stack and the one way edits of the project are made.

    Parameters
    ----------
    window : MainWindow
        Whose ``project`` is edited.
    """

    def __init__(self, window: MainWindow) -> None:
        super().__init__(window)
        self.window = window
        self.stack = QUndoStack(self)
        self.stack.setUndoLimit(UNDO_LIMIT)
        self.stack.indexChanged.connect(self.sync_modified)
        self.stack.cleanChanged.connect(self.sync_modified)
        self._depth = 0  # inside record: nested edits are part of the outer one
        self.restoring = False
        self._had_result = False  # calibrated when undo found the inputs missing
        self.history_dock: QDockWidget | None = None
        self.actions: dict = {}

    # ---- recording edits -----------------------------------------------------------
    def record(self, kind: str, apply: Callable[[], Any], text: str | Callable[[Any], str],
               ident: str = "", keys: Callable[[Any], set[str]] | None = None) -> Any:
        """Make an edit with ``apply()`` and push it as one command; ``apply``'s value.

        Parameters
        ----------
        kind : str
            ``"image"``, ``"strip"``, ``"block"``, ``"settings"`` or ``"relocation"``:
            how undo and redo re-run (:meth:`after_change`).
        apply : callable
            Makes the edit (and its own signals and re-run, as without undo).
        text : str or callable
            The command's text, or a function of ``apply``'s value giving it.
        ident : str
            The image, strip or block edited (passed on with ``edited``).
        keys : callable, optional
            The changed settings keys from ``apply``'s value (``"settings"``).
        """
        project = self.window.project
        if project is None or self._depth or self.restoring:
            return apply()
        before = copy.deepcopy(project.data)
        self._depth += 1
        try:
            value = apply()
        finally:
            self._depth -= 1
        changed = _changed_keys(before, project.data)
        if not changed:
            return value
        after = {k: copy.deepcopy(project.data.get(k, _ABSENT)) for k in changed}
        label = text(value) if callable(text) else text
        command = ProjectEdit(self, project, label, kind, ident, changed, after,
                              (list(before), list(project.data)),
                              set(keys(value)) if keys is not None else set(changed))
        self.stack.push(command)
        return value

    def restore(self, command: ProjectEdit, values: dict, order: list) -> None:
        """Write a command's keys back (in the dictionary's order then) and re-run."""
        project = self.window.project
        if project is not command.project:  # (the stack is cleared with the project)
            return
        data = project.data
        for key, value in values.items():
            if value is _ABSENT:
                data.pop(key, None)
            else:
                data[key] = copy.deepcopy(value)
        ordered = {k: data[k] for k in order if k in data}
        ordered.update(data)
        data.clear()
        data.update(ordered)
        self.restoring = True
        try:
            self.after_change(command.kind, command.ident, command.keys)
        finally:
            self.restoring = False

    def after_change(self, kind: str, ident: str, keys: set[str]) -> None:
        """Show a restored state and re-run as the edit of that kind does."""
        window = self.window
        if kind in _TREE_KINDS:
            window.tree_model.refresh()
            window.tree_model.edited.emit(kind, ident)
        elif kind == "settings":
            window.settings_changed(keys)
        elif kind == "relocation":
            self._read_inputs_again()

    def _read_inputs_again(self) -> None:
        """Inputs relocated (or back): read them, or show them missing (no dialog)."""
        from .file_watch import missing_inputs, watched_files

        window, safety = self.window, self.window.safety
        project = window.project
        missing = missing_inputs(project)
        if missing:  # as a project opened with missing files: nothing read
            self._had_result = window.output is not None and window.output.result is not None
            window._rerun_pending = False  # (as set_project: nothing may follow)
            window.runner.abandon()
            window.rerun_timer.stop()
            window.output = None
            window.tree_model.clear()
            window.results.clear()
            for plot in window.plots.values():
                plot.clear_data()
            safety.missing = missing
            safety.watcher.watch(watched_files(project))
            safety._show_missing()
            safety.edited()
            window._update_actions()
            return
        out = window.output
        run = out.result is not None if out is not None else self._had_result
        self._had_result = False
        window.set_project(project, run_calibration=run)  # (none missing: no dialog)
        safety.edited()

    def edit_settings(self) -> set[str]:
        """The settings dialog; its accepted changes one command. The changed keys."""
        from .settings_dialog import SettingsDialog

        w = self.window
        return self.record("settings", lambda: SettingsDialog.edit(w, w.project),
                           lambda keys: "Change settings: " + ", ".join(sorted(keys)),
                           keys=lambda keys: keys)

    # ---- edits of many images or strips (one command) --------------------------------
    def set_images(self, images: Sequence[int] | np.ndarray, mode: str,
                   text: str | None = None) -> bool:
        """Set the override of many images as one command; True when something changed.

        ``mode``: ``"exclude"``; ``"include"`` (force in); ``"reset"`` (to the rule);
        ``"check"`` (as ticking the checkbox: forced in when an outlier, else reset).
        """
        model, project = self.window.tree_model, self.window.project
        images = np.asarray(images, np.intp)
        if project is None or images.size == 0:
            return False
        ids = model.image_id[images].tolist()
        if mode == "check":
            outlier = (model.result.outlier[images] if model.result is not None
                       else np.zeros(images.size, bool))
            wanted = ["include" if o else None for o in outlier.tolist()]
        else:
            value = {"exclude": "exclude", "include": "include", "reset": None}[mode]
            wanted = [value] * len(ids)
        if text is None:
            verb = {"exclude": "Exclude", "include": "Force in", "reset": "Reset",
                    "check": "Include"}[mode]
            text = (f"{verb} image {ids[0]}" if len(ids) == 1
                    else f"{verb} {len(ids)} images")
            if mode == "reset":
                text += " to the rule"

        def apply() -> bool:
            changed = set_image_overrides(project, ids, wanted)
            if changed:
                model.refresh()
                model.edited.emit("image", ids[0] if len(ids) == 1 else "")
            return changed

        return bool(self.record("image", apply, text, ids[0] if len(ids) == 1 else ""))

    def set_strips(self, enabled: dict[int, bool], text: str) -> bool:
        """Switch strips (tree numbers) on or off as one command."""
        model, project = self.window.tree_model, self.window.project
        if project is None or not enabled:
            return False

        def apply() -> bool:
            changed = False
            for s, on in enabled.items():
                changed |= project.set_strip_enabled(model.strip_ids[s], on)
            if changed:
                model.refresh()
                model.edited.emit("strip", "")
            return changed

        return bool(self.record("strip", apply, text))

    # ---- clean state, projects ------------------------------------------------------
    @Slot()
    def sync_modified(self, *_) -> None:
        """The window's modified mark: the stack away from its clean state."""
        if self.window.project is not None:
            self.window.setWindowModified(not self.stack.isClean())

    def project_changing(self, project: Project) -> None:
        """Before ``project`` is shown: another project clears the stack."""
        if project is not self.window.project:
            self.stack.clear()

    def saved(self) -> None:
        self.stack.setClean()

    def restored(self) -> None:
        """The project came from its recovery copy: no state of the stack is its file."""
        self.stack.resetClean()

    # ---- menus and the history -------------------------------------------------------
    def install(self) -> None:
        """The Edit menu (Undo, Redo) and the history dock, toggled from the View menu."""
        w = self.window
        undo = self.stack.createUndoAction(w, "&Undo")
        undo.setShortcuts(QKeySequence.keyBindings(QKeySequence.StandardKey.Undo))
        redo = self.stack.createRedoAction(w, "&Redo")
        first = QKeySequence("Ctrl+Shift+Z")  # shown in the menu; the platform's too
        redo.setShortcuts([first] + [k for k in QKeySequence.keyBindings(
            QKeySequence.StandardKey.Redo) if k != first])
        from .icons import icon

        for a, what in ((undo, "Undo"), (redo, "Redo")):
            a.setIcon(icon(what.lower()))  # resources/icons/undo.svg, redo.svg
            w.actions_[what.lower()] = a
            a.setObjectName(f"action_{what.lower()}")
            a.setStatusTip(f"{what} the last edit of the project (strips, images, "
                           "settings, relocated files); it is calibrated again")
        view = QUndoView(self.stack)
        view.setEmptyLabel("<project as opened>")
        view.setObjectName("undo_view")
        dock = QDockWidget("Undo History", w)
        dock.setObjectName("dock_undo_history")
        dock.setWidget(view)
        w.addDockWidget(Qt.DockWidgetArea.RightDockWidgetArea, dock)
        dock.hide()
        self.history_dock = dock
        bar = w.menuBar()
        menus = {a.text().replace("&", ""): a for a in bar.actions() if a.menu() is not None}
        edit = QMenu("&Edit", w)
        edit.setObjectName("menu_edit")
        edit.addAction(undo)
        edit.addAction(redo)
        edit.addSeparator()
        history = dock.toggleViewAction()
        history.setText("Undo &History")
        edit.addAction(history)
        after_file = next((a for t, a in menus.items() if t != "File"), None)
        if after_file is not None:
            bar.insertMenu(after_file, edit)
        else:
            bar.addMenu(edit)
        if "View" in menus:
            menus["View"].menu().addAction(history)
        self.actions = {"undo": undo, "redo": redo, "history": history}


def set_image_overrides(project: Project, ids: list[str], overrides: list[str | None]) -> bool:
    """Many :meth:`Project.set_image_override` at once (the same lists, in one pass).

    An id already in its wanted list keeps its place; one newly wanted is appended
    in the order given; True when a list changed.
    """
    wanted = dict(zip(ids, overrides))
    images = project.data.setdefault("images", {})
    changed = False
    for key in ("include", "exclude"):
        old = [str(i) for i in images.get(key, [])]
        kept = [i for i in old if wanted.get(i, key) == key]
        present = set(kept)
        added = [i for i in wanted if wanted[i] == key and i not in present]
        new = kept + added
        changed |= new != old
        images[key] = new
    return changed


class UndoTreeModel(CameraTreeMixin, ProjectTreeModel):
    """The project tree (with a rig's camera level) whose checkbox edits go through the
    undo stack."""

    def __init__(self, undo: ProjectUndo, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._init_cameras()
        self.undo = undo

    def set_camera_enabled(self, c: int, enabled: bool) -> bool:
        cid = self.camera_ids[c]
        return self.undo.record("camera", lambda: super(UndoTreeModel, self)
                                .set_camera_enabled(c, enabled),
                                f"{'Enable' if enabled else 'Disable'} camera {cid}", cid)

    def set_image_checked(self, i: int, checked: bool) -> bool:
        iid = str(self.image_id[i])
        verb = "Exclude" if not checked else ("Force in" if self.is_outlier(i) else "Include")
        return self.undo.record("image", lambda: super(UndoTreeModel, self)
                                .set_image_checked(i, checked), f"{verb} image {iid}", iid)

    def set_strip_enabled(self, s: int, enabled: bool) -> bool:
        sid = self.strip_ids[s]
        return self.undo.record("strip", lambda: super(UndoTreeModel, self)
                                .set_strip_enabled(s, enabled),
                                f"{'Enable' if enabled else 'Disable'} strip {sid}", sid)

    def set_block_enabled(self, b: int, enabled: bool) -> bool:
        bid = self.block_ids[b]
        return self.undo.record("block", lambda: super(UndoTreeModel, self)
                                .set_block_enabled(b, enabled),
                                f"{'Enable' if enabled else 'Disable'} block {bid}", bid)
