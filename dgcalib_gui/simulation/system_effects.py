"""System-calibration effects on top of a simulated block (forward model only).

:func:`apply_system_effects` changes a :class:`~dgcalib_gui.simulation.block.Simulation`
as the errors of issue 5 would:

- one GNSS shift for all strips instead of a shift per strip
  (``common_shift_enu_m``), and/or a linear drift per strip in time;
- a camera constant error: the AT used ``c_AT = c_true - dc``, so its
  projection centres lie too low by ``(H / c) dc`` (``H`` height above ground);
- a boresight that drifts linearly in time.

A lever-arm error needs no change here: give the estimator a lever arm other
than the simulation's (``dl = given - true``).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..core.frames import GridFrame, TangentPlane, enu_to_ecef_matrix, geodetic_to_ecef
from ..core.rotations import matrix_to_opk, opk_to_matrix, xyz_to_matrix
from .block import Simulation, _ecef_to_at


def strip_index(sim: Simulation) -> np.ndarray:
    """0-based strip index of every image."""
    return np.repeat(np.arange(sim.strip_count.shape[0]), sim.strip_count)


def strip_mid_time(sim: Simulation) -> np.ndarray:
    """Mean exposure time of each strip (s)."""
    s = strip_index(sim)
    return np.bincount(s, sim.time_s) / np.bincount(s)


def apply_system_effects(
    sim: Simulation,
    *,
    common_shift_enu_m=None,
    drift_enu_m_per_h=None,
    dc_mm: float = 0.0,
    focal_length_mm: float = 153.0,
    boresight_rate_deg_per_h=None,
) -> Simulation:
    """A copy of ``sim`` with the system effects applied.

    Parameters
    ----------
    common_shift_enu_m : (3,) array_like, optional
        Replaces the per-strip GNSS shifts by this one shift (local ENU, m).
    drift_enu_m_per_h : (S, 3) or (3,) array_like, optional
        GNSS drift per strip, ``shift(t) = shift + drift (t - t_strip)``, with
        ``t_strip`` the strip's mean exposure time.
    dc_mm : float
        Camera constant error: AT projection centres go down by
        ``(H / focal_length_mm) dc_mm`` metres, ``H = h - terrain``.
    boresight_rate_deg_per_h : (3,) array_like, optional
        ``(ex, ey, ez)`` of the true boresight change linearly with time about
        the block's mean time.
    """
    cfg = sim.config
    s = strip_index(sim)
    R_enu_e = enu_to_ecef_matrix(sim.lat_rad, sim.lon_rad)
    nav = sim.nav_ecef_m.copy()
    shifts = sim.strip_shift_enu_m.copy()
    if common_shift_enu_m is not None:
        common = np.asarray(common_shift_enu_m, float)
        nav += np.einsum("nij,nj->ni", R_enu_e, common - shifts[s])
        shifts[:] = common
    if drift_enu_m_per_h is not None:
        drift = np.broadcast_to(np.asarray(drift_enu_m_per_h, float), shifts.shape)
        tau_h = (sim.time_s - strip_mid_time(sim)[s]) / 3600.0
        nav += np.einsum("nij,nj->ni", R_enu_e, drift[s] * tau_h[:, None])
    pc_at = sim.pc_at_m
    if dc_mm:
        grid = GridFrame(cfg.crs)
        tp = TangentPlane.from_degrees(*cfg.ltp_origin, ell=grid.ell)
        height = sim.h_m - cfg.terrain_h_m
        down = height / focal_length_mm * dc_mm
        # move the AT centre along the ellipsoid normal at the image
        pc_ecef = _at_to_ecef(pc_at, cfg.at_frame, grid, tp)
        pc_ecef = pc_ecef - R_enu_e[:, :, 2] * down[:, None]
        pc_at = _ecef_to_at(pc_ecef, cfg.at_frame, grid, tp)
    opk = sim.opk_at_rad
    if boresight_rate_deg_per_h is not None:
        M = np.asarray(cfg.mounting, float)
        E0 = xyz_to_matrix(*np.radians(cfg.boresight_deg))
        tau_h = (sim.time_s - sim.time_s.mean()) / 3600.0
        e_t = np.radians(np.asarray(cfg.boresight_deg)[None, :]
                         + np.outer(tau_h, boresight_rate_deg_per_h))
        E_t = xyz_to_matrix(e_t[:, 0], e_t[:, 1], e_t[:, 2])
        # R_c^m = R_b^m E0 M (noise in between is kept): swap E0 for E(t)
        opk = matrix_to_opk(opk_to_matrix(opk) @ M.T @ E0.T @ E_t @ M)
    return replace(sim, nav_ecef_m=nav, pc_at_m=pc_at, opk_at_rad=opk,
                   strip_shift_enu_m=shifts)


def _at_to_ecef(xyz: np.ndarray, frame: str, grid: GridFrame, tp: TangentPlane) -> np.ndarray:
    if frame == "ltp":
        return tp.to_ecef(xyz)
    lat, lon = grid.to_geodetic(xyz[:, :2])
    return geodetic_to_ecef(lat, lon, xyz[:, 2], grid.ell)
