"""Small statistics without scipy: chi-square tail, normal quantiles, a median."""

from __future__ import annotations

import math
from statistics import NormalDist

import numpy as np

_NORMAL = NormalDist()


def median_columns(values):
    """``np.median(values, axis=0)`` of an (N, ...) array, N > 0, the way numpy computes it.

    The middle order statistics from one ``np.partition`` and their mean, as
    numpy's median does; without its NaN check, which imports ``numpy.ma``
    (about 20 ms) on first use. Arrays with NaN go to ``np.median``.
    """
    values = np.asarray(values, dtype=float)
    if not np.isfinite(values).all():
        return np.median(values, axis=0)
    n = values.shape[0]
    half = n // 2
    kth = [half - 1, half] if n % 2 == 0 else [half]
    part = np.partition(values, kth, axis=0)
    return np.mean(part[kth[0] : half + 1], axis=0)


def normal_quantile(p: float) -> float:
    """Quantile of the standard normal distribution."""
    return _NORMAL.inv_cdf(p)


def two_sided_critical(alpha: float) -> float:
    """``z`` with ``P(|Z| > z) = alpha`` for a standard normal ``Z``."""
    return _NORMAL.inv_cdf(1.0 - alpha / 2.0)


def _gamma_p_series(a: float, x: float) -> float:
    term = 1.0 / a
    total = term
    ap = a
    for _ in range(10000):
        ap += 1.0
        term *= x / ap
        total += term
        if abs(term) < abs(total) * 1e-16:
            break
    return total * math.exp(-x + a * math.log(x) - math.lgamma(a))


def _gamma_q_fraction(a: float, x: float) -> float:
    # Lentz's continued fraction for the upper incomplete gamma (Numerical Recipes 6.2).
    tiny = 1e-300
    b = x + 1.0 - a
    c = 1.0 / tiny
    d = 1.0 / b
    h = d
    for i in range(1, 10000):
        an = -i * (i - a)
        b += 2.0
        d = an * d + b
        d = tiny if abs(d) < tiny else d
        c = b + an / c
        c = tiny if abs(c) < tiny else c
        d = 1.0 / d
        delta = d * c
        h *= delta
        if abs(delta - 1.0) < 1e-16:
            break
    return math.exp(-x + a * math.log(x) - math.lgamma(a)) * h


def chi2_critical(p: float, dof: int) -> float:
    """``x`` with ``chi2_sf(x, dof) = p`` (``0 < p < 1``), by bisection to 1e-12 relative."""
    lo, hi = 0.0, float(dof) + 10.0
    while chi2_sf(hi, dof) > p:
        lo, hi = hi, 2.0 * hi
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if chi2_sf(mid, dof) > p:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-12 * hi:
            break
    return 0.5 * (lo + hi)


def chi2_sf(x: float, dof: int) -> float:
    """``P(X > x)`` for ``X`` chi-square with ``dof`` degrees of freedom."""
    if dof <= 0:
        return 1.0
    if x <= 0.0:
        return 1.0
    a, y = dof / 2.0, x / 2.0
    if y < a + 1.0:
        return max(0.0, 1.0 - _gamma_p_series(a, y))
    return min(1.0, _gamma_q_fraction(a, y))
