"""The tree model (qtmodeltester, lazy images), the task function without threads,
and the ``--screenshot`` command line."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from unittest.mock import Mock

import numpy as np
import pytest
from PySide6.QtCore import QModelIndex, Qt
from PySide6.QtGui import QImage

from dgcalib_gui.core.calibration import calibrate
from dgcalib_gui.errors import Cancelled
from dgcalib_gui.gui.project_tree import FETCH_BATCH, ProjectTreeModel
from dgcalib_gui.gui.worker import TaskState, run
from dgcalib_gui.io.loader import load_project_data
from dgcalib_gui.io.project import Project

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = ROOT / "sample_projects" / "oeepe_c1_5000" / "project.dgcal"
CHECK = Qt.ItemDataRole.CheckStateRole

needs_sample = pytest.mark.skipif(not SAMPLE.exists(), reason="sample project not available")


@pytest.fixture
def calibrated():
    project = Project.load(SAMPLE)
    data = load_project_data(project)
    return project, data, calibrate(data.obs, project.settings())


def filled_model(project, data, result) -> ProjectTreeModel:
    model = ProjectTreeModel()
    obs = data.obs
    model.set_layout(project, obs.image_id, obs.time_s, obs.nav_rph_rad[:, 2],
                     [s.id for s in result.strips], result.strip_index)
    model.set_result(result)
    return model


@needs_sample
def test_tree_model_passes_qtmodeltester(qapp, qtmodeltester, calibrated):
    project, data, result = calibrated
    model = filled_model(project, data, result)
    qtmodeltester.check(model)
    for s in range(model.rowCount()):  # and with every strip's images fetched
        model.fetchMore(model.index(s, 0))
    qtmodeltester.check(model)
    assert model.rowCount(model.index(0, 0)) == result.strips[0].n_images


@needs_sample
def test_tree_rows_checkboxes_icons_tooltips(qapp, calibrated):
    project, data, result = calibrated
    model = filled_model(project, data, result)
    assert model.rowCount() == len(result.strips)
    assert model.index(0, 0).data() == "Strip 1"
    assert model.index(0, 2).data() in ("E", "W", "N", "S", "NE", "NW", "SE", "SW")
    assert model.index(0, 0).data(CHECK) == Qt.CheckState.Checked
    assert "ex =" in model.index(0, 0).data(Qt.ItemDataRole.ToolTipRole)
    i = int(np.flatnonzero(result.outlier)[0])
    index = model.index_of_image(i)
    assert model.data(index) == str(result.image_id[i])
    assert model.data(index, CHECK) == Qt.CheckState.Unchecked  # outliers are out
    assert not model.data(index, Qt.ItemDataRole.DecorationRole).isNull()
    tip = model.data(index, Qt.ItemDataRole.ToolTipRole)
    assert str(result.image_id[i]) in tip and "outlier" in tip and "dE, dN, dU" in tip
    # the checkbox writes onto the project
    edits = []
    model.edited.connect(lambda kind, ident: edits.append((kind, ident)))
    assert model.setData(index, Qt.CheckState.Checked, CHECK)
    assert project.image_override(str(result.image_id[i])) == "include"
    assert model.setData(model.index(2, 0), Qt.CheckState.Unchecked, CHECK)
    assert project.strips["disabled"] == [result.strips[2].id]
    assert edits == [("image", str(result.image_id[i])), ("strip", result.strips[2].id)]


def test_tree_is_lazy_for_a_large_project(qapp):
    n, per_strip = 100_000, 500
    ids = np.char.add("img", np.arange(n).astype(str))
    strip_index = np.arange(n) // per_strip
    project = Project({"dgcalib_project": 1, "crs": "EPSG:32632",
                       "at": {"path": "a"}, "navigation": {"path": "b"}})
    model = ProjectTreeModel()
    # (its time is measured by bench/bench_tree.py, not asserted here: no wall time in tests)
    model.set_layout(project, ids, np.arange(n, dtype=float), np.zeros(n),
                     [str(s) for s in range(n // per_strip)], strip_index)
    strip = model.index(7, 0)
    assert model.rowCount() == n // per_strip
    assert model.hasChildren(strip) and model.rowCount(strip) == 0  # nothing built yet
    assert model.canFetchMore(strip)
    model.fetchMore(strip)
    assert model.rowCount(strip) == min(per_strip, FETCH_BATCH)
    index = model.index_of_image(n - 1)
    assert model.data(index) == f"img{n - 1}"
    assert model.parent(index) == model.index(n // per_strip - 1, 0)
    assert model.parent(model.index(0, 0)) == QModelIndex()


def test_bench_tree_runs(qapp, capsys):
    """Smoke test of the benchmark of the layout's time (a tiny project; no timing)."""
    sys.path.insert(0, str(ROOT / "bench"))
    try:
        import bench_tree
    finally:
        sys.path.remove(str(ROOT / "bench"))
    assert bench_tree.main(["--images", "1200", "--per-strip", "100", "--runs", "1",
                            "--json"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == bench_tree.HEADER and out[2].startswith("| tree 1,200 images, strips of 100 |")
    assert '"set_layout_median_s"' in out[3]


@needs_sample
def test_run_task_without_threads():
    project = Project.load(SAMPLE)
    settings = project.settings()
    state = Mock()
    state.is_cancelled.return_value = False
    out = run(project, settings, state)
    assert out.loaded and out.result is not None
    assert state.set_progress.call_args_list[-1].args[0] == pytest.approx(1.0)
    ref = calibrate(load_project_data(project).obs, settings)
    np.testing.assert_allclose(out.result.block_angles_rad, ref.block_angles_rad, atol=1e-12)
    # a rerun reuses the data and the geometry
    settings.strips.disabled = ["1"]
    again = run(out.data, settings, state, geometry=out.geometry, geometry_key=out.geometry_key)
    assert not again.loaded and again.geometry is out.geometry and again.data is out.data
    assert not again.result.strips[0].enabled
    # load only: strips without a calibration
    first = run(project, project.settings(), state, do_calibrate=False)
    assert first.result is None and first.strip_ids == [s.id for s in ref.strips]


@needs_sample
def test_run_task_cancelled():
    state = TaskState()
    state.cancel()
    with pytest.raises(Cancelled):
        run(Project.load(SAMPLE), Project.load(SAMPLE).settings(), state)


@needs_sample
def test_screenshot_writes_a_png_of_the_right_size(tmp_path):
    out = tmp_path / "shot.png"
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen", XDG_CONFIG_HOME=str(tmp_path / "cfg"))
    proc = subprocess.run(
        [sys.executable, "-m", "dgcalib_gui.gui.app", str(SAMPLE), "--run", "--screenshot",
         str(out)], env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "propagateSizeHints" not in proc.stderr  # the offscreen plugin's noise, dropped
    assert out.stat().st_size > 10_000
    image = QImage(str(out))
    assert (image.width(), image.height()) == (1400, 900)


def test_screenshot_of_a_missing_project_fails_cleanly(tmp_path):
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen", XDG_CONFIG_HOME=str(tmp_path / "cfg"))
    proc = subprocess.run(
        [sys.executable, "-m", "dgcalib_gui.gui.app", str(tmp_path / "nope.dgcal"),
         "--screenshot", str(tmp_path / "x.png")], env=env, capture_output=True, text=True,
        timeout=120)
    assert proc.returncode == 2
    assert "nope.dgcal" in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "x.png").exists()


def test_a_result_sent_before_the_cancel_is_dropped(qapp):
    """The task had finished (its result queued for the GUI thread) when the GUI cancelled
    it: the result is stale and must not be shown (an undo of several steps showed the
    result of a cancelled read as the final one)."""
    from dgcalib_gui.gui.worker import TaskRunner

    runner = TaskRunner()
    got: list = []
    runner.resultReady.connect(lambda out: got.append(("result", out)))
    runner.cancelled.connect(lambda: got.append(("cancelled", None)))
    runner.start(lambda state: 42)
    assert runner.wait()  # finished; its done signal waits in the GUI thread's queue
    runner.cancel()
    qapp.processEvents()
    assert got == [("cancelled", None)] and not runner.running
    runner.start(lambda state: 43)  # not cancelled: delivered
    assert runner.wait()
    qapp.processEvents()
    assert got[-1] == ("result", 43)
