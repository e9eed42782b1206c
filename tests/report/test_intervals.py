import numpy as np
import pytest
from scipy import stats

from infantroll.report.intervals import (
    age_trend,
    bootstrap_difference,
    cochran_armitage,
    fisher_detectable_rise,
    fisher_p,
    fisher_power,
    models_to_exceed,
    trend_detectable_difference,
    trend_power,
    wilson,
)


def test_cochran_armitage_matches_the_textbook_statistic():
    # The committed study's successful models: 1/8, 3/8, 7/8, 15/16 at 1, 3, 6, 9 months.
    z, p = cochran_armitage([1, 3, 7, 15], [8, 8, 8, 16], [1, 3, 6, 9])
    k, n, s = np.array([1, 3, 7, 15]), np.array([8, 8, 8, 16]), np.array([1, 3, 6, 9.0])
    pbar = k.sum() / n.sum()
    t = (s * (k - n * pbar)).sum()
    var = pbar * (1 - pbar) * ((n * s * s).sum() - (n * s).sum() ** 2 / n.sum())
    assert z == pytest.approx(t / np.sqrt(var)) and z > 0
    assert p == pytest.approx(2 * stats.norm.sf(z)) and p < 1e-4
    assert np.isnan(cochran_armitage([0, 0], [8, 8], [1, 9])[1])  # nothing to test


def test_fisher_p_of_the_study_pairs():
    assert fisher_p(1, 8, 3, 8) == pytest.approx(0.5692, abs=1e-4)
    assert fisher_p(3, 8, 7, 8) == pytest.approx(0.1189, abs=1e-4)


def test_fisher_power_is_exact():
    # 0/8 against 8/8 is always rejected (p = 1.6e-4); equal shares rarely (size <= alpha).
    assert fisher_power(0.0, 8, 1.0, 8) == pytest.approx(1.0)
    assert fisher_power(0.5, 8, 0.5, 8) <= 0.05
    d = fisher_detectable_rise(0.0, 8, 8)
    assert d is not None
    assert fisher_power(0.0, 8, d, 8) >= 0.8 > fisher_power(0.0, 8, d - 0.01, 8)
    # From 7/8 no share up to 100 % gives 80 % power with 8 and 16 models.
    assert fisher_detectable_rise(7 / 8, 8, 16) is None


def test_trend_power_at_no_trend_is_the_test_size_and_grows_with_the_difference():
    ns, s = [8, 8, 8, 16], [1, 3, 6, 9]
    assert trend_power([0.5] * 4, ns, s) < 0.07
    d = trend_detectable_difference(0.5, ns, s)
    assert d is not None and 0.2 < d < 0.8
    rel = (np.array(s) - np.mean(s)) / 8
    assert trend_power(0.5 + d * rel, ns, s) >= 0.8


def test_age_trend_slope_and_its_interval():
    # Exactly linear per-model values (slope 0.5 per month) with a little spread per age.
    pairs = [(a, 0.5 * a + e) for a in (1.0, 3.0, 6.0, 9.0) for e in (-0.1, 0.0, 0.1)]
    t = age_trend(pairs)
    assert t is not None and t.slope == pytest.approx(0.5)
    assert t.low < 0.5 < t.high and t.low > 0.4 and t.rho > 0.9 and t.p_value < 1e-3
    # No relation to age: the interval spans zero.
    rng = np.random.default_rng(1)
    flat = age_trend([(a, float(v)) for a in (6.0, 9.0) for v in rng.normal(5, 1, 8)])
    assert flat is not None and flat.low < 0 < flat.high
    assert age_trend([(9.0, 1.0), (9.0, 2.0)]) is None  # one age: no trend


def test_difference_bootstrap_resamples_models_within_each_group():
    a = np.array([1.0, 1.0, 1.0, 1.0])
    b = np.array([0.0, 0.0, 2.0, 2.0])

    def diff(ia, ib):
        return float(a[ia].mean() - b[ib].mean())

    low, high = bootstrap_difference(len(a), len(b), diff, n_resamples=500)
    # a never varies; b's resampled mean runs from 0 to 2, so the difference from 1 to -1.
    assert -1.0 <= low < -0.4 and 0.4 < high <= 1.0
    same = bootstrap_difference(4, 4, lambda ia, ib: float(a[ia].mean() - a[ib].mean()))
    assert same == (0.0, 0.0)


def test_difference_bootstrap_needs_two_models_in_each_group():
    low, high = bootstrap_difference(1, 5, lambda ia, ib: 1.0)
    assert np.isnan(low) and np.isnan(high)


def test_models_to_exceed_is_the_smallest_all_successful_count_above_the_share():
    n = models_to_exceed(0.9)
    # Closed form: Wilson's lower bound of n/n is n / (n + z^2), above 0.9 once n > 9 z^2.
    z = stats.norm.ppf(0.975)
    assert n == int(np.floor(9 * z * z)) + 1 == 35
    assert wilson(n - 1, n - 1)[0] <= 0.9 < wilson(n, n)[0]
    with pytest.raises(ValueError, match="share must be in"):
        models_to_exceed(1.0)
