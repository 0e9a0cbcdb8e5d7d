"""A camera rig in the window (issue 19): the camera selector and the Cameras tab.

:class:`RigView` hooks into the main window with a few calls: the selector
("All cameras" or one head) sits in the plot tabs' corner and decides what
the angle and residual plots show (:mod:`.camera_filter`); the results dock
gains a **Cameras** tab (:class:`CamerasTab`): per head its images, used
images, boresight with sigmas, lever-arm correction with its determinability
and notes, and the rig table (each head's rotation relative to the reference
head, :class:`~dgcalib_gui.core.rig_check.RigCheck`). For a one-camera project
the selector and the tab are hidden and the window is as before.
"""

from __future__ import annotations

import math

import numpy as np
from PySide6.QtCore import Qt
from PySide6.QtGui import QFontDatabase, QStandardItemModel
from PySide6.QtWidgets import QComboBox, QLabel, QSizePolicy, QVBoxLayout, QWidget

from .camera_filter import camera_series, is_rig
from .camera_tree import rig_camera_ids
from .result_view import residual_series, restyle, show_output
from .results_panel import SORT_ROLE, CopyableTableView, _cell, _sortable, fmt

CAMERA_COLUMNS = ("Camera", "On", "Images", "Used", "ex [°]", "ey [°]", "ez [°]", "σex [°]",
                  "σey [°]", "σez [°]", "dlx [m]", "dly [m]", "dlz [m]", "Notes")
RIG_COLUMNS = ("Camera", "On", "a [°]", "b [°]", "c [°]", "σa [°]", "σb [°]", "σc [°]",
               "Pairs")
#: Text of a lever-arm cell that the flight cannot determine (its reason in the tooltip).
NOT_DETERMINABLE = "not determinable"
LEVER_DIGITS = 4


def lever_text(p) -> tuple[str, str]:
    """(cell text, tooltip) of one lever-arm correction component (a ``Parameter``)."""
    if p is None:
        return "–", "not estimated (system.lever_arm)"
    if not p.determinable or p.value is None:
        return NOT_DETERMINABLE, p.reason or "not determinable"
    sigma = "–" if p.sigma is None else f"{p.sigma:.{LEVER_DIGITS}f}"
    return f"{p.value:.{LEVER_DIGITS}f} ± {sigma}", p.reason


class CamerasTab(QWidget):
    """The per-head table and the rig table of a rig's result."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        mono = QFontDatabase.systemFont(QFontDatabase.SystemFont.FixedFont)
        self.camera_model = QStandardItemModel(0, len(CAMERA_COLUMNS), self)
        self.camera_model.setHorizontalHeaderLabels(list(CAMERA_COLUMNS))
        self.camera_model.setSortRole(SORT_ROLE)  # numbers sort as numbers
        self.camera_table = CopyableTableView()
        self.camera_table.setModel(self.camera_model)
        self.camera_table.setFont(mono)
        self.rig_label = QLabel("Rig: relative rotations")
        self.rig_label.setWordWrap(True)
        self.rig_model = QStandardItemModel(0, len(RIG_COLUMNS), self)
        self.rig_model.setHorizontalHeaderLabels(list(RIG_COLUMNS))
        self.rig_model.setSortRole(SORT_ROLE)
        self.rig_table = CopyableTableView()
        self.rig_table.setModel(self.rig_model)
        self.rig_table.setFont(mono)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        title = QLabel("<b>Boresight and lever-arm correction dl per camera</b> "
                       "(dl = given − true, body frame; shifts shared by the heads)")
        title.setWordWrap(True)  # else the Results dock is at least ~700 px wide
        layout.addWidget(title)
        layout.addWidget(self.camera_table, 3)
        layout.addWidget(self.rig_label)
        layout.addWidget(self.rig_table, 2)

    def clear(self) -> None:
        self.camera_model.setRowCount(0)
        self.rig_model.setRowCount(0)

    def set_result(self, result) -> None:
        self.clear()
        for cam in result.cameras:
            a, sg = np.degrees(cam.angles_rad), np.degrees(cam.sigma_rad)
            row = [_cell(cam.id, cam.id, False), _cell("yes" if cam.enabled else "no",
                                                       int(cam.enabled), False),
                   _cell(str(cam.n_images), cam.n_images), _cell(str(cam.n_used), cam.n_used)]
            row += [_cell(fmt(v), _sortable(v)) for v in (*a, *sg)]
            for k in range(3):
                p = cam.lever_arm[k] if len(cam.lever_arm) == 3 else None
                text, tip = lever_text(p)
                item = _cell(text, _sortable(p.value) if p is not None and p.value is not None
                             else -math.inf)
                item.setToolTip(tip)
                row.append(item)
            notes = list(cam.notes) + [str(d) for d in cam.diagnostics]
            note = _cell("; ".join(notes) if notes else "", len(notes), False)
            note.setToolTip("\n".join(notes))
            row.append(note)
            if not cam.enabled:
                for item in row:
                    item.setForeground(Qt.GlobalColor.gray)
            self.camera_model.appendRow(row)
        rig = result.rig
        if rig is not None:
            self.rig_label.setText(f"<b>Rig</b>: each head's rotation relative to camera "
                                   f"<b>{rig.reference}</b> (the reference), the deviation "
                                   "from the nominal mounting in body axes")
            self.rig_label.setToolTip(rig.definition + ("\n" + "\n".join(rig.notes)
                                                        if rig.notes else ""))
            for h in rig.heads:
                a, sg = np.degrees(h.angles_rad), np.degrees(h.sigma_rad)
                row = [_cell(h.camera, h.camera, False),
                       _cell("yes" if h.enabled else "no", int(h.enabled), False)]
                row += [_cell(fmt(v), _sortable(v)) for v in (*a, *sg)]
                row.append(_cell(str(h.n_pairs), h.n_pairs))
                self.rig_model.appendRow(row)
        self.camera_table.resizeColumnsToContents()
        self.rig_table.resizeColumnsToContents()

    def texts(self, model: QStandardItemModel) -> list[list[str]]:
        """A table's cells as shown (tests)."""
        return [[model.item(r, c).text() for c in range(model.columnCount())]
                for r in range(model.rowCount())]


class RigView:
    """The rig's parts of the main window (``window.cameras``)."""

    def __init__(self, window) -> None:
        self.window = window
        self.selector = QComboBox()
        self.selector.setToolTip("Which camera the angle and residual plots show: all "
                                 "(coloured by camera), or one head against its own strip "
                                 "estimates and boresight")
        self.selector.currentIndexChanged.connect(lambda *_: window.update_plots())
        window.tabs.setCornerWidget(self.selector, Qt.Corner.TopRightCorner)
        self.selector.setVisible(False)
        self.tab = CamerasTab()
        # its wide tables must not widen the results dock (a stacked layout leaves a page
        # of Ignored policy out of its size hint, a hidden tab's too)
        self.tab.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)
        tabs = window.results.tabs
        self.tab_index = tabs.addTab(self.tab, "Cameras")
        tabs.setTabToolTip(self.tab_index, "Per camera: boresight, lever-arm correction, "
                                           "notes; the rig's relative rotations")
        tabs.setTabVisible(self.tab_index, False)

    # ---- state --------------------------------------------------------------------
    def set_project(self, project) -> None:
        """A project was opened: the selector's heads (hidden without a rig)."""
        ids = rig_camera_ids(project)
        self.selector.blockSignals(True)
        self.selector.clear()
        if ids:
            self.selector.addItem("All cameras", None)
            for c, cid in enumerate(ids):
                self.selector.addItem(f"Camera {cid}", c)
        self.selector.blockSignals(False)
        self.selector.setVisible(bool(ids))
        self.tab.clear()
        self.window.results.tabs.setTabVisible(self.tab_index, False)

    def set_result(self, result) -> None:
        rig = is_rig(result)
        tabs = self.window.results.tabs
        tabs.setTabVisible(self.tab_index, rig)
        if rig:
            self.tab.set_result(result)
            tabs.setTabText(self.tab_index, f"Cameras ({len(result.cameras)})")
            label = self.window.results.method_label  # the block box: the reference head's
            if result.rig is not None:
                label.setText(f"camera {result.rig.reference} (the reference head; every "
                              f"head in Cameras), {label.text()}")

    def camera(self) -> int | None:
        """The head the plots show (index into ``result.cameras``), None for all."""
        return self.selector.currentData() if self.selector.count() else None

    def select(self, c: int | None) -> None:
        """Show head ``c`` (None: all)."""
        self.selector.setCurrentIndex(max(self.selector.findData(c), 0) if c is not None
                                      else 0)

    def camera_enabled(self, result) -> np.ndarray:
        """(C,) the heads on in the project, in ``result.cameras`` order."""
        project = self.window.project
        off = {str(c.get("id")) for c in (project.data.get("cameras") or [])
               if isinstance(c, dict) and c.get("enabled", True) is False} if project else set()
        return np.array([c.id not in off for c in result.cameras], bool)

    def _result(self):
        out = self.window.output
        result = out.result if out is not None else None
        return result if is_rig(result) else None

    # ---- plots ------------------------------------------------------------------
    def show_output(self, angle_plot, residual_plot, plan_view, data, strip_enabled,
                    angles_against_time: bool = False, residuals_after: bool = False,
                    only: str | None = None, residual_view: str = "enu") -> None:
        """:func:`.result_view.show_output`, with the camera selector for a rig."""
        result = self._result()
        if result is None or data.angles is None:
            return show_output(angle_plot, residual_plot, plan_view, data, strip_enabled,
                               angles_against_time, residuals_after, only, residual_view)
        if only in (None, "plan"):
            show_output(angle_plot, residual_plot, plan_view, data, strip_enabled, only="plan")
        camera, on = self.camera(), self.camera_enabled(result)
        enabled = np.asarray(strip_enabled, bool)
        if only in (None, "angles"):
            series = data.angles_time if angles_against_time else data.angles
            angle_plot.set_series(*camera_series(series, result, camera, "angles", enabled, on))
        if only in (None, "residuals"):
            after = residuals_after and data.residuals_after is not None
            kind = ("direction" if residual_view != "enu"
                    else "other" if after else "residuals")
            series = residual_series(data, residual_view, residuals_after)
            residual_plot.set_series(*camera_series(series, result, camera, kind, enabled, on))

    def restyle(self, plots, strip_enabled) -> None:
        """A strip, block or camera was switched: restyle (a rig: draw again, cheaply)."""
        if self._result() is None:
            restyle(plots, strip_enabled)
        else:
            self.window.update_plots()
