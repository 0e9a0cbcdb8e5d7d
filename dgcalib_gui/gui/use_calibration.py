"""Using the calibration from the GUI (issue 6).

File > Export Exterior Orientation (direct georeferencing of the project's
images with the current result), File > Export Report (the HTML report) and
Calibration > Compare with Calibration File (differences with their test, and
the other file's block boresight drawn over the angle plot).

The dialogs go through patchable class methods of the main window
(``ask_eo_options``, ``ask_save_path``, ``ask_calibration_path``,
``show_comparison``) so the tests replace them.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QFormLayout,
    QWidget,
)

from ..core.frames import parse_crs
from ..errors import InputError
from ..io.calibration_file import calibration_to_dict, read_calibration
from ..io.compare import compare
from ..io.eo_export import EO_FORMATS, check_project, georef_project, write_eo
from ..io.report import write_report
from . import feedback
from .compare_view import display_names
from .export import confirm_outputs

if TYPE_CHECKING:
    from .main_window import MainWindow

#: File suffix and file-dialog filter per EO format.
EO_SUFFIX = {"opk": ".opk.txt", "metashape": ".metashape.csv", "pix4d": ".pix4d.txt",
             "csv": ".eo.csv"}
EO_FILTER = {"opk": "OPK text (*.txt *.opk);;All (*)",
             "metashape": "Metashape reference CSV (*.csv *.txt);;All (*)",
             "pix4d": "Pix4D external orientation (*.txt);;All (*)",
             "csv": "CSV (*.csv);;All (*)"}


class EOExportDialog(QDialog):
    """Format, frame and whether the estimated shifts are applied."""

    def __init__(self, parent: QWidget | None = None, has_shifts: bool = False,
                 unavailable: dict[str, str] | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Export exterior orientation")
        form = QFormLayout(self)
        self.format_combo = QComboBox()
        self.format_combo.addItems(list(EO_FORMATS))
        self.format_combo.setToolTip("opk: the engine's text; metashape: reference import CSV; "
                                     "pix4d: external orientation import; csv: with a header")
        self.frame_combo = QComboBox()
        self.frame_combo.addItem("grid (project CRS, meridian convergence applied)", "grid")
        self.frame_combo.addItem("ltp (local tangent plane)", "ltp")
        model = self.frame_combo.model()
        for row in range(self.frame_combo.count()):  # a frame the project cannot give: greyed
            reason = (unavailable or {}).get(self.frame_combo.itemData(row))
            if reason:
                model.item(row).setEnabled(False)
                model.item(row).setToolTip(reason)
                if row == self.frame_combo.currentIndex() and row + 1 < self.frame_combo.count():
                    self.frame_combo.setCurrentIndex(row + 1)
        self.shifts_box = QCheckBox("Apply the estimated shifts")
        self.shifts_box.setEnabled(has_shifts)
        if not has_shifts:
            self.shifts_box.setToolTip("The current result has no estimated shifts")
        form.addRow("Format:", self.format_combo)
        form.addRow("Frame:", self.frame_combo)
        form.addRow("", self.shifts_box)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok
                                   | QDialogButtonBox.StandardButton.Cancel)
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        form.addRow(buttons)

    def options(self) -> dict:
        return {"format": self.format_combo.currentText(),
                "frame": self.frame_combo.currentData(),
                "apply_shifts": self.shifts_box.isEnabled() and self.shifts_box.isChecked()}

    @classmethod
    def ask(cls, parent: QWidget | None, has_shifts: bool,
            unavailable: dict[str, str] | None = None) -> dict | None:
        dlg = cls(parent, has_shifts, unavailable)
        return dlg.options() if dlg.exec() == QDialog.DialogCode.Accepted else None


def has_shifts(calib: dict) -> bool:
    return bool((calib.get("system") or {}).get("shifts"))


def unavailable_frames(project, calib: dict) -> dict[str, str]:
    """Frame -> why the export cannot use it (no tangent-plane origin, unprojected CRS)."""
    out = {}
    try:
        if not parse_crs(project.crs).is_projected:
            out["grid"] = f"the project's CRS {project.crs} is not projected"
    except (ValueError, KeyError):
        pass
    if project.settings().frame.ltp_origin_deg is None and not calib.get("ltp_origin"):
        out["ltp"] = "no tangent-plane origin: set at.ltp_origin in the project's settings"
    return out


def current_calibration(w: MainWindow) -> dict | None:
    """The calibration file's content for the current result; None (and a message) if none."""
    out = w.output
    if w.project is None or out is None or out.result is None:
        feedback.show_notice(w, "No calibration", "run the calibration first (F5)")
        return None
    return calibration_to_dict(out.result, w.project.settings(), w.project.name,
                               (out.data.report.at_only, out.data.report.navigation_only))


def _suggest(w: MainWindow, suffix: str, kind: str) -> str:
    """The project's name with ``suffix``, in the folder last used for ``kind``."""
    p = w.project.path
    return feedback.suggest_path(w, kind, (p.stem if p else w.project.name) + suffix)


def export_eo_interactive(w: MainWindow) -> Path | None:
    """File > Export Exterior Orientation: options, path, georef, write, log the check."""
    calib = current_calibration(w)
    if calib is None:
        return None
    opts = w.ask_eo_options(w, has_shifts(calib),
                            unavailable=unavailable_frames(w.project, calib))
    if not opts:
        return None
    fmt = opts["format"]
    path = w.ask_save_path(w, "Export exterior orientation", _suggest(w, EO_SUFFIX[fmt], "eo"),
                           EO_FILTER[fmt])
    if not path:
        return None
    if not confirm_outputs(w, [path], "Cannot export the exterior orientation", "eo"):
        return None
    try:
        run = georef_project(w.project, calib, frame=opts["frame"],
                             apply_shifts=opts["apply_shifts"], check=True)
        write_eo(path, run.eo, fmt, comments=[f"calibration: current result of "
                                               f"{w.project.name}"])
    except (InputError, OSError, ValueError, KeyError) as exc:
        feedback.show_problem(w, "Cannot export the exterior orientation", str(exc),
                              feedback.export_key("eo"))
        return None
    if run.check is not None:
        for line in run.check.lines():
            w.log.log(line)
    for warning in run.warnings:
        w.log.log(warning, "warning")
    feedback.show_written(w, "Exterior orientation exported", [path], "eo",
                          f"{fmt}, {opts['frame']} frame, {len(run.eo.image_id)} images")
    return Path(path)


def export_report_interactive(w: MainWindow) -> Path | None:
    """File > Export Report: the HTML report of the current result, with the georef check."""
    calib = current_calibration(w)
    if calib is None:
        return None
    path = w.ask_save_path(w, "Export report", _suggest(w, ".report.html", "report"),
                           "HTML (*.html *.htm);;All (*)")
    if not path:
        return None
    if not confirm_outputs(w, [path], "Cannot write the report", "report"):
        return None
    out = w.output
    warnings = list(out.data.report.warnings) + list(out.warnings) + list(out.result.warnings)
    checks = []
    try:
        checks.append(check_project(w.project, calib, apply_shifts=False))
        if has_shifts(calib):
            checks.append(check_project(w.project, calib, apply_shifts=True))
    except (InputError, OSError, ValueError, KeyError) as exc:
        warnings.append(f"georef check not computed: {exc}")
    for c in checks:  # what applying the calibration to the project warned about
        warnings += [x for x in c.warnings if x not in warnings]
    try:
        write_report(path, calib, w.project, checks, warnings)
    except (InputError, OSError) as exc:
        feedback.show_problem(w, "Cannot write the report", str(exc),
                              feedback.export_key("report"))
        return None
    for c in checks:
        for line in c.lines():
            w.log.log(line)
    feedback.show_written(w, "Report exported", [path], "report")
    return Path(path)


def boresight_deg(calib: dict) -> tuple[float, float, float] | None:
    b = calib.get("boresight") or {}
    try:
        return tuple(float(b[f"{n}_deg"]) for n in ("ex", "ey", "ez"))
    except (KeyError, TypeError, ValueError):
        return None


def compare_interactive(w: MainWindow) -> list[str] | None:
    """Calibration > Compare: current result (A) against a calibration file (B)."""
    calib = current_calibration(w)
    if calib is None:
        return None
    folder = str(feedback.start_folder(w, "compare", "calibration"))
    path = w.ask_calibration_path(w, folder)
    if not path:
        return None
    try:
        lines = _compare_with(w, calib, path)
    except (InputError, OSError, ValueError, KeyError, TypeError) as exc:
        feedback.show_problem(w, "Cannot compare",
                              str(exc) if str(path) in str(exc) else f"{path}: {exc}")
        return None
    feedback.remember_folder("compare", path)
    return lines


def _compare_with(w: MainWindow, calib: dict, path: str | Path, log: bool = True,
                  table: bool = True) -> list[str]:
    """Compare ``calib`` (the current result) with the file ``path``: the log (``log``),
    the angle plot's overlay and the table (``table``); raises what reading or
    comparing raises."""
    other = read_calibration(path)
    cmp = compare(calib, other)
    cmp.a_name, cmp.b_name = display_names(w.project.path, path,
                                           a_default=f"current result of {w.project.name}")
    lines = cmp.lines()
    if log:
        w.log.log(f"compare: current result of {w.project.path or w.project.name} (A) with "
                  f"{path} (B)")
        for line in lines:
            w.log.log(line)
    b = boresight_deg(other)
    w.angle_plot.clear_compare()
    if b is not None:
        w.angle_plot.set_compare(b, Path(path).name)
    w.actions_["clear_compare"].setEnabled(True)
    w.compare_path = Path(path)
    if table:
        w.show_comparison(w, f"{cmp.a_name} (A, current result) compared with "
                             f"{cmp.b_name} (B)",
                          cmp, (str(w.project.path or "current result"), str(path)))
    return lines


#: The bar's key of the message about a comparison closed by a reload.
COMPARE_KEY = "compare"


def clear_compare(w: MainWindow, close_table: bool = False) -> None:
    """The overlay off; ``close_table``: the table too (another project or a reload:
    its A is a result no longer shown)."""
    w.angle_plot.clear_compare()
    w.actions_["clear_compare"].setEnabled(False)
    w.compare_path = None
    w.compare_pending = None
    dialog = getattr(w, "compare_dialog", None)
    if close_table and dialog is not None:
        dialog.close()


def keep_compare(w: MainWindow, path: Path | None) -> None:
    """A reload: compare the new result with ``path`` again when it is applied
    (:func:`reapply_compare`); ``None``: nothing was compared."""
    w.compare_pending = path
    if path is not None and w.output is None and not w.runner.running:  # no run started
        _compare_closed(w, path, "the reloaded project was not calibrated")


def _compare_closed(w: MainWindow, path: Path, why: str) -> None:
    w.compare_pending = None
    text = f"the comparison with {path} was closed: {why}"
    w.log.log(text, "warning")
    w.message_bar.warning(text, title="Compare", key=COMPARE_KEY)


def reapply_compare(w: MainWindow) -> None:
    """After a result is applied: the comparison a reload kept, or the one shown while
    an edit re-ran, against the new result (its A is the result shown, never an older
    one); else a message in the bar saying why it was closed. After an edit the table
    is updated only when it is open, and the log is not repeated."""
    path = getattr(w, "compare_pending", None)
    reload = path is not None
    if path is None:
        path = getattr(w, "compare_path", None)
    if path is None:
        return
    w.compare_pending = None
    when = "after the reload" if reload else "for the new result"
    out = w.output
    if out is None or out.result is None:
        clear_compare(w, close_table=True)
        _compare_closed(w, path, "the reloaded project has no result" if reload else
                        "the new run has no result")
        return
    calib = calibration_to_dict(out.result, w.project.settings(), w.project.name,
                                (out.data.report.at_only, out.data.report.navigation_only))
    table_open = getattr(w, "compare_dialog", None) is not None
    try:
        _compare_with(w, calib, path, log=reload, table=reload or table_open)
    except (InputError, OSError, ValueError, KeyError, TypeError) as exc:
        text = str(exc)
        clear_compare(w, close_table=True)
        _compare_closed(w, path, f"cannot read it {when}: "
                        + (text.split(": ", 1)[1] if text.startswith(f"{path}: ") else text))
        return
    w.message_bar.remove_key(COMPARE_KEY)
    w.log.log(f"compare: {path} compared again with the "
              + ("reloaded result" if reload else "new result"))


def compare_failed(w: MainWindow) -> None:
    """The reload's run failed: a kept comparison is closed, and said so."""
    path = getattr(w, "compare_pending", None)
    if path is not None:
        _compare_closed(w, path, "the reloaded project's calibration failed")
