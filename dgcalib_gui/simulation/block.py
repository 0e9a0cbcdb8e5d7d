"""Seeded, vectorised flight simulator: the forward model of ``docs/method.md``.

numpy + pyproj only; no estimator is called here. One call builds a block of
parallel strips flown in alternating directions plus cross strips, the true
body and camera attitudes, the AT exterior orientation (grid or tangent plane)
and the GNSS/IMU navigation record, with noise, per-strip GNSS shifts and a few
gross errors, all recorded in a :class:`Simulation`.

Forward model, per image ``i`` (whole arrays, chunked only to bound memory):

- ``R_b^n = Rz(heading) Ry(pitch) Rx(roll)`` (true), NED at the projection centre;
- ``R_c^b = Rx(ex) Ry(ey) Rz(ez) M``; ``R_c^ENU = NED_TO_ENU R_b^n R_c^b``;
- grid: ``R_c^grid = Rz(gamma) R_c^ENU``; ltp: ``R_c^l0 = R_e^l0 R_li^e R_c^ENU``;
- AT: ``R_c^m exp([n_at]x)``; IMU: ``R_b^n exp([n_imu]x)``;
- ``R_b^e = R_ENU^e NED_TO_ENU R_b^n``; IMU centre ``= PC - R_b^e l_cam``;
  antenna ``= IMU + R_b^e l_gnss``; navigation ``= antenna + R_ENU^e (shift_strip
  + noise)``, so ``PC_nav = P_nav + R_b^e (l_cam - l_gnss)`` (paper eq. 2) is
  ``PC + R_ENU^e (shift + noise)``;
- AT projection centre ``= PC + R_ENU^e n_pc``.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace

import numpy as np

from ..core.frames import (
    NED_TO_ENU,
    Ellipsoid,
    GridFrame,
    TangentPlane,
    ecef_to_geodetic,
    enu_to_ecef_matrix,
    geodetic_to_ecef,
    parse_crs,
)
from ..core.rotations import (
    exp_so3,
    matrix_to_opk,
    matrix_to_rph,
    rot_z,
    rph_to_matrix,
    xyz_to_matrix,
)

#: Angle units: factor from radians and the decimals written (all below 1e-6 deg).
ANGLE_UNITS: dict[str, tuple[float, int]] = {
    "deg": (180.0 / math.pi, 6),
    "gon": (200.0 / math.pi, 6),
    "rad": (1.0, 9),
}
GROSS_KINDS = ("at_angle", "imu_angle", "nav_position")
PAPER_MOUNTING = ((1.0, 0.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.0, -1.0))
_CHUNK = 131072
Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class SimConfig:
    """Everything that defines a simulated calibration block (angles in degrees).

    The block is centred at ``centre_lat_deg, centre_lon_deg``; parallel strips
    run along grid east (courses 90 / 270 alternately), cross strips along grid
    north (0 / 180). ``n_lines`` (default: ``n_strips``) is the number of distinct
    parallel lines: strips beyond it re-fly the lines (large benchmark blocks).
    ``n_images`` truncates the flight after that many exposures.
    """

    scale: float = 5000.0
    n_strips: int = 7
    images_per_strip: int = 14
    n_cross_strips: int = 2
    cross_images_per_strip: int | None = None
    n_lines: int | None = None
    n_images: int | None = None
    centre_lat_deg: float = 59.25
    centre_lon_deg: float = 10.95
    crs: str = "EPSG:32632"
    terrain_h_m: float = 100.0
    focal_m: float = 0.153
    format_m: float = 0.23
    overlap: float = 0.6
    side_overlap: float = 0.3
    speed_m_s: float = 70.0
    turn_s: float = 120.0
    t0_s: float = 300000.0
    boresight_deg: Vec3 = (0.092727, -0.008713, 0.059715)
    mounting: tuple[Vec3, Vec3, Vec3] = PAPER_MOUNTING
    lever_cam_m: Vec3 = (0.05, -0.02, 0.25)
    lever_gnss_m: Vec3 = (-0.30, 0.10, -1.55)
    at_frame: str = "grid"
    ltp_origin: Vec3 = (59.25, 10.95, 0.0)
    max_crab_deg: float = 4.0
    max_tilt_deg: float = 2.0
    track_jitter_m: Vec3 = (1.0, 2.0, 1.0)
    sigma_at_deg: Vec3 = (0.0025, 0.0025, 0.0025)
    sigma_imu_deg: Vec3 = (0.005, 0.005, 0.007)
    sigma_at_pos_m: Vec3 = (0.03, 0.03, 0.04)
    sigma_nav_m: Vec3 = (0.06, 0.06, 0.09)
    shift_range_m: tuple[float, float] = (0.10, 0.30)
    n_gross: int = 3
    gross_angle_deg: tuple[float, float] = (0.03, 0.10)
    gross_position_m: tuple[float, float] = (1.0, 3.0)
    seed: int = 1

    @property
    def base_m(self) -> float:
        """Photo base ``(1 - overlap) * format * scale``."""
        return (1.0 - self.overlap) * self.format_m * self.scale

    @property
    def strip_spacing_m(self) -> float:
        return (1.0 - self.side_overlap) * self.format_m * self.scale

    @property
    def flying_height_m(self) -> float:
        """Height above terrain, ``c * scale``."""
        return self.focal_m * self.scale

    @property
    def interval_s(self) -> float:
        return self.base_m / self.speed_m_s

    def noise_free(self) -> SimConfig:
        """Same block and truth, without noise, GNSS shifts or gross errors."""
        z = (0.0, 0.0, 0.0)
        return replace(self, sigma_at_deg=z, sigma_imu_deg=z, sigma_at_pos_m=z,
                       sigma_nav_m=z, shift_range_m=(0.0, 0.0), n_gross=0)


@dataclass(frozen=True)
class GrossError:
    """One planted gross error.

    ``kind`` is ``at_angle`` (rotation vector in the camera frame, deg, applied as
    ``R_c^m exp([v]x)``), ``imu_angle`` (body frame, deg, ``R_b^n exp([v]x)``) or
    ``nav_position`` (local ENU, m, added to the navigation antenna position).
    """

    index: int
    image_id: str
    kind: str
    vector: Vec3
    unit: str

    @property
    def magnitude(self) -> float:
        return float(np.linalg.norm(self.vector))


@dataclass
class Simulation:
    """A simulated block: the truth and the observations, per image and per strip.

    Per image, ``(N,)`` or ``(N, 3)``; angles in radians, positions in metres.
    ``rph_*`` are roll, pitch, heading (heading in [0, 2 pi)); ``opk_*`` omega,
    phi, kappa in the AT frame; ``pc_at*`` the projection centre in the AT frame
    (grid: easting, northing, ellipsoidal height; ltp: x, y, z). Per strip,
    ``(S,)`` or ``(S, 3)``; ``strip_shift_enu_m`` is the GNSS shift of the strip
    in the local ENU frame of each image.
    """

    config: SimConfig
    image_id: np.ndarray
    strip: np.ndarray
    time_s: np.ndarray
    lat_rad: np.ndarray
    lon_rad: np.ndarray
    h_m: np.ndarray
    gamma_rad: np.ndarray
    pc_ecef_m: np.ndarray
    imu_ecef_m: np.ndarray
    antenna_ecef_m: np.ndarray
    nav_ecef_m: np.ndarray
    rph_true_rad: np.ndarray
    rph_imu_rad: np.ndarray
    opk_true_rad: np.ndarray
    opk_at_rad: np.ndarray
    pc_at_true_m: np.ndarray
    pc_at_m: np.ndarray
    strip_number: np.ndarray
    strip_first: np.ndarray
    strip_count: np.ndarray
    strip_is_cross: np.ndarray
    strip_course_grid_deg: np.ndarray
    strip_crab_deg: np.ndarray
    strip_shift_enu_m: np.ndarray
    gross_errors: tuple[GrossError, ...] = field(default_factory=tuple)

    @property
    def n_images(self) -> int:
        return int(self.image_id.shape[0])

    @property
    def mounting(self) -> np.ndarray:
        return np.asarray(self.config.mounting, dtype=float)

    @property
    def boresight_rad(self) -> np.ndarray:
        return np.radians(np.asarray(self.config.boresight_deg, dtype=float))

    @property
    def R_c_b(self) -> np.ndarray:
        """True ``R_c^b = Rx(ex) Ry(ey) Rz(ez) M``, ``(3, 3)``."""
        return xyz_to_matrix(*self.boresight_rad) @ self.mounting

    def strip_ids(self, k: int) -> tuple[str, str]:
        """First and last image id of strip index ``k``."""
        a = int(self.strip_first[k])
        return str(self.image_id[a]), str(self.image_id[a + int(self.strip_count[k]) - 1])


# --------------------------------------------------------------------------- plan


def _plan(cfg: SimConfig, grid: GridFrame) -> dict[str, np.ndarray]:
    """Strips of the flight plan: start (grid E, N), unit direction, counts, kind."""
    e0, n0 = grid.from_geodetic(np.radians(cfg.centre_lat_deg), np.radians(cfg.centre_lon_deg))
    base, spacing = cfg.base_m, cfg.strip_spacing_m
    n_lines = cfg.n_lines or cfg.n_strips
    k = np.arange(cfg.n_strips)
    line = k % n_lines
    length = (cfg.images_per_strip - 1) * base
    east = (k % 2) == 0
    sgn = np.where(east, 1.0, -1.0)
    par_n = n0 + (line - (n_lines - 1) / 2.0) * spacing
    par_e = e0 - sgn * length / 2.0
    extent = (n_lines - 1) * spacing
    n_cross_img = cfg.cross_images_per_strip or int(math.ceil(extent / base)) + 3
    c = np.arange(cfg.n_cross_strips)
    north = (c % 2) == 0
    csgn = np.where(north, 1.0, -1.0)
    c_len = (n_cross_img - 1) * base
    cr_e = e0 - length / 2.0 + (c + 1) * length / (cfg.n_cross_strips + 1)
    cr_n = n0 - csgn * c_len / 2.0
    return {
        "start": np.concatenate([np.stack([par_e, par_n], -1), np.stack([cr_e, cr_n], -1)]),
        "dir": np.concatenate([np.stack([sgn, 0 * sgn], -1), np.stack([0 * csgn, csgn], -1)]),
        "course": np.concatenate([np.where(east, 90.0, 270.0), np.where(north, 0.0, 180.0)]),
        "count": np.concatenate([np.full(cfg.n_strips, cfg.images_per_strip),
                                 np.full(cfg.n_cross_strips, n_cross_img)]).astype(np.int64),
        "cross": np.concatenate([np.zeros(cfg.n_strips, bool), np.ones(cfg.n_cross_strips, bool)]),
    }


def _image_ids(strip_no: np.ndarray, image_no: np.ndarray) -> np.ndarray:
    """Zero-padded ``SSIII`` ids (strip 2+ digits, image 3+ digits) as strings."""
    ws = max(2, len(str(int(strip_no.max()))))
    wi = max(3, len(str(int(image_no.max()))))
    return np.char.add(np.char.zfill(strip_no.astype(str), ws),
                       np.char.zfill(image_no.astype(str), wi))


# ---------------------------------------------------------------------- simulate


def simulate(cfg: SimConfig) -> Simulation:
    """Run the forward model for ``cfg``; deterministic for a given ``cfg.seed``.

    Random draws always happen in the same order whatever the noise levels, so
    ``simulate(cfg.noise_free())`` has exactly the truth of ``simulate(cfg)``.
    """
    if cfg.at_frame not in ("grid", "ltp"):
        raise ValueError(f"at_frame must be 'grid' or 'ltp', not {cfg.at_frame!r}")
    rng = np.random.default_rng(cfg.seed)
    grid = GridFrame(cfg.crs)
    plan = _plan(cfg, grid)
    count = plan["count"]
    n_total = int(count.sum())
    if cfg.n_images is not None:
        n_total = min(n_total, int(cfg.n_images))
        first_all = np.concatenate([[0], np.cumsum(count)[:-1]])
        keep = first_all < n_total
        plan = {key: v[keep] for key, v in plan.items()}
        first_all = first_all[keep]
        plan["count"] = np.minimum(plan["count"], n_total - first_all)
        count = plan["count"]
    n_s, n = count.shape[0], n_total
    first = np.concatenate([[0], np.cumsum(count)[:-1]]).astype(np.int64)
    s_of = np.repeat(np.arange(n_s), count)
    j = np.arange(n) - first[s_of]

    # Times: constant interval along a strip, a turn between strips.
    dt = cfg.interval_s
    t_start = cfg.t0_s + np.concatenate([[0.0], np.cumsum((count[:-1] - 1) * dt + cfg.turn_s)])
    time_s = t_start[s_of] + j * dt

    # Per-strip randomness (fixed draw order).
    wind_dir = rng.uniform(0.0, 2 * np.pi)
    crab = cfg.max_crab_deg * rng.uniform(0.6, 1.0, n_s) * np.sin(
        np.radians(plan["course"]) - wind_dir)
    tilt = cfg.max_tilt_deg
    tilt_off = rng.uniform(-0.35, 0.35, (n_s, 2)) * tilt
    tilt_amp = rng.uniform(0.0, 0.35, (n_s, 2)) * tilt
    tilt_per = rng.uniform(60.0, 240.0, (n_s, 2))
    tilt_ph = rng.uniform(0.0, 2 * np.pi, (n_s, 2))
    dh_strip = rng.uniform(-5.0, 5.0, n_s)
    shift_dir = rng.standard_normal((n_s, 3))
    shift_dir /= np.linalg.norm(shift_dir, axis=1, keepdims=True)
    lo, hi = cfg.shift_range_m
    shift = shift_dir * rng.uniform(lo, hi, n_s)[:, None]
    # Per-image truth randomness.
    jitter = rng.standard_normal((n, 3)) * np.asarray(cfg.track_jitter_m)
    tilt_white = rng.standard_normal((n, 2)) * (0.05 * tilt)
    head_white = rng.standard_normal(n) * 0.05
    # Observation noise (radians / metres).
    n_at = rng.standard_normal((n, 3)) * np.radians(cfg.sigma_at_deg)
    n_imu = rng.standard_normal((n, 3)) * np.radians(cfg.sigma_imu_deg)
    n_pc = rng.standard_normal((n, 3)) * np.asarray(cfg.sigma_at_pos_m)
    n_nav = rng.standard_normal((n, 3)) * np.asarray(cfg.sigma_nav_m)

    # Projection centres: plan + jitter (along, across, up), on the grid.
    d = plan["dir"][s_of]
    along = j * cfg.base_m + jitter[:, 0]
    en = plan["start"][s_of] + d * along[:, None] + np.stack([-d[:, 1], d[:, 0]], -1) * jitter[
        :, 1:2]
    lat, lon = grid.to_geodetic(en)
    h = cfg.terrain_h_m + cfg.flying_height_m + dh_strip[s_of] + jitter[:, 2]
    pc = geodetic_to_ecef(lat, lon, h, grid.ell)
    gamma = grid.convergence(lat, lon)
    del en, jitter

    # True attitude: course on the grid + convergence = true course; + crab.
    tau = (time_s - t_start[s_of])[:, None]
    rp = tilt_off[s_of] + tilt_amp[s_of] * np.sin(2 * np.pi * tau / tilt_per[s_of]
                                                   + tilt_ph[s_of]) + tilt_white
    rp = np.clip(rp, -tilt, tilt)
    heading = plan["course"][s_of] + np.degrees(gamma) + crab[s_of] + head_white
    rph_true = np.radians(np.stack([rp[:, 0], rp[:, 1], np.mod(heading, 360.0)], -1))
    del rp, tau, heading, tilt_white, head_white

    gross = _draw_gross(cfg, rng, n)
    for g in gross:
        if g.kind == "at_angle":
            n_at[g.index] += np.radians(g.vector)
        elif g.kind == "imu_angle":
            n_imu[g.index] += np.radians(g.vector)
        else:
            n_nav[g.index] += np.asarray(g.vector)

    R_c_b = xyz_to_matrix(*np.radians(cfg.boresight_deg)) @ np.asarray(cfg.mounting, float)
    l_cam = np.asarray(cfg.lever_cam_m, float)
    l_gnss = np.asarray(cfg.lever_gnss_m, float)
    tp = TangentPlane.from_degrees(*cfg.ltp_origin, ell=grid.ell)
    out = {k: np.empty((n, 3)) for k in ("imu", "ant", "nav", "rph", "opk_t", "opk",
                                          "at_t", "at")}
    shift_i = shift[s_of]
    for a in range(0, n, _CHUNK):
        sl = slice(a, min(n, a + _CHUNK))
        R_enu_e = enu_to_ecef_matrix(lat[sl], lon[sl])
        R_b_n = rph_to_matrix(rph_true[sl])
        R_b_e = R_enu_e @ (NED_TO_ENU @ R_b_n)
        imu = pc[sl] - R_b_e @ l_cam
        out["imu"][sl] = imu
        out["ant"][sl] = ant = imu + R_b_e @ l_gnss
        del R_b_e
        out["nav"][sl] = ant + np.einsum("nij,nj->ni", R_enu_e, shift_i[sl] + n_nav[sl])
        out["rph"][sl] = matrix_to_rph(R_b_n @ exp_so3(n_imu[sl]))
        R_c_enu = NED_TO_ENU @ (R_b_n @ R_c_b)
        del R_b_n
        if cfg.at_frame == "grid":
            # = grid.enu_to_grid(lat, lon), with the convergence computed once.
            R_c_m = rot_z(gamma[sl]) @ R_c_enu
        else:
            R_c_m = tp.enu_to_l0(lat[sl], lon[sl]) @ R_c_enu
        del R_c_enu
        out["opk_t"][sl] = matrix_to_opk(R_c_m)
        out["opk"][sl] = matrix_to_opk(R_c_m @ exp_so3(n_at[sl]))
        del R_c_m
        pc_at = pc[sl] + np.einsum("nij,nj->ni", R_enu_e, n_pc[sl])
        out["at_t"][sl] = _ecef_to_at(pc[sl], cfg.at_frame, grid, tp)
        out["at"][sl] = _ecef_to_at(pc_at, cfg.at_frame, grid, tp)

    strip_no = np.arange(1, n_s + 1)
    ids = _image_ids(strip_no[s_of], j + 1)
    return Simulation(
        config=cfg, image_id=ids, strip=strip_no[s_of],
        time_s=time_s, lat_rad=lat, lon_rad=lon, h_m=h, gamma_rad=gamma, pc_ecef_m=pc,
        imu_ecef_m=out["imu"], antenna_ecef_m=out["ant"], nav_ecef_m=out["nav"],
        rph_true_rad=rph_true, rph_imu_rad=out["rph"], opk_true_rad=out["opk_t"],
        opk_at_rad=out["opk"], pc_at_true_m=out["at_t"], pc_at_m=out["at"],
        strip_number=strip_no, strip_first=first, strip_count=count,
        strip_is_cross=plan["cross"], strip_course_grid_deg=plan["course"],
        strip_crab_deg=crab, strip_shift_enu_m=shift,
        gross_errors=tuple(replace(g, image_id=str(ids[g.index])) for g in gross),
    )


def _draw_gross(cfg: SimConfig, rng: np.random.Generator, n: int) -> list[GrossError]:
    """``cfg.n_gross`` distinct images with AT, IMU or navigation gross errors."""
    k = min(cfg.n_gross, n)
    idx = np.sort(rng.choice(n, size=k, replace=False)) if k else np.zeros(0, int)
    kinds = [GROSS_KINDS[i % 3] for i in rng.permutation(k)] if k else []
    out = []
    for i, kind in zip(idx.tolist(), kinds, strict=True):
        sign = 1.0 if rng.uniform() < 0.5 else -1.0
        if kind == "nav_position":
            v = rng.standard_normal(3)
            v *= rng.uniform(*cfg.gross_position_m) / np.linalg.norm(v)
            unit = "m"
        else:
            v = np.zeros(3)
            v[int(rng.integers(3))] = sign * rng.uniform(*cfg.gross_angle_deg)
            unit = "deg"
        out.append(GrossError(i, "", kind, tuple(float(x) for x in v), unit))
    return out


def _ecef_to_at(xyz: np.ndarray, frame: str, grid: GridFrame, tp: TangentPlane) -> np.ndarray:
    """ECEF to the AT frame: grid E, N, ellipsoidal h, or tangent-plane x, y, z."""
    if frame == "ltp":
        return tp.from_ecef(xyz)
    llh = ecef_to_geodetic(xyz, grid.ell)
    return np.column_stack([grid.from_geodetic(llh[:, 0], llh[:, 1]), llh[:, 2]])


def simulate_n_images(n: int, seed: int = 0, images_per_strip: int = 100,
                      n_lines: int = 40, **overrides) -> Simulation:
    """A block of exactly ``n`` images, for benchmarks.

    Strips of ``images_per_strip`` images re-fly at most ``n_lines`` parallel
    lines (so the block stays a few km wide), no cross strips. Times grow past
    one GPS week for very large ``n`` (not wrapped).
    """
    n_strips = max(1, math.ceil(n / images_per_strip))
    kw = dict(n_strips=n_strips, images_per_strip=images_per_strip, n_cross_strips=0,
              n_lines=min(n_lines, n_strips), n_images=n, seed=seed)
    kw.update(overrides)
    return simulate(SimConfig(**kw))


# ------------------------------------------------------------------------ writers


def angle_factor(unit: str) -> tuple[float, int]:
    """Factor from radians and decimals written for ``deg``, ``gon`` or ``rad``."""
    try:
        return ANGLE_UNITS[unit]
    except KeyError:
        raise ValueError(f"angle unit must be one of {sorted(ANGLE_UNITS)}, not {unit!r}") from None


def nav_positions(sim: Simulation, crs: str) -> np.ndarray:
    """Navigation antenna positions in ``crs``, ``(N, 3)``.

    Projected CRS: easting, northing, ellipsoidal height (m); geographic:
    latitude, longitude (degrees), ellipsoidal height (m).
    """
    c = parse_crs(crs)
    llh = ecef_to_geodetic(sim.nav_ecef_m, Ellipsoid.of_crs(c))
    if c.is_projected:
        return np.column_stack([GridFrame(crs).from_geodetic(llh[:, 0], llh[:, 1]), llh[:, 2]])
    if c.is_geographic:
        return np.column_stack([np.degrees(llh[:, 0]), np.degrees(llh[:, 1]), llh[:, 2]])
    raise ValueError(f"{crs}: navigation CRS must be projected or geographic")


def _write_rows(path: str | os.PathLike, header: str, fmt: str, cols: list) -> None:
    """Write ``header`` then one ``fmt % row`` line per image, in blocks."""
    n = len(cols[0])
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        f.write(header + "\n")
        for a in range(0, n, 65536):
            block = zip(*[c[a:a + 65536].tolist() for c in cols], strict=True)
            f.write("".join([fmt % r for r in block]))


def write_at_file(sim: Simulation, path: str | os.PathLike, angle_unit: str = "deg") -> None:
    """AT exterior orientation ``image_id X Y Z omega phi kappa`` (4 decimals in m)."""
    f, dec = angle_factor(angle_unit)
    opk = sim.opk_at_rad * f
    xyz = sim.pc_at_m
    fmt = "%s %.4f %.4f %.4f " + " ".join([f"%.{dec}f"] * 3) + "\n"
    _write_rows(path, "# image_id X Y Z omega phi kappa", fmt,
                [sim.image_id, xyz[:, 0], xyz[:, 1], xyz[:, 2], opk[:, 0], opk[:, 1], opk[:, 2]])


def write_nav_file(sim: Simulation, path: str | os.PathLike, crs: str | None = None,
                   angle_unit: str = "deg") -> None:
    """Navigation ``image_id time X Y Z roll pitch heading`` of the GNSS antenna.

    Projected ``crs``: easting northing height (4 decimals); geographic: latitude
    longitude (degrees, 9 decimals) height. Angles in ``angle_unit``.
    """
    crs = crs or sim.config.crs
    f, dec = angle_factor(angle_unit)
    pos = nav_positions(sim, crs)
    rph = sim.rph_imu_rad * f
    if parse_crs(crs).is_projected:
        header, pfmt = "# image_id time X Y Z roll pitch heading", "%.4f %.4f %.4f"
    else:
        header = "# image_id time latitude longitude height roll pitch heading"
        pfmt = "%.9f %.9f %.4f"
    fmt = "%s %.4f " + pfmt + " " + " ".join([f"%.{dec}f"] * 3) + "\n"
    _write_rows(path, header, fmt, [sim.image_id, sim.time_s, pos[:, 0], pos[:, 1], pos[:, 2],
                                    rph[:, 0], rph[:, 1], rph[:, 2]])
