"""The GUI of a camera rig (issue 19; pytest-qt, offscreen), one window for the file.

A three-head rig flown by tests/rig_io_data.py (heads listed ``1, 3, 2`` in the
project, not in the AT's order, so a head shown by file or sorted order is caught):
the tree's camera level switches a head off and the calibration reruns without it
(checked against the engine on the data WITHOUT that head: the shared GNSS shifts
must be the same), and back on restores the exact result; the camera selector
plots exactly one head's images against its OWN strip estimates; the Cameras tab
and the rig table show the result's numbers; a one-camera project shows none of it.
"""

from __future__ import annotations

import json
import re
from dataclasses import replace

import numpy as np
import pytest
from PySide6.QtCore import Qt
from rig_io_data import HEADS, simulate, write_rig

from dgcalib_gui.core.calibration import calibrate
from dgcalib_gui.gui.camera_filter import camera_colour, drawn_points
from dgcalib_gui.gui.camera_tree import STRIP_UNDER_CAMERA, CameraTreeModel
from dgcalib_gui.gui.cameras_view import NOT_DETERMINABLE
from dgcalib_gui.gui.plot_data import N_COLORS
from dgcalib_gui.io.project import Project

CHECK = Qt.ItemDataRole.CheckStateRole
TIMEOUT = 15000
ORDER = ["1", "3", "2"]  # the project's order of the heads
SYSTEM = {"shift": "strip", "lever_arm": True}


@pytest.fixture(scope="module")
def rig(tmp_path_factory, qapp):
    """The rig project, its data, and one window (with its first result) for the file."""
    from PySide6.QtCore import QEventLoop, QSettings, QTimer

    from dgcalib_gui.gui.main_window import MainWindow

    folder = tmp_path_factory.mktemp("gui_rig")
    settings_dir = folder / "qsettings"
    settings_dir.mkdir()
    mp = pytest.MonkeyPatch()
    mp.setenv("DGCALIB_SETTINGS_DIR", str(settings_dir))
    QSettings.setPath(QSettings.Format.IniFormat, QSettings.Scope.UserScope, str(settings_dir))
    path = write_rig(folder / "rig", "column", system=SYSTEM)
    w = MainWindow(remember_layout=False)
    errors: list = []
    w.show_error = lambda parent, title, text, details="": errors.append((title, text))
    w.ask_save_changes = lambda parent: "discard"
    w.resize(1400, 900)
    w.rerun_timer.setInterval(0)  # a checkbox reruns at once
    w.show()
    outputs: list = []
    loop = QEventLoop()
    w.resultApplied.connect(outputs.append)
    w.resultApplied.connect(loop.quit)
    QTimer.singleShot(TIMEOUT, loop.quit)
    assert w.open_project(path, run_calibration=True)
    if not outputs:
        loop.exec()
    w.resultApplied.disconnect(loop.quit)
    yield {"window": w, "path": path, "first": outputs[0] if outputs else None,
           "errors": errors}
    w.runner.abandon()
    w.setWindowModified(False)
    w.close()
    w.deleteLater()
    mp.undo()


def first(rig):
    out = rig["first"]
    assert out is not None and out.result is not None, rig["errors"]
    return out


def rerun(qtbot, window, edit):
    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT) as blocker:
        assert edit()
    return blocker.args[0]


def image_rows(model, parent):
    model.fetchMore(parent)
    return [model.image_of(model.index(r, 0, parent)) for r in range(model.rowCount(parent))]


# ---- the tree ---------------------------------------------------------------------
def test_camera_level_switches_a_head_off_and_back(qtbot, rig, qtmodeltester):
    w, out0 = rig["window"], first(rig)
    r0 = out0.result
    model = w.tree_model
    assert [model.index(c, 0).data() for c in range(model.rowCount())] == \
        [f"Camera {c}" for c in ORDER]
    assert [c.id for c in r0.cameras] == ORDER
    # under each camera: the flight's strips, each with exactly that head's images
    for c, cid in enumerate(ORDER):
        cam_row = model.index(c, 0)
        assert model.rowCount(cam_row) == len(r0.strips)
        assert model.index(c, 1).data() == f"{r0.cameras[c].n_used}/{r0.cameras[c].n_images}"
        for s in range(len(r0.strips)):
            strip_row = model.index(s, 0, cam_row)
            want = np.flatnonzero((r0.camera == cid) & (r0.strip_index == s))
            got = image_rows(model, strip_row)
            assert sorted(got) == want.tolist()
            assert np.all(np.diff(r0.time_s[got]) >= 0)  # in flight order
            st = r0.cameras[c].strips[s]
            assert model.index(s, 1, cam_row).data() == f"{st.n_used}/{want.size}"
            assert float(model.index(s, 3, cam_row).data()) == \
                pytest.approx(np.degrees(st.angles_rad[0]), abs=5e-7)
        i = int(np.flatnonzero(r0.camera == cid)[5])
        assert model.index_of_image(i).parent().parent() == cam_row
    assert STRIP_UNDER_CAMERA in model.index(0, 0, model.index(1, 0)).data(
        Qt.ItemDataRole.ToolTipRole)
    # Qt's model tester on a model of its own (attached to the window's, it would check
    # every later signal: seconds)
    own = CameraTreeModel()
    obs = out0.data.obs
    own.set_layout(w.project, obs.image_id, obs.time_s, obs.nav_rph_rad[:, 2], out0.strip_ids,
                   out0.strip_index, obs.block, camera=obs.camera)
    own.set_result(r0)
    for i in range(0, r0.image_id.size, 25):
        own.index_of_image(i)  # some strips fetched
    qtmodeltester.check(own)

    # camera 3 (the second row) off: it reruns without it
    out1 = rerun(qtbot, w, lambda: model.setData(model.index(1, 0), Qt.CheckState.Unchecked,
                                                 CHECK))
    r1 = out1.result
    assert w.project.data["cameras"][1] == {**w.project.data["cameras"][1], "enabled": False}
    assert w.project.settings().disabled_cameras == ["3"]
    assert model.index(1, 0).data(CHECK) == Qt.CheckState.Unchecked
    assert [c.enabled for c in r1.cameras] == [True, False, True]
    off = r1.camera == "3"
    assert not r1.used[off].any() and not r1.used_in_strip[off].any()
    np.testing.assert_array_equal(r1.used[~off], r0.used[~off])
    assert r1.system.n_images == int(r1.used.sum()) == int(r0.used.sum()) - int(off.sum())
    n_used = np.bincount(r1.strip_index[r1.used_in_strip], minlength=len(r1.strips))
    assert [s.n_used for s in r1.strips] == n_used.tolist()
    # its own estimate is still there and unchanged
    np.testing.assert_array_equal(r1.cameras[1].angles_rad, r0.cameras[1].angles_rad)
    assert r1.cameras[1].n_used == r0.cameras[1].n_used > 0
    # the shared shifts are the engine's on the data WITHOUT camera 3's images
    data = out0.data  # the files as read by the window
    settings = replace(w.project.settings(), disabled_cameras=[])
    # (the window's first result is the engine's: each head's own lever arm in its
    # projection centre, not the reference head's for all)
    full = calibrate(data.obs, settings)
    np.testing.assert_allclose(r0.pc_residual_m, full.pc_residual_m, rtol=0, atol=1e-9)
    for a, b in zip(r0.system.shifts, full.system.shifts):
        np.testing.assert_allclose(a.value_m, b.value_m, rtol=0, atol=1e-9)
    keep = np.flatnonzero(data.obs.camera != "3")
    alone = calibrate(data.obs.take(keep),
                      replace(settings, cameras=[c for c in settings.cameras if c.id != "3"]))
    assert [s.id for s in r1.system.shifts] == [s.id for s in alone.system.shifts]
    for a, b in zip(r1.system.shifts, alone.system.shifts):
        np.testing.assert_allclose(a.value_m, b.value_m, rtol=0, atol=1e-9)
    both = [s.value_m for s in r0.system.shifts]
    assert not all(np.allclose(a.value_m, b, atol=1e-6) for a, b in zip(r1.system.shifts, both))
    for cid in ("1", "2"):
        mine = r1.system.camera_lever_arm[ORDER.index(cid)]
        ref = alone.system.camera_lever_arm[[c.id for c in alone.cameras].index(cid)]
        assert [p.value for p in mine] == pytest.approx([p.value for p in ref], abs=1e-9) \
            if mine[0].value is not None else [p.value for p in ref] == [None] * 3
    # the Cameras tab says so; the tree still shows its own estimate
    assert [row[1] for row in w.cameras.tab.texts(w.cameras.tab.camera_model)] == \
        ["yes", "no", "yes"]
    assert model.index(1, 1).data() == f"{r1.cameras[1].n_used}/{int(off.sum())}"
    # in the all-heads plot its points are faded, the others' not
    colour = camera_colour(1)
    x_faded, _ = w.angle_plot.strip_points(0, colour, faded=True)
    assert x_faded.size == int((off & drawn_points(r1)).sum()) > 0
    assert w.angle_plot.strip_points(0, colour)[0].size == 0

    # back on: exactly the first result
    out2 = rerun(qtbot, w, lambda: model.setData(model.index(1, 0), Qt.CheckState.Checked,
                                                 CHECK))
    r2 = out2.result
    assert "enabled" not in w.project.data["cameras"][1]
    np.testing.assert_array_equal(r2.angles_rad, r0.angles_rad)
    np.testing.assert_array_equal(r2.used, r0.used)
    for a, b in zip(r2.system.shifts, r0.system.shifts):
        np.testing.assert_array_equal(a.value_m, b.value_m)
    for a, b in zip(r2.cameras, r0.cameras):
        assert a.enabled and a.n_used == b.n_used
        np.testing.assert_array_equal(a.angles_rad, b.angles_rad)
        np.testing.assert_array_equal(a.sigma_rad, b.sigma_rad)
    for a, b in zip(r2.rig.heads, r0.rig.heads):
        np.testing.assert_array_equal(a.angles_rad, b.angles_rad)

    # a strip under one camera is the flight's strip: off under every camera
    w.rerun_timer.stop()
    assert model.setData(model.index(1, 0, model.index(2, 0)), Qt.CheckState.Unchecked, CHECK)
    w.rerun_timer.stop()
    assert [str(s) for s in w.project.strips["disabled"]] == [r0.strips[1].id]
    assert [model.index(1, 0, model.index(c, 0)).data(CHECK) for c in range(3)] == \
        [Qt.CheckState.Unchecked] * 3
    counts = [model.index(1, 1, model.index(c, 0)).data() for c in range(3)]
    assert all(t.endswith(" off") for t in counts), counts  # under every camera
    assert model.index(0, 0, model.index(0, 0)).data(CHECK) == Qt.CheckState.Checked
    assert model.setData(model.index(1, 0, model.index(0, 0)), Qt.CheckState.Checked, CHECK)
    w.rerun_timer.stop()
    assert w.project.strips["disabled"] == []
    assert not rig["errors"]


def test_a_camera_tooltip_gives_the_heads_angles_with_their_sigmas(rig):
    first(rig)
    out = rig["window"].output  # (the result shown now)
    model = rig["window"].tree_model
    for c, cam in enumerate(out.result.cameras):
        tip = model.camera_node_index(c).data(Qt.ItemDataRole.ToolTipRole).splitlines()
        a, sg = np.degrees(cam.angles_rad), np.degrees(cam.sigma_rad)
        want = [f"{n} = {a[k]:.6f} ± {sg[k]:.6f}°" for k, n in enumerate(("ex", "ey", "ez"))]
        assert [line for line in tip if line[:5] in ("ex = ", "ey = ", "ez = ")] == want


# ---- the plots -------------------------------------------------------------------
def plotted(plot, panel: int) -> tuple[np.ndarray, np.ndarray]:
    """Every strip point drawn in a panel (all styles)."""
    return plot.points[panel].getData()


def test_camera_selector_filters_the_points(qtbot, rig):
    w, r = rig["window"], first(rig).result
    assert w.cameras.selector.isVisibleTo(w)
    assert [w.cameras.selector.itemText(k) for k in range(4)] == \
        ["All cameras"] + [f"Camera {c}" for c in ORDER]
    drawn = drawn_points(r)
    ang = np.degrees(r.angles_rad)
    # all heads: every drawn image, each head in its colour, a legend entry per head
    w.cameras.select(None)
    assert w.angle_plot.legend_texts() == [f"camera {c}" for c in ORDER]
    for c, cid in enumerate(ORDER):
        x, y = w.angle_plot.strip_points(1, camera_colour(c))
        mine = (r.camera == cid) & drawn
        np.testing.assert_allclose(np.sort(y), np.sort(ang[mine, 1]), rtol=0, atol=1e-12)
        # its strip means in its colour are its own strips' (not the reference head's)
        seg = w.angle_plot.means[1].segments(camera_colour(c))
        np.testing.assert_allclose(seg[:, 1], [np.degrees(st.angles_rad[1])
                                               for st in r.cameras[c].strips], rtol=0,
                                   atol=1e-12)
    # one head (the last listed, not the AT's last nor the reference)
    w.cameras.select(2)
    cam = r.cameras[2]
    assert cam.id == "2"
    rows = np.flatnonzero((r.camera == "2") & drawn)
    order = rows[np.argsort(r.time_s[rows], kind="stable")]
    ref_strips = np.degrees(np.array([s.angles_rad for s in r.strips]))
    own_strips = np.degrees(np.array([s.angles_rad for s in cam.strips]))
    assert np.abs(own_strips - ref_strips).max() > 0.05  # the heads differ: a real check
    for k in range(3):
        x, y = plotted(w.angle_plot, k)
        assert x.size == rows.size
        np.testing.assert_allclose(y[np.argsort(x)], ang[order, k], rtol=0, atol=1e-12)
        np.testing.assert_array_equal(np.sort(x), np.arange(rows.size))
        seg = w.angle_plot.means[k].segments()
        np.testing.assert_allclose(seg[:, 1], own_strips[:, k], rtol=0, atol=1e-12)
        assert w.angle_plot.block_lines[k].value() == pytest.approx(
            np.degrees(cam.angles_rad[k]), abs=1e-12)
        x, y = plotted(w.residual_plot, k)
        np.testing.assert_allclose(y[np.argsort(x)], r.pc_residual_m[order, k], rtol=0,
                                   atol=1e-12)
        seg = w.residual_plot.means[k].segments()
        np.testing.assert_allclose(seg[:, 1], [s.pc_mean_m[k] for s in cam.strips], rtol=0,
                                   atol=1e-12)
    # the hidden heads cannot be picked (their values are not drawn)
    other = int(np.flatnonzero(r.camera == "1")[0])
    assert not np.isfinite(w.angle_plot.data.values[other]).any()
    # against time, the head's own drift-free points keep their times
    w.angle_time_box.setChecked(True)
    x, _ = plotted(w.angle_plot, 0)
    t = r.time_s[rows]
    np.testing.assert_allclose(np.sort(x), np.sort((t - np.nanmin(r.time_s)) / 3600.0),
                               rtol=0, atol=1e-12)
    w.angle_time_box.setChecked(False)
    w.cameras.select(None)
    # a point picked in a plot: its row in the tree shown (camera and strip opened)
    i = int(order[3])
    w.select_image(i)
    current = w.tree.currentIndex()
    assert w.tree_model.image_of(current) == i
    assert w.tree.isExpanded(current.parent()) and w.tree.isExpanded(current.parent().parent())
    assert current.parent().parent() == w.tree_model.index(2, 0)  # camera 2's row
    assert plotted(w.angle_plot, 0)[0].size == int(drawn.sum())
    assert N_COLORS + camera_colour(0) in set(w.angle_plot.points[0].styles().tolist())


# ---- the Cameras tab ------------------------------------------------------------------
def number(text: str) -> float:
    return float(text.replace("–", "nan"))


def test_cameras_tab_and_rig_table(rig):
    w, r = rig["window"], first(rig).result
    tabs = w.results.tabs
    index = w.cameras.tab_index
    assert tabs.isTabVisible(index) and tabs.tabText(index) == "Cameras (3)"
    tab = w.cameras.tab
    rows = tab.texts(tab.camera_model)
    assert [row[0] for row in rows] == ORDER
    for row, cam in zip(rows, r.cameras):
        assert row[1] == "yes" and int(row[2]) == cam.n_images and int(row[3]) == cam.n_used
        np.testing.assert_allclose([number(v) for v in row[4:7]], np.degrees(cam.angles_rad),
                                   rtol=0, atol=5.1e-7)
        np.testing.assert_allclose([number(v) for v in row[7:10]], np.degrees(cam.sigma_rad),
                                   rtol=0, atol=5.1e-7)
        assert len(cam.lever_arm) == 3
        for k, p in enumerate(cam.lever_arm):
            text = row[10 + k]
            tip = tab.camera_model.item(rows.index(row), 10 + k).toolTip()
            if p.determinable:
                value, sigma = (float(v) for v in re.fullmatch(
                    r"(-?\d+\.\d{4}) ± (\d+\.\d{4})", text).groups())
                assert value == pytest.approx(p.value, abs=5.1e-5)
                assert sigma == pytest.approx(p.sigma, abs=5.1e-5)
            else:
                assert text == NOT_DETERMINABLE and tip == p.reason
    # the reference head's lever arm: absorbed by the strip shifts (a real case here)
    assert rows[0][10:13] == [NOT_DETERMINABLE] * 3
    assert rows[1][10] != NOT_DETERMINABLE
    rig_rows = tab.texts(tab.rig_model)
    assert [row[0] for row in rig_rows] == [h.camera for h in r.rig.heads] == ORDER
    assert f"camera <b>{r.rig.reference}</b>" in tab.rig_label.text()
    for row, h in zip(rig_rows, r.rig.heads):
        np.testing.assert_allclose([number(v) for v in row[2:5]], np.degrees(h.angles_rad),
                                   rtol=0, atol=5.1e-7)
        np.testing.assert_allclose([number(v) for v in row[5:8]], np.degrees(h.sigma_rad),
                                   rtol=0, atol=5.1e-7)
        assert int(row[8]) == h.n_pairs
    assert max(abs(number(v)) for v in rig_rows[2][2:5]) > 0.01  # not the reference's zeros


# ---- the settings dialog -------------------------------------------------------------
def test_settings_dialog_of_a_rig(rig):
    """The dialog writes no top-level mounting or camera lever arm for a rig (the project
    refuses them: the dialog could not be accepted at all), and keeps the antenna's."""
    from dgcalib_gui.gui.rig_settings import PER_CAMERA
    from dgcalib_gui.gui.settings_dialog import SettingsDialog

    w = rig["window"]
    before = json.loads(json.dumps(w.project.data))
    dialog = SettingsDialog(w.project, w)
    assert not dialog.lever_cam[0].isEnabled() and not dialog.matrix[0][0].isEnabled()
    assert not dialog.preset.isEnabled() and dialog.focal.toolTip().startswith(PER_CAMERA)
    assert dialog.lever_gnss[0].isEnabled()
    dialog.k.setValue(2.5)
    assert dialog.validate() is None
    new = dialog.new_data()
    assert "mounting" not in new and "camera" not in new
    assert new["lever_arm"] == before["lever_arm"]
    assert new["cameras"] == before["cameras"] and new["outliers"]["k"] == 2.5
    dialog.deleteLater()


# ---- one camera -----------------------------------------------------------------------
def test_one_camera_shows_no_camera_level(qtbot, rig, tmp_path):
    w = rig["window"]
    path = write_rig(tmp_path / "one", "column", sim=simulate(heads=HEADS[:1]))
    data = json.loads(path.read_text(encoding="utf-8"))
    del data["cameras"], data["at"]["columns"]  # no cameras: today's one-camera project
    data["mounting"] = HEADS[0].mounting.tolist()
    path.write_text(json.dumps(data), encoding="utf-8")
    with qtbot.waitSignal(w.resultApplied, timeout=TIMEOUT) as blocker:
        assert w.open_project(path, run_calibration=True)
    r = blocker.args[0].result
    assert r.cameras in (None, [])
    model = w.tree_model
    assert model.n_cameras == 0
    assert [model.index(s, 0).data() for s in range(model.rowCount())] == \
        [f"Strip {s.id}" for s in r.strips]
    assert not w.cameras.selector.isVisibleTo(w) and w.cameras.selector.count() == 0
    assert not w.results.tabs.isTabVisible(w.cameras.tab_index)
    assert w.angle_plot.legend_texts() == []
    # a rig of one camera (cameras with one entry) is one camera in the window too
    path = write_rig(tmp_path / "named", "column", sim=simulate(heads=HEADS[:1]))
    with qtbot.waitSignal(w.resultApplied, timeout=TIMEOUT) as blocker:
        assert w.open_project(path, run_calibration=True)
    r = blocker.args[0].result
    assert [c.id for c in r.cameras] == ["1"]
    assert model.n_cameras == 0 and model.index(0, 0).data() == f"Strip {r.strips[0].id}"
    assert w.cameras.selector.count() == 0
    assert not w.results.tabs.isTabVisible(w.cameras.tab_index)


# ---- Block > Camera > Strip (no calibration: the model alone) ------------------------------
def test_blocks_cameras_strips_tree(qtbot, qtmodeltester):
    """Two blocks, two heads listed ``R, N`` (not sorted), strips interleaved in time."""
    project = Project({"dgcalib_project": 1, "crs": "EPSG:32632", "at": {"path": "a"},
                       "navigation": {"path": "b"},
                       "cameras": [{"id": h, "mounting": np.eye(3).tolist()} for h in "RN"]})
    n_s, per = 4, 6
    strip = np.repeat(np.arange(n_s), 2 * per)            # 4 strips, 12 images each
    head = np.tile(np.array(["N", "R"]), n_s * per)       # the AT alternates N, R
    block = np.where(strip < 2, "A", "B")
    ids = np.char.add(np.char.add(head, "_"), np.arange(strip.size).astype(str))
    time_s = np.arange(strip.size, dtype=float)[::-1].copy()  # flown backwards
    strip_ids = ["A/1", "A/2", "B/1", "B/2"]
    model = CameraTreeModel()
    model.set_layout(project, ids, time_s, np.zeros(strip.size), strip_ids, strip, block,
                     camera=head)
    assert [model.index(b, 0).data() for b in range(2)] == ["Block A", "Block B"]
    blk = model.index(1, 0)
    assert [model.index(c, 0, blk).data() for c in range(2)] == ["Camera R", "Camera N"]
    cam_r = model.index(0, 0, blk)
    assert [model.index(s, 0, cam_r).data() for s in range(2)] == ["Strip 1", "Strip 2"]
    assert model.index(0, 1, blk).data() == "12"  # camera R's images in block B
    assert model.index(0, 1, cam_r).data() == "6"  # of strip B/1
    strip_row = model.index(1, 0, cam_r)  # B/2 under camera R
    got = image_rows(model, strip_row)
    want = np.flatnonzero((strip == 3) & (head == "R"))
    assert got == want[np.argsort(time_s[want])].tolist()  # in flight order
    for i in (0, 13, strip.size - 1):
        index = model.index_of_image(i)
        assert model.image_of(index) == i and model.strip_of(index) == strip[i]
        assert model.camera_of(index) == "RN".index(head[i])
        assert index.parent().parent().parent() == model.index(int(block[i] == "B"), 0)
    # one head under two blocks is one switch
    edits: list = []
    model.edited.connect(lambda kind, ident: edits.append((kind, ident)))
    assert model.setData(model.index(1, 0, model.index(0, 0)), Qt.CheckState.Unchecked, CHECK)
    assert project.data["cameras"][1]["enabled"] is False and edits == [("camera", "N")]
    assert model.index(1, 0, blk).data(CHECK) == Qt.CheckState.Unchecked
    assert model.index(0, 0, blk).data(CHECK) == Qt.CheckState.Checked
    # a block switches its strips, under every camera
    assert model.setData(blk, Qt.CheckState.Unchecked, CHECK)
    assert project.strips["disabled"] == ["B/1", "B/2"]
    assert model.index(0, 0, model.index(1, 0, blk)).data(CHECK) == Qt.CheckState.Unchecked
    assert model.index(0, 0, model.index(0, 0, model.index(0, 0))).data(CHECK) == \
        Qt.CheckState.Checked
    qtmodeltester.check(model)  # last: attached, it would walk the model at every signal


# ---- the files of a rig: watched, missing ones relocated ---------------------------------
def test_every_at_file_of_a_rig_is_watched_and_relocatable(tmp_path):
    from dgcalib_gui.gui.file_watch import apply_relocations, missing_inputs, watched_files
    from dgcalib_gui.gui.worker import _largest_input

    path = write_rig(tmp_path / "files", "files")
    project = Project.load(path)
    at = [tmp_path / "files" / f"at_{h.id}.txt" for h in HEADS]
    assert set(at) <= set(watched_files(project))
    assert _largest_input(project) == max(p.stat().st_size for p in
                                          [*at, tmp_path / "files" / "nav.txt"])
    moved = tmp_path / "elsewhere.txt"
    at[2].rename(moved)  # camera 3's file (listed third in at.files)
    missing = missing_inputs(project)
    assert [(m.key, m.path) for m in missing] == [("at.files[2].path", at[2])]
    assert apply_relocations(project, missing, {"at.files[2].path": str(moved)}) == \
        ["at.files[2].path"]
    assert project.data["at"]["files"][2] == {"camera": "3", "path": str(moved)}
    assert missing_inputs(project) == []


def test_the_cameras_tab_does_not_widen_the_results_dock(rig):
    """Hidden (every one-camera project), its wide tables must not count in the results
    dock's size: they did, the dock took 620 of 1400 px and squeezed the tree."""
    from PySide6.QtWidgets import QWidget

    w = rig["window"]
    tabs, page, i = w.results.tabs, w.cameras.tab, w.cameras.tab_index
    filler = QWidget()
    filler.setMinimumWidth(2000)  # as wide tables make it
    page.layout().addWidget(filler)
    tabs.setTabVisible(i, False)
    try:
        assert page.sizeHint().width() >= 2000
        assert w.results.sizeHint().width() < 1000
    finally:
        page.layout().removeWidget(filler)
        filler.deleteLater()
        tabs.setTabVisible(i, True)

