"""Menus, toolbar and shortcuts of the main window."""

from __future__ import annotations

from typing import TYPE_CHECKING

from PySide6.QtCore import Qt
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QMenu, QToolBar

from .icons import app_icon, icon

if TYPE_CHECKING:
    from .main_window import MainWindow

Key = QKeySequence.StandardKey

#: The icon of each action (``resources/icons/<name>.svg``); an action that is not
#: built (``undo``/``redo`` before the Edit menu exists) is skipped.
ACTION_ICONS = {
    "new": "new", "open": "open", "save": "save", "save_as": "save_as",
    "export": "export", "export_plots": "export_plots", "export_eo": "export_eo",
    "export_report": "export_report", "compare": "compare",
    "clear_compare": "clear_compare", "run": "run", "cancel": "cancel",
    "settings": "settings", "undo": "undo", "redo": "redo",
}
#: The toolbar's actions, in order (None: a separator).
TOOLBAR = ("open", "save", None, "run", "cancel", "settings", None,
           "export", "export_eo", "export_report")
#: Shorter labels beside the toolbar's icons than the menus' texts.
TOOLBAR_TEXT = {"export": "Export Calibration", "export_eo": "Exterior Orientation",
                "export_report": "Report"}


def _action(w: MainWindow, text: str, slot, shortcut=None, tip: str = "") -> QAction:
    a = QAction(text, w)
    if shortcut is not None:
        a.setShortcuts(shortcut if isinstance(shortcut, list) else [QKeySequence(shortcut)])
    if tip:
        a.setStatusTip(tip)
        a.setToolTip(tip)
    a.triggered.connect(slot)
    return a


def _fill_recent(w: MainWindow, menu: QMenu) -> None:
    menu.clear()
    files = w.recent_files()
    for f in files:
        a = menu.addAction(f)
        a.setData(f)
    if not files:
        menu.addAction("(none)").setEnabled(False)


def build_actions(w: MainWindow) -> dict[str, QAction]:
    """Create the actions, menus and toolbar of ``w``; the actions by name."""
    a = {
        "new": _action(w, "&New Project from Files…", w.new_project, Key.New,
                       "Make a project from an AT file and a navigation file"),
        "open": _action(w, "&Open…", w.open_dialog, Key.Open,
                        "Open a project (.dgcal)"),
        "save": _action(w, "&Save", w.save, Key.Save,
                        "Save the project"),
        "save_as": _action(w, "Save &As…", w.save_as, Key.SaveAs),
        "export": _action(w, "&Export Calibration…", w.export_calibration, "Ctrl+E",
                          "Write the calibration JSON, the summary and the plots"),
        "export_plots": _action(w, "Export &Plots (PNG/SVG)…", w.export_plots),
        "export_eo": _action(w, "Export E&xterior Orientation…", w.export_eo,
                             tip="Direct georeferencing of the images with the current "
                                 "calibration: OPK, Metashape, Pix4D or CSV"),
        "export_report": _action(w, "Export Repor&t (HTML)…", w.export_report,
                                 tip="The calibration report of the current result"),
        "compare": _action(w, "Compare with Calibration &File…", w.compare_calibration,
                           tip="Differences to another calibration file, tested; its "
                               "boresight drawn on the angle plot"),
        "clear_compare": _action(w, "C&lear Comparison", w.clear_compare,
                                 tip="Remove the other calibration's lines from the plot"),
        "quit": _action(w, "&Quit", w.close, Key.Quit),
        "run": _action(w, "&Run", w.run_calibration, [QKeySequence("F5"), QKeySequence("Ctrl+R")],
                       "Run the calibration (F5)"),
        "cancel": _action(w, "&Cancel", w.cancel_calibration, "Esc",
                          "Cancel the running calibration"),
        "settings": _action(w, "&Settings…", w.edit_settings, Key.Preferences,
                            "Calibration settings of the project"),
        "about": _action(w, "&About dgcalib", w.about),
    }
    a["clear_compare"].setEnabled(False)
    for key, name in ACTION_ICONS.items():
        if key in a:
            a[key].setIcon(icon(name))
    a["about"].setIcon(app_icon())
    for key, text in TOOLBAR_TEXT.items():
        a[key].setIconText(text)
    if not a["settings"].shortcuts():
        a["settings"].setShortcut(QKeySequence("Ctrl+,"))

    bar = w.menuBar()
    file_menu = bar.addMenu("&File")
    file_menu.addAction(a["new"])
    file_menu.addAction(a["open"])
    recent = file_menu.addMenu("Open &Recent")
    recent.aboutToShow.connect(lambda: _fill_recent(w, recent))
    recent.triggered.connect(w.open_action_path)
    samples = file_menu.addMenu("Open Sa&mple")
    from .preferences import sample_projects

    for path in sample_projects():
        act = samples.addAction(path.parent.name)
        act.setData(str(path))
        act.setStatusTip(str(path))
    if samples.isEmpty():
        samples.addAction("(no sample projects found)").setEnabled(False)
    samples.triggered.connect(w.open_action_path)
    file_menu.addSeparator()
    file_menu.addAction(a["save"])
    file_menu.addAction(a["save_as"])
    file_menu.addSeparator()
    file_menu.addAction(a["export"])
    file_menu.addAction(a["export_plots"])
    file_menu.addAction(a["export_eo"])
    file_menu.addAction(a["export_report"])
    file_menu.addSeparator()
    file_menu.addAction(a["quit"])
    a["recent_menu"] = recent.menuAction()
    a["sample_menu"] = samples.menuAction()

    cal = bar.addMenu("&Calibration")
    for key in ("run", "cancel"):
        cal.addAction(a[key])
    cal.addSeparator()
    cal.addAction(a["compare"])
    cal.addAction(a["clear_compare"])
    cal.addSeparator()
    cal.addAction(a["settings"])

    view = bar.addMenu("&View")
    for dock in (w.tree_dock, w.results_dock, w.log_dock):
        view.addAction(dock.toggleViewAction())

    bar.addMenu("&Help").addAction(a["about"])

    tb = QToolBar("Main", w)
    tb.setObjectName("toolbar_main")
    tb.setToolButtonStyle(Qt.ToolButtonStyle.ToolButtonTextBesideIcon)
    for key in TOOLBAR:
        if key is None:
            tb.addSeparator()
        else:
            tb.addAction(a[key])
    w.addToolBar(tb)
    return a

