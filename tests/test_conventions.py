"""Rotation and frame conventions against the reference numbers of issue 2.

Camera at 59.27 N 10.99 E, tangent-plane origin 59.25 N 10.95 E,
roll/pitch/heading (1.2, -0.8, 35) deg, boresight (0.05, -0.03, 0.10) deg,
M = diag(1, -1, -1).
"""

import numpy as np
import pytest

from dgcalib_gui.core import rotations as rot
from dgcalib_gui.core.frames import (
    NED_TO_ENU,
    GridFrame,
    TangentPlane,
    ecef_to_geodetic,
    enu_to_ecef_matrix,
    geodetic_to_ecef,
)

M_PAPER = np.diag([1.0, -1.0, -1.0])
LAT, LON = np.radians(59.27), np.radians(10.99)


def camera_in_enu() -> np.ndarray:
    R_b_n = rot.rph_to_matrix(np.radians([1.2, -0.8, 35.0]))
    R_c_b = rot.xyz_to_matrix(*np.radians([0.05, -0.03, 0.10])) @ M_PAPER
    return NED_TO_ENU @ R_b_n @ R_c_b


@pytest.mark.parametrize(
    "frame, expected_deg",
    [
        ("ltp", (0.016304, 1.520434, 54.925495)),
        ("enu", (0.037210, 1.499973, 54.891113)),
        ("grid", (-0.007597, 1.500415, 56.602454)),
    ],
)
def test_reference_opk(frame, expected_deg):
    R_c_enu = camera_in_enu()
    if frame == "ltp":
        R = TangentPlane.from_degrees(59.25, 10.95).enu_to_l0(LAT, LON) @ R_c_enu
    elif frame == "enu":
        R = R_c_enu
    else:
        R = GridFrame("EPSG:32632").enu_to_grid(LAT, LON) @ R_c_enu
    np.testing.assert_allclose(np.degrees(rot.matrix_to_opk(R)), expected_deg, atol=1e-5)


def test_meridian_convergence():
    gamma = GridFrame("EPSG:32632").convergence(LAT, LON)
    assert np.degrees(gamma) == pytest.approx(1.710754, abs=1e-5)


@pytest.mark.parametrize("crs", ["EPSG:32632", "EPSG:2180", "EPSG:3035"])
def test_convergence_equals_proj_factors(crs):
    """The central difference equals PROJ's own meridian convergence (get_factors)."""
    import pyproj

    rng = np.random.default_rng(3)
    lat_deg = rng.uniform(35.0, 70.0, 2000)
    lon_deg = rng.uniform(3.0, 15.0, 2000)  # up to 6 degrees off the UTM 32 meridian
    ours = GridFrame(crs).convergence(np.radians(lat_deg), np.radians(lon_deg))
    proj = pyproj.Proj(crs).get_factors(lon_deg, lat_deg).meridian_convergence
    np.testing.assert_allclose(np.degrees(ours), proj, atol=1e-8)
    assert np.ptp(proj) > 1.0  # the points do span a range of convergences


def test_level_camera_kappa_grid_is_kappa_enu_plus_gamma():
    grid = GridFrame("EPSG:32632")
    R_enu = rot.rot_z(np.radians(20.0))
    R_grid = grid.enu_to_grid(LAT, LON) @ R_enu
    kappa = np.degrees(rot.matrix_to_opk(R_grid)[2])
    assert kappa == pytest.approx(20.0 + np.degrees(grid.convergence(LAT, LON)), abs=1e-12)


def test_rotation_round_trips():
    rng = np.random.default_rng(1)
    a = rng.uniform(-1.2, 1.2, size=(50, 3))
    np.testing.assert_allclose(rot.matrix_to_xyz(rot.xyz_to_matrix(*a.T)), a, atol=1e-12)
    rph = np.column_stack([a[:, 0], a[:, 1], np.mod(a[:, 2], 2 * np.pi)])
    np.testing.assert_allclose(rot.matrix_to_rph(rot.rph_to_matrix(rph)), rph, atol=1e-12)
    # closed forms equal the products of elementary rotations
    np.testing.assert_allclose(
        rot.xyz_to_matrix(*a.T), rot.rot_x(a[:, 0]) @ rot.rot_y(a[:, 1]) @ rot.rot_z(a[:, 2]),
        atol=1e-14,
    )
    np.testing.assert_allclose(
        rot.rph_to_matrix(a), rot.rot_z(a[:, 2]) @ rot.rot_y(a[:, 1]) @ rot.rot_x(a[:, 0]),
        atol=1e-14,
    )
    v = a * 0.5
    np.testing.assert_allclose(rot.log_so3(rot.exp_so3(v)), v, atol=1e-12)


def test_enu_matrix_is_rotation_and_ecef_round_trip():
    assert rot.is_rotation(enu_to_ecef_matrix(LAT, LON))
    xyz = geodetic_to_ecef(LAT, LON, 812.3)
    np.testing.assert_allclose(ecef_to_geodetic(xyz), [LAT, LON, 812.3], atol=1e-9)
    # up column is the ellipsoid normal: moving 1 m up adds it
    up = enu_to_ecef_matrix(LAT, LON)[:, 2]
    np.testing.assert_allclose(geodetic_to_ecef(LAT, LON, 813.3) - xyz, up, atol=1e-8)


def test_slerp_midpoint():
    R0 = rot.rot_z(np.radians([350.0]))
    R1 = rot.rot_z(np.radians([10.0]))
    R = rot.slerp(R0, R1, [0.5])
    assert np.degrees(rot.matrix_to_xyz(R)[0, 2]) == pytest.approx(0.0, abs=1e-12)
