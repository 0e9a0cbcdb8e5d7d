"""The outlier threshold for any positive finite k (issue 12): no underflow of the normal tail.

References independent of the code under test: tables computed once with mpmath at 60
digits (the expressions are at each table; the tests need no mpmath), the defining
relation ``P(|z| < t)^m = P(|z| < k)`` evaluated forward with ``math.erfc``/``math.erf``,
the large-k asymptote ``t^2 - k^2 = 2 ln m - 2 ln(t/k)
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


def old_sidak(k: float, m: int) -> float:
    """The function before issue 12 (accurate only while 1 - cdf(k) keeps its digits)."""
    nd = NormalDist()
    alpha_one = 2.0 * (1.0 - nd.cdf(k))
    alpha_each = 1.0 - (1.0 - alpha_one) ** (1.0 / m)
    return nd.inv_cdf(1.0 - alpha_each / 2.0)


#: (k, t for m = 2, t for m = 6, t for m = 1000): the Sidak threshold ``t`` of ``m`` tests
#: at the level of one test at ``k`` sigmas, for k in ``np.geomspace(1e-3, 1e6, 45)`` and
#: 3, 9, 37, 38, 40, 100. Computed once with mpmath 1.3.0 at ``mp.dps = 60`` (its erfc has
#: no exponent range), rounded to the nearest float; the same at 90 digits agrees to 1e-59:
#:     kk = mp.mpf(k); q = mp.erfc(kk / mp.sqrt(2)); q_each = -mp.expm1(mp.log1p(-q) / m)
#:     t = mp.findroot(lambda t: mp.log(mp.erfc(t / mp.sqrt(2))) - mp.log(q_each),
#:                     mp.sqrt(kk**2 + 2 * mp.log(m)))
SIDAK_GOLDEN = [
    (0.001, 0.03540957231556405, 0.39146796996466987, 2.691733902311949),
    (0.0016015682644458355, 0.04481753562593872, 0.42534962005023336, 2.7143589041008758),
    (0.0025650209056800456, 0.05672938539822054, 0.462557659558274, 2.7384767343055088),
    (0.004108056080177276, 0.0718159196337593, 0.5035402650212273, 2.764313642654382),
    (0.006579332246575682, 0.09093215577166743, 0.548845300559788, 2.7921526177035116),
    (0.010537249727360731, 0.1151725202104975, 0.5991554649625096, 2.8223542220200253),
    (0.01687612475788148, 0.14594715197363714, 0.6553407219836977, 2.8553879009053755),
    (0.027028265839051636, 0.1850915989970833, 0.7185390564477079, 2.8918806310983833),
    (0.04328761281083059, 0.23503238177807964, 0.790285359568979, 2.932695414364753),
    (0.06932806692144527, 0.2990511038559713, 0.8727253022869511, 2.9790633759007514),
    (0.11103363181676379, 0.3817305113959298, 0.9689855073546241, 3.0328167540858546),
    (0.1778279410038923, 0.4897491229008617, 1.0838436772531592, 3.096821846415332),
    (0.2848035868435802, 0.6333628806055248, 1.2250006105551987, 3.1758317953386768),
    (0.45613238628902153, 0.8292683059604998, 1.40561726733369, 3.278280347211831),
    (0.7305271542664457, 1.106270265412725, 1.6496362692202196, 3.4203439654754018),
    (1.1699891065890664, 1.5165864853877182, 2.0034429661304127, 3.635873215936774),
    (1.873817422860385, 2.157625455998657, 2.561326216439754, 4.00169425264143),
    (3.001046517818875, 3.205950082350397, 3.509514270837936, 4.69285709379919),
    (4.806380863064394, 4.943217864202225, 5.1531512856087005, 6.0404477854944965),
    (7.697747057123719, 7.785855452941032, 7.9235573321429715, 8.536385185818292),
    (12.32846739442066, 12.384203473239115, 12.472039230111621, 12.873274307909476),
    (19.744882128159386, 19.779867086413788, 19.83519116327502, 20.090826657742035),
    (31.622776601683793, 31.644666425139413, 31.679330050961813, 31.840254870199473),
    (50.64603543891714, 50.659714373024464, 50.681387413424716, 50.78219226086293),
    (81.11308307896873, 81.12162677332451, 81.13516636605489, 81.19818754414942),
    (129.90813969063495, 129.91347493664895, 129.921930652749, 129.96129981758946),
    (208.05675382171717, 208.06008524743345, 208.06536532300206, 208.08995170912362),
    (333.21709412448234, 333.2191742661882, 333.2224711861879, 333.237823787917),
    (533.6699231206312, 533.6712219457538, 533.6732805283929, 533.6828667904106),
    (854.7088125592528, 854.7096235324085, 854.710908892873, 854.7168945084065),
    (1368.874509537082, 1368.8750158995556, 1368.875818464704, 1368.879555827894),
    (2192.345972483451, 2192.3462886502402, 2192.346789762651, 2192.3491233314307),
    (3511.1917342151346, 3511.1919316259164, 3511.1922445145797, 3511.1937015679046),
    (5623.413251903491, 5623.413375164422, 5623.413570528369, 5623.414480295216),
    (9006.280202112795, 9006.280279075443, 9006.280401058351, 9006.28096910591),
    (14424.172552410664, 14424.172600465217, 14424.172676629883, 14424.173031311973),
    (23101.297000831626, 23101.29703083631, 23101.297078392618, 23101.29729985186),
    (36998.304144069654, 36998.30416280422, 36998.3041924978, 36998.3043307743),
    (59255.30975545687, 59255.309767154504, 59255.30978569482, 59255.30987203301),
    (94901.42360424735, 94901.42361155122, 94901.42362312757, 94901.42367703609),
    (151991.10829529332, 151991.10829985377, 151991.10830708191, 151991.10834074175),
    (243424.1355236922, 243424.1355265397, 243424.13553105286, 243424.13555206967),
    (389860.370254908, 389860.37025668594, 389860.3702595039, 389860.3702726265),
    (624387.9965653644, 624387.9965664746, 624387.996568234, 624387.9965764277),
    (1000000.0, 1000000.0000006931, 1000000.0000017917, 1000000.0000069077),
    (3.0, 3.2049604558452605, 3.5085993084701927, 4.692153362173418),
    (9.0, 9.075787065491832, 9.194656061690669, 9.729491851967575),
    (37.0, 37.018715326832194, 37.04835907889187, 37.18609271268975),
    (38.0, 38.018223745586276, 38.04708984238623, 38.1812258590404),
    (40.0, 40.01731412676465, 40.04474105196566, 40.17221588247908),
    (100.0, 100.00693053875243, 100.01791419919815, 100.06904681455681),
]
SIDAK_CASES = [(k, m, t) for k, *ts in SIDAK_GOLDEN for m, t in zip((2, 6, 1000), ts)]


@pytest.mark.parametrize("k, m, want", SIDAK_CASES)
def test_against_mpmath_from_tiny_to_huge_k(k, m, want):
    assert sidak_threshold(k, m) == pytest.approx(want, rel=2e-15, abs=0)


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


#: (x, ln erfc(x)), computed once with mpmath 1.3.0 at ``mp.dps = 60`` (the same at 90
#: digits agrees to 1e-55), rounded to the nearest float: ``mp.log(mp.erfc(mp.mpf(x)))``.
LOG_ERFC_GOLDEN = [
    (0.0, 0.0),
    (1e-08, -1.1283791734617103e-08),
    (0.5, -0.7350111298370844),
    (1.0, -1.8496055099332482),
    (5.0, -27.200889545537436),
    (10.0, -102.87988902484489),
    (24.999999, -628.7919891341364),
    (25.0, -628.7920391740716),
    (25.000001, -628.792089214009),
    (40.0, -1604.2615566532736),
    (1000.0, -1000007.4801207219),
    (700000.0, -490000000014.0312),
    (1e+150, -9.999999999999999e+299),
]


@pytest.mark.parametrize("x, want", LOG_ERFC_GOLDEN)
def test_log_erfc_and_its_inverse(x, want):
    assert log_erfc(x) == pytest.approx(want, rel=2e-16, abs=2e-16), x
    if x > 0:
        assert inverse_log_erfc(want) == pytest.approx(x, rel=4e-16), x


def test_log_erfc_continuous_and_the_two_sided_tail():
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


#: (t, standard deviation of a standard normal truncated to [-t, t]), computed once with
#: mpmath 1.3.0 at ``mp.dps = 60``, rounded to the nearest float (the closed form
#: ``1 - t sqrt(2/pi) exp(-t^2/2) / erf(t/sqrt 2)`` of the variance agrees to 1e-49)::
#:     tt = mp.mpf(t)
#:     mp.sqrt(mp.quad(lambda z: z**2 * mp.exp(-z**2 / 2), [0, tt])
#:             / mp.quad(lambda z: mp.exp(-z**2 / 2), [0, tt]))
TRUNCATED_STD_GOLDEN = [
    (1e-06, 5.773502691895872e-07),
    (0.1, 0.05769654241546717),
    (0.7, 0.3910482640554892),
    (0.999999, 0.5395596280943037),
    (1.0, 0.539560093754897),
    (1.5, 0.7426468984393265),
    (3.5086, 0.9970232356335503),
    (8.0, 0.9999999999999596),
    (40.0, 1.0),
]


@pytest.mark.parametrize("t, want", TRUNCATED_STD_GOLDEN)
def test_truncated_normal_std(t, want):
    assert truncated_normal_std(t) == pytest.approx(want, rel=1e-14), t


def test_truncated_normal_std_of_a_tiny_core():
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
