"""The main window: project tree, plot tabs, results, log; the calibration loop.

Dialogs go through patchable class methods (:meth:`MainWindow.ask_save_changes`,
:meth:`MainWindow.show_error`, :meth:`MainWindow.ask_open_path`, ...) so the
tests replace them instead of clicking.
"""

from __future__ import annotations

import traceback
import weakref
from pathlib import Path

import numpy as np
from PySide6.QtCore import QItemSelectionModel, QModelIndex, Qt, QTimer, Signal, Slot
from PySide6.QtGui import QAction, QCloseEvent
from PySide6.QtWidgets import (
    QCheckBox,
    QDockWidget,
    QHBoxLayout,
    QLabel,
    QMainWindow,
    QTabWidget,
    QVBoxLayout,
    QWidget,
)

import dgcalib_gui

from ..core.diagnostics import ImplausibleInput
from ..errors import InputError
from ..io import atomic
from ..io.project import PROJECT_SUFFIX, Project
from . import export as export_mod
from . import feedback, preferences
from . import use_calibration as use_mod
from .actions import build_actions
from .cameras_view import RigView
from .context_menus import install_context_menus
from .data_safety import DataSafety
from .message_bar import MessageBar, above
from .plots import PlanView, StripSeriesPlot
from .preferences import app_settings
from .result_steps import ResultSteps
from .result_view import residual_view_combo
from .results_panel import LogPanel, ResultsPanel
from .status_progress import StatusProgress
from .tree_view import ProjectTreeView
from .turns import Turns
from .undo import ProjectUndo, UndoTreeModel
from .window_dialogs import WindowDialogs
from .worker import RunOutput, TaskRunner, run

RERUN_DELAY_MS = 300
#: Between the steps of showing a result: room for the layouts and paints each step
#: leaves to Qt, so that they and the next step do not share one event-loop turn.
APPLY_STEP_GAP_MS = 12
#: Checkbox changes rerun by themselves when the last run took less than this.
AUTO_RERUN_MAX_S = 3.0


class MainWindow(ResultSteps, WindowDialogs, QMainWindow):
    """dgcalib's main window.

    Signals
    -------
    resultApplied(object)
        A :class:`~dgcalib_gui.gui.worker.RunOutput` has been shown in every panel.
    """

    resultApplied = Signal(object)

    def __init__(self, parent: QWidget | None = None, remember_layout: bool = True) -> None:
        super().__init__(parent)
        self.remember_layout = remember_layout
        self.project: Project | None = None
        self.output: RunOutput | None = None
        self._rerun_pending = False
        self._last_elapsed_s = 0.0
        self._selected: int | None = None
        self.compare_path: Path | None = None  # the file compared with (use_calibration.py)
        self.compare_pending: Path | None = None  # kept over a reload, compared again

        self.runner = TaskRunner(self)
        self.runner.started.connect(self._on_task_started)
        self.runner.progressChanged.connect(self._on_progress)
        self.runner.resultReady.connect(self._on_result)
        self.runner.errorOccurred.connect(self._on_error)
        self.runner.cancelled.connect(self._on_cancelled)
        self.runner.finished.connect(self._on_task_finished)
        self.rerun_timer = QTimer(self, singleShot=True, interval=RERUN_DELAY_MS)
        self.rerun_timer.timeout.connect(self._auto_rerun)
        self.turns = Turns(self, APPLY_STEP_GAP_MS, lambda: self.output,
                           lambda: any(p.prerender_pending() for p in self.plots.values()))
        self.turns.chore(Project.warm_up)  # in the first turn (start-up): PROJ's database

        self.angle_plot = StripSeriesPlot(("ex", "ey", "ez"), "°",
                                          "Angular differences per image (paper Fig. 5)",
                                          show_block=True, digits=6)
        self.residual_plot = StripSeriesPlot(("dE", "dN", "dU"), "m",
                                             "Projection-centre residuals GNSS − AT "
                                             "(paper Fig. 6)", show_block=False, digits=3)
        self.plan_view = PlanView()
        self.plots = {"angles": self.angle_plot, "residuals": self.residual_plot,
                      "plan": self.plan_view}
        self.angle_time_box = QCheckBox("Against time, with each block's drift line")
        self.angle_time_box.setToolTip("x axis: hours since the first image; the boresight "
                                       "drift estimated per block drawn as a line")
        self.residual_after_box = QCheckBox("After the system model")
        self.residual_after_box.setToolTip("Residuals minus the fitted system calibration: "
                                           "lever arm, shifts, drift, dc, dt (needs a system "
                                           "result)")
        self.residual_after_box.setEnabled(False)
        for box in (self.angle_time_box, self.residual_after_box):
            box.toggled.connect(self._on_view_option)
        self.residual_view = residual_view_combo()  # Fig. 6: ENU or along / across track
        self.residual_view.currentIndexChanged.connect(self._on_view_option)
        self.tabs = QTabWidget()
        self.tabs.addTab(self._with_options(self.angle_plot, self.angle_time_box),
                         "Angular differences")
        self.tabs.addTab(self._with_options(self.residual_plot, self.residual_view,
                                            self.residual_after_box), "Projection centres")
        self.tabs.addTab(self.plan_view, "Plan view")
        self.message_bar = MessageBar()  # exports, warnings, reloads (gui/feedback.py)
        self.setCentralWidget(above(self.message_bar, self.tabs))
        for plot in self.plots.values():
            plot.describe = self.describe_image
            plot.imageClicked.connect(self.select_image)
            plot.imageActivated.connect(self.toggle_image)

        self.undo = ProjectUndo(self)  # every edit a command (undo.py)
        self.tree_model = UndoTreeModel(self.undo, self)  # with a rig's camera level
        self.tree_model.edited.connect(self._on_project_edited)
        self.tree = ProjectTreeView()
        self.tree.setModel(self.tree_model)
        self.tree.selectionModel().currentChanged.connect(self._on_tree_current)
        self.results = ResultsPanel()
        self.log = LogPanel()
        self.tree_dock = self._dock("Project", self.tree, Qt.DockWidgetArea.LeftDockWidgetArea)
        self.results_dock = self._dock("Results", self.results,
                                       Qt.DockWidgetArea.RightDockWidgetArea)
        self.log_dock = self._dock("Log", self.log, Qt.DockWidgetArea.BottomDockWidgetArea)
        self.cameras = RigView(self)  # a rig's camera selector and Cameras tab

        self.path_label = QLabel("No project")
        self.progress = StatusProgress()  # one elided line of text and the percentage
        self.progress.setVisible(False)
        self.statusBar().addWidget(self.path_label, 1)
        self.statusBar().addPermanentWidget(self.progress)

        self.actions_ = build_actions(self)
        self.undo.install()  # Edit menu, undo history
        install_context_menus(self)  # plots, tree, strip table (context_menus.py)
        self.safety = DataSafety(self)  # recovery copy, files on disk (data_safety.py)
        self._restore_settings()
        self._update_title()
        self._update_actions()

    @staticmethod
    def _with_options(plot: QWidget, *options: QWidget) -> QWidget:
        """A plot tab: the plot with its options in a row above it."""
        page = QWidget()
        layout = QVBoxLayout(page)
        layout.setContentsMargins(6, 2, 0, 0)
        layout.setSpacing(0)
        row = QHBoxLayout()
        row.setSpacing(12)
        for option in options:
            row.addWidget(option)
        row.addStretch(1)
        layout.addLayout(row)
        layout.addWidget(plot, 1)
        return page

    def _dock(self, title: str, widget: QWidget, area: Qt.DockWidgetArea) -> QDockWidget:
        dock = QDockWidget(title, self)
        dock.setObjectName(f"dock_{title.lower()}")
        dock.setWidget(widget)
        self.addDockWidget(area, dock)
        return dock

    # ---- projects -----------------------------------------------------------
    def open_project(self, path: str | Path, run_calibration: bool = False) -> bool:
        """Open a project file and read its data in the worker; False on error."""
        if not self.maybe_save():
            return False
        try:
            project = Project.load(path)
        except InputError as exc:
            self.show_input_error(exc)
            return False
        project, restored = self.safety.opening(project)  # offer a recovery copy
        self.set_project(project, run_calibration)
        if restored:
            self.undo.restored()  # no clean state: it differs from the file
            self.setWindowModified(True)
        self.turns.chore(lambda: self.add_recent(project.path))  # (a settings write: 8 ms)
        return True

    def _inputs(self) -> list:
        """The open project's files: no export may replace them (io/atomic.py)."""
        return self.project.input_files() if self.project is not None else []

    def set_project(self, project: Project, run_calibration: bool = False) -> None:
        ref = weakref.WeakMethod(self._inputs)  # (the registry must not keep a window)
        atomic.protect(("window", id(self)), lambda: (ref() or list)())
        self.undo.project_changing(project)  # another project: a new undo stack
        self._rerun_pending = False
        self.runner.abandon()
        self.rerun_timer.stop()
        self.project = project
        self.output = None
        self.turns.drop_steps()
        self._selected = None
        self.message_bar.clear()  # the previous project's messages
        self.tree_model.clear()
        self.results.clear()
        self.cameras.set_project(project)
        # each plot cleared in a turn of its own (5-8 ms each at 100,000 images), before
        # any step of the new project's result; until then its points answer no click
        for plot in self.plots.values():
            plot.forget_picks()
        self.turns.chore(*(plot.clear_data for plot in self.plots.values()))
        use_mod.clear_compare(self, close_table=True)  # a reload keeps it: data_safety.py
        self.setWindowModified(False)
        self._update_title()
        self.log.log(f"project: {project.name} ({project.path})")
        self.path_label.setText(str(project.path) if project.path else "unsaved project")
        if self.safety.project_set(project):  # watch files; inputs missing: do not read
            return
        self._start(project, do_calibrate=run_calibration)

    def maybe_save(self) -> bool:
        """Ask about unsaved changes; False when the user cancels."""
        if self.project is None or not self.isWindowModified():
            return True
        answer = self.ask_save_changes(self)
        if answer == "save":
            return self.save()
        if answer == "discard":
            self.safety.discarded()
        return answer == "discard"

    @Slot()
    def open_dialog(self) -> None:
        path = self.ask_open_path(self, str(feedback.start_folder(self, "project")))
        if path:
            self.open_project(path)

    @Slot()
    def save(self) -> bool:
        if self.project is None:
            return False
        if self.project.path is None:
            return self.save_as()
        return self._save_to(None)

    @Slot()
    def save_as(self) -> bool:
        if self.project is None:
            return False
        suggested = str(self.project.path or feedback.start_folder(self, "project")
                        / f"project{PROJECT_SUFFIX}")
        path = self.ask_save_path(self, "Save project as", suggested,
                                  f"dgcalib projects (*{PROJECT_SUFFIX})")
        if not path:
            return False
        if not path.endswith(PROJECT_SUFFIX):
            path += PROJECT_SUFFIX
        # the dialog does not ask "replace?": an input is refused first, then asked
        try:
            atomic.output_target(path, allow=self.project.path)
        except InputError as exc:
            self.show_error(self, "Cannot save", str(exc))
            self.log.log(f"cannot save: {exc}", "error")
            return False
        same = self.project.path is not None and Path(path).exists() and \
            Path(path).resolve() == Path(self.project.path).resolve()
        if Path(path).exists() and not same and not feedback.ask_replace(self, [Path(path)]):
            return False
        return self._save_to(path)

    def _save_to(self, path: str | None) -> bool:
        old_path = self.project.path
        try:
            self.project.save(path)
        except (InputError, OSError, ValueError) as exc:
            self.show_error(self, "Cannot save", str(exc))
            self.log.log(f"cannot save: {exc}", "error")
            return False
        self.setWindowModified(False)
        self.undo.saved()
        self.safety.saved(old_path)  # drop the recovery copy, watch the saved file
        self._update_title()
        self.path_label.setText(str(self.project.path))
        self.log.log(f"saved {self.project.path}")
        self.add_recent(self.project.path)
        return True

    # ---- calibration ----------------------------------------------------------
    @Slot()
    def run_calibration(self) -> None:
        if self.project is None or self.runner.running:
            return
        self.rerun_timer.stop()
        source = self.output.data if self.output is not None else self.project
        self._start(source, do_calibrate=True)

    def _start(self, source, do_calibrate: bool) -> None:
        try:
            settings = self.project.settings()
        except (InputError, ValueError) as exc:
            self._on_error(exc, "")
            return
        out = self.output
        self.runner.start(run, source, settings,
                          geometry=out.geometry if out else None,
                          geometry_key=out.geometry_key if out else None,
                          do_calibrate=do_calibrate)

    @Slot()
    def cancel_calibration(self) -> None:
        self._rerun_pending = False
        self.runner.cancel()

    @Slot(str, str)
    def _on_project_edited(self, kind: str, ident: str) -> None:
        self.setWindowModified(True)
        self.safety.edited()  # the recovery copy
        if self.output is None:
            if self.runner.running:  # a first read: it has the project as it was
                self._auto_rerun()
            return
        if kind in ("strip", "block", "camera"):
            # at once, before the rerun
            self.cameras.restyle(self.plots.values(), self.strip_enabled())
        if self._last_elapsed_s <= AUTO_RERUN_MAX_S:
            self.rerun_timer.start()
        else:
            self.statusBar().showMessage("Changed: press Run (F5) to recalibrate", 5000)

    @Slot()
    def _auto_rerun(self) -> None:
        if self.runner.running:
            self._rerun_pending = True
            self.runner.cancel()
        else:
            self.run_calibration()

    @Slot()
    def _on_task_started(self) -> None:
        self.progress.setValue(0)
        self.progress.setVisible(True)
        self._update_actions()

    @Slot(float, str)
    def _on_progress(self, fraction: float, text: str) -> None:
        self.progress.set_progress(fraction, text)

    @Slot()
    def _on_task_finished(self) -> None:
        self.progress.setVisible(False)
        self._update_actions()
        if self._rerun_pending:
            self._rerun_pending = False
            self.run_calibration()

    @Slot()
    def _on_cancelled(self) -> None:
        if not self._rerun_pending:
            self.log.log("calibration cancelled", "warning")
            self.statusBar().showMessage("Cancelled", 3000)

    @Slot(object, str)
    def _on_error(self, exc: object, tb: str) -> None:
        use_mod.compare_failed(self)
        if isinstance(exc, InputError):
            self.show_input_error(exc)
        elif isinstance(exc, ImplausibleInput):
            self.log.log(f"inputs: {exc}", "error")
            self.show_error(self, "The inputs do not describe one flight", str(exc))
        elif isinstance(exc, ValueError):
            self.log.log(f"settings: {exc}", "error")
            self.show_error(self, "Settings cannot be applied", str(exc))
        else:
            self.log.log(f"{type(exc).__name__}: {exc}", "error")
            self.show_error(self, "Unexpected error", f"{type(exc).__name__}: {exc}", tb)

    def show_input_error(self, exc: InputError) -> None:
        """A dialog with the file, line and message, and the same in the log."""
        self.log.log(str(exc), "error")
        parts = [f"<b>File:</b> {exc.path or '(none)'}"]
        if exc.line is not None:
            parts.append(f"<b>Line:</b> {exc.line}"
                         + (f", column {exc.column}" if exc.column is not None else ""))
        parts.append(f"<b>Problem:</b> {exc.message}")
        self.show_error(self, "Error in an input file", "<br>".join(parts))

    def _axis_names(self) -> tuple[str, str]:
        if self.project is not None and self.project.at["frame"] == "ltp":
            return "x, tangent plane east [m]", "y, tangent plane north [m]"
        return f"Easting [m] ({self.project.crs})", "Northing [m]"

    def update_plots(self) -> None:
        """Put the current data and result into the three plots (in place)."""
        if self.output is None:
            return
        if self.output.plots is None:
            return
        self.cameras.show_output(self.angle_plot, self.residual_plot, self.plan_view,
                                 self.output.plots, self.strip_enabled(),
                                 self.angle_time_box.isChecked(),
                                 self.residual_after_box.isChecked(),
                                 residual_view=self.residual_view.currentData())
        if self._selected is not None:
            for plot in self.plots.values():
                plot.select_image(self._selected)

    def strip_enabled(self) -> np.ndarray:
        """(S,) bool: which strips of the current output are on in the project."""
        if self.output is None:
            return np.zeros(0, bool)
        disabled = {str(s) for s in self.project.strips["disabled"]} if self.project else set()
        return np.array([sid not in disabled for sid in self.output.strip_ids], dtype=bool)

    def _on_view_option(self, *_) -> None:
        self.update_plots()

    # ---- selection between tree and plots -------------------------------------
    def describe_image(self, i: int) -> str:
        return self.tree_model.data(self.tree_model.index_of_image(i), Qt.ItemDataRole.ToolTipRole)

    @Slot(int)
    def select_image(self, i: int) -> None:
        index = self.tree_model.index_of_image(i)
        if not index.isValid():
            return
        self.tree.expand(index.parent())
        self.tree.selectionModel().setCurrentIndex(
            index, QItemSelectionModel.SelectionFlag.ClearAndSelect
            | QItemSelectionModel.SelectionFlag.Rows)
        self.tree.scrollTo(index)

    @Slot(int)
    def toggle_image(self, i: int) -> None:
        self.select_image(i)
        self.tree_model.toggle_image(i)

    @Slot(QModelIndex, QModelIndex)
    def _on_tree_current(self, current: QModelIndex, previous: QModelIndex) -> None:
        self._selected = self.tree_model.image_of(current)
        for plot in self.plots.values():
            plot.select_image(self._selected)

    # ---- export, settings, about ---------------------------------------------
    @Slot()
    def export_calibration(self) -> None:
        export_mod.export_calibration_interactive(self)

    @Slot()
    def export_plots(self) -> None:
        export_mod.export_plots_interactive(self)

    @Slot()
    def export_eo(self) -> None:
        use_mod.export_eo_interactive(self)

    @Slot()
    def export_report(self) -> None:
        use_mod.export_report_interactive(self)

    @Slot()
    def compare_calibration(self) -> None:
        use_mod.compare_interactive(self)

    @Slot()
    def clear_compare(self) -> None:
        use_mod.clear_compare(self)

    @Slot()
    def edit_settings(self) -> None:
        if self.project is not None:
            self.settings_changed(self.undo.edit_settings())  # the dialog, one command

    def settings_changed(self, changed: set[str]) -> None:
        """Read again or re-run after settings changed (an edit, its undo or redo)."""
        if not changed:
            return
        self.setWindowModified(True)
        self.safety.edited()  # the recovery copy
        self.log.log("settings changed: " + ", ".join(sorted(changed)))
        if changed & {"at", "navigation", "crs", "blocks"}:
            # files must be read again with the new formats/units
            self._rerun_pending = False
            self.runner.abandon()
            self.output = None
            self._start(self.project, do_calibrate=True)
        elif self.output is not None or self.runner.running:  # (a read: the old settings)
            self._auto_rerun()

    @Slot()
    def new_project(self) -> None:
        if not self.maybe_save():
            return
        from .new_project_dialog import NewProjectDialog

        project = NewProjectDialog.create(self)
        if project is not None:
            self.set_project(project)
            if project.path is not None:
                self.add_recent(project.path)

    @Slot(QAction)
    def open_action_path(self, action: QAction) -> None:
        """Open Recent / Open Sample: the action's data is the project path."""
        path = action.data()
        if path:
            self.open_project(path)

    @Slot()
    def about(self) -> None:
        self.show_about(self)

    def handle_exception(self, exc_type, exc, tb) -> None:
        """``sys.excepthook``: show the error and keep running."""
        text = "".join(traceback.format_exception(exc_type, exc, tb))
        self.log.log(text, "error")
        self.show_error(self, "Unexpected error", f"{exc_type.__name__}: {exc}", text)

    # ---- recent files, window state, title ------------------------------------
    def recent_files(self) -> list[str]:
        return preferences.recent_files()

    def add_recent(self, path: str | Path | None) -> None:
        if path is not None:
            preferences.add_recent(path)
            feedback.remember_folder("project", path)

    def _restore_settings(self) -> None:
        self.resize(1400, 900)
        self._default_docks()
        if not self.remember_layout:
            return
        s = app_settings()
        geometry = s.value("main_window/geometry")
        if geometry is not None:
            self.restoreGeometry(geometry)
        state = s.value("main_window/state")
        if state is not None:
            self.restoreState(state)

    def _default_docks(self) -> None:
        self.resizeDocks([self.tree_dock, self.results_dock], [350, 440],
                         Qt.Orientation.Horizontal)
        self.resizeDocks([self.log_dock], [120], Qt.Orientation.Vertical)

    def _update_title(self) -> None:
        name = self.project.name if self.project else "no project"
        self.setWindowTitle(f"{name}[*] — dgcalib {dgcalib_gui.__version__}")

    def _update_actions(self) -> None:
        a = self.actions_
        has = self.project is not None
        busy = self.runner.running
        a["run"].setEnabled(has and not busy)
        a["cancel"].setEnabled(busy)
        for key in ("save", "save_as", "settings"):
            a[key].setEnabled(has)
        done = self.output is not None and self.output.result is not None
        a["export"].setEnabled(done and not busy)
        for key in ("export_eo", "export_report", "compare"):
            a[key].setEnabled(done and not busy)
        a["export_plots"].setEnabled(self.output is not None)

    def closeEvent(self, event: QCloseEvent) -> None:
        if not self.maybe_save():
            event.ignore()
            return
        self.rerun_timer.stop()
        self._rerun_pending = False
        self.runner.abandon()
        self.turns.drop_steps()
        self.turns.run_all()  # the chores left (the recent-files entry)
        if self.remember_layout:
            s = app_settings()
            s.setValue("main_window/geometry", self.saveGeometry())
            s.setValue("main_window/state", self.saveState())
        atomic.unprotect(("window", id(self)))
        event.accept()

