"""Trajectories with events: SBET reading, wander angle, interpolation, time checks.

Real data from ``../shared/data/sbet`` (skipped where absent): PDAL's
``2-points.sbet`` against PDAL's own expected values (SbetReaderTest.cpp,
tolerance 1e-4, degrees), ``badfile.sbet`` refused, ``leeward-200hz-1s.sbet``
record 0. Then a simulated flight written both as SBET + events and as per-image
text navigation must give the same calibration.
"""

from __future__ import annotations

import importlib.util
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dgcalib_gui.cli import main as cli_main
from dgcalib_gui.core.calibration import calibrate
from dgcalib_gui.core.interpolation import AFTER, BEFORE, IN_GAP, INSIDE, bracket
from dgcalib_gui.core.rotations import rph_to_matrix
from dgcalib_gui.errors import InputError
from dgcalib_gui.io.loader import load_project_data
from dgcalib_gui.io.project import Project
from dgcalib_gui.io.sbet import (
    RECORD_SIZE,
    SBET_DTYPE,
    open_sbet,
    read_sbet,
    true_heading,
    wander_to_ned_velocity,
    write_sbet,
)
from dgcalib_gui.io.trajectory import (
    ArrayTrajectory,
    interpolate_at,
    load_trajectory_navigation,
    time_warnings,
)
from dgcalib_gui.simulation.block import write_at_file, write_nav_file
from dgcalib_gui.simulation.trajectory import (
    simulate_trajectory,
    synthetic_sbet_records,
    write_events_file,
    write_trajectory_text,
)

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
SBET_DIR = DATA / "sbet"
needs_data = pytest.mark.skipif(not SBET_DIR.is_dir(), reason="../shared/data is absent")

# PDAL test/unit/io/SbetReaderTest.cpp, testRead (angles in degrees, tolerance 1e-4).
# PDAL's record-0 latitude 32.545149 is 6.7e-5 degrees from the file's 0.5680211853 rad
# (32.5452166 degrees): inside PDAL's own tolerance, so kept as PDAL gives it.
PDAL_2POINTS = [
    dict(time=151631.002836071, latitude=32.545149, longitude=-116.978180,
         altitude=107.7152953296560, x_velocity=-2.332420866600025,
         y_velocity=-0.3335067504871401, z_velocity=-0.03093961631767838,
         roll=-1.611964, pitch=-1.392233, platform_heading=174.567247, wander_angle=-1.259599,
         x_acceleration=0.7859639737752390, y_acceleration=0.7849084719295495,
         z_acceleration=-0.2978807916450262, x_angular_rate=0.003568,
         y_angular_rate=0.533548, z_angular_rate=4.135502),
    dict(time=151631.0078318641, latitude=32.545216, longitude=-116.978180,
         altitude=107.7151424357507, roll=-1.612221, pitch=-1.389546,
         platform_heading=174.587752, wander_angle=-1.259600),
]
ANGLES = {"latitude", "longitude", "roll", "pitch", "platform_heading", "wander_angle",
          "x_angular_rate", "y_angular_rate", "z_angular_rate"}


# ------------------------------------------------------------------ real SBET files


@needs_data
@pytest.mark.parametrize("record", [0, 1])
def test_pdal_two_points(record):
    r = read_sbet(SBET_DIR / "2-points.sbet")
    assert r.shape == (2,) and r.dtype == SBET_DTYPE and RECORD_SIZE == 136
    for name, expected in PDAL_2POINTS[record].items():
        value = r[name][record]
        value = np.degrees(value) if name in ANGLES else value
        assert value == pytest.approx(expected, abs=1e-4), name


@needs_data
def test_badfile_refused_one_line():
    with pytest.raises(InputError) as err:
        open_sbet(SBET_DIR / "badfile.sbet")
    msg = str(err.value)
    assert msg == (f"{SBET_DIR / 'badfile.sbet'}: size 271 bytes is not a whole number of "
                   "136-byte SBET records")
    assert "\n" not in msg


@needs_data
def test_leeward_record_0_and_wander_rule():
    r = read_sbet(SBET_DIR / "leeward-200hz-1s.sbet")
    assert r.shape == (200,)
    r0 = r[0]
    assert r0["time"] == pytest.approx(400825.0013, abs=1e-4)
    assert np.degrees(r0["latitude"]) == pytest.approx(37.76475432, abs=1e-8)
    assert np.degrees(r0["longitude"]) == pytest.approx(-119.02382361, abs=1e-8)
    assert r0["altitude"] == pytest.approx(6991.647, abs=1e-3)
    assert np.degrees(r0["roll"]) == pytest.approx(-0.090, abs=5e-4)
    assert np.degrees(r0["pitch"]) == pytest.approx(2.906, abs=5e-4)
    assert np.degrees(r0["platform_heading"]) == pytest.approx(165.009, abs=5e-4)
    assert np.degrees(r0["wander_angle"]) == pytest.approx(1.02, abs=5e-3)
    # True heading = platform heading - wander angle.
    assert np.degrees(true_heading(r0["platform_heading"], r0["wander_angle"])) == \
        pytest.approx(165.009 - 1.0217, abs=1e-3)
    # The velocity rotation of the wander frame (x, y west, z up) agrees with the
    # course over ground from one second of positions (158.46 degrees).
    dn = (r["latitude"][-1] - r["latitude"][0]) * 6378137.0
    de = (r["longitude"][-1] - r["longitude"][0]) * 6378137.0 * np.cos(r["latitude"][0])
    course = np.degrees(np.arctan2(de, dn)) % 360
    v = wander_to_ned_velocity(r["x_velocity"], r["y_velocity"], r["z_velocity"],
                               r["wander_angle"]).mean(axis=0)
    assert course == pytest.approx(158.46, abs=0.01)
    assert np.degrees(np.arctan2(v[1], v[0])) % 360 == pytest.approx(course, abs=0.2)


@needs_data
def test_leeward_interpolation_matches_records():
    path = SBET_DIR / "leeward-200hz-1s.sbet"
    r = read_sbet(path)
    from dgcalib_gui.io.trajectory import read_sbet_trajectory

    traj = read_sbet_trajectory(path)
    res = interpolate_at(traj, r["time"][[0, 57, 199]])
    assert (res.status == INSIDE).all()
    assert res.position[:, 0] == pytest.approx(np.degrees(r["latitude"][[0, 57, 199]]),
                                               abs=1e-12)
    # Between records, the Hermite position is within 1 mm of the records' chord midpoint
    # (at 5 ms and these accelerations the difference is micrometres).
    mid = 0.5 * (r["time"][10] + r["time"][11])
    p = interpolate_at(traj, np.array([mid])).position[0]
    chord = 0.5 * (r["altitude"][10] + r["altitude"][11])
    assert abs(p[2] - chord) < 1e-3


def test_short_and_empty_sbet_refused(tmp_path):
    f = tmp_path / "one.sbet"
    f.write_bytes(np.zeros(17).tobytes())
    with pytest.raises(InputError, match="1 SBET record"):
        open_sbet(f)
    with pytest.raises(InputError, match="not found"):
        open_sbet(tmp_path / "missing.sbet")


# ---------------------------------------------------------------- interpolation core


def test_bracket_status_gap_and_ends():
    times = np.array([0.0, 0.005, 0.010, 0.015, 0.5, 0.505])
    t = np.array([-0.001, 0.0, 0.0075, 0.015, 0.2, 0.505, 0.6])
    b = bracket(times, t)
    assert b.status.tolist() == [BEFORE, INSIDE, INSIDE, INSIDE, IN_GAP, INSIDE, AFTER]
    assert b.u[2] == pytest.approx(0.5)
    assert b.u[5] == pytest.approx(1.0)


def test_heading_wrap_north_interpolated_by_rotation():
    # A flight heading north: 359.9 -> 0.1 degrees between two samples; at mid-time
    # heading 0 (never 180, which angle averaging would give).
    t = np.array([0.0, 0.005, 0.010])
    rph = np.radians([[1.0, 2.0, 359.9], [1.0, 2.0, 0.1], [1.0, 2.0, 0.3]])
    pos = np.array([[59.0, 10.0, 1000.0], [59.0000031, 10.0, 1000.0],
                    [59.0000062, 10.0, 1000.0]])
    traj = ArrayTrajectory("mem", "trajectory-text", t, pos, rph, geographic=True)
    res = interpolate_at(traj, np.array([0.0025, 0.0075]))
    h = np.degrees(res.rph_rad[:, 2])
    d = (h + 180.0) % 360.0 - 180.0
    assert d == pytest.approx([0.0, 0.2], abs=1e-9)
    np.testing.assert_allclose(np.degrees(res.rph_rad[:, :2]), [[1.0, 2.0], [1.0, 2.0]],
                               atol=1e-9)
    R = rph_to_matrix(res.rph_rad[0])
    assert R[0, 0] > 0.99  # x axis north


def test_synthetic_turn_through_north_hermite_and_slerp():
    # Analytic steady turn: heading passes 0/360 every 600 s; exact state known.
    t = 1000.0 + np.arange(0, 1300 * 200) / 200.0
    rec = synthetic_sbet_records(t)
    from dgcalib_gui.io.trajectory import SbetTrajectory

    traj = SbetTrajectory("mem", rec)
    q = np.array([1000.0 + 600.0 + 0.0013, 1000.0 + 1200.0 - 0.0021, 1000.0 + 300.0017])
    res = interpolate_at(traj, q)
    exact = synthetic_sbet_records(np.concatenate([[t[0]], q]))[1:]
    assert res.position[:, 0] == pytest.approx(np.degrees(exact["latitude"]), abs=1e-11)
    assert res.position[:, 1] == pytest.approx(np.degrees(exact["longitude"]), abs=1e-11)
    h_exact = np.degrees(true_heading(exact["platform_heading"], exact["wander_angle"]))
    dh = (np.degrees(res.rph_rad[:, 2]) - h_exact + 180.0) % 360.0 - 180.0
    assert np.abs(dh).max() < 1e-7
    assert np.degrees(res.rph_rad[:2, 2]) % 360 == pytest.approx([0.0, 360.0], abs=0.02)


# ------------------------------------------------------------- events and the project


def _write_project(folder: Path, nav: dict, ts, name: str = "p") -> Path:
    data = {"dgcalib_project": 1, "crs": "EPSG:32632", "at": {"path": "at.txt"},
            "navigation": nav,
            "lever_arm": {"gnss_antenna_m": list(ts.sim.config.lever_gnss_m),
                          "camera_m": list(ts.sim.config.lever_cam_m)}}
    p = folder / f"{name}.dgcal"
    p.write_text(json.dumps(data), encoding="utf-8")
    return p


@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    d = tmp_path_factory.mktemp("flight")
    ts = simulate_trajectory()
    write_sbet(d / "flight.sbet", ts.records)
    # The events file holds the camera pulse; mid-exposure is 2.5 ms later.
    write_events_file(d / "events.txt", ts.event_id, ts.event_time_s - 0.0025)
    write_at_file(ts.sim, d / "at.txt")
    write_nav_file(ts.sim, d / "nav.txt")
    return d, ts


def test_sbet_and_text_give_the_same_calibration(flight):
    d, ts = flight
    text = Project.load(_write_project(d, {"path": "nav.txt", "format": "text"}, ts, "text"))
    sbet = Project.load(_write_project(
        d, {"path": "flight.sbet", "format": "sbet", "events": "events.txt",
            "time_offset_s": 0.0025, "time_system": "gps-sow"}, ts, "sbet"))
    a = load_project_data(text)
    b = load_project_data(sbet)
    assert b.report.n_matched == a.report.n_matched == ts.sim.n_images
    # Interpolation error stated: the trajectory passes exactly through the image
    # records; between 200 Hz samples the Hermite/slerp error is below 1e-5 degrees
    # and 1 mm, the text file's rounding 1e-6 degrees and 0.1 mm.
    dr = b.obs.nav_rph_rad - a.obs.nav_rph_rad
    dr[:, 2] = (dr[:, 2] + np.pi) % (2 * np.pi) - np.pi
    assert np.degrees(np.abs(dr)).max() < 5e-5
    ra = calibrate(a.obs, text.settings())
    rb = calibrate(b.obs, sbet.settings())
    assert np.degrees(rb.block_angles_rad) == pytest.approx(
        np.degrees(ra.block_angles_rad), abs=1e-5)
    assert np.abs(rb.pc_residual_m - ra.pc_residual_m).max() < 1e-3
    assert (rb.outlier == ra.outlier).all()
    # And the truth is recovered (noise of the block: a few thousandths of a degree).
    assert np.degrees(rb.block_angles_rad) == pytest.approx(ts.sim.config.boresight_deg,
                                                            abs=0.005)
    lines = "\n".join(b.report.lines())
    assert "wander angle: 1.020000 .. " in lines
    assert "time system: gps-sow" in lines
    assert f"{ts.sim.n_images} interpolated, 0 left out" in lines


def test_trajectory_text_linear(flight):
    d, ts = flight
    write_trajectory_text(d / "traj.txt", ts.records, step=2)  # 100 Hz
    p = Project.load(_write_project(
        d, {"path": "traj.txt", "format": "trajectory-text", "crs": "EPSG:4979",
            "events": "events.txt", "time_offset_s": 0.0025}, ts, "ttext"))
    b = load_project_data(p)
    a = load_project_data(Project.load(_write_project(
        d, {"path": "nav.txt", "format": "text"}, ts, "text")))
    # Linear at 100 Hz: position error h^2/8 |a| (well under 1 mm here).
    dp = (b.obs.nav_llh - a.obs.nav_llh) * [6.4e6, 3.3e6, 1.0]
    assert np.abs(dp).max() < 1e-3
    assert "position linear" in "\n".join(b.report.lines())


def test_events_outside_and_in_gap_reported_not_extrapolated(tmp_path):
    t = 300000.0 + np.arange(2000) / 200.0
    rec = synthetic_sbet_records(t)
    rec = np.concatenate([rec[:800], rec[1000:]])  # a 1.0 s gap
    write_sbet(tmp_path / "g.sbet", rec)
    ids = np.array(["00012", "12", "A3", "A4", "A5"])
    times = np.array([299999.0, 300001.0, 300004.5, 300010.5, 300001.5])
    write_events_file(tmp_path / "ev.txt", ids, times)
    nav = load_trajectory_navigation(tmp_path / "g.sbet", tmp_path / "ev.txt")
    assert nav.image_id.tolist() == ["12", "A5"]
    assert np.isfinite(nav.position).all()
    w = "\n".join(nav.warnings)
    assert "image '00012' (" in w and "before the trajectory start" in w
    assert "image 'A3' (" in w and "in a trajectory gap of 1.005 s" in w
    assert "image 'A4' (" in w and "after the trajectory end" in w
    assert f"{tmp_path / 'ev.txt'}:2," in w  # the events file and line of '00012'
    assert nav.facts.left_out_id.tolist() == ["00012", "A3", "A4"]


def test_leap_second_offset_named():
    # Events in UTC, trajectory in GPS time: 18 s early, all outside a short trajectory.
    ev = np.array([100.0, 101.0, 102.0])
    status = np.full(3, BEFORE, dtype=np.int8)
    w = time_warnings(118.0, 130.0, ev, status, "gps-sod", 0.0, "sbet trajectory")
    assert any("3 of 3 events outside" in s and "+18 s (GPS-UTC leap seconds)" in s
               for s in w)
    w = time_warnings(400000.0, 400500.0, ev + 400000.0 - 3 * 86400.0,
                      np.full(3, BEFORE, np.int8), "gps-sow", 0.0, "sbet trajectory")
    assert any("+259200 s (3 day(s)" in s for s in w)
    # One late event among many is not a time-system problem: no offset is named.
    many = np.arange(100.0, 130.0)
    st = np.where(many > 128.0, AFTER, INSIDE).astype(np.int8)
    assert time_warnings(100.0, 128.0, many, st, None, 0.0, "x") == []
    w = time_warnings(400000.0, 400100.0, ev, np.full(3, INSIDE, np.int8), "gps-sod", 0.0, "x")
    assert any("not within 0 .. 86400 s" in s for s in w)
    w = time_warnings(10.0, 20.0, ev, np.full(3, AFTER, np.int8), None, 0.0, "x")
    assert len(w) == 1 and w[0].startswith("no event is inside the trajectory")


def test_project_validation_of_trajectory_keys(tmp_path):
    def load(nav):
        d = {"dgcalib_project": 1, "crs": "EPSG:32632", "at": {"path": "a"}, "navigation": nav}
        return Project.from_json(json.dumps(d), tmp_path / "p.dgcal")

    with pytest.raises(InputError, match="navigation.events: format 'sbet' needs"):
        load({"path": "t.sbet", "format": "sbet"})
    with pytest.raises(InputError, match="navigation.time_system: 'gps' is not one of"):
        load({"path": "t.sbet", "format": "sbet", "events": "e", "time_system": "gps"})
    with pytest.raises(InputError, match="navigation.time_offset_s: expected a number"):
        load({"path": "t.sbet", "format": "sbet", "events": "e", "time_offset_s": "18"})
    with pytest.raises(InputError, match="use a geographic CRS"):
        load({"path": "t.sbet", "format": "sbet", "events": "e", "crs": "EPSG:32632"})
    with pytest.raises(InputError, match="only used with format"):
        load({"path": "n.txt", "format": "text", "events": "e"})
    p = load({"path": "t.sbet", "format": "sbet", "events": "sub/e.txt"})
    assert p.navigation["crs"] == "EPSG:4979"
    assert p.events_path == tmp_path / "sub" / "e.txt"
    (tmp_path / "other").mkdir()
    p.save(tmp_path / "other" / "q.dgcal")
    assert p.data["navigation"]["events"] == str(Path("..") / "sub" / "e.txt")


def test_cli_events_and_info(flight, tmp_path, capsys):
    d, ts = flight
    proj = _write_project(d, {"path": "flight.sbet", "format": "sbet", "events": "events.txt",
                              "time_offset_s": 0.0025}, ts, "sbet_cli")
    out = tmp_path / "nav.txt"
    assert cli_main(["events", str(proj), "-o", str(out)]) == 0
    text = out.read_text()
    assert text.startswith("# dgcalib events")
    rows = [s for s in text.splitlines() if not s.startswith("#")]
    assert len(rows) == ts.sim.n_images
    first = rows[0].split()
    assert first[0] == str(ts.event_id[0])
    assert float(first[1]) == pytest.approx(ts.event_time_s[0], abs=1e-6)
    # The exported file reads back as per-image text navigation.
    back = {"dgcalib_project": 1, "crs": "EPSG:32632", "at": {"path": str(d / "at.txt")},
            "navigation": {"path": str(out), "format": "text", "crs": "EPSG:4979"}}
    (tmp_path / "back.dgcal").write_text(json.dumps(back))
    assert load_project_data(Project.load(tmp_path / "back.dgcal")).report.n_matched == \
        ts.sim.n_images
    capsys.readouterr()
    assert cli_main(["info", str(proj)]) == 0
    info = capsys.readouterr().out
    assert "wander angle:" in info and "time system:" in info
    text_proj = _write_project(d, {"path": "nav.txt", "format": "text"}, ts, "text")
    assert cli_main(["events", str(text_proj), "-o", str(tmp_path / "x.txt")]) == 2
    err = capsys.readouterr().err
    assert "no events to interpolate" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x.txt").exists()


def test_bench_smoke(tmp_path):
    """The benchmark script runs on a tiny case (not a timing test)."""
    code = ("import sys; sys.path.insert(0, %r); from bench.bench_sbet import run; "
            "r = run(2000, 50, 1, %r); print(r['interpolated'], r['left_out'])"
            % (str(ROOT), str(tmp_path)))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT)
    assert out.stdout.split() == ["50", "0"]


SAMPLE = ROOT / "sample_projects" / "oeepe_sbet"


def test_sample_project_regenerates_and_calibrates(tmp_path):
    spec = importlib.util.spec_from_file_location(
        "make_sbet_sample", ROOT / "sample_projects" / "make_sbet_sample.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    mod.make(tmp_path)
    for name in ("events.txt", "at_eo.txt", "project.dgcal", "late_events.dgcal", "README.md"):
        assert (tmp_path / name).read_bytes() == (SAMPLE / name).read_bytes(), name
    # The binary trajectory to the last few bits: the engine's ECEF-to-geodetic
    # may round differently between versions (heights of the committed file
    # are from a version 5e-9 m less exact).
    new, committed = (np.fromfile(folder / "trajectory.sbet", dtype="<f8").reshape(-1, 17)
                      for folder in (tmp_path, SAMPLE))
    assert new.shape == committed.shape
    # time; latitude, longitude (rad); height (m); velocities; angles; the rest
    atol = np.r_[0.0, 1e-14, 1e-14, 1e-7, np.full(13, 1e-10)]
    assert np.all(np.abs(new - committed) <= atol)
    assert (SAMPLE / "trajectory.sbet").stat().st_size < 5_000_000
    project = Project.load(SAMPLE / "project.dgcal")
    data = load_project_data(project)
    assert data.report.n_matched == 45
    assert data.report.trajectory.left_out_id.tolist() == ["99001"]
    result = calibrate(data.obs, project.settings())
    assert np.degrees(result.block_angles_rad) == pytest.approx(
        [0.092727, -0.008713, 0.059715], abs=0.004)


def test_late_events_sample_names_its_delay():
    """late_events.dgcal: time_offset_s 30 ms too small; the time-delay diagnostic names
    the delay (within 3 sigma of the 30 ms planted) and the time_offset_s to set."""
    project = Project.load(SAMPLE / "late_events.dgcal")
    assert project.data["navigation"]["time_offset_s"] == pytest.approx(0.0025 - 0.030)
    result = calibrate(load_project_data(project).obs, project.settings())
    found = [d for d in result.diagnostics if d.code == "time-delay"]
    assert len(found) == 1
    m = re.search(r"dt = ([+-][0-9.]+) \+- ([0-9.]+) ms", found[0].message)
    dt_ms, sigma_ms = float(m.group(1)), float(m.group(2))
    assert abs(dt_ms - 30.0) < 3 * sigma_ms and sigma_ms < 3.0
    set_to = float(re.search(r"time_offset_s: set it to ([-0-9.e]+)", found[0].check).group(1))
    assert set_to == pytest.approx(-0.0275 + dt_ms / 1000, abs=6e-5)  # dt shown to 0.1 ms
