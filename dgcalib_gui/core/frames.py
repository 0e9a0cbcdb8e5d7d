"""Frames: geodetic, ECEF, local ENU, the tangent plane ``l0`` and the grid.

All angles here are in radians unless a name says ``_deg``. Positions are in
metres. The frames are those of ``docs/method.md``:

- local ENU at a point: x east, y north, z along the ellipsoid normal;
- tangent plane ``l0``: the local ENU frame at an origin, kept fixed;
- grid: x grid east, y grid north, z ellipsoid normal (a projected CRS with
  ellipsoidal heights); the local ENU frame turned about the vertical by the
  meridian convergence ``gamma``: ``R_c^ENU = Rz(-gamma) R_c^grid``.
"""

from __future__ import annotations

import functools
import threading
from dataclasses import dataclass

import numpy as np
import pyproj
from numpy.typing import ArrayLike

from .rotations import rot_z

#: NED to ENU, the paper's ``R(pi, 0, -pi/2)``.
NED_TO_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
#: Half the latitude step of :meth:`GridFrame.convergence` (about 64 m): the
#: truncation error (step squared) and the rounding of the grid coordinates
#: (1e-9 m over the step) are both below 1e-9 degrees.
CONVERGENCE_STEP_RAD = 1e-5


@dataclass(frozen=True)
class Ellipsoid:
    """A reference ellipsoid by semi-major axis (m) and flattening."""

    a_m: float
    f: float

    @property
    def e2(self) -> float:
        return self.f * (2.0 - self.f)

    @classmethod
    def of_crs(cls, crs: pyproj.CRS) -> Ellipsoid:
        ell = crs.ellipsoid
        if ell is None:
            raise ValueError(f"CRS {crs.name!r} has no ellipsoid")
        inv_f = ell.inverse_flattening
        return cls(ell.semi_major_metre, 0.0 if inv_f == 0 else 1.0 / inv_f)


WGS84 = Ellipsoid(6378137.0, 1.0 / 298.257223563)


def geodetic_to_ecef(
    lat: ArrayLike, lon: ArrayLike, h_m: ArrayLike, ell: Ellipsoid = WGS84
) -> np.ndarray:
    """Geodetic latitude, longitude (radians) and height to ECEF, ``(N, 3)`` m."""
    lat = np.asarray(lat, dtype=float)
    lon = np.asarray(lon, dtype=float)
    h_m = np.asarray(h_m, dtype=float)
    s = np.sin(lat)
    n = ell.a_m / np.sqrt(1.0 - ell.e2 * s * s)
    c = np.cos(lat)
    return np.stack(
        [(n + h_m) * c * np.cos(lon), (n + h_m) * c * np.sin(lon), (n * (1.0 - ell.e2) + h_m) * s],
        axis=-1,
    )


def ecef_to_geodetic(xyz_m: ArrayLike, ell: Ellipsoid = WGS84) -> np.ndarray:
    """ECEF ``(N, 3)`` m to latitude, longitude (radians), height (m), ``(N, 3)``.

    Bowring's method, iterated twice: from the reduced latitude ``u``
    (``tan u = (a/b) z/p`` to start, then ``tan u = (b/a) tan B``),
    ``tan B = (z + e'^2 b sin^3 u) / (p - e^2 a cos^3 u)``; sines and cosines of
    ``u`` by normalising, so no division by zero at the poles. Height
    ``h = p cos B + z sin B - a sqrt(1 - e^2 sin^2 B)``. Errors below 1e-15 rad
    and 1e-8 m from -1 km to 20 km above the ellipsoid.
    """
    xyz = np.asarray(xyz_m, dtype=float)
    x, y, z = xyz[..., 0], xyz[..., 1], xyz[..., 2]
    a, e2 = ell.a_m, ell.e2
    b_over_a = np.sqrt(1.0 - e2)
    ep2_b = e2 / (1.0 - e2) * a * b_over_a  # e'^2 b
    e2_a = e2 * a
    p = np.hypot(x, y)
    lon = np.arctan2(y, x)
    su, cu = z, b_over_a * p  # proportional to sin u, cos u
    for _ in range(2):
        r = np.hypot(su, cu)
        su = su / r
        cu = cu / r
        num = z + ep2_b * su * su * su
        den = p - e2_a * cu * cu * cu
        su, cu = b_over_a * num, den
    lat = np.arctan2(num, den)
    s = np.sin(lat)
    h = p * np.cos(lat) + z * s - a * np.sqrt(1.0 - e2 * s * s)
    return np.stack([lat, lon, h], axis=-1)


def enu_to_ecef_matrix(lat: ArrayLike, lon: ArrayLike) -> np.ndarray:
    """``R_ENU^e`` at latitude B, longitude L (radians): columns east, north, up.

    ``[[-sin L, -sin B cos L, cos B cos L], [cos L, -sin B sin L, cos B sin L],
    [0, cos B, sin B]]``; shape ``lat.shape + (3, 3)``.
    """
    lat = np.asarray(lat, dtype=float)
    lon = np.asarray(lon, dtype=float)
    sb, cb, sl, cl = np.sin(lat), np.cos(lat), np.sin(lon), np.cos(lon)
    z = np.zeros_like(lat)
    rows = [[-sl, -sb * cl, cb * cl], [cl, -sb * sl, cb * sl], [z, cb, sb]]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


@dataclass(frozen=True)
class TangentPlane:
    """The tangent plane ``l0``: local ENU at a fixed origin.

    Parameters
    ----------
    lat0, lon0 : float
        Origin latitude and longitude in radians.
    h0_m : float
        Origin ellipsoidal height in metres.
    ell : Ellipsoid
    """

    lat0: float
    lon0: float
    h0_m: float = 0.0
    ell: Ellipsoid = WGS84

    @classmethod
    def from_degrees(cls, lat0_deg: float, lon0_deg: float, h0_m: float = 0.0,
                     ell: Ellipsoid = WGS84) -> TangentPlane:
        return cls(np.radians(lat0_deg), np.radians(lon0_deg), float(h0_m), ell)

    @property
    def R_l0_e(self) -> np.ndarray:
        """``R_l0^e``: tangent plane to ECEF, ``(3, 3)``."""
        return enu_to_ecef_matrix(self.lat0, self.lon0)

    @property
    def origin_ecef_m(self) -> np.ndarray:
        return geodetic_to_ecef(self.lat0, self.lon0, self.h0_m, self.ell)

    def to_ecef(self, xyz_m: ArrayLike) -> np.ndarray:
        """Tangent-plane coordinates ``(N, 3)`` to ECEF ``(N, 3)``."""
        return self.origin_ecef_m + np.asarray(xyz_m, dtype=float) @ self.R_l0_e.T

    def from_ecef(self, xyz_m: ArrayLike) -> np.ndarray:
        """ECEF ``(N, 3)`` to tangent-plane coordinates ``(N, 3)``."""
        return (np.asarray(xyz_m, dtype=float) - self.origin_ecef_m) @ self.R_l0_e

    def enu_to_l0(self, lat: ArrayLike, lon: ArrayLike) -> np.ndarray:
        """``R_e^l0 R_li^e``: local ENU at each point to the tangent plane."""
        return self.R_l0_e.T @ enu_to_ecef_matrix(lat, lon)


def per_thread_cache(fn):
    """Memoise ``fn`` per thread: pyproj CRS and Transformer objects must not be
    shared between threads (pyproj's documentation on thread safety), and the GUI
    calibrates in a worker thread."""
    local = threading.local()

    @functools.wraps(fn)
    def cached(*args):
        cache = getattr(local, "cache", None)
        if cache is None:
            cache = local.cache = {}
        try:
            return cache[args]
        except KeyError:
            if len(cache) > 64:
                cache.clear()
            value = cache[args] = fn(*args)
            return value

    return cached


@per_thread_cache
def parse_crs(text: str) -> pyproj.CRS:
    """``pyproj.CRS`` from user text (``EPSG:32632``, WKT, PROJ string)."""
    return pyproj.CRS.from_user_input(text)


@per_thread_cache
def crs_height_unit(crs_text: str) -> tuple[str, float, str]:
    """The unit of the heights of positions in a CRS: ``(name, metres per unit, why)``.

    The unit of the CRS's vertical axis when it has one (3D or compound CRS); else,
    for a projected CRS, the unit of its horizontal axes (US practice: heights in
    the grid's feet); else (a 2D geographic CRS) the metre. ``why`` says which
    (``"the vertical axis unit of EPSG:2263+6360"``).
    """
    crs = parse_crs(crs_text)
    axes = crs.axis_info
    vertical = [a for a in axes if a.direction.lower() == "up"]
    if vertical:
        a = vertical[0]
        return a.unit_name, float(a.unit_conversion_factor), f"the vertical axis unit of {crs_text}"
    if crs.is_projected and axes:
        a = axes[0]
        return (a.unit_name, float(a.unit_conversion_factor),
                f"the horizontal unit of {crs_text}, which has no vertical axis")
    return "metre", 1.0, f"{crs_text} is geographic without a height axis: metres"


@per_thread_cache
def _to_geodetic(crs_text: str) -> pyproj.Transformer:
    crs = parse_crs(crs_text)
    return pyproj.Transformer.from_crs(crs, crs.geodetic_crs, always_xy=True)


@per_thread_cache
def _from_geodetic(crs_text: str) -> pyproj.Transformer:
    crs = parse_crs(crs_text)
    return pyproj.Transformer.from_crs(crs.geodetic_crs, crs, always_xy=True)


class GridFrame:
    """A projected CRS used as the AT frame, with ellipsoidal heights.

    Parameters
    ----------
    crs_text : str
        Anything ``pyproj.CRS.from_user_input`` takes; must be projected.
    """

    def __init__(self, crs_text: str) -> None:
        self.crs_text = crs_text
        self.crs = parse_crs(crs_text)
        if not self.crs.is_projected:
            raise ValueError(f"{crs_text} is not a projected CRS")
        self.ell = Ellipsoid.of_crs(self.crs)

    def to_geodetic(self, en_m: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Easting, northing ``(N, 2)`` to latitude, longitude in radians."""
        en = np.asarray(en_m, dtype=float)
        lon_deg, lat_deg = _to_geodetic(self.crs_text).transform(en[..., 0], en[..., 1])
        return np.radians(lat_deg), np.radians(lon_deg)

    def from_geodetic(self, lat: ArrayLike, lon: ArrayLike) -> np.ndarray:
        """Latitude, longitude (radians) to easting, northing ``(N, 2)``."""
        e, n = _from_geodetic(self.crs_text).transform(np.degrees(lon), np.degrees(lat))
        return np.stack([np.asarray(e, float), np.asarray(n, float)], axis=-1)

    def convergence(self, lat: ArrayLike, lon: ArrayLike) -> np.ndarray:
        """Meridian convergence ``gamma`` in radians (clockwise, true to grid north).

        The grid direction of the meridian, ``atan2(-dE, dN)`` over a central
        difference of the projection at ``lat +- CONVERGENCE_STEP_RAD``: one
        transform of ``2 N`` points. (PROJ's ``get_factors`` differentiates
        numerically too, and computes every distortion factor besides; this is
        a third of its cost and agrees with its ``meridian_convergence`` to 1e-9
        degrees.)
        """
        lat = np.asarray(lat, dtype=float)
        lon_deg = np.degrees(np.asarray(lon, dtype=float))
        shape = np.broadcast_shapes(lat.shape, lon_deg.shape)
        lat = np.broadcast_to(lat, shape).ravel()
        lon_deg = np.broadcast_to(lon_deg, shape).ravel()
        h = CONVERGENCE_STEP_RAD
        both_lat = np.degrees(np.clip(np.concatenate([lat + h, lat - h]), -np.pi / 2, np.pi / 2))
        e, n = _from_geodetic(self.crs_text).transform(np.concatenate([lon_deg, lon_deg]),
                                                       both_lat)
        e = np.asarray(e, dtype=float)
        n = np.asarray(n, dtype=float)
        k = lat.size
        return np.arctan2(e[k:] - e[:k], n[:k] - n[k:]).reshape(shape)

    def enu_to_grid(self, lat: ArrayLike, lon: ArrayLike) -> np.ndarray:
        """``R_ENU^grid = Rz(gamma)`` at each point, ``(N, 3, 3)``."""
        return rot_z(self.convergence(lat, lon))

    def to_ecef(self, enh_m: ArrayLike) -> np.ndarray:
        """Grid easting, northing, ellipsoidal height ``(N, 3)`` to ECEF."""
        enh = np.asarray(enh_m, dtype=float)
        lat, lon = self.to_geodetic(enh[..., :2])
        return geodetic_to_ecef(lat, lon, enh[..., 2], self.ell)


@per_thread_cache
def _between(source_text: str, target_text: str) -> pyproj.Transformer:
    return pyproj.Transformer.from_crs(parse_crs(source_text), parse_crs(target_text),
                                       always_xy=True)


def navigation_to_geodetic(position: ArrayLike, nav_crs_text: str,
                           project_crs_text: str) -> np.ndarray:
    """Navigation positions to latitude, longitude (radians), height on the project datum.

    Parameters
    ----------
    position : (N, 3) array_like
        ``(latitude_deg, longitude_deg, h_m)`` when ``nav_crs_text`` is
        geographic, else ``(easting_m, northing_m, h_m)`` in that CRS.
    nav_crs_text, project_crs_text : str
        The navigation CRS and the project CRS (whose geodetic CRS, and so
        whose ellipsoid, is the target). Heights are ellipsoidal and kept.

    Returns
    -------
    (N, 3) ndarray
        Latitude, longitude in radians, ellipsoidal height in metres.
    """
    p = np.asarray(position, dtype=float)
    nav_crs = parse_crs(nav_crs_text)
    target = parse_crs(project_crs_text)
    target_geo = target.geodetic_crs if not target.is_geographic else target
    if nav_crs.is_geographic:
        x, y = p[:, 1], p[:, 0]  # always_xy: longitude first
    else:
        x, y = p[:, 0], p[:, 1]
    if nav_crs.is_geographic and nav_crs.ellipsoid == target_geo.ellipsoid and \
            nav_crs.datum == target_geo.datum:
        lon_deg, lat_deg = x, y
    else:
        lon_deg, lat_deg = _between(nav_crs_text, target_geo.to_string()).transform(x, y)
    return np.column_stack([np.radians(lat_deg), np.radians(lon_deg), p[:, 2]])
