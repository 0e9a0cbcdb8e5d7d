"""Along-track and across-track: residuals in each strip's direction of flight.

A camera event logged ``dt`` late or early moves every navigation projection
centre by ``-v dt`` (``v`` the velocity at the exposure): along the track, by the
same amount in every strip of one speed, so in the fixed east/north axes the
strips flown in opposite directions get opposite shifts. Rotated into each
strip's direction of flight the pattern is one constant along-track offset.

- :func:`strip_tracks`: each strip's direction of flight (azimuth, clockwise from
  north, in local ENU) and mean ground speed: the least-squares slope of its
  projection centres against time (whole-array ``bincount``; no sort); without
  exposure times, the strip's mean heading and an unknown speed;
- :func:`along_track_components`: ``(N, 3)`` along, across (positive to the right
  of the direction of flight), up;
- :func:`along_track_of`: the same for a :class:`~.calibration.CalibrationResult`
  (what the GUI's Fig. 6 view and the report draw);
- :func:`neighbour_velocity`: per-image velocity in local ENU from the
  neighbouring images of the same strip (central differences in time; one-sided
  at the strip ends and where one neighbour is more than ``max_gap_s`` away; left
  out, NaN, where both are), for the time delay of per-image navigation.

Sign convention of the time delay (``system.time_delay``): a positive ``dt``
means the exposure happened ``dt`` seconds after the logged time; adding ``dt``
to the event times (``navigation.time_offset_s``) removes it. The residual
``PC_nav - PC_AT`` it causes is ``-v dt``: an along-track component of
``-speed * dt``, so ``dt = -along / speed``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # (no import cycle at run time)
    from .calibration import CalibrationResult


@dataclass
class StripTracks:
    """Per strip (``S``): direction of flight and speed (NaN where unknown)."""

    track_rad: np.ndarray       # (S,) azimuth of the direction of flight, clockwise from north
    speed_m_s: np.ndarray       # (S,) mean ground speed; NaN without times
    velocity_enu_m_s: np.ndarray  # (S, 3) mean velocity E, N, U; NaN without times


def strip_tracks(position_ecef_m: np.ndarray, time_s: np.ndarray,
                 group: np.ndarray, mask: np.ndarray, n_groups: int,
                 heading_rad: np.ndarray | None = None) -> StripTracks:
    """Direction of flight and speed of each strip from its positions against time.

    Parameters
    ----------
    position_ecef_m : (N, 3) ndarray
        Projection centres (ECEF, m; on WGS84 or any ellipsoid as close).
    time_s : (N,) ndarray
        Exposure times (NaN: not known).
    group : (N,) ndarray of int
        Strip index of each image.
    mask : (N,) ndarray of bool
        The images to use.
    n_groups : int
    heading_rad : (N,) ndarray, optional
        Navigation heading: the direction of a strip without two exposure times.

    Returns
    -------
    StripTracks
        The velocity is the least-squares slope ``sum((t - t_s)(p - p_s)) /
        sum((t - t_s)^2)`` of each strip, turned into local ENU at the strip's mean
        position.
    """
    from .frames import ecef_to_geodetic, enu_to_ecef_matrix

    n_groups = max(int(n_groups), 1)
    g = np.where(mask, group, 0)
    w = mask.astype(float)
    cnt = np.bincount(g, w, n_groups)
    ok = mask & np.isfinite(time_s)
    t0 = np.where(ok, time_s, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        n_t = np.bincount(g, ok.astype(float), n_groups)
        tbar = np.bincount(g, t0, n_groups) / n_t
        dt = np.where(ok, t0 - tbar[g], 0.0)
        stt = np.bincount(g, dt * dt, n_groups)
        v_e = np.stack([np.bincount(g, dt * position_ecef_m[:, k], n_groups)
                        for k in range(3)], -1) / stt[:, None]
        centre = np.stack([np.bincount(g, w * position_ecef_m[:, k], n_groups)
                           for k in range(3)], -1) / cnt[:, None]
    v_e[~(stt > 0)] = np.nan
    # ENU at each strip's mean position (a strip spans kilometres: < 0.1 deg apart)
    # (a strip without images, as a rig head's on another head's strips: any point)
    known = np.isfinite(centre).all(axis=1)
    llh = ecef_to_geodetic(np.where(known[:, None], centre, (6378137.0, 0.0, 0.0)))
    R = enu_to_ecef_matrix(llh[:, 0], llh[:, 1])
    v = np.einsum("gji,gj->gi", R, v_e)
    speed = np.hypot(v[:, 0], v[:, 1])
    track = np.arctan2(v[:, 0], v[:, 1])
    unknown = ~np.isfinite(track) | ~(speed > 0)
    if heading_rad is not None and unknown.any():
        c = np.bincount(g, w * np.cos(heading_rad), n_groups)
        s = np.bincount(g, w * np.sin(heading_rad), n_groups)
        track = np.where(unknown, np.arctan2(s, c), track)
        track[unknown & ~(cnt > 0)] = np.nan
    elif unknown.any():
        track[unknown] = np.nan
    speed[unknown] = np.nan
    v[unknown] = np.nan
    return StripTracks(np.mod(track, 2.0 * np.pi), speed, v)


def along_track_components(residual_m: np.ndarray, strip_index: np.ndarray,
                           track_rad: np.ndarray) -> np.ndarray:
    """Residuals rotated into each image's strip direction of flight.

    Parameters
    ----------
    residual_m : (N, 3) ndarray
        dE, dN, dU (local ENU, m).
    strip_index : (N,) ndarray of int
        Index into ``track_rad``; negative: in no strip (NaN out).
    track_rad : (S,) ndarray
        Azimuth of each strip's direction of flight, clockwise from north.

    Returns
    -------
    (N, 3) ndarray
        Along track (positive forward), across track (positive to the right of the
        direction of flight), up (unchanged).
    """
    residual_m = np.asarray(residual_m, float)
    idx = np.asarray(strip_index)
    out = np.full(residual_m.shape, np.nan)
    if not len(track_rad) or not idx.size:
        return out
    inside = idx >= 0
    az = np.asarray(track_rad, float)[np.where(inside, idx, 0)]
    s, c = np.sin(az), np.cos(az)
    e, n = residual_m[:, 0], residual_m[:, 1]
    along = e * s + n * c
    across = e * c - n * s
    res = np.stack([along, across, residual_m[:, 2]], -1)
    out[inside] = res[inside]
    return out


def along_track_of(result: CalibrationResult, after_system: bool = False) -> np.ndarray:
    """Along, across, up of a calibration's per-image residuals (``(N, 3)``, m).

    ``after_system``: the residuals after the system calibration's model
    (``result.system.residual_after_m``) instead of the raw ``PC_nav - PC_AT``.
    Images in no strip, and (after the model) images not used, are NaN.
    """
    if after_system and result.system is not None:
        r = result.system.residual_after_m
    else:
        r = result.pc_residual_m
    track = np.array([s.track_rad for s in result.strips], float)
    return along_track_components(r, result.strip_index, track)


def neighbour_velocity(position_ecef_m: np.ndarray, R_enu_e: np.ndarray, time_s: np.ndarray,
                       group: np.ndarray, mask: np.ndarray, max_gap_s: float
                       ) -> tuple[np.ndarray, int, int]:
    """Per-image velocity (local ENU, m/s) from the neighbouring images of its strip.

    Central differences ``(p[i+1] - p[i-1]) / (t[i+1] - t[i-1])`` between the images
    of the same strip in time order; one-sided at the strip ends; a neighbour more
    than ``max_gap_s`` away is not used (one-sided with the other one), and an image
    with neither is left out (NaN).

    Returns
    -------
    velocity : (N, 3) ndarray
        NaN for images outside ``mask``, without a time, or left out.
    n_one_sided_gap : int
        Images made one-sided by a gap over ``max_gap_s`` (not the strip ends).
    n_left_out : int
        Images with no neighbour within ``max_gap_s`` (in a strip of two or more).
    """
    n = position_ecef_m.shape[0]
    out = np.full((n, 3), np.nan)
    idx = np.flatnonzero(mask & np.isfinite(time_s))
    if idx.size < 2:
        return out, 0, 0
    order = idx[np.lexsort((time_s[idx], group[idx]))]
    g, t, p = group[order], time_s[order], position_ecef_m[order]
    k = np.arange(order.size)
    same = g[1:] == g[:-1]
    gap = np.diff(t)
    near = same & (gap <= max_gap_s) & (gap > 0)
    has_prev = np.r_[False, near]
    has_next = np.r_[near, False]
    prev = np.where(has_prev, k - 1, k)
    nxt = np.where(has_next, k + 1, k)
    dt = t[nxt] - t[prev]
    with np.errstate(divide="ignore", invalid="ignore"):
        v = (p[nxt] - p[prev]) / dt[:, None]
    v[~(dt > 0)] = np.nan
    in_strip_prev = np.r_[False, same]
    in_strip_next = np.r_[same, False]
    one_sided_gap = (has_prev ^ has_next) & (in_strip_prev & in_strip_next)
    left_out = ~has_prev & ~has_next & (in_strip_prev | in_strip_next)
    out[order] = np.einsum("nji,nj->ni", R_enu_e[order], v)
    return out, int(one_sided_gap.sum()), int(left_out.sum())


#: Half-step (s) of the central difference of a trajectory's interpolation: far under
#: any sample interval (200 Hz: 5 ms), far over the rounding of the positions.
VELOCITY_STEP_S = 1e-3


def trajectory_velocity(renavigate, nav_llh: np.ndarray, ell, rows: np.ndarray | None = None,
                        step_s: float = VELOCITY_STEP_S) -> np.ndarray:
    """Velocity at the exposures (local ENU, m/s): the derivative of the trajectory's own
    interpolation (cubic Hermite with the SBET velocities, linear for a text
    trajectory), by a central difference of ``renavigate`` at ``t +- step_s``; one-sided
    where one side is off the trajectory, NaN where both are.

    Parameters
    ----------
    renavigate : callable
        :attr:`~.geometry.Observations.renavigate`.
    nav_llh : (N, 3) ndarray
        The navigation positions at the logged times (radians, m).
    ell : Ellipsoid
        Of the project CRS (the datum of ``nav_llh``).
    rows : ndarray of int, optional
        The images (default: all).
    """
    from .frames import enu_to_ecef_matrix, geodetic_to_ecef

    rows = np.arange(nav_llh.shape[0]) if rows is None else np.asarray(rows)

    def ecef(llh):
        return geodetic_to_ecef(llh[:, 0], llh[:, 1], llh[:, 2], ell)

    p0 = ecef(nav_llh[rows])
    plus, minus = ecef(renavigate(step_s, rows)), ecef(renavigate(-step_s, rows))
    central = (plus - minus) / (2.0 * step_s)
    forward = (plus - p0) / step_s
    backward = (p0 - minus) / step_s
    ok_p = np.all(np.isfinite(plus), axis=1)
    ok_m = np.all(np.isfinite(minus), axis=1)
    v = np.where((ok_p & ok_m)[:, None], central,
                 np.where(ok_p[:, None], forward, backward))
    R = enu_to_ecef_matrix(nav_llh[rows, 0], nav_llh[rows, 1])
    return np.einsum("nji,nj->ni", R, v)
