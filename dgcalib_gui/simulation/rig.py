"""A simulated multi-camera rig: one IMU, one antenna, several heads (issue 19).

Forward model only (no estimator). :func:`simulate_rig` flies the block of
:func:`.block.simulate` (its IMU centre, true attitude, navigation record with the
per-strip GNSS shifts and noise: one antenna, so all of that is SHARED by the heads)
and gives each head ``h`` its own camera:

- ``R_c^b,h = Rx(ex_h) Ry(ey_h) Rz(ez_h) M_h`` (its boresight and nominal mounting);
- projection centre ``PC_h = IMU + R_b^e l_cam,h``;
- AT attitude ``R_c^m,h exp([n_at]x)`` with ``R_c^m,h`` the true one in the AT frame
  at ``PC_h`` (grid: meridian convergence there; ltp: eq. 4), AT position
  ``PC_h + R_ENU^e n_pc``; the AT noise is drawn per head (independent AT runs).

Image ids are ``<head>_<block id>`` (``N_01003``), one image per head and exposure;
the heads' images of one exposure share its time and navigation record.

The mountings (:func:`oblique_mounting`): the paper's nadir ``M_p = diag(1, -1, -1)``
(camera x forward, z up: the camera looks down body z) turned about the body axes
so the viewing direction ``R_c^b (0, 0, -1)`` tilts toward forward (``Ry(+t) M_p``),
back (``Ry(-t) M_p``), right (``Rx(-t) M_p``) or left (``Rx(+t) M_p``).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field, replace

import numpy as np

from ..core.frames import NED_TO_ENU, GridFrame, TangentPlane, ecef_to_geodetic, enu_to_ecef_matrix
from ..core.rotations import (
    exp_so3,
    matrix_to_opk,
    rot_x,
    rot_y,
    rot_z,
    rph_to_matrix,
    xyz_to_matrix,
)
from .block import PAPER_MOUNTING, SimConfig, Simulation, _ecef_to_at, angle_factor, simulate

Vec3 = tuple[float, float, float]
DIRECTIONS = ("nadir", "forward", "back", "right", "left")


def oblique_mounting(direction: str, tilt_deg: float = 45.0) -> np.ndarray:
    """The nominal mounting of a head looking ``direction`` (see the module notes)."""
    M = np.asarray(PAPER_MOUNTING, float)
    t = np.radians(tilt_deg)
    turn = {"nadir": np.eye(3), "forward": rot_y(t), "back": rot_y(-t), "right": rot_x(-t),
            "left": rot_x(t)}
    if direction not in turn:
        raise ValueError(f"direction must be one of {', '.join(DIRECTIONS)}, not {direction!r}")
    return turn[direction] @ M


@dataclass(frozen=True)
class Head:
    """One head of the simulated rig (angles in degrees, lengths in metres)."""

    id: str
    direction: str
    boresight_deg: Vec3
    lever_cam_m: Vec3
    tilt_deg: float = 45.0

    @property
    def mounting(self) -> np.ndarray:
        return oblique_mounting(self.direction, self.tilt_deg)


#: A "Maltese cross" rig: nadir and four 45-degree obliques, each with its own
#: boresight and lever arm (IMU centre to projection centre, body frame).
MALTESE_CROSS = (
    Head("N", "nadir", (0.092727, -0.008713, 0.059715), (0.05, -0.02, 0.25)),
    Head("F", "forward", (0.031200, 0.118400, -0.044100), (0.21, -0.02, 0.29)),
    Head("B", "back", (-0.052300, -0.083600, 0.071900), (-0.11, -0.02, 0.29)),
    Head("R", "right", (-0.118100, 0.064300, 0.022700), (0.05, 0.14, 0.29)),
    Head("L", "left", (0.146500, 0.027100, -0.109400), (0.05, -0.18, 0.29)),
)


@dataclass(frozen=True)
class RigConfig:
    """The flight (``block``: its boresight, mounting and camera lever arm unused) and
    the heads."""

    block: SimConfig = field(default_factory=lambda: SimConfig(n_gross=0))
    heads: tuple[Head, ...] = MALTESE_CROSS
    seed: int = 7
    #: one GNSS shift for the whole flight (local ENU, m) instead of the block's
    #: per-strip shifts (:func:`.system_effects.apply_system_effects`)
    common_shift_enu_m: Vec3 | None = None
    #: AT attitude gross errors ``(head id, exposure index, rotation vector deg)``, applied
    #: as ``R_c^m exp([v]x)`` (camera frame) to that head's image only
    at_gross: tuple[tuple[str, int, Vec3], ...] = ()
    #: the camera's event delay: the exposures happen ``time_delay_s`` after the logged
    #: times, so the navigation positions (taken at the logged times) lag by ``v dt``
    #: (``v`` from the projection centres of the strip; the attitude is left as is)
    time_delay_s: float = 0.0


@dataclass
class RigSimulation:
    """The flight (``flight``: shared navigation, truth) and per head, ``(H, E, 3)``
    arrays over the ``E`` exposures: AT attitude and position, true projection centre."""

    config: RigConfig
    flight: Simulation
    pc_ecef_m: np.ndarray      # (H, E, 3) true projection centres
    opk_at_rad: np.ndarray     # (H, E, 3)
    pc_at_m: np.ndarray        # (H, E, 3) AT frame
    opk_true_rad: np.ndarray   # (H, E, 3)

    @property
    def heads(self) -> tuple[Head, ...]:
        return self.config.heads

    @property
    def n_exposures(self) -> int:
        return self.flight.n_images

    def image_ids(self, h: int) -> np.ndarray:
        return np.char.add(f"{self.heads[h].id}_", self.flight.image_id.astype(str))

    def stacked(self):
        """All heads' images, head after head: ``(image_id, camera, exposure, opk, xyz)``."""
        n_h, n_e = len(self.heads), self.n_exposures
        ids = np.concatenate([self.image_ids(h) for h in range(n_h)])
        cam = np.repeat(np.array([h.id for h in self.heads]), n_e)
        exposure = np.tile(np.arange(n_e), n_h)
        return (ids, cam, exposure, self.opk_at_rad.reshape(-1, 3),
                self.pc_at_m.reshape(-1, 3))

    def true_relative_deg(self, h: int, ref: int = 0) -> np.ndarray:
        """True deviation ``E_ref^T E_h`` (Rx Ry Rz angles, degrees; :mod:`..core.rig_check`)."""
        from ..core.rotations import matrix_to_xyz

        E = [xyz_to_matrix(*np.radians(self.heads[k].boresight_deg)) for k in (ref, h)]
        return np.degrees(matrix_to_xyz(E[0].T @ E[1]))


def simulate_rig(cfg: RigConfig) -> RigSimulation:
    """Run the rig's forward model; deterministic for ``cfg`` (flight seed and ``cfg.seed``)."""
    base = replace(cfg.block, lever_cam_m=(0.0, 0.0, 0.0), mounting=PAPER_MOUNTING)
    flight = simulate(base)  # its IMU centre is its projection centre (zero lever arm)
    if cfg.common_shift_enu_m is not None:
        from .system_effects import apply_system_effects

        flight = apply_system_effects(flight, common_shift_enu_m=cfg.common_shift_enu_m)
    if cfg.time_delay_s:
        flight = replace(flight, nav_ecef_m=flight.nav_ecef_m
                         - _strip_velocity_ecef(flight) * cfg.time_delay_s)
    rng = np.random.default_rng(cfg.seed)
    c = cfg.block
    grid = GridFrame(c.crs)
    tp = TangentPlane.from_degrees(*c.ltp_origin, ell=grid.ell)
    n_e = flight.n_images
    lat0, lon0 = flight.lat_rad, flight.lon_rad
    R_b_n = rph_to_matrix(flight.rph_true_rad)
    R_b_e = enu_to_ecef_matrix(lat0, lon0) @ (NED_TO_ENU @ R_b_n)
    shape = (len(cfg.heads), n_e, 3)
    pc, opk, at, opk_t = (np.empty(shape) for _ in range(4))
    ids = [head.id for head in cfg.heads]
    for hid, _, _ in cfg.at_gross:
        if hid not in ids:
            raise ValueError(f"at_gross: no head {hid!r}")
    for h, head in enumerate(cfg.heads):
        n_at = rng.standard_normal((n_e, 3)) * np.radians(c.sigma_at_deg)
        for hid, k, v in cfg.at_gross:
            if hid == head.id:
                n_at[k] += np.radians(np.asarray(v, float))
        n_pc = rng.standard_normal((n_e, 3)) * np.asarray(c.sigma_at_pos_m)
        pc[h] = flight.imu_ecef_m + R_b_e @ np.asarray(head.lever_cam_m, float)
        llh = ecef_to_geodetic(pc[h], grid.ell)
        R_enu_e = enu_to_ecef_matrix(llh[:, 0], llh[:, 1])
        # the body attitude at the head's centre: R_b^ENU there from R_b^e
        R_b_enu = np.swapaxes(R_enu_e, -1, -2) @ R_b_e
        R_c_b = xyz_to_matrix(*np.radians(head.boresight_deg)) @ head.mounting
        R_c_enu = R_b_enu @ R_c_b
        if c.at_frame == "grid":
            R_c_m = rot_z(grid.convergence(llh[:, 0], llh[:, 1])) @ R_c_enu
        else:
            R_c_m = tp.enu_to_l0(llh[:, 0], llh[:, 1]) @ R_c_enu
        opk_t[h] = matrix_to_opk(R_c_m)
        opk[h] = matrix_to_opk(R_c_m @ exp_so3(n_at))
        at[h] = _ecef_to_at(pc[h] + np.einsum("nij,nj->ni", R_enu_e, n_pc), c.at_frame, grid, tp)
    return RigSimulation(cfg, flight, pc, opk, at, opk_t)


def _strip_velocity_ecef(f: Simulation) -> np.ndarray:
    """Velocity of the projection centres (ECEF, m/s): central differences within each
    strip, one-sided at its ends."""
    p, t = f.pc_ecef_m, f.time_s
    v = np.empty_like(p)
    for a, k in zip(f.strip_first.tolist(), f.strip_count.tolist()):
        sl = slice(a, a + k)
        v[sl] = np.gradient(p[sl], t[sl], axis=0) if k > 1 else 0.0
    return v


def rig_observations(sim: RigSimulation):
    """The rig's :class:`~dgcalib_gui.core.geometry.Observations` (all heads, head after
    head), as the loader would give them: navigation in radians on the ellipsoid."""
    from ..core.geometry import Observations

    ids, cam, e, opk, xyz = sim.stacked()
    f = sim.flight
    nav_llh = ecef_to_geodetic(f.nav_ecef_m)
    return Observations(ids, f.time_s[e], xyz, opk, nav_llh[e], f.rph_imu_rad[e], camera=cam)


def write_rig_at_files(sim: RigSimulation, folder: str | os.PathLike,
                       angle_unit: str = "deg") -> list[str]:
    """One AT file per head, ``at_<head>.txt`` (``image_id X Y Z omega phi kappa``); the
    file names."""
    fac, dec = angle_factor(angle_unit)
    names = []
    for h, head in enumerate(sim.heads):
        name = f"at_{head.id}.txt"
        ids = sim.image_ids(h)
        xyz, a = sim.pc_at_m[h], sim.opk_at_rad[h] * fac
        fmt = "%s %.4f %.4f %.4f " + " ".join([f"%.{dec}f"] * 3) + "\n"
        with open(os.path.join(folder, name), "w", encoding="utf-8", newline="\n") as out:
            out.write("# image_id X Y Z omega phi kappa\n")
            out.write("".join(fmt % r for r in zip(ids.tolist(), *xyz.T.tolist(),
                                                       *a.T.tolist())))
        names.append(name)
    return names
