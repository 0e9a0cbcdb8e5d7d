"""Bring AT and navigation into one frame (paper eq. 4 and the grid case).

Inputs are the observations as read (:class:`Observations`); the output
(:class:`Geometry`) has, per image, the camera attitude ``R_c^m`` from AT, the
navigation body attitude ``R_b^m`` in the same AT frame ``m``, and both
projection centres in ECEF with their residual in local ENU.

- ``frame="ltp"``: ``R_b^l0 = R_e^l0 R_li^e R_NED->ENU R_b^n`` (eq. 4, earth
  curvature included; ``R_li^e`` at the image's projection centre).
- ``frame="grid"``: ``R_b^grid = Rz(gamma) R_NED->ENU R_b^n`` with the meridian
  convergence ``gamma`` at the image's projection centre.

"At the image" means at the camera projection centre from navigation
(``PC_nav``, eq. 2): the IMU, the camera and that point are within a metre or
two, where the frames differ by less than 1e-6 degrees.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import parallel
from .frames import (
    NED_TO_ENU,
    Ellipsoid,
    GridFrame,
    TangentPlane,
    ecef_to_geodetic,
    enu_to_ecef_matrix,
    geodetic_to_ecef,
    parse_crs,
)
from .projection_centres import camera_centre_from_navigation, residual_enu
from .rotations import opk_to_matrix, rot_z, rph_to_matrix

FRAMES = ("grid", "ltp")


@dataclass
class Observations:
    """Matched per-image observations, all arrays of length N.

    Attributes
    ----------
    image_id : (N,) ndarray of str
    time_s : (N,) ndarray
        Exposure time in seconds (NaN when the navigation has no time).
    at_xyz_m : (N, 3) ndarray
        AT projection centre in the AT frame: grid (E, N, h) or tangent plane.
    at_opk_rad : (N, 3) ndarray
        AT omega, phi, kappa in radians, in the AT frame.
    nav_llh : (N, 3) ndarray
        Navigation position: latitude, longitude (radians) and ellipsoidal
        height (m) on the ellipsoid of the project CRS.
    nav_rph_rad : (N, 3) ndarray
        Roll, pitch, true heading in radians (body to NED).
    strip_column : (N,) ndarray of str, optional
        Strip labels read from the navigation file (``strips.mode = "column"``).
    block : (N,) ndarray of str, optional
        Block id of each image (projects of several blocks); None for one block.
    renavigate : callable, optional
        ``renavigate(shift_s, rows) -> (len(rows), 3)``: the navigation positions of
        the images ``rows`` (latitude, longitude in radians, height in metres, as
        ``nav_llh``) with their exposure times moved by ``shift_s``, NaN where the
        trajectory does not reach; only for navigation interpolated from a trajectory
        (the diagnostics try whole time offsets with it).
    nav_sigma_enu_m : (N, 3) ndarray, optional
        (N, 3) a-priori standard deviations of the navigation position, east/north/up
        in metres; NaN where unknown; None when the navigation has none.
    velocity_enu_m_s : (N, 3) ndarray, optional
        Velocity of the navigation point at the exposure in local ENU (m/s), when a
        reader gives it; None otherwise, and then, with ``system.time_delay`` on only,
        the calibration derives it (:func:`.time_delay.exposure_velocity`: the
        derivative of the trajectory's interpolation through ``renavigate``, else the
        neighbouring images of the strip).
    reorient : callable, optional
        ``reorient(shift_s, rows) -> (len(rows), 3)``: roll, pitch, true heading
        (radians, as ``nav_rph_rad``) of the images ``rows`` with their exposure times
        moved by ``shift_s`` (NaN where the trajectory does not reach); the attitude
        twin of ``renavigate``, only for navigation interpolated from a trajectory.
    camera : (N,) ndarray of str, optional
        Camera (head) id of each image, ids of ``CalibrationSettings.cameras`` (a rig:
        :mod:`.rig`); None for one camera (today's path).
    """

    image_id: np.ndarray
    time_s: np.ndarray
    at_xyz_m: np.ndarray
    at_opk_rad: np.ndarray
    nav_llh: np.ndarray
    nav_rph_rad: np.ndarray
    strip_column: np.ndarray | None = None
    block: np.ndarray | None = None
    renavigate: Callable[[float, np.ndarray], np.ndarray] | None = None
    nav_sigma_enu_m: np.ndarray | None = None
    velocity_enu_m_s: np.ndarray | None = None
    reorient: Callable[[float, np.ndarray], np.ndarray] | None = None
    camera: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.image_id.shape[0])

    def take(self, index: np.ndarray) -> Observations:
        """A subset (boolean mask or integer index)."""
        rows_of = np.arange(len(self))[index]

        def sub(parent):
            return None if parent is None else _Rows(parent, rows_of)

        def part(a):
            return None if a is None else a[index]
        return Observations(
            self.image_id[index], self.time_s[index], self.at_xyz_m[index],
            self.at_opk_rad[index], self.nav_llh[index], self.nav_rph_rad[index],
            part(self.strip_column), part(self.block), sub(self.renavigate),
            part(self.nav_sigma_enu_m), part(self.velocity_enu_m_s), sub(self.reorient),
            part(self.camera),
        )

    @staticmethod
    def concatenate(parts: list[Observations], block_ids: list[str]) -> Observations:
        """Join the observations of several blocks, labelling each image with its block."""
        if len(parts) == 1 and len(block_ids) == 1:
            one = parts[0]
            one.block = np.full(len(one), block_ids[0])
            return one

        def cat(name):
            return np.concatenate([getattr(p, name) for p in parts])

        columns = [p.strip_column for p in parts]
        starts = np.cumsum([0] + [len(p) for p in parts])

        def joined(name: str):
            if all(getattr(p, name) is None for p in parts):
                return None
            return _Joined([getattr(p, name) for p in parts], starts)

        def stacked(name: str):
            """(N, 3) arrays of the parts, NaN for a part without one; None for none."""
            if all(getattr(p, name) is None for p in parts):
                return None
            return np.concatenate([np.full((len(p), 3), np.nan) if getattr(p, name) is None
                                   else getattr(p, name) for p in parts])
        return Observations(
            cat("image_id"), cat("time_s"), cat("at_xyz_m"), cat("at_opk_rad"), cat("nav_llh"),
            cat("nav_rph_rad"),
            None if any(c is None for c in columns) else np.concatenate(columns),
            np.concatenate([np.full(len(p), b) for p, b in zip(parts, block_ids)]),
            joined("renavigate"), stacked("nav_sigma_enu_m"), stacked("velocity_enu_m_s"),
            joined("reorient"), _cameras([p.camera for p in parts], [len(p) for p in parts]),
        )


def _cameras(cameras: list, sizes: list[int]) -> np.ndarray | None:
    """The parts' camera ids joined; None when no part has any. A part without them
    in a project of cameras is an error (the loader gives every block's)."""
    if all(c is None for c in cameras):
        return None
    if any(c is None for c in cameras):
        raise ValueError("camera ids given for some blocks only")
    return np.concatenate([np.asarray(c).astype(str) for c in cameras]) if sizes else None


class _Rows:
    """A moved-times callable (``renavigate``, ``reorient``) of a subset's rows."""

    def __init__(self, parent, rows_of: np.ndarray) -> None:
        self.parent, self.rows_of = parent, rows_of

    def __call__(self, shift_s: float, rows: np.ndarray) -> np.ndarray:
        return self.parent(shift_s, self.rows_of[rows])


class _Joined:
    """A moved-times callable of joined blocks (NaN for a block without one)."""

    def __init__(self, parts: list, starts: np.ndarray) -> None:
        self.parts, self.starts = parts, starts

    def __call__(self, shift_s: float, rows: np.ndarray) -> np.ndarray:
        out = np.full((len(rows), 3), np.nan)
        for f, a, b in zip(self.parts, self.starts[:-1], self.starts[1:]):
            mine = (rows >= a) & (rows < b)
            if f is not None and mine.any():
                out[mine] = f(shift_s, rows[mine] - a)
        return out


@dataclass(frozen=True)
class FrameSettings:
    """The AT frame: ``"grid"`` (the projected ``crs``) or ``"ltp"`` at an origin.

    ``ltp_origin_deg`` is (latitude, longitude in degrees, ellipsoidal height m).
    """

    frame: str = "grid"
    crs: str = "EPSG:32632"
    ltp_origin_deg: tuple[float, float, float] | None = None


@dataclass
class Geometry:
    """Per-image attitudes and projection centres in one frame (N images)."""

    R_c_m: np.ndarray          # (N, 3, 3) camera to AT frame, from AT
    R_b_m: np.ndarray          # (N, 3, 3) body to AT frame, from navigation
    R_b_enu: np.ndarray        # (N, 3, 3) body to local ENU at the image
    R_b_e: np.ndarray          # (N, 3, 3) body to ECEF
    R_enu_e: np.ndarray        # (N, 3, 3) local ENU at the image to ECEF
    pc_at_ecef_m: np.ndarray   # (N, 3)
    pc_nav_ecef_m: np.ndarray  # (N, 3)
    pc_residual_m: np.ndarray  # (N, 3) dE, dN, dU of PC_nav - PC_AT
    convergence_rad: np.ndarray | None  # (N,) grid frame only
    at_height_m: np.ndarray    # (N,) ellipsoidal height of the AT projection centre
    #: ``l_cam - l_gnss`` it was computed with, ``(3,)`` or ``(N, 3)`` per image (a rig
    #: checks that a geometry given to it has its heads' lever arms)
    lever_m: np.ndarray | None = None

    def take(self, index: np.ndarray) -> Geometry:
        """A subset of the images (boolean mask or integer index)."""
        lever = self.lever_m
        if lever is not None and lever.ndim == 2:
            lever = lever[index]
        return Geometry(*[None if v is None else v[index] for v in (
            self.R_c_m, self.R_b_m, self.R_b_enu, self.R_b_e, self.R_enu_e, self.pc_at_ecef_m,
            self.pc_nav_ecef_m, self.pc_residual_m, self.convergence_rad, self.at_height_m)],
            lever_m=lever)


@dataclass(frozen=True)
class FrameChain:
    """The pieces of an AT frame: its ellipsoid and the grid or the tangent plane."""

    settings: FrameSettings
    ell: Ellipsoid
    grid: GridFrame | None = None
    plane: TangentPlane | None = None

    @classmethod
    def of(cls, frame: FrameSettings) -> FrameChain:
        if frame.frame not in FRAMES:
            raise ValueError(f"unknown frame {frame.frame!r}; use one of {', '.join(FRAMES)}")
        if frame.frame == "grid":
            grid = GridFrame(frame.crs)
            return cls(frame, grid.ell, grid=grid)
        if frame.ltp_origin_deg is None:
            raise ValueError("frame 'ltp' needs an origin (at.ltp_origin)")
        ell = Ellipsoid.of_crs(parse_crs(frame.crs))
        return cls(frame, ell, plane=TangentPlane.from_degrees(*frame.ltp_origin_deg, ell=ell))

    def camera_centre(self, nav_llh: np.ndarray, R_b_enu: np.ndarray, lever_m) -> np.ndarray:
        """Eq. (2), ``P_nav + R_b^e l`` in ECEF, body attitude at the navigation point.

        ``lever_m`` is ``l_cam - l_gnss`` (body frame, m): ``(3,)``, or ``(N, 3)`` per
        image (a rig: each image its head's).
        """
        lat_n, lon_n, h_n = nav_llh[:, 0], nav_llh[:, 1], nav_llh[:, 2]
        p_nav = geodetic_to_ecef(lat_n, lon_n, h_n, self.ell)
        if np.ndim(lever_m) == 2:
            R_b_e = enu_to_ecef_matrix(lat_n, lon_n) @ R_b_enu
            return p_nav + np.einsum("nij,nj->ni", R_b_e, np.asarray(lever_m, float))
        return camera_centre_from_navigation(
            p_nav, enu_to_ecef_matrix(lat_n, lon_n) @ R_b_enu, lever_m, (0.0, 0.0, 0.0))

    def enu_to_frame(self, lat: np.ndarray, lon: np.ndarray,
                     R_enu_e: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """``R_ENU^m`` at each point (and the meridian convergence in the grid)."""
        if self.grid is not None:
            convergence = self.grid.convergence(lat, lon)
            return rot_z(convergence), convergence
        return self.plane.R_l0_e.T @ R_enu_e, None


def compute_geometry(
    obs: Observations, frame: FrameSettings, lever_camera_m=(0.0, 0.0, 0.0),
    lever_gnss_m=(0.0, 0.0, 0.0),
) -> Geometry:
    """Attitudes and projection centres of every image in the AT frame.

    ``lever_camera_m`` is ``(3,)``, or ``(N, 3)`` per image (a rig, :mod:`.rig`).
    """
    chain = FrameChain.of(frame)
    lever = np.subtract(lever_camera_m, lever_gnss_m, dtype=float)

    def navigation_side():
        R_b_enu = NED_TO_ENU @ rph_to_matrix(obs.nav_rph_rad)
        # Eq. (2) with the body attitude at the navigation point, then every frame
        # (local ENU, meridian convergence) at the camera projection centre.
        pc_nav = chain.camera_centre(obs.nav_llh, R_b_enu, lever)
        llh_c = ecef_to_geodetic(pc_nav, chain.ell)
        lat, lon = llh_c[:, 0], llh_c[:, 1]
        R_enu_e = enu_to_ecef_matrix(lat, lon)
        R_enu_m, convergence = chain.enu_to_frame(lat, lon, R_enu_e)
        return R_b_enu, pc_nav, R_enu_e, R_enu_e @ R_b_enu, R_enu_m @ R_b_enu, convergence

    def at_side():
        plane_or_grid = chain.grid if chain.grid is not None else chain.plane
        return opk_to_matrix(obs.at_opk_rad), plane_or_grid.to_ecef(obs.at_xyz_m)

    # independent until the residual: side by side on the cores (core/parallel.py)
    (R_b_enu, pc_nav, R_enu_e, R_b_e, R_b_m, convergence), (R_c_m, pc_at) = parallel.run(
        navigation_side, at_side)
    return Geometry(
        R_c_m=R_c_m,
        R_b_m=R_b_m,
        R_b_enu=R_b_enu,
        R_b_e=R_b_e,
        R_enu_e=R_enu_e,
        pc_at_ecef_m=pc_at,
        pc_nav_ecef_m=pc_nav,
        pc_residual_m=residual_enu(pc_nav, pc_at, R_enu_e),
        convergence_rad=convergence,
        at_height_m=(obs.at_xyz_m[:, 2] if frame.frame == "grid"
                     else ecef_to_geodetic(pc_at, chain.ell)[:, 2]),
        lever_m=lever,
    )
