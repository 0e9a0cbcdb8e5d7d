"""The boresight's drift in time per block (a linear trend of each angle).

Moved out of :mod:`.system` (which imports it back), unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .rotations import wrap_rad
from .stats import t_critical

ALPHA = 0.01


@dataclass
class DriftEstimate:
    block: str
    value_deg_per_h: np.ndarray     # (3,)
    sigma_deg_per_h: np.ndarray     # (3,)
    significant: np.ndarray         # (3,) bool
    duration_h: float



def boresight_drift(per_image_rad: np.ndarray, block_angles_rad: np.ndarray,
                    time_s: np.ndarray, used: np.ndarray, block_index: np.ndarray,
                    block_ids: list[str], alpha: float = ALPHA) -> list[DriftEstimate]:
    """Linear trend in time of each per-image angle, per block (degrees per hour).

    The slope of ``e_i - e_block`` (wrapped) against ``t_i - mean(t)`` by least
    squares; its sigma from the residual scatter with ``m - 2`` degrees of freedom
    (``m`` images in the block); significant when ``|slope| > t_(m-2) sigma`` with
    ``t_(m-2)`` Student's two-sided critical value at ``alpha``
    (:func:`.stats.t_critical`): with normal residuals ``slope / sigma`` is ``t`` with
    ``m - 2`` dof, so the false-alarm rate is ``alpha`` exactly (the normal ``z`` gave
    1.6 % at 30 images and 3.3 % at 10 for a 1 % level).
    """
    out = []
    for b, bid in enumerate(block_ids):
        m = used & (block_index == b) & np.isfinite(time_s)
        if m.sum() < 3:
            continue
        t = (time_s[m] - time_s[m].mean()) / 3600.0
        sxx = float(np.sum(t * t))
        if sxx <= 0:
            continue
        y = np.degrees(wrap_rad(per_image_rad[m] - block_angles_rad[b]))
        slope = (t @ (y - y.mean(axis=0))) / sxx
        res = y - y.mean(axis=0) - np.outer(t, slope)
        dof = int(m.sum()) - 2
        s = np.sqrt(np.sum(res**2, axis=0) / dof)
        sigma = s / math.sqrt(sxx)
        critical = t_critical(alpha, dof)
        out.append(DriftEstimate(bid, slope, sigma, np.abs(slope) > critical * sigma,
                                 float(t.max() - t.min())))
    return out
