"""Seeded trajectory + exposure-events simulator, built on :mod:`dgcalib_gui.simulation.block`.

:func:`simulate_trajectory` runs :func:`dgcalib_gui.simulation.block.simulate` for a block
and then flies a continuous trajectory through its per-image navigation: at each
image time the trajectory is exactly the image's navigation record (antenna
position with GNSS shift and noise, IMU attitude with noise), so a trajectory
interpolated at the events gives back the per-image navigation file up to the
interpolation error. Between the images:

- position: a C1 piecewise cubic (Hermite) in ECEF, with Catmull-Rom tangents
  along each strip and the strips' end velocities across the turns; outside the
  images, straight lines at constant velocity for ``margin_s``;
- attitude: the same C1 cubic on roll, pitch and the unwrapped heading (the
  heading is continuous through 0/360);
- SBET fields: velocities are the exact derivative of the position curve, turned
  into the wander-azimuth frame with a slowly drifting wander angle; platform
  heading = true heading + wander angle (:mod:`dgcalib_gui.io.sbet`); body
  accelerations and angular rates are left zero.

:func:`synthetic_sbet_records` is an analytic flight (a steady turn, heading
through 0/360 every turn) for benchmarks of any length, generated in chunks.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace

import numpy as np

from ..core.frames import NED_TO_ENU, WGS84, ecef_to_geodetic, enu_to_ecef_matrix
from ..core.interpolation import hermite
from ..io.sbet import SBET_DTYPE, ned_to_wander_velocity, platform_heading, write_sbet
from .block import SimConfig, Simulation, simulate

#: A short block (1:2000, 4 strips of 9 images + 1 cross strip, 15 s turns): about
#: 2.9 minutes of trajectory, 4.7 MB of SBET at 200 Hz.
SHORT_BLOCK = SimConfig(
    scale=2000.0, n_strips=4, images_per_strip=9, n_cross_strips=1, turn_s=15.0,
    lever_cam_m=(0.05, -0.02, 0.25), lever_gnss_m=(-0.30, 0.10, -1.55),
    sigma_at_deg=(0.0025, 0.0025, 0.0025), sigma_imu_deg=(0.005, 0.005, 0.007),
    sigma_at_pos_m=(0.03, 0.03, 0.04), sigma_nav_m=(0.05, 0.05, 0.08),
    boresight_deg=(0.092727, -0.008713, 0.059715), n_gross=2, seed=42001,
)


@dataclass
class TrajectorySimulation:
    """A simulated block flown as a continuous trajectory.

    Attributes
    ----------
    sim : Simulation
        The per-image truth and observations (``sim.time_s`` are the events).
    records : (M,) ndarray of SBET_DTYPE
        The trajectory at ``rate_hz``.
    rate_hz : float
    wander_rad : (2,) ndarray
        Wander angle at the first record and its rate (rad, rad/s).
    """

    sim: Simulation
    records: np.ndarray
    rate_hz: float
    wander_rad: np.ndarray

    @property
    def event_id(self) -> np.ndarray:
        return self.sim.image_id

    @property
    def event_time_s(self) -> np.ndarray:
        return self.sim.time_s


def _knot_tangents(t: np.ndarray, x: np.ndarray, group: np.ndarray) -> np.ndarray:
    """Catmull-Rom tangents of ``x`` (``(K, D)``) at times ``t``, within each group."""
    k = t.shape[0]
    i = np.arange(k)
    prev = np.where((i > 0) & (group == np.roll(group, 1)), i - 1, i)
    nxt = np.where((i < k - 1) & (group == np.roll(group, -1)), i + 1, i)
    dt = t[nxt] - t[prev]
    safe = np.where(dt > 0, dt, 1.0)
    return np.where((dt > 0)[:, None], (x[nxt] - x[prev]) / safe[:, None], 0.0)


def _cubic_through(t_knot: np.ndarray, x: np.ndarray, v: np.ndarray,
                   tg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """C1 cubic through ``(t_knot, x)`` with tangents ``v`` at ``tg``; value and derivative.

    Outside the knots, the line through the end knot with its tangent.
    """
    k = t_knot.shape[0]
    i0 = np.clip(np.searchsorted(t_knot, tg, side="right") - 1, 0, k - 2)
    h = t_knot[i0 + 1] - t_knot[i0]
    u = np.clip((tg - t_knot[i0]) / h, 0.0, 1.0)
    val = hermite(x[i0], x[i0 + 1], v[i0], v[i0 + 1], h, u)
    uu = u[:, None]
    dh00 = (6.0 * uu**2 - 6.0 * uu) / h[:, None]
    dh10 = 3.0 * uu**2 - 4.0 * uu + 1.0
    dh01 = -dh00
    dh11 = 3.0 * uu**2 - 2.0 * uu
    der = dh00 * x[i0] + dh01 * x[i0 + 1] + dh10 * v[i0] + dh11 * v[i0 + 1]
    before = tg < t_knot[0]
    after = tg > t_knot[-1]
    val[before] = x[0] + (tg[before] - t_knot[0])[:, None] * v[0]
    der[before] = v[0]
    val[after] = x[-1] + (tg[after] - t_knot[-1])[:, None] * v[-1]
    der[after] = v[-1]
    return val, der


def simulate_trajectory(cfg: SimConfig = SHORT_BLOCK, rate_hz: float = 200.0,
                        margin_s: float = 3.0, wander_deg: float = 1.02,
                        wander_rate_deg_s: float = 2e-4) -> TrajectorySimulation:
    """Simulate ``cfg`` and fly it as a continuous ``rate_hz`` trajectory (seeded by cfg)."""
    sim = simulate(cfg)
    t = sim.time_s
    group = sim.strip
    p = sim.nav_ecef_m
    vp = _knot_tangents(t, p, group)
    rph = sim.rph_imu_rad.copy()
    rph[:, 2] = np.unwrap(rph[:, 2])
    va = _knot_tangents(t, rph, group)
    n = int(np.floor((t[-1] - t[0] + 2.0 * margin_s) * rate_hz)) + 1
    tg = t[0] - margin_s + np.arange(n) / rate_hz
    pos, vel = _cubic_through(t, p, vp, tg)
    att, _ = _cubic_through(t, rph, va, tg)
    llh = ecef_to_geodetic(pos, WGS84)
    R_enu_e = enu_to_ecef_matrix(llh[:, 0], llh[:, 1])
    v_ned = np.einsum("ij,nkj,nk->ni", NED_TO_ENU, R_enu_e, vel)  # (R_enu^e)^T, ENU->NED
    wander = np.radians(wander_deg + wander_rate_deg_s * (tg - tg[0]))
    rec = np.zeros(n, dtype=SBET_DTYPE)
    rec["time"] = tg
    rec["latitude"], rec["longitude"], rec["altitude"] = llh[:, 0], llh[:, 1], llh[:, 2]
    vw = ned_to_wander_velocity(v_ned, wander)
    rec["x_velocity"], rec["y_velocity"], rec["z_velocity"] = vw[:, 0], vw[:, 1], vw[:, 2]
    rec["roll"], rec["pitch"] = att[:, 0], att[:, 1]
    rec["platform_heading"] = platform_heading(att[:, 2], wander)
    rec["wander_angle"] = wander
    return TrajectorySimulation(sim, rec, float(rate_hz),
                                np.radians([wander_deg, wander_rate_deg_s]))


def short_block(**overrides) -> SimConfig:
    """:data:`SHORT_BLOCK` with some fields replaced."""
    return replace(SHORT_BLOCK, **overrides)


# ------------------------------------------------------------------------ writers


def write_events_file(path: str | os.PathLike, image_id: np.ndarray, time_s: np.ndarray,
                      header: str = "# image_id time") -> None:
    """Events ``image_id time`` (6 decimals: 1 microsecond)."""
    rows = [f"{i} {t:.6f}\n" for i, t in zip(np.asarray(image_id).tolist(),
                                             np.asarray(time_s, float).tolist())]
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        f.write(header + "\n" + "".join(rows))


def write_trajectory_text(path: str | os.PathLike, records: np.ndarray, step: int = 1) -> None:
    """Every ``step``-th SBET record as ``time lat lon h roll pitch heading`` (degrees)."""
    r = records[::step]
    cols = [r["time"], np.degrees(r["latitude"]), np.degrees(r["longitude"]), r["altitude"],
            np.degrees(r["roll"]), np.degrees(r["pitch"]),
            np.mod(np.degrees(r["platform_heading"] - r["wander_angle"]), 360.0)]
    fmt = "%.6f %.10f %.10f %.4f %.9f %.9f %.9f\n"
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        f.write("# time latitude longitude height roll pitch heading\n")
        f.write("".join(fmt % row for row in zip(*[c.tolist() for c in cols])))


# ------------------------------------------------------------- analytic (bench)


def synthetic_sbet_records(t: np.ndarray, lat0_deg: float = 59.25, lon0_deg: float = 10.95,
                           h_m: float = 1000.0, speed_m_s: float = 70.0,
                           turn_period_s: float = 600.0) -> np.ndarray:
    """An analytic steady turn (heading ``2 pi t / period``) as SBET records at times ``t``."""
    t = np.asarray(t, dtype=float)
    w = 2.0 * np.pi / turn_period_s
    r = speed_m_s / w
    tau = t - t[0] if t.size else t
    north, east = r * np.sin(w * tau), r * (1.0 - np.cos(w * tau))
    lat0 = np.radians(lat0_deg)
    s2 = np.sin(lat0) ** 2
    m = WGS84.a_m * (1 - WGS84.e2) / (1 - WGS84.e2 * s2) ** 1.5
    nr = WGS84.a_m / np.sqrt(1 - WGS84.e2 * s2)
    heading = w * tau
    wander = np.radians(1.02) + 1e-6 * tau
    v_ned = np.stack([speed_m_s * np.cos(heading), speed_m_s * np.sin(heading),
                      np.zeros_like(tau)], axis=-1)
    rec = np.zeros(t.shape[0], dtype=SBET_DTYPE)
    rec["time"] = t
    rec["latitude"] = lat0 + north / (m + h_m)
    rec["longitude"] = np.radians(lon0_deg) + east / ((nr + h_m) * np.cos(lat0))
    rec["altitude"] = h_m
    vw = ned_to_wander_velocity(v_ned, wander)
    rec["x_velocity"], rec["y_velocity"], rec["z_velocity"] = vw[:, 0], vw[:, 1], vw[:, 2]
    rec["roll"] = np.arctan(speed_m_s * w / 9.81)
    rec["pitch"] = np.radians(2.0)
    rec["platform_heading"] = platform_heading(heading, wander)
    rec["wander_angle"] = wander
    rec["z_angular_rate"] = w
    return rec


def write_synthetic_sbet(path: str | os.PathLike, n_records: int, rate_hz: float = 200.0,
                         t0_s: float = 300000.0, chunk: int = 100_000) -> tuple[float, float]:
    """Write an analytic ``n_records`` SBET in chunks; returns its first and last time."""
    t_all0 = t0_s
    first = True
    for a in range(0, n_records, chunk):
        t = t_all0 + np.arange(a, min(n_records, a + chunk)) / rate_hz
        rec = synthetic_sbet_records(np.concatenate([[t_all0], t]))[1:]
        write_sbet(path, rec, append=not first)
        first = False
    return t0_s, t0_s + (n_records - 1) / rate_hz
