"""The small statistics of core/stats.py against published table values."""

import math

import pytest

from dgcalib_gui.core.stats import chi2_critical, chi2_sf, normal_quantile, two_sided_critical


@pytest.mark.parametrize("x, dof, p", [
    # chi-square upper quantiles (NIST/SEMATECH e-Handbook, table 1.3.6.7.4)
    (11.345, 3, 0.01), (7.815, 3, 0.05), (6.635, 1, 0.01), (23.209, 10, 0.01),
    (135.807, 100, 0.01), (124.342, 100, 0.05),
])
def test_chi2_sf_matches_tables(x, dof, p):
    assert chi2_sf(x, dof) == pytest.approx(p, rel=2e-3)


def test_chi2_sf_closed_form_three_dof():
    # P(X > x) for 3 dof: erfc(sqrt(x/2)) + sqrt(2x/pi) exp(-x/2)
    for x in (0.1, 1.0, 4.0, 11.0, 30.0, 60.0):
        exact = math.erfc(math.sqrt(x / 2)) + math.sqrt(2 * x / math.pi) * math.exp(-x / 2)
        assert chi2_sf(x, 3) == pytest.approx(exact, rel=1e-10)


@pytest.mark.parametrize("p, dof", [(0.01, 3), (1e-6, 3), (0.5, 100), (0.05, 1)])
def test_chi2_critical_inverts_sf(p, dof):
    c = chi2_critical(p, dof)
    assert chi2_sf(c, dof) == pytest.approx(p, rel=1e-9)
    assert chi2_sf(c * (1 - 1e-6), dof) > p > chi2_sf(c * (1 + 1e-6), dof)


def test_normal_quantiles():
    assert normal_quantile(0.975) == pytest.approx(1.959964, abs=1e-6)
    assert two_sided_critical(0.01) == pytest.approx(2.575829, abs=1e-6)
