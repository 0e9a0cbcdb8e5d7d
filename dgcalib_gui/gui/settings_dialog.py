"""Calibration settings of a project (stored in the project file).

Method, outlier threshold, strip detection, mounting matrix (presets or
custom), lever arms, AT frame with the tangent-plane origin, angle units, the
system calibration (shift model, lever arm, dc, boresight drift, time delay), the camera
constant and the terrain height of each block. The dialog edits a copy of the
project dictionary, validates it with :meth:`Project.validate` and only then
writes it back; keys it does not know are left as they were.

Projects of several blocks keep their per-block sections: the frame and
origin (shared by every block) and the angle units are written into each
block's ``at`` / ``navigation``; a unit that differs between blocks cannot be
edited here (the field is disabled with a note). No top-level ``at`` is made.
"""

from __future__ import annotations

import copy

import numpy as np
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QFormLayout,
    QGridLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QVBoxLayout,
    QWidget,
)

from ..core.boresight import METHODS
from ..core.calibration import STRIP_MODES
from ..core.geometry import FRAMES
from ..core.system import SHIFT_MODELS
from ..errors import InputError
from ..io.project import ANGLE_UNITS, DEFAULTS, Project
from ..io.schema_nodes import ELLIPSOID_LIMITS
from . import rig_settings
from .range_spin import NOT_SET, NOT_SET_VALUE, RangeSpinBox

#: Mounting presets ``M`` (``R_c^b = Rx(ex) Ry(ey) Rz(ez) M``), see docs/method.md.
MOUNTING_PRESETS: dict[str, list[list[float]]] = {
    "Aerial camera, paper (image x forward, y left, z up)":
        [[1, 0, 0], [0, -1, 0], [0, 0, -1]],
    "Drone gimbal, nadir (image x to the right wing)":
        [[0, 1, 0], [1, 0, 0], [0, 0, -1]],
    "Drone gimbal, nadir (image x to the left wing)":
        [[0, -1, 0], [-1, 0, 0], [0, 0, -1]],
    "Aerial camera, turned (image x backward)":
        [[-1, 0, 0], [0, 1, 0], [0, 0, -1]],
}
#: The project key (under ``system``) of the time-delay estimate.
TIME_DELAY_KEY = "time_delay"
CUSTOM = "Custom"
#: The value of a terrain height that is not set (a field's "not set", range_spin.py).
TERRAIN_MIN_M = NOT_SET_VALUE
SHIFT_LABELS = {"none": "none (no GNSS shift)", "common": "common (one for the project)",
                "block": "block (one per block)", "strip": "strip (one per strip)",
                "strip-drift": "strip-drift (per strip, with a drift in time)"}
METHOD_LABELS = {"iterated": "iterated (eq. 8 repeated, exact)",
                 "paper-linear": "paper-linear (eq. 8 once, first order)"}


def _spin(decimals: int, step: float, suffix: str, what: str, **range_) -> RangeSpinBox:
    """A number field; its range from the schema (``key=``) or ``lo=``, ``hi=``: a value
    outside is kept red, not changed (range_spin.py)."""
    return RangeSpinBox(decimals, step, suffix, what, **range_)


def _combo(items, labels: dict | None = None) -> QComboBox:
    box = QComboBox()
    for item in items:
        box.addItem((labels or {}).get(item, item), item)
    return box


def _set_combo(box: QComboBox, value) -> None:
    i = box.findData(value)
    box.setCurrentIndex(max(i, 0))


def _vector(decimals: int, suffix: str, what: str, key: str) -> tuple[QWidget, list]:
    w = QWidget()
    row = QHBoxLayout(w)
    row.setContentsMargins(0, 0, 0, 0)
    boxes = [_spin(decimals, 10 ** -min(decimals, 2), suffix, f"{what} {axis}", key=key)
             for axis in "xyz"]
    for b in boxes:
        row.addWidget(b)
    return w, boxes


class SettingsDialog(QDialog):
    """Edit the calibration settings of a :class:`Project`."""

    def __init__(self, project: Project, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Calibration settings")
        self.project = project
        self.units_note = QLabel()
        self.units_note.setWordWrap(True)
        self.units_note.setStyleSheet("color: #555;")

        self.method = _combo(METHODS, METHOD_LABELS)
        self.k = _spin(2, 0.5, " σ", "Outlier threshold k", key="outliers.k")
        est = QGroupBox("Estimation")
        f = QFormLayout(est)
        f.addRow("Method", self.method)
        f.addRow("Outlier threshold k", self.k)

        self.strip_mode = _combo(STRIP_MODES)
        self.max_gap = _spin(1, 1.0, " s", "New strip after a gap of", key="strips.max_gap_s")
        self.max_turn = _spin(1, 5.0, " °", "New strip after a turn of",
                              key="strips.max_turn_deg")
        self.strip_column = QLineEdit()
        self.strip_column.setPlaceholderText("header name or 0-based column")
        strips = QGroupBox("Strips")
        f = QFormLayout(strips)
        f.addRow("Detection", self.strip_mode)
        f.addRow("New strip after a gap of", self.max_gap)
        f.addRow("or a turn of", self.max_turn)
        f.addRow("Strip column (mode column)", self.strip_column)

        self.preset = QComboBox()
        self.preset.addItems([*MOUNTING_PRESETS, CUSTOM])
        self.matrix = [[_spin(6, 1.0, "", f"Mounting M row {r + 1} column {c + 1}", lo=-1.0,
                              hi=1.0) for c in range(3)] for r in range(3)]
        grid_w = QWidget()
        grid = QGridLayout(grid_w)
        grid.setContentsMargins(0, 0, 0, 0)
        for r in range(3):
            for c in range(3):
                grid.addWidget(self.matrix[r][c], r, c)
        mount = QGroupBox("Mounting M (R_c^b = Rx(ex) Ry(ey) Rz(ez) M)")
        f = QFormLayout(mount)
        f.addRow("Preset", self.preset)
        f.addRow("Matrix", grid_w)

        lever_cam_w, self.lever_cam = _vector(3, " m", "Lever arm IMU → camera",
                                              "lever_arm.camera_m")
        lever_gnss_w, self.lever_gnss = _vector(3, " m", "Lever arm IMU → GNSS antenna",
                                                "lever_arm.gnss_antenna_m")
        lever = QGroupBox("Lever arms in the body frame (x forward, y right, z down)")
        f = QFormLayout(lever)
        f.addRow("IMU → camera", lever_cam_w)
        f.addRow("IMU → GNSS antenna", lever_gnss_w)

        self.frame = _combo(FRAMES, {"grid": "grid (the project's projected CRS)",
                                     "ltp": "ltp (local tangent plane at an origin)"})
        origin_w = QWidget()
        row = QHBoxLayout(origin_w)
        row.setContentsMargins(0, 0, 0, 0)
        self.origin = [_spin(d, step, unit, f"Tangent-plane origin {name}", lo=lo, hi=hi)
                       for (name, lo, hi), d, step, unit in zip(
                           ELLIPSOID_LIMITS, (8, 8, 3), (0.01, 0.01, 1.0), (" °", " °", " m"))]
        for b in self.origin:
            row.addWidget(b)
        self.at_unit = _combo(ANGLE_UNITS)
        self.nav_unit = _combo(ANGLE_UNITS)
        frames = QGroupBox("Frames and units")
        f = QFormLayout(frames)
        f.addRow("AT frame", self.frame)
        f.addRow("Tangent-plane origin (lat, lon, h)", origin_w)
        f.addRow("AT angle unit", self.at_unit)
        f.addRow("Navigation angle unit", self.nav_unit)
        f.addRow(self.units_note)

        self.shift = _combo(SHIFT_MODELS, SHIFT_LABELS)
        self.est_lever = QCheckBox("Lever arm correction dl")
        self.est_dc = QCheckBox("Camera constant correction dc (needs two heights, shift "
                                "common)")
        self.est_drift = QCheckBox("Boresight drift in time, per block")
        self.est_time_delay = QCheckBox("Estimate time delay dt")
        self.time_delay_per_block = QCheckBox("one dt per block")
        self.time_delay_per_block.setToolTip("system.time_delay \"block\": a dt for each "
                                             "block (needs several blocks)")
        self.est_time_delay.toggled.connect(self._update_enabled)
        self.est_time_delay.setToolTip(
            "system.time_delay: the camera's event delay dt from the projection centres "
            "(model + v dt, v the velocity at the exposure); determinable with strips flown "
            "in different directions or at different speeds. Positive: the exposure happened "
            "dt after the logged time; add dt to navigation.time_offset_s to remove it.")
        self.focal = _spin(3, 1.0, " mm", "Camera constant c", key="camera.focal_length_mm",
                           nullable=True, start=150.0)
        self.focal.setToolTip("camera.focal_length_mm: the camera constant c the AT used "
                              f"(needed for dc); empty: {NOT_SET}")
        system = QGroupBox("System calibration")
        f = QFormLayout(system)
        f.addRow("GNSS shift model", self.shift)
        f.addRow(self.est_lever)
        f.addRow(self.est_dc)
        f.addRow(self.est_drift)
        delay_row = QWidget()
        row = QHBoxLayout(delay_row)
        row.setContentsMargins(0, 0, 0, 0)
        row.addWidget(self.est_time_delay)
        row.addWidget(self.time_delay_per_block)
        row.addStretch(1)
        f.addRow(delay_row)
        f.addRow("Camera constant c", self.focal)
        self.blocks_box = QGroupBox("Blocks: terrain height (for dc)")
        f = QFormLayout(self.blocks_box)
        self.terrain: list[RangeSpinBox] = []
        for block in project.blocks:
            name = f"Block {block.id}" if project.is_multi_block else "Terrain height"
            box = _spin(1, 10.0, " m", f"{name}: terrain height", key="terrain_height_m",
                        nullable=True)
            self.terrain.append(box)
            f.addRow(name, box)
        self.error_label = QLabel()
        self.error_label.setStyleSheet("color: #C00000;")
        self.error_label.setWordWrap(True)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok
                                   | QDialogButtonBox.StandardButton.Cancel)
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        self.ok_button = buttons.button(QDialogButtonBox.StandardButton.Ok)

        columns = QHBoxLayout()
        left, right = QVBoxLayout(), QVBoxLayout()
        for box in (est, strips, frames):
            left.addWidget(box)
        for box in (mount, lever, system, self.blocks_box):
            right.addWidget(box)
        left.addStretch(1)
        right.addStretch(1)
        columns.addLayout(left)
        columns.addLayout(right)
        layout = QVBoxLayout(self)
        layout.addLayout(columns)
        layout.addWidget(self.error_label)
        layout.addWidget(buttons)

        self.preset.currentTextChanged.connect(self._preset_changed)
        self.strip_mode.currentIndexChanged.connect(self._update_enabled)
        self.frame.currentIndexChanged.connect(self._update_enabled)
        self.numbers = self.findChildren(RangeSpinBox)
        for box in self.numbers:
            box.checked.connect(self._update_ok)
        self.load(project)
        rig_settings.disable_camera_widgets(self)  # a rig: each camera's own (cameras[])

    # ---- project <-> widgets --------------------------------------------------
    def load(self, project: Project) -> None:
        d = project.data
        _set_combo(self.method, d.get("method", "iterated"))
        self.k.setValue(float(d.get("outliers", {}).get("k", 3.0)))
        strips = project.strips
        _set_combo(self.strip_mode, strips["mode"])
        self.max_gap.setValue(float(strips["max_gap_s"]))
        self.max_turn.setValue(float(strips["max_turn_deg"]))
        self.strip_column.setText("" if strips["column"] is None else str(strips["column"]))
        m = np.array(d.get("mounting", MOUNTING_PRESETS[next(iter(MOUNTING_PRESETS))]), float)
        self.set_matrix(m)
        name = next((k for k, v in MOUNTING_PRESETS.items() if np.allclose(v, m)), CUSTOM)
        self.preset.setCurrentText(name)
        lever = d.get("lever_arm", {})
        for boxes, key in ((self.lever_cam, "camera_m"), (self.lever_gnss, "gnss_antenna_m")):
            for b, v in zip(boxes, lever.get(key, [0.0, 0.0, 0.0])):
                b.setValue(float(v))
        at = project.at
        _set_combo(self.frame, at["frame"])
        origin = at["ltp_origin"] or [0.0, 0.0, 0.0]
        for b, v in zip(self.origin, list(origin) + [0.0] * (3 - len(origin))):
            b.setValue(float(v))
        _set_combo(self.at_unit, at["angle_unit"])
        _set_combo(self.nav_unit, project.navigation["angle_unit"])
        text_nav = [b for b in project.blocks if b.navigation["format"] != "sbet"]
        self._units_shared = {
            "at": len({b.at["angle_unit"] for b in project.blocks}) == 1,
            "navigation": len({b.navigation["angle_unit"] for b in text_nav}) <= 1}
        notes = [f"The {name} angle unit differs between the blocks: edit it in the project "
                 "file." for name, same in (("AT", self._units_shared["at"]),
                                             ("navigation", self._units_shared["navigation"]))
                 if not same]
        if project.is_multi_block:
            notes.insert(0, f"{len(project.blocks)} blocks: the frame, origin and units are "
                            "written into every block.")
        self.units_note.setText(" ".join(notes))
        self.units_note.setVisible(bool(notes))
        self.at_unit.setEnabled(self._units_shared["at"])
        self.nav_unit.setEnabled(self._units_shared["navigation"] and bool(text_nav))
        if not text_nav:
            self.nav_unit.setToolTip("SBET angles are radians: no unit to choose")
        system = self._system(d)
        _set_combo(self.shift, system["shift"])
        self.est_lever.setChecked(bool(system["lever_arm"]))
        self.est_dc.setChecked(bool(system["dc"]))
        self.est_drift.setChecked(bool(system["boresight_drift"]))
        delay = system.get(TIME_DELAY_KEY, False)
        self.est_time_delay.setChecked(delay is True or delay == "block")
        self.time_delay_per_block.setChecked(delay == "block")
        self._multi_block = project.is_multi_block
        self.focal.set_number(self._camera(d)["focal_length_mm"])
        for box, block in zip(self.terrain, project.blocks):
            box.set_number(block.terrain_height_m)
        self._update_enabled()

    @staticmethod
    def _system(d: dict) -> dict:
        merged = dict(DEFAULTS["system"])
        merged.update(d.get("system") if isinstance(d.get("system"), dict) else {})
        return merged

    @staticmethod
    def _camera(d: dict) -> dict:
        merged = dict(DEFAULTS["camera"])
        merged.update(d.get("camera") if isinstance(d.get("camera"), dict) else {})
        return merged

    def set_matrix(self, m) -> None:
        for r in range(3):
            for c in range(3):
                self.matrix[r][c].setValue(float(m[r][c]))

    def matrix_value(self) -> list[list[float]]:
        return [[self.matrix[r][c].value() for c in range(3)] for r in range(3)]

    def _preset_changed(self, name: str) -> None:
        if name in MOUNTING_PRESETS:
            self.set_matrix(MOUNTING_PRESETS[name])
        self._update_enabled()

    def _update_enabled(self) -> None:
        custom = self.preset.currentText() == CUSTOM
        for row in self.matrix:
            for b in row:
                b.setEnabled(custom)
        auto = self.strip_mode.currentData() == "auto"
        self.max_gap.setEnabled(auto)
        self.max_turn.setEnabled(auto)
        self.strip_column.setEnabled(self.strip_mode.currentData() == "column")
        for b in self.origin:
            b.setEnabled(self.frame.currentData() == "ltp")
        self.time_delay_per_block.setEnabled(self.est_time_delay.isChecked()
                                             and getattr(self, "_multi_block", False))
        self._update_ok()

    def problems(self) -> list[str]:
        """Why each enabled number field refuses its value (empty: all are allowed)."""
        return [p for b in getattr(self, "numbers", []) if b.isEnabled()
                for p in [b.problem()] if p]

    def _update_ok(self, *_) -> None:
        """OK only while every enabled field is allowed; the first refusal shown."""
        if not hasattr(self, "ok_button"):
            return
        problems = self.problems()
        self.ok_button.setEnabled(not problems)
        self.error_label.setText(problems[0] if problems else "")

    def new_data(self) -> dict:
        """The project dictionary with the dialog's values."""
        d = copy.deepcopy(self.project.data)
        d["method"] = self.method.currentData()
        d.setdefault("outliers", {})["k"] = self.k.value()
        s = d.setdefault("strips", {})
        s["mode"] = self.strip_mode.currentData()
        s["max_gap_s"] = self.max_gap.value()
        s["max_turn_deg"] = self.max_turn.value()
        column = self.strip_column.text().strip()
        if column:
            s["column"] = int(column) if column.isdigit() else column
        elif "column" in s:
            s["column"] = None
        d["mounting"] = self.matrix_value()
        d["lever_arm"] = {"camera_m": [b.value() for b in self.lever_cam],
                          "gnss_antenna_m": [b.value() for b in self.lever_gnss]}
        blocks = d.get("blocks")
        targets = blocks if isinstance(blocks, list) and blocks else [d]
        for target, terrain in zip(targets, self.terrain):
            if not isinstance(target, dict):
                continue
            at = target.setdefault("at", {})
            at["frame"] = self.frame.currentData()
            if at["frame"] == "ltp":
                at["ltp_origin"] = [b.value() for b in self.origin]
            if self.at_unit.isEnabled():
                at["angle_unit"] = self.at_unit.currentData()
            nav = target.setdefault("navigation", {})
            if self.nav_unit.isEnabled() and nav.get("format") != "sbet":  # SBET: radians
                nav["angle_unit"] = self.nav_unit.currentData()
            if terrain.number() is None:
                target.pop("terrain_height_m", None)
            else:
                target["terrain_height_m"] = terrain.number()
        system = {"shift": self.shift.currentData(), "lever_arm": self.est_lever.isChecked(),
                  "dc": self.est_dc.isChecked(),
                  "boresight_drift": self.est_drift.isChecked(),
                  TIME_DELAY_KEY: self.time_delay_value()}
        if system != {k: self._system(d).get(k, False) for k in system}:  # no key for defaults
            d["system"] = {**(d.get("system") if isinstance(d.get("system"), dict) else {}),
                           **system}
        c = self.focal.number()
        if c != self._camera(d)["focal_length_mm"]:
            d.setdefault("camera", {})["focal_length_mm"] = c
        return rig_settings.without_camera_keys(d)

    def time_delay_value(self) -> bool | str:
        """``system.time_delay``: false, true (one dt) or ``"block"`` (one per block)."""
        if not self.est_time_delay.isChecked():
            return False
        return "block" if self.time_delay_per_block.isEnabled() and \
            self.time_delay_per_block.isChecked() else True

    def validate(self) -> str | None:
        """None when the values make a valid project, else the message."""
        problems = self.problems()
        if problems:
            return problems[0]
        try:
            Project(self.new_data(), self.project.path).validate()
        except InputError as exc:
            return exc.message
        return None

    def accept(self) -> None:
        problem = self.validate()
        if problem:
            self.error_label.setText(problem)
            return
        super().accept()

    def apply(self) -> set[str]:
        """Write the values onto the project; the top-level keys that changed."""
        new = self.new_data()
        old = self.project.data
        changed = {k for k in set(new) | set(old) if new.get(k) != old.get(k)}
        self.project.data.clear()
        self.project.data.update(new)
        return changed

    @classmethod
    def edit(cls, parent: QWidget | None, project: Project) -> set[str]:
        """Show the dialog; the changed top-level keys (empty when cancelled)."""
        dialog = cls(project, parent)
        if dialog.exec() != QDialog.DialogCode.Accepted:
            return set()
        return dialog.apply()
