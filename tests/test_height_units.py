"""Heights follow the vertical unit of the CRS (or the project's height_unit).

A block simulated in EPSG:32118 (NAD83 / New York Long Island, metres) is written
a second time in EPSG:2263 (the same projection in US survey feet: easting,
northing *and heights* in feet, as US practice writes them). Read with the rule,
both give the same boresight and residuals; read as before (heights taken as
metres) the feet block is off by hundreds of metres in height.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from dgcalib_gui.core.calibration import calibrate
from dgcalib_gui.core.frames import crs_height_unit
from dgcalib_gui.core.geometry import compute_geometry
from dgcalib_gui.errors import InputError
from dgcalib_gui.io.loader import load_project_data
from dgcalib_gui.io.project import Project
from dgcalib_gui.io.trajectory import read_trajectory
from dgcalib_gui.simulation.block import SimConfig, nav_positions, simulate

CRS_M, CRS_FT = "EPSG:32118", "EPSG:2263"
US_FT = 1200.0 / 3937.0


@pytest.fixture(scope="module")
def sim():
    return simulate(SimConfig(centre_lat_deg=40.8, centre_lon_deg=-73.3, crs=CRS_M,
                              n_strips=3, images_per_strip=8, n_cross_strips=1, n_gross=0,
                              seed=12))


def write_block(folder: Path, sim, at_crs: str, nav_crs: str, factor_at: float,
                factor_nav: float, **extra) -> Path:
    """The simulated block with positions divided by the factors (metres per unit)."""
    folder.mkdir()
    xyz = sim.pc_at_m / factor_at
    opk = np.degrees(sim.opk_at_rad)
    rows = [f"{i} {x:.6f} {y:.6f} {z:.6f} {o:.9f} {p:.9f} {k:.9f}"
            for i, (x, y, z), (o, p, k) in zip(sim.image_id, xyz, opk)]
    (folder / "at.txt").write_text("id X Y Z omega phi kappa\n" + "\n".join(rows) + "\n")
    pos = nav_positions(sim, CRS_M if nav_crs == CRS_FT else nav_crs)
    if nav_crs == CRS_FT:
        pos = pos / factor_nav
    rph = np.degrees(sim.rph_imu_rad)
    rows = [f"{i} {t:.4f} {a:.9f} {b:.9f} {h:.6f} {r:.9f} {p:.9f} {k:.9f}"
            for i, t, (a, b, h), (r, p, k) in zip(sim.image_id, sim.time_s, pos, rph)]
    (folder / "nav.txt").write_text("id time X Y Z roll pitch heading\n" + "\n".join(rows) + "\n")
    d = {"dgcalib_project": 1, "crs": at_crs, "at": {"path": "at.txt"},
         "navigation": {"path": "nav.txt", "crs": nav_crs},
         "mounting": sim.mounting.tolist(),
         "lever_arm": {"gnss_antenna_m": list(sim.config.lever_gnss_m),
                       "camera_m": list(sim.config.lever_cam_m)}}
    for section, values in extra.items():
        d[section].update(values)
    (folder / "p.dgcal").write_text(json.dumps(d))
    return folder / "p.dgcal"


def run(path: Path):
    project = Project.load(path)
    data = load_project_data(project)
    return data, calibrate(data.obs, project.settings())


def test_the_feet_grid_is_the_metre_grid_in_us_survey_feet():
    import pyproj

    t = pyproj.Transformer.from_crs(CRS_M, CRS_FT, always_xy=True)
    e, n = t.transform([300000.0, 330000.0], [60000.0, 75000.0])
    np.testing.assert_allclose(np.array([e, n]) * US_FT, [[300000.0, 330000.0],
                                                          [60000.0, 75000.0]], atol=1e-6)


@pytest.mark.parametrize("nav_crs", [CRS_FT, "EPSG:4979"])
def test_feet_block_gives_the_metre_result(tmp_path, sim, nav_crs):
    _, ref = run(write_block(tmp_path / "m", sim, CRS_M, "EPSG:4979" if nav_crs != CRS_FT
                             else CRS_M, 1.0, 1.0))
    data, got = run(write_block(tmp_path / "ft", sim, CRS_FT, nav_crs, US_FT, US_FT))
    np.testing.assert_allclose(np.degrees(got.block_angles_rad),
                               np.degrees(ref.block_angles_rad), atol=2e-8)
    np.testing.assert_allclose(got.pc_residual_m, ref.pc_residual_m, atol=2e-5)
    np.testing.assert_allclose(np.degrees(got.block_angles_rad), sim.config.boresight_deg,
                               atol=0.005)  # and the truth, within the noise
    lines = data.report.lines()
    assert ("AT heights: US survey foot (0.304800609601 m; the horizontal unit of EPSG:2263, "
            "which has no vertical axis), converted to metres") in lines
    assert any(line.startswith("navigation heights: US survey foot") for line in lines) == \
        (nav_crs == CRS_FT)


def test_feet_heights_taken_as_metres_are_far_off(tmp_path, sim):
    """What happened before (and happens when a project states the wrong unit)."""
    path = write_block(tmp_path / "ft", sim, CRS_FT, "EPSG:4979", US_FT, 1.0,
                       at={"height_unit": "m"})
    project = Project.load(path)
    data = load_project_data(project)
    assert not any(" heights: " in line for line in data.report.lines())
    s = project.settings()
    geometry = compute_geometry(data.obs, s.frame, s.lever_camera_m, s.lever_gnss_m)
    du = np.median(geometry.pc_residual_m[:, 2])
    h = np.median(sim.pc_at_m[:, 2])
    assert du == pytest.approx(h - h / US_FT, rel=1e-3)  # about -2.28 h
    with pytest.raises(ValueError, match="apart vertically"):  # the diagnostics refuse it
        calibrate(data.obs, s)


def test_stated_height_units(tmp_path, sim):
    _, ref = run(write_block(tmp_path / "m", sim, CRS_M, CRS_M, 1.0, 1.0))
    _, stated = run(write_block(tmp_path / "m2", sim, CRS_M, CRS_M, 1.0, 1.0,
                                at={"height_unit": "m"}, navigation={"height_unit": "m"}))
    np.testing.assert_array_equal(stated.block_angles_rad, ref.block_angles_rad)
    np.testing.assert_array_equal(stated.pc_residual_m, ref.pc_residual_m)
    # heights in feet in a metre grid, said so: converted (only the heights)
    folder = tmp_path / "mixed"
    write_block(folder, sim, CRS_M, CRS_M, 1.0, 1.0, at={"height_unit": "ft"})
    at = folder / "at.txt"
    lines = at.read_text().splitlines()
    rows = [r.split() for r in lines[1:]]
    for r in rows:
        r[3] = f"{float(r[3]) / 0.3048:.6f}"
    at.write_text(lines[0] + "\n" + "\n".join(" ".join(r) for r in rows) + "\n")
    data, got = run(folder / "p.dgcal")
    np.testing.assert_allclose(got.pc_residual_m, ref.pc_residual_m, atol=2e-5)
    assert "AT heights: foot (0.3048 m; at.height_unit), converted to metres" in \
        data.report.lines()


@pytest.mark.parametrize(("crs", "name", "metres"), [
    ("EPSG:2263", "US survey foot", US_FT), ("EPSG:2222", "foot", 0.3048),
    ("EPSG:32632", "metre", 1.0), ("EPSG:4979", "metre", 1.0), ("EPSG:4326", "metre", 1.0),
    ("EPSG:2263+6360", "US survey foot", US_FT), ("EPSG:32632+5773", "metre", 1.0),
    ("EPSG:4326+6360", "US survey foot", US_FT),  # geographic + NAVD88 height (ftUS)
])
def test_crs_height_unit(crs, name, metres):
    got = crs_height_unit(crs)
    assert got[0] == name and got[1] == pytest.approx(metres, abs=1e-15)


def test_tangent_plane_and_sbet_heights_are_metres(tmp_path):
    from dgcalib_gui.io.loader import height_unit_of

    assert height_unit_of({}, "at", None)[0].metres == 1.0  # the ltp frame
    assert height_unit_of({"height_unit": "us-ft"}, "at", None)[0].key == "us-ft"
    with pytest.raises(InputError, match="at.height_unit: unknown height unit 'yd'"):
        height_unit_of({"height_unit": "yd"}, "at", None)
    sbet = tmp_path / "t.sbet"
    sbet.write_bytes(b"\0" * 272)
    with pytest.raises(InputError, match="navigation.height_unit: an SBET's heights are "
                                         "metres, not foot"):
        read_trajectory(sbet, "sbet", height_unit="ft")


def test_trajectory_text_heights_in_feet(tmp_path):
    path = tmp_path / "traj.txt"
    path.write_text("time E N h roll pitch heading\n1.0 984250 200000 3000 0 0 0\n"
                    "2.0 984300 200000 3010 0 0 0\n")
    traj = read_trajectory(path, "trajectory-text", geographic=False, height_unit="us-ft")
    np.testing.assert_allclose(traj.position[:, 2], np.array([3000.0, 3010.0]) * US_FT)
    np.testing.assert_array_equal(traj.position[:, :2], [[984250, 200000], [984300, 200000]])


def test_info_names_the_height_units(tmp_path, sim, capsys):
    from dgcalib_gui import cli

    path = write_block(tmp_path / "ft", sim, CRS_FT, CRS_FT, US_FT, US_FT)
    assert cli.main(["info", str(path)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert [line.split(" (")[0] for line in out if " heights: " in line] == [
        "AT heights: US survey foot", "navigation heights: US survey foot"]
