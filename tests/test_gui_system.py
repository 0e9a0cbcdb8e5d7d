"""GUI parts of the system calibration (pytest-qt, offscreen) on the two-block sample:
blocks in the tree, the system and blocks tabs, residuals after the model, angles
against time with the drift lines, and the settings dialog on several blocks."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import copy_sample
from PySide6.QtCore import Qt

from dgcalib_gui.core.calibration import calibrate
from dgcalib_gui.gui.project_tree import ProjectTreeModel
from dgcalib_gui.gui.settings_dialog import TERRAIN_MIN_M, SettingsDialog
from dgcalib_gui.io.loader import load_project_data
from dgcalib_gui.io.project import Project

SAMPLE = Path(__file__).resolve().parents[1] / "sample_projects" / "oeepe_c1_two_heights"
CHECK = Qt.ItemDataRole.CheckStateRole
TIMEOUT = 15000

pytestmark = [pytest.mark.usefixtures("private_qsettings"),
              pytest.mark.skipif(not (SAMPLE / "project.dgcal").exists(),
                                reason="two-block sample not available")]


@pytest.fixture
def project_path(tmp_path) -> Path:
    return copy_sample(tmp_path, "oeepe_c1_two_heights")


def open_and_run(qtbot, window, path):
    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT) as blocker:
        assert window.open_project(path, run_calibration=True)
    return blocker.args[0]


def engine(path: Path):
    project = Project.load(path)
    return calibrate(load_project_data(project).obs, project.settings())


def test_blocks_in_the_tree(qtbot, window, project_path, qtmodeltester):
    out = open_and_run(qtbot, window, project_path)
    model = window.tree_model
    assert model.rowCount() == 2
    assert [model.index(b, 0).data() for b in range(2)] == ["Block 1:5000", "Block 1:10000"]
    block = model.index(0, 0)
    n_strips = model.rowCount(block)
    assert n_strips == sum(s.id.startswith("1:5000/") for s in out.result.strips)
    assert model.index(2, 0, block).data() == "Strip 3"  # without the block prefix
    strip = model.index(0, 0, block)
    model.fetchMore(strip)
    assert model.rowCount(strip) == out.result.strips[0].n_images
    i = model.image_of(model.index(0, 0, strip))
    assert model.index_of_image(i).parent() == strip

    # a strip under a block: the project, and the block's check state
    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT):
        assert model.setData(model.index(2, 0, block), Qt.CheckState.Unchecked, CHECK)
    assert window.project.strips["disabled"] == ["1:5000/3"]
    assert block.data(CHECK) == Qt.CheckState.PartiallyChecked
    # the whole block
    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT) as blocker:
        assert model.setData(model.index(1, 0), Qt.CheckState.Unchecked, CHECK)
    assert model.index(1, 0).data(CHECK) == Qt.CheckState.Unchecked
    disabled = set(window.project.strips["disabled"])
    assert {s.id for s in out.result.strips if s.id.startswith("1:10000/")} <= disabled
    assert blocker.args[0].result.blocks[1].n_used == 0
    # (last: the tester then watches every later signal of the model, and the reruns
    # above under its watch took seconds)
    qtmodeltester.check(model)


def test_system_and_blocks_tabs(qtbot, window, project_path):
    out = open_and_run(qtbot, window, project_path)
    ref = engine(project_path)
    text = window.results.system_text.toPlainText()
    dl = ref.system.lever_arm
    assert f"{dl[0].value:+.4f}" in text and f"{dl[1].value:+.4f}" in text
    assert not dl[2].determinable
    assert "not determinable: the vertical lever arm is not separable" in text
    assert f"{ref.system.dc_mm.value:+.4f}" in text
    assert "Boresight drift" in text and "Strip consistency" in text
    rows = window.results.block_model
    assert rows.rowCount() == 2
    for r, b in enumerate(ref.blocks):
        assert rows.index(r, 0).data() == b.id
        assert rows.index(r, 3).data() == f"{np.degrees(b.angles_rad[0]):.6f}"
    assert window.residual_after_box.isEnabled()
    assert out.result.system is not None


def test_residuals_after_and_angles_against_time(qtbot, window, project_path):
    out = open_and_run(qtbot, window, project_path)
    result = out.result
    plot = window.residual_plot
    x_before, y_before = plot.points[2].getData()
    window.residual_after_box.setChecked(True)
    x_after, y_after = plot.points[2].getData()
    v = result.system.residual_after_m[:, 2]
    drawn = result.used_in_strip & ~result.outlier & np.isfinite(v)
    assert np.allclose(np.sort(y_after), np.sort(v[drawn]))
    assert np.nanstd(y_after) < np.nanstd(y_before)  # the model takes out shift, dc, lever arm
    window.residual_after_box.setChecked(False)
    assert np.array_equal(plot.points[2].getData()[1], y_before)

    angles = window.angle_plot
    window.angle_time_box.setChecked(True)
    x_t, _ = angles.points[0].getData()
    t = result.time_s
    assert x_t.max() == pytest.approx((np.nanmax(t[drawn]) - np.nanmin(t)) / 3600, rel=1e-6)
    segments = angles.lines[0].segments()
    assert len(segments) == len(result.system.boresight_drift) == 2
    d = result.system.boresight_drift[0]
    x0, y0, x1, y1 = segments[0]
    assert (y1 - y0) / (x1 - x0) == pytest.approx(d.value_deg_per_h[0], rel=1e-9)
    assert "time" in angles.panels[-1].getAxis("bottom").labelText
    window.angle_time_box.setChecked(False)
    assert len(angles.lines[0].segments()) == 0


def test_settings_dialog_on_several_blocks(qtbot, project_path):
    project = Project.load(project_path)
    dialog = SettingsDialog(project)
    qtbot.addWidget(dialog)
    assert len(dialog.terrain) == 2 and dialog.terrain[0].value() == 100.0
    assert dialog.shift.currentData() == "common" and dialog.est_dc.isChecked()
    assert dialog.focal.value() == 153.0
    assert dialog.at_unit.isEnabled()  # the same in both blocks
    dialog.shift.setCurrentIndex(dialog.shift.findData("block"))
    dialog.est_drift.setChecked(False)
    dialog.terrain[1].setValue(250.0)
    dialog.at_unit.setCurrentIndex(dialog.at_unit.findData("gon"))
    assert dialog.validate() is None
    changed = dialog.apply()
    assert {"system", "blocks"} <= changed and "at" not in project.data
    blocks = project.data["blocks"]
    assert [b["at"]["angle_unit"] for b in blocks] == ["gon", "gon"]
    assert blocks[1]["terrain_height_m"] == 250.0
    assert project.data["system"]["shift"] == "block"
    assert project.data["system"]["boresight_drift"] is False
    project.validate()
    settings = project.settings()
    assert settings.terrain_height_m == {"1:5000": 100.0, "1:10000": 250.0}

    # units that differ between blocks cannot be edited here; unset terrain and c
    blocks[1]["navigation"]["angle_unit"] = "rad"
    dialog = SettingsDialog(project)
    qtbot.addWidget(dialog)
    assert not dialog.nav_unit.isEnabled() and "differs between the blocks" in \
        dialog.units_note.text()
    dialog.terrain[0].setValue(TERRAIN_MIN_M)
    dialog.focal.set_number(None)  # empty: not set (0 is refused: c > 0)
    dialog.apply()
    assert "terrain_height_m" not in project.data["blocks"][0]
    assert project.data["camera"]["focal_length_mm"] is None
    assert [b["navigation"]["angle_unit"] for b in project.data["blocks"]] == ["deg", "rad"]
    json.dumps(project.data)


def test_single_block_tree_has_no_block_level(qapp):
    model = ProjectTreeModel()
    ids = np.array(["a", "b", "c"])
    model.set_layout(None, ids, np.arange(3.0), np.zeros(3), ["1"], np.zeros(3, np.intp),
                     np.array(["x", "x", "x"]))
    assert model.rowCount() == 1 and model.index(0, 0).data() == "Strip 1"
