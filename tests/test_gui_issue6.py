"""GUI tests of issue 6 (pytest-qt, offscreen): export the exterior orientation and the
report, compare with another calibration file and its overlay on the angle plot.

Same fixtures as ``test_gui_main_window.py``: a copy of a sample project in
``tmp_path``, private QSettings, dialogs replaced by monkeypatched class methods.

What the files hold is checked (issue 15), not only that they exist: the exterior
orientation's numbers against a georeferencing written here from method.md with pyproj
and numpy only (:func:`independent_georef`), the report's tables (parsed, the markup
checked for balance) against the engine's result and that georeferencing minus the AT.
"""

from __future__ import annotations

import json
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pyproj
import pytest

from dgcalib_gui.core.strips import compass
from dgcalib_gui.gui.main_window import MainWindow
from dgcalib_gui.io.at_readers import read_at
from dgcalib_gui.io.calibration_file import calibration_to_dict, write_calibration

SAMPLE = Path(__file__).resolve().parents[1] / "sample_projects" / "oeepe_c1_5000"
TIMEOUT = 15000
pytestmark = pytest.mark.usefixtures("private_qsettings")


# ------------------------------------------------- an independent georeferencing

_A, _F = 6378137.0, 1.0 / 298.257223563  # WGS 84
_E2 = _F * (2.0 - _F)
_NED_TO_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


def _rot(axis: int, a: np.ndarray) -> np.ndarray:
    """``(N, 3, 3)`` Rx, Ry or Rz of method.md."""
    a = np.broadcast_to(np.asarray(a, float), np.shape(a) or (1,))
    c, s, o, z = np.cos(a), np.sin(a), np.ones_like(a), np.zeros_like(a)
    rows = {0: [[o, z, z], [z, c, -s], [z, s, c]], 1: [[c, z, s], [z, o, z], [-s, z, c]],
            2: [[c, -s, z], [s, c, z], [z, z, o]]}[axis]
    return np.stack([np.stack(r, -1) for r in rows], -2)


def _enu_to_ecef(lat: np.ndarray, lon: np.ndarray) -> np.ndarray:
    sb, cb, sl, cl = np.sin(lat), np.cos(lat), np.sin(lon), np.cos(lon)
    return np.stack([np.stack([-sl, -sb * cl, cb * cl], -1),
                     np.stack([cl, -sb * sl, cb * sl], -1),
                     np.stack([np.zeros_like(lat), cb, sb], -1)], -2)


def read_rows(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Ids (text) and the numbers of a whitespace text file (``#`` comments)."""
    rows = [ln.split() for ln in path.read_text().splitlines()
            if ln.strip() and not ln.startswith("#")]
    return np.array([r[0] for r in rows]), np.array([[float(x) for x in r[1:]] for r in rows])


def independent_georef(nav_path: Path, crs: str, lever_camera_m, lever_gnss_m, mounting,
                       boresight_deg, shift_enu_m=None):
    """Grid exterior orientation (E, N, h; omega, phi, kappa deg) of every image of a text
    navigation file ``id time E N h roll pitch heading`` in ``crs`` (method.md):
    ``PC = P + R_b^e (l_cam - l_gnss) - R_ENU^e s``,
    ``R_c^grid = Rz(gamma) R_NED->ENU R_b^n Rx(ex) Ry(ey) Rz(ez) M`` (gamma from pyproj)."""
    ids, v = read_rows(nav_path)
    lon, lat = pyproj.Transformer.from_crs(crs, "EPSG:4326", always_xy=True).transform(
        v[:, 1], v[:, 2])
    lat, lon, h = np.radians(lat), np.radians(lon), v[:, 3]
    nu = _A / np.sqrt(1.0 - _E2 * np.sin(lat) ** 2)
    p = np.column_stack([(nu + h) * np.cos(lat) * np.cos(lon),
                         (nu + h) * np.cos(lat) * np.sin(lon), (nu * (1 - _E2) + h) * np.sin(lat)])
    roll, pitch, heading = np.radians(v[:, 4:7]).T
    R_b_enu = _NED_TO_ENU @ _rot(2, heading) @ _rot(1, pitch) @ _rot(0, roll)
    pc = p + _enu_to_ecef(lat, lon) @ R_b_enu @ (np.subtract(lever_camera_m, lever_gnss_m))
    to_llh = pyproj.Transformer.from_crs("EPSG:4978", "EPSG:4979", always_xy=True)
    if shift_enu_m is not None:
        lon_c, lat_c, _ = to_llh.transform(*pc.T)
        pc = pc - np.einsum("nij,nj->ni", _enu_to_ecef(np.radians(lat_c), np.radians(lon_c)),
                            shift_enu_m)
    lon_c, lat_c, h_c = to_llh.transform(*pc.T)
    e, n = pyproj.Transformer.from_crs("EPSG:4326", crs, always_xy=True).transform(lon_c, lat_c)
    gamma = np.radians(pyproj.Proj(crs).get_factors(lon_c, lat_c).meridian_convergence)
    ex, ey, ez = np.radians(boresight_deg)
    R = _rot(2, gamma) @ R_b_enu @ (_rot(0, ex) @ _rot(1, ey) @ _rot(2, ez) @ np.asarray(
        mounting, float))
    opk = np.column_stack([np.arctan2(-R[:, 1, 2], R[:, 2, 2]), np.arcsin(R[:, 0, 2]),
                           np.arctan2(-R[:, 0, 1], R[:, 0, 0])])
    return ids, np.column_stack([e, n, h_c]), np.degrees(opk)


def reference_eo(window: MainWindow, project_path: Path, apply_shifts: bool):
    """:func:`independent_georef` of the sample with the window's current result."""
    res, st = window.output.result, window.project.settings()
    shift = None
    if apply_shifts:
        by_strip = {s.id: s.value_m for s in res.system.shifts}
        strip_of = dict(zip(res.image_id.tolist(), res.strip.tolist()))
        ids, _ = read_rows(project_path.with_name("gnss_imu.txt"))
        shift = np.array([by_strip.get(strip_of.get(i), np.zeros(3)) for i in ids])
    return independent_georef(project_path.with_name("gnss_imu.txt"), window.project.crs,
                              st.lever_camera_m, st.lever_gnss_m, st.mounting,
                              np.degrees(res.block_angles_rad), shift)


def check_eo_file(target: Path, fmt: str, want) -> None:
    """The written file's ids, positions and angles are the reference's."""
    ids, xyz, opk_deg = want
    if fmt == "csv":
        back = read_at(target, format="opk", columns={
            "image_id": "image_id", "x": "X", "y": "Y", "z": "Z", "omega": "omega",
            "phi": "phi", "kappa": "kappa"})
    else:
        back = read_at(target, format="pix4d" if fmt == "pix4d" else "opk", angle_unit="deg")
    assert back.image_id.tolist() == ids.tolist()
    np.testing.assert_allclose(back.xyz_m, xyz, rtol=0, atol=1e-4)        # 4 decimals
    d = (np.degrees(back.opk_rad) - opk_deg + 180.0) % 360.0 - 180.0
    assert np.abs(d).max() < 1e-6                                          # 6 decimals


def open_and_run(qtbot, window: MainWindow, path: Path):
    with qtbot.waitSignal(window.resultApplied, timeout=TIMEOUT) as blocker:
        assert window.open_project(path, run_calibration=True)
    return blocker.args[0]


def save_path_to(monkeypatch, target: Path) -> None:
    monkeypatch.setattr(MainWindow, "ask_save_path",
                        classmethod(lambda cls, parent, title, suggested, filters: str(target)))


def test_actions_disabled_without_a_result(window):
    for key in ("export_eo", "export_report", "compare", "clear_compare"):
        assert not window.actions_[key].isEnabled()


def test_export_eo_opk_read_back(qtbot, window, project_path, monkeypatch, errors):
    out = open_and_run(qtbot, window, project_path)
    assert window.actions_["export_eo"].isEnabled()
    asked = []

    def options(cls, parent, has_shifts, unavailable=None):
        asked.append(has_shifts)
        return {"format": "opk", "frame": "grid", "apply_shifts": False}

    monkeypatch.setattr(MainWindow, "ask_eo_options", classmethod(options))
    target = project_path.with_name("eo.opk.txt")
    save_path_to(monkeypatch, target)
    window.actions_["export_eo"].trigger()
    assert errors == [] and len(asked) == 1
    check_eo_file(target, "opk", reference_eo(window, project_path, apply_shifts=False))
    assert len(out.data.obs.image_id) == 126
    log = window.log.toPlainText()
    assert f"written: {target}" in log
    assert "georef" in log.lower()  # the check lines


@pytest.mark.parametrize("fmt", ["metashape", "pix4d", "csv"])
def test_export_eo_other_formats(qtbot, window, project_path, monkeypatch, errors, fmt):
    out = open_and_run(qtbot, window, project_path)
    monkeypatch.setattr(MainWindow, "ask_eo_options", classmethod(
        lambda cls, parent, has_shifts, unavailable=None:
        {"format": fmt, "frame": "grid", "apply_shifts": True}))
    target = project_path.with_name(f"eo.{fmt}.txt")
    save_path_to(monkeypatch, target)
    window.actions_["export_eo"].trigger()
    assert errors == []
    want = reference_eo(window, project_path, apply_shifts=True)
    assert len(want[0]) == len(out.data.obs.image_id)
    check_eo_file(target, fmt, want)
    # the shifts matter (0.1 to 0.3 m): the file is not the unshifted georef
    unshifted = reference_eo(window, project_path, apply_shifts=False)
    assert np.abs(unshifted[1] - want[1]).max() > 0.05


def test_export_eo_ltp_without_origin_is_an_error(qtbot, window, project_path, monkeypatch,
                                                  errors):
    open_and_run(qtbot, window, project_path)
    monkeypatch.setattr(MainWindow, "ask_eo_options", classmethod(
        lambda cls, parent, has_shifts, unavailable=None:
        {"format": "opk", "frame": "ltp", "apply_shifts": False}))
    target = project_path.with_name("eo.ltp.txt")
    save_path_to(monkeypatch, target)
    window.actions_["export_eo"].trigger()
    assert errors == [] and "origin" in window.message_bar.text()  # the bar, not a dialog
    assert not target.exists()


def test_eo_dialog_greys_out_a_frame_the_project_cannot_give(qtbot, window, project_path,
                                                             monkeypatch):
    from dgcalib_gui.gui.use_calibration import EOExportDialog, unavailable_frames

    open_and_run(qtbot, window, project_path)
    seen = []
    monkeypatch.setattr(MainWindow, "ask_eo_options", classmethod(
        lambda cls, parent, has_shifts, unavailable=None: seen.append(unavailable)))
    window.actions_["export_eo"].trigger()
    assert seen == [unavailable_frames(window.project, {})]
    assert "ltp" in seen[0] and "grid" not in seen[0]  # the sample: UTM, no origin
    dlg = EOExportDialog(window, has_shifts=False, unavailable=seen[0])
    qtbot.addWidget(dlg)
    model = dlg.frame_combo.model()
    assert model.item(0).isEnabled() and not model.item(1).isEnabled()
    assert not dlg.shifts_box.isEnabled()
    dlg.format_combo.setCurrentText("pix4d")
    assert dlg.options() == {"format": "pix4d", "frame": "grid", "apply_shifts": False}
    only_ltp = EOExportDialog(window, has_shifts=True, unavailable={"grid": "geographic"})
    qtbot.addWidget(only_ltp)
    only_ltp.shifts_box.setChecked(True)
    assert only_ltp.options()["frame"] == "ltp" and only_ltp.options()["apply_shifts"]


def test_export_eo_cancelled_writes_nothing(qtbot, window, project_path, monkeypatch):
    open_and_run(qtbot, window, project_path)
    monkeypatch.setattr(MainWindow, "ask_eo_options",
                        classmethod(lambda cls, p, s, unavailable=None: None))
    called = []
    monkeypatch.setattr(MainWindow, "ask_save_path", classmethod(lambda cls, *a: called.append(a)))
    window.actions_["export_eo"].trigger()
    assert called == []


class ReportTables(HTMLParser):
    """The report's tables by id (rows of cell texts) and its section ids; every end tag
    must close the element last opened (the markup is balanced)."""

    VOID = {"meta", "br", "img", "hr", "link", "input", "col", "area", "base", "source", "wbr"}

    def __init__(self) -> None:
        super().__init__()
        self.stack: list[str] = []
        self.tables: dict[str, list[list[str]]] = {}
        self.sections: list[str] = []
        self._table = self._row = self._cell = None

    def handle_starttag(self, tag, attrs):
        if tag not in self.VOID:
            self.stack.append(tag)
        a = dict(attrs)
        if tag == "section":
            self.sections.append(a.get("id"))
        elif tag == "table":
            self._table = self.tables.setdefault(a.get("id") or f"t{len(self.tables)}", [])
        elif tag == "tr":
            self._row = []
        elif tag in ("td", "th"):
            self._cell = []

    def handle_endtag(self, tag):
        if tag in self.VOID:
            return
        assert self.stack and self.stack[-1] == tag, (tag, self.stack[-3:], self.getpos())
        self.stack.pop()
        if tag in ("td", "th"):
            self._row.append("".join(self._cell).strip())
            self._cell = None
        elif tag == "tr":
            self._table.append(self._row)

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def georef_minus_at(want, at_path: Path):
    """RMS of the rotation R_AT^T R_georef about the AT camera's x, y, z axes (deg; its
    rotation vector, composed, not Euler differences), RMS and mean of the position
    differences (m)."""
    from dgcalib_gui.core.rotations import opk_to_matrix

    ids, xyz, opk = want
    at_ids, at = read_rows(at_path)
    assert at_ids.tolist() == ids.tolist()
    dR = np.swapaxes(opk_to_matrix(np.radians(at[:, 3:6])), -1, -2) @ \
        opk_to_matrix(np.radians(opk))
    skew = np.stack([dR[:, 2, 1] - dR[:, 1, 2], dR[:, 0, 2] - dR[:, 2, 0],
                     dR[:, 1, 0] - dR[:, 0, 1]], -1) / 2.0
    angle = np.arccos(np.clip((np.trace(dR, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0))
    scale = np.where(angle > 1e-12, angle / np.maximum(np.sin(angle), 1e-300), 1.0)
    d_axes = np.degrees(skew * scale[:, None])
    d_xyz = xyz - at[:, 0:3]
    return (np.sqrt(np.mean(d_axes**2, 0)), np.sqrt(np.mean(d_xyz**2, 0)), d_xyz.mean(0))


def test_export_report_html(qtbot, window, project_path, monkeypatch, errors):
    from dgcalib_gui.io.report import SECTIONS

    out = open_and_run(qtbot, window, project_path)
    res = out.result
    target = project_path.with_name("report.html")
    save_path_to(monkeypatch, target)
    window.actions_["export_report"].trigger()
    assert errors == []
    assert f"written: {target}" in window.log.toPlainText()
    html = ReportTables()
    html.feed(target.read_text())
    html.close()
    assert html.stack == [] and html.sections == list(SECTIONS)
    t = html.tables
    counts = {r[0]: r[1] for r in t["counts"][1:]}
    assert counts["images matched"] == str(len(res.image_id)) == "126"
    assert counts["used in the block estimate"] == str(int(res.used.sum()))
    assert counts["flagged as outliers"] == str(res.n_outliers)
    assert counts["strips"] == str(len(res.strips))
    # the block estimate and its sigma (6 decimals, degrees)
    row = t["boresight-table"][1]
    assert row[:2] == ["all", str(res.block_n_used)]
    np.testing.assert_allclose([float(x) for x in row[2:8]], np.degrees(np.concatenate(
        [res.block_angles_rad, res.block_sigma_rad])), rtol=0, atol=5.01e-7)
    # one row per strip: id, direction, counts, angles, sigmas, projection-centre means
    rows = t["strip-table"][1:]
    assert [r[0] for r in rows] == [s.id for s in res.strips]
    for r, s in zip(rows, res.strips):
        assert r[2] == "yes" and r[3] == compass(s.heading_deg)
        assert (int(r[4]), int(r[5])) == (s.n_images, s.n_used)
        np.testing.assert_allclose([float(x) for x in r[6:12]], np.degrees(np.concatenate(
            [s.angles_rad, s.sigma_rad])), rtol=0, atol=5.01e-7)
        np.testing.assert_allclose([float(x) for x in r[12:18]],
                                   np.concatenate([s.pc_mean_m, s.pc_std_m]), atol=5.01e-4)
    system = {r[0]: r[1] for r in t["system-table"][1:]}
    assert system["sigma0"] == f"{res.system.sigma0:.3f}"
    assert system["shift model"] == res.system.shift_model == "strip"
    shifts = t["shift-table"][1:]
    assert [r[0] for r in shifts] == [sh.id for sh in res.system.shifts]
    for r, sh in zip(shifts, res.system.shifts):
        np.testing.assert_allclose([float(x) for x in r[1:7]],
                                   np.concatenate([sh.value_m, sh.sigma_m]), atol=5.01e-4)
    # the georef check, without and with the shifts: the independent georef minus the AT
    check = t["check-table"][1:]
    assert [r[0] for r in check] == ["without shifts", "with the calibration's shifts"]
    for r, shifted in zip(check, (False, True)):
        rms_deg, rms_m, mean_m = georef_minus_at(
            reference_eo(window, project_path, shifted), project_path.with_name("at_eo.txt"))
        assert r[1] == "126"
        np.testing.assert_allclose([float(x) for x in r[2:5]], rms_deg, rtol=0, atol=2e-6)
        np.testing.assert_allclose([float(x) for x in r[5:8]], rms_deg * 400 / 360, atol=2e-6)
        np.testing.assert_allclose([float(x) for x in r[8:14]], np.concatenate([rms_m, mean_m]),
                                   rtol=0, atol=1.5e-4)
    # with the strips' shifts the positions agree to the noise (about 0.06 m E and N)
    assert np.all(np.array([float(x) for x in check[1][8:10]]) < 0.1)


def other_calibration(window: MainWindow, path: Path, sigmas: float) -> dict:
    """The current result's file with ex moved by ``sigmas`` times its sigma."""
    out = window.output
    calib = calibration_to_dict(out.result, window.project.settings(), "other",
                                (out.data.report.at_only, out.data.report.navigation_only))
    write_calibration(path, calib)
    data = json.loads(path.read_text())
    b = data["boresight"]
    b["ex_deg"] += sigmas * b["sigma_deg"][0]
    path.write_text(json.dumps(data))
    return data


def test_compare_logs_shows_and_overlays(qtbot, window, project_path, monkeypatch, errors):
    open_and_run(qtbot, window, project_path)
    other_path = project_path.with_name("other.calibration.json")
    data = other_calibration(window, other_path, 10.0)
    monkeypatch.setattr(MainWindow, "ask_calibration_path",
                        classmethod(lambda cls, parent, folder: str(other_path)))
    shown = []
    monkeypatch.setattr(MainWindow, "show_comparison",
                        classmethod(lambda cls, parent, title, cmp, paths:
                                    shown.append(cmp.lines())))
    window.actions_["compare"].trigger()
    assert errors == []
    assert len(shown) == 1
    log = window.log.toPlainText()
    assert "significant difference(s)" in log
    assert "SIGNIFICANT" in log and "1 significant difference(s): boresight ex" in log
    assert shown[0][-1] == "1 significant difference(s): boresight ex"
    # the overlay: a dashed line per angle at the other file's boresight
    b = data["boresight"]
    for k, name in enumerate(("ex", "ey", "ez")):
        item = window.angle_plot.compare_lines[k]
        assert item.isVisible()
        x, y = item.getData()
        np.testing.assert_allclose(y, [b[f"{name}_deg"]] * 2)
        assert x[1] > x[0]
    assert window.actions_["clear_compare"].isEnabled()
    window.actions_["clear_compare"].trigger()
    assert not any(item.isVisible() for item in window.angle_plot.compare_lines)
    assert not window.actions_["clear_compare"].isEnabled()


def test_compare_one_sigma_not_significant(qtbot, window, project_path, monkeypatch, errors):
    open_and_run(qtbot, window, project_path)
    other_path = project_path.with_name("other.calibration.json")
    other_calibration(window, other_path, 1.0)
    monkeypatch.setattr(MainWindow, "ask_calibration_path",
                        classmethod(lambda cls, parent, folder: str(other_path)))
    monkeypatch.setattr(MainWindow, "show_comparison", classmethod(lambda cls, *a: None))
    window.actions_["compare"].trigger()
    assert errors == []
    assert "0 significant difference(s)" in window.log.toPlainText()


def test_compare_bad_file_shows_error(qtbot, window, project_path, monkeypatch, errors):
    open_and_run(qtbot, window, project_path)
    bad = project_path.with_name("bad.json")
    bad.write_text("{not json")
    monkeypatch.setattr(MainWindow, "ask_calibration_path", classmethod(lambda cls, p, f: str(bad)))
    window.actions_["compare"].trigger()
    assert errors == [] and window.message_bar.text().startswith("Cannot compare")
