"""Direct georeferencing of a rig: each image with its own head's calibration.

:func:`georef_cameras` runs :func:`.georef.georef` once per head on that head's
images, with the head's mounting, boresight (and sigma) and lever arm (and its
correction), and scatters the exterior orientations back into the input order. The
GNSS shifts, the antenna lever arm and ``dc`` are the flight's, shared by the heads
(:func:`camera_parameters` builds a head's parameters from the shared ones).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

import numpy as np

from .georef import CalibrationParameters, ExteriorOrientation, NavigationInput, georef


def camera_parameters(base: CalibrationParameters, mounting, boresight_rad,
                      boresight_sigma_rad, lever_camera_m, lever_correction_m=None,
                      lever_correction_sigma_m=None,
                      determinable=None) -> CalibrationParameters:
    """A head's georeferencing parameters: ``base`` (the calibration's shared part:
    shifts, antenna lever arm, dc, strips of the images) with this head's mounting,
    boresight and camera lever arm; its lever-arm correction where ``determinable``
    (None: none applied)."""
    cam = np.asarray(lever_camera_m, float)
    gnss = np.zeros(3) if base.lever_gnss_m is None else np.asarray(base.lever_gnss_m, float)
    det = np.zeros(3, bool) if determinable is None else np.asarray(determinable, bool)
    dl = np.zeros(3) if lever_correction_m is None else np.where(
        det, np.nan_to_num(np.asarray(lever_correction_m, float)), 0.0)
    dl_s = np.zeros(3) if lever_correction_sigma_m is None else np.where(
        det, np.nan_to_num(np.asarray(lever_correction_sigma_m, float)), 0.0)
    sig = np.nan_to_num(np.asarray(boresight_sigma_rad, float))
    return replace(base, mounting=np.asarray(mounting, float),
                   boresight_rad=np.asarray(boresight_rad, float), boresight_sigma_rad=sig,
                   lever_m=cam - gnss, lever_camera_m=cam, lever_correction_m=dl,
                   lever_correction_sigma_m=dl_s, lever_correction_determinable=det,
                   mounting_given=True, notes=list(base.notes))


def _take(nav: NavigationInput, rows: np.ndarray) -> NavigationInput:
    def part(a):
        return None if a is None else np.asarray(a)[rows]
    return NavigationInput(nav.image_id[rows], nav.nav_llh[rows], nav.rph_rad[rows],
                           part(nav.time_s), part(nav.block), part(nav.strip))


def georef_cameras(nav: NavigationInput, camera: np.ndarray,
                   per_camera: Mapping[str, CalibrationParameters],
                   **kwargs) -> ExteriorOrientation:
    """Exterior orientation of every image of a rig, each with its head's parameters.

    Parameters
    ----------
    nav : NavigationInput
        The images (any order, any heads).
    camera : (N,) array_like of str
        The head of each image.
    per_camera : mapping of camera id to CalibrationParameters
        Each head's parameters (:func:`camera_parameters`).
    **kwargs
        :func:`.georef.georef`'s keywords (frame, crs, shifts, accuracies).

    Raises
    ------
    ValueError
        An image whose head has no parameters (naming it and one image).
    """
    camera = np.asarray(camera).astype(str)
    if camera.shape != (len(nav),):
        raise ValueError(f"camera: expected {len(nav)} ids, got shape {camera.shape}")
    unknown = sorted(set(np.unique(camera).tolist()) - set(per_camera))
    if unknown:
        first = nav.image_id[camera == unknown[0]][0]
        raise ValueError(f"camera {unknown[0]} (image {first}) has no calibration: the "
                         f"calibration's cameras are {', '.join(per_camera)}")
    n = len(nav)
    out = None
    notes: list[str] = []
    for cid in [c for c in per_camera if np.any(camera == c)]:
        rows = np.flatnonzero(camera == cid)
        eo = georef(_take(nav, rows), per_camera[cid], **kwargs)
        if out is None:
            out = ExteriorOrientation(
                np.asarray(nav.image_id).astype(str), np.full((n, 3), np.nan),
                np.full((n, 3), np.nan), np.full((n, 3), np.nan), np.full((n, 3), np.nan),
                eo.frame, eo.crs, eo.ltp_origin_deg, np.full(n, "", dtype=object), notes)
        for name in ("xyz_m", "opk_rad", "sigma_xyz_m", "sigma_opk_rad", "shift_id"):
            getattr(out, name)[rows] = getattr(eo, name)
        notes += [f"camera {cid}: {t}" for t in eo.notes if f"camera {cid}: {t}" not in notes]
    if out is None:  # no image
        return georef(nav, next(iter(per_camera.values())), **kwargs)
    out.shift_id = out.shift_id.astype(str)
    return out
