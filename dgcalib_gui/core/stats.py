"""Small statistics without scipy: chi-square tail, normal tails and quantiles, a median.

The two-sided normal tail ``Q(k) = P(|Z| > k) = erfc(k / sqrt(2))`` and its inverse
are computed in log space (:func:`log_erfc`, :func:`inverse_log_erfc`), so they hold
for any ``k`` a float can hold: ``1 - NormalDist().cdf(k)`` has only absolute
precision (``6e-16`` at ``k = 8``, wrong by 10 % there, and 0 from ``k = 8.3``), and
``erfc`` itself underflows beyond ``k = 38``. Beyond ``x = 25`` (``erfc(x) < 1e-273``)
``log erfc(x) = -x^2 - log(x sqrt(pi)) + log S(x)`` with the asymptotic series of
the Mills ratio ``S(x) = sum_n (-1)^n (2n-1)!! / (2x^2)^n`` (its terms fall below
``1e-17`` after at most 7 terms there; the error of a truncated alternating series
is below its first omitted term); below it ``math.erfc``, correctly rounded to
within an ulp in glibc. The inverse is Newton's method on the concave
``log erfc`` (or ``log erf`` near zero), which converges monotonically.
"""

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
    """``z`` with ``P(|Z| > z) = alpha`` for a standard normal ``Z`` (``0 < alpha < 1``).

    From the lower quantile ``-Phi^-1(alpha / 2)``, accurate for tiny ``alpha`` too
    (``Phi^-1(1 - alpha / 2)`` rounds ``1 - alpha / 2`` to 1 below ``alpha = 1e-16``).
    """
    a = float(alpha)
    if not 0.0 < a < 1.0:
        raise ValueError(f"alpha must be between 0 and 1 (exclusive), got {alpha!r}")
    return -_NORMAL.inv_cdf(a / 2.0)


_LOG_SQRT_PI = 0.5 * math.log(math.pi)
_TWO_OVER_SQRT_PI = 2.0 / math.sqrt(math.pi)
#: Above this ``x`` :func:`log_erfc` uses the asymptotic series (``erfc(25) = 8e-274``).
_ASYMPTOTIC_FROM = 25.0


def _log_mills_series(x: float) -> float:
    """``log S(x)``, ``S(x) = x sqrt(pi) exp(x^2) erfc(x) = sum (-1)^n (2n-1)!!/(2x^2)^n``."""
    u = 1.0 / (2.0 * x * x)
    total, term, n = 1.0, 1.0, 0
    while abs(term) > 1e-17 and n < 60:
        n += 1
        term *= -(2 * n - 1) * u
        total += term
    return math.log(total)


def log_erfcx(x: float) -> float:
    """``log(exp(x^2) erfc(x))`` (``x >= 0`` gives ``log`` of the scaled complement)."""
    x = float(x)
    if x >= _ASYMPTOTIC_FROM:
        return _log_mills_series(x) - math.log(x) - _LOG_SQRT_PI
    return math.log(math.erfc(x)) + x * x


def log_erfc(x: float) -> float:
    """``log erfc(x)`` for every finite ``x``, without underflow."""
    x = float(x)
    if x >= _ASYMPTOTIC_FROM:
        return log_erfcx(x) - x * x
    return math.log(math.erfc(x))


def _newton(f, start: float) -> float:
    """Root of the concave increasing/decreasing ``f`` (``f(y) -> (value, slope)``) by
    Newton from ``start``; stops when the step is a few ulps."""
    y = start
    for _ in range(100):
        value, slope = f(y)
        if slope == 0.0 or not math.isfinite(value):
            break
        step = value / slope
        y_new = max(y - step, 0.0)
        if abs(y_new - y) <= 4.0 * math.ulp(y_new) or y_new == y:
            return y_new
        y = y_new
    return y


def inverse_log_erfc(log_q: float) -> float:
    """``x >= 0`` with ``log erfc(x) = log_q`` (``log_q <= log 1 = 0``)."""
    log_q = float(log_q)
    if not log_q <= 0.0:
        raise ValueError(f"log erfc(x) of x >= 0 is at most 0, got {log_q!r}")
    if log_q == 0.0:
        return 0.0
    if log_q > -700.0:  # start from the normal quantile (good to a few ulps)
        start = -_NORMAL.inv_cdf(math.exp(log_q) / 2.0) / math.sqrt(2.0)
    else:  # x^2 = -log_q - log(x sqrt(pi)) + log S(x)
        start = math.sqrt(-log_q)
        for _ in range(3):
            start = math.sqrt(-log_q - math.log(start) - _LOG_SQRT_PI)

    def f(y: float) -> tuple[float, float]:
        # d/dy log erfc(y) = -2/sqrt(pi) exp(-y^2) / erfc(y) = -2/sqrt(pi) / erfcx(y)
        return log_erfc(y) - log_q, -_TWO_OVER_SQRT_PI * math.exp(-log_erfcx(y))

    return _newton(f, start)


def inverse_log_erf(log_p: float) -> float:
    """``x >= 0`` with ``log erf(x) = log_p`` (``log_p <= 0``; for small ``x``)."""
    log_p = float(log_p)
    if not log_p <= 0.0:
        raise ValueError(f"log erf(x) is at most 0, got {log_p!r}")
    p = math.exp(log_p)
    start = (p / _TWO_OVER_SQRT_PI if p < 1e-8
             else _NORMAL.inv_cdf(min(0.5 + p / 2.0, 1.0 - 1e-16)) / math.sqrt(2.0))

    def f(y: float) -> tuple[float, float]:
        e = math.erf(y)
        if e <= 0.0:
            return -math.inf, math.inf
        return math.log(e) - log_p, _TWO_OVER_SQRT_PI * math.exp(-y * y) / e

    return _newton(f, max(start, 5e-324))


def log_normal_two_sided_tail(k: float) -> float:
    """``log P(|Z| > k)`` for a standard normal ``Z`` and ``k >= 0``."""
    return log_erfc(float(k) / math.sqrt(2.0))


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
