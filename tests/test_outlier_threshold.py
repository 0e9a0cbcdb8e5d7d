"""The outlier threshold for any positive finite k (issue 12): no underflow of the normal tail.

References independent of the code under test: mpmath at 60 digits (its erfc has no
exponent range), the defining relation ``P(|z| < t)^m = P(|z| < k)`` evaluated forward
with ``math.erfc``/``math.erf``, the large-k asymptote ``t^2 - k^2 = 2 ln m - 2 ln(t/k)
+ O(k^-4)``, and ``statistics.NormalDist`` where it is accurate.
"""

import json
import math
from statistics import NormalDist

import numpy as np
import pytest
from conftest import sample_project

from dgcalib_gui.cli import main
from dgcalib_gui.core.outliers import flag_outliers, sidak_threshold, truncated_normal_std
from dgcalib_gui.core.stats import (
    inverse_log_erfc,
    log_erfc,
    log_normal_two_sided_tail,
    two_sided_critical,
)

K_GRID = list(np.geomspace(1e-3, 1e6, 45)) + [3.0, 9.0, 37.0, 38.0, 40.0, 100.0]


def old_sidak(k: float, m: int) -> float:
    """The function before issue 12 (accurate only while 1 - cdf(k) keeps its digits)."""
    nd = NormalDist()
    alpha_one = 2.0 * (1.0 - nd.cdf(k))
    alpha_each = 1.0 - (1.0 - alpha_one) ** (1.0 / m)
    return nd.inv_cdf(1.0 - alpha_each / 2.0)


def test_against_mpmath_from_tiny_to_huge_k():
    mp = pytest.importorskip("mpmath")
    mp.mp.dps = 60
    for k in K_GRID:
        for m in (2, 6, 1000):
            kk = mp.mpf(float(k))
            q = mp.erfc(kk / mp.sqrt(2))
            q_each = -mp.expm1(mp.log1p(-q) / m)
            t = mp.findroot(lambda t, q_each=q_each: mp.log(mp.erfc(t / mp.sqrt(2)))
                            - mp.log(q_each),
                            mp.sqrt(kk**2 + 2 * mp.log(m)))
            assert sidak_threshold(k, m) == pytest.approx(float(t), rel=2e-15, abs=0), (k, m)


@pytest.mark.parametrize("m", [2, 6, 50])
def test_defining_relation_forward(m):
    # P(|z| > t) of each test from P(|z| > k): 1 - (1 - Q(t))^m = Q(k), Q = erfc(x/sqrt 2)
    for k in np.linspace(0.05, 37.0, 120):
        t = sidak_threshold(k, m)
        q_t, q_k = math.erfc(t / math.sqrt(2)), math.erfc(k / math.sqrt(2))
        assert -math.expm1(m * math.log1p(-q_t)) == pytest.approx(q_k, rel=1e-11)
    # near zero the centre is small: erf(t/sqrt 2)^m = erf(k/sqrt 2)
    for k in (1e-12, 1e-6, 1e-3, 0.02):
        t = sidak_threshold(k, m)
        assert math.erf(t / math.sqrt(2)) ** m == pytest.approx(math.erf(k / math.sqrt(2)),
                                                                 rel=1e-12)


@pytest.mark.parametrize("m", [2, 6, 1000])
def test_large_k_asymptote(m):
    for k in (1e2, 1e3, 1e4, 1e5, 1e6):
        t = sidak_threshold(k, m)
        lhs = (t - k) * (t + k)
        rhs = 2 * math.log(m) - 2 * math.log(t / k)
        assert lhs == pytest.approx(rhs, abs=1e-6 + 1e-15 * t * t), k
        assert t > k


def test_ordinary_k_unchanged_and_better_where_the_old_one_lost_digits():
    assert sidak_threshold(3.0, 6) == pytest.approx(3.5085993084702, abs=1e-12)
    for k in np.linspace(0.5, 4.0, 36):
        for m in (2, 6):
            assert sidak_threshold(k, m) == pytest.approx(old_sidak(k, m), abs=1e-12)
    nd = NormalDist()
    for k in np.linspace(4.0, 30.0, 27):   # NormalDist's lower quantile keeps its digits
        for m in (2, 6):
            q_each = -math.expm1(math.log1p(-math.erfc(k / math.sqrt(2))) / m)
            want = -nd.inv_cdf(q_each / 2)
            assert sidak_threshold(k, m) == pytest.approx(want, rel=1e-13)
    # the old function was off by 0.008 at k = 8 (1 - cdf(8) has one significant digit)
    assert abs(old_sidak(8.0, 6) - sidak_threshold(8.0, 6)) > 5e-3


def test_monotone_and_at_least_k():
    ks = np.geomspace(1e-3, 1e6, 3000)
    for m in (1, 2, 6, 1000):
        t = np.array([sidak_threshold(k, m) for k in ks])
        assert np.all(t >= ks)
        assert np.all(np.diff(t) > 0)
        if m == 1:
            assert np.array_equal(t, ks)
    # in m too: more tests, a higher per-value threshold
    assert sidak_threshold(5.0, 2) < sidak_threshold(5.0, 6) < sidak_threshold(5.0, 100)


@pytest.mark.parametrize("k", [0, 0.0, -1, -1e-300, math.nan, math.inf, -math.inf, True,
                               "3", None, 10**400])
def test_bad_k_is_a_value_error(k):
    with pytest.raises(ValueError, match="positive finite"):
        sidak_threshold(k, 6)


def test_log_erfc_and_its_inverse():
    mp = pytest.importorskip("mpmath")
    mp.mp.dps = 40
    for x in (0.0, 1e-8, 0.5, 1.0, 5.0, 10.0, 24.999999, 25.0, 25.000001, 40.0, 1e3, 7e5,
              1e150):
        want = float(mp.log(mp.erfc(mp.mpf(x))))
        assert log_erfc(x) == pytest.approx(want, rel=2e-16, abs=2e-16), x
        if x > 0:
            assert inverse_log_erfc(want) == pytest.approx(x, rel=4e-16), x
    # continuous where the series takes over
    assert log_erfc(25.0 - 1e-13) == pytest.approx(log_erfc(25.0), rel=1e-14)
    assert log_normal_two_sided_tail(3.0) == pytest.approx(math.log(0.0026997960632601866),
                                                           rel=1e-14)


def test_two_sided_critical_for_tiny_alpha():
    assert two_sided_critical(0.01) == pytest.approx(2.5758293035489, abs=1e-12)
    for alpha in (1e-10, 1e-20, 1e-100, 1e-300):
        z = two_sided_critical(alpha)
        assert math.erfc(z / math.sqrt(2)) == pytest.approx(alpha, rel=1e-12)
    for bad in (0.0, 1.0, -0.1, 2.0, math.nan):
        with pytest.raises(ValueError, match="alpha"):
            two_sided_critical(bad)


def test_truncated_normal_std():
    mp = pytest.importorskip("mpmath")
    mp.mp.dps = 30
    for t in (1e-6, 0.1, 0.7, 0.999999, 1.0, 1.5, 3.5086, 8.0, 40.0):
        tt = mp.mpf(t)
        var = (mp.quad(lambda z: z**2 * mp.exp(-z**2 / 2), [0, tt])
               / mp.quad(lambda z: mp.exp(-z**2 / 2), [0, tt]))
        assert truncated_normal_std(t) == pytest.approx(float(mp.sqrt(var)), rel=1e-14), t
    # a uniform-like core for small t: std t / sqrt(3)
    assert truncated_normal_std(1e-9) == pytest.approx(1e-9 / math.sqrt(3), rel=1e-15)


def test_flag_outliers_with_large_and_small_k():
    rng = np.random.default_rng(3)
    n = 60
    values = rng.normal(0.0, 1.0, (n, 6))
    values[7, 2] += 30.0               # a 30-sigma error (after the strip median)
    group = np.repeat(np.arange(3), n // 3)
    cand = np.ones(n, bool)
    for k, flagged_7 in ((9.0, True), (20.0, True), (50.0, False), (1e6, False)):
        res = flag_outliers(values, group, 3, cand, k=k)
        assert res.threshold == pytest.approx(sidak_threshold(k, 6), rel=1e-15)
        assert bool(res.flagged[7]) is flagged_7, k
        assert np.isfinite(res.scale).all() and np.isfinite(res.normalised).all()
        assert res.flagged.sum() == int(flagged_7)
    tiny = flag_outliers(values, group, 3, cand, k=1e-3)   # everything is an outlier
    assert np.isfinite(tiny.scale).all() and tiny.flagged.all()


def test_cli_k_beyond_the_old_limit(tmp_path, capsys):
    out = tmp_path / "c.json"
    assert main(["calibrate", str(sample_project("oeepe_c1_5000")), "-o", str(out),
                 "--k", "12"]) == 0
    text = out.read_text()
    calib = json.loads(text, parse_constant=lambda c: pytest.fail(f"{c} in the file"))
    assert calib["outliers"]["k"] == 12.0
    # t^2 = 144 + 2 ln 6 - 2 ln(t / 12): t = 12.1474
    assert calib["outliers"]["threshold"] == round(sidak_threshold(12.0, 6), 4) == 12.1474
