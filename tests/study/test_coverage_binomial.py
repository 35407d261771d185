"""The binomial test beside each coverage cell (optcal.study.coverage.binomial_p), hand-computed."""
import math

import pytest

from optcal.study.coverage import binomial_p


def _pmf(k, n=23, p=0.95):
    return math.comb(n, k) * p ** k * (1 - p) ** (n - k)


def test_binomial_p_of_23_poses():
    # 20 of 23: the outcomes no more likely than 20 are 0..20 (P(23) = 0.307 > P(20) = 0.079)
    assert binomial_p(20, 23) == pytest.approx(1 - _pmf(21) - _pmf(22) - _pmf(23), rel=1e-12)
    assert binomial_p(20, 23) == pytest.approx(0.1051, abs=5e-4)
    assert binomial_p(23, 23) == pytest.approx(1 - _pmf(22), rel=1e-12)  # all inside: not evidence
    assert binomial_p(22, 23) == 1.0
    assert binomial_p(15, 23) < 1e-3
    assert _pmf(21) + _pmf(22) == pytest.approx(0.5875, abs=5e-4)  # a calibrated cell lands in 0.90-0.98
