"""analysis.stats: the intervals against published values and their coverage."""

from __future__ import annotations

import math

import numpy as np
import pytest

from analysis import stats


def test_clopper_pearson_matches_the_beta_quantiles():
    iv = stats.share(0, 10)
    assert iv.lo == 0 and iv.hi == pytest.approx(1 - 0.025 ** 0.1, abs=1e-12)  # 0.3085
    iv = stats.share(5, 10)
    assert (iv.lo, iv.hi) == pytest.approx((0.187086, 0.812914), abs=1e-6)
    iv = stats.share(10, 10)
    assert iv.hi == 1 and iv.lo == pytest.approx(0.025 ** 0.1, abs=1e-12)
    # a fractional count (tie weights) lies between its neighbours
    assert stats.share(4, 10).lo < stats.share(4.5, 10).lo < stats.share(5, 10).lo


def test_wilson_and_newcombe_match_newcombe_1998():
    iv = stats.wilson(81, 263)  # Newcombe's example: 0.3080, [0.2553, 0.3662]
    assert (iv.lo, iv.hi) == pytest.approx((0.2553, 0.3662), abs=1e-4)
    d = stats.share_difference(56, 70, 48, 80)  # 0.2, [0.0524, 0.3339]
    assert d.estimate == pytest.approx(0.2)
    assert (d.lo, d.hi) == pytest.approx((0.0524, 0.3339), abs=1e-4)


def test_share_comparison_is_the_exact_conditional_test():
    # 30 OO against 10 XX of 100: OO's share of the 40 is 0.75, clearly above 1/2
    iv = stats.share_comparison(30, 10, 100)
    assert iv.estimate == pytest.approx(0.2) and iv.lo > 0
    q = stats.share(30, 40)
    assert iv.lo == pytest.approx((2 * q.lo - 1) * 0.4)
    # 6 against 4 of 10 cannot tell
    iv = stats.share_comparison(6, 4, 10)
    assert iv.lo < 0 < iv.hi


def test_median_interval_uses_the_binomial_order_statistics():
    x = np.arange(1.0, 11.0)  # n = 10: ranks 2 and 9 (coverage 97.9 %)
    iv = stats.median(x)
    assert (iv.estimate, iv.lo, iv.hi) == (5.5, 2.0, 9.0)
    assert not stats.median([1.0, 2.0, 3.0]).defined  # too few for 95 %


def test_kaplan_meier_median_counts_the_censored_runs():
    # 10 runs: 6 converge at 100..600 s, 4 never (censored at t_max = 12000 s)
    times = [100, 200, 300, 400, 500, 600, 12000, 12000, 12000, 12000]
    done = [True] * 6 + [False] * 4
    km = stats.km_median(times, done)
    assert (km.events, km.censored) == (6, 4)
    # the median over converged runs only (350 s) is what the full distribution is not
    assert km.median.estimate == 500.0
    assert km.median.lo <= 500 <= km.median.hi
    # more than half censored: the median lies beyond t_max
    km = stats.km_median(times, [True] * 4 + [False] * 6)
    assert math.isinf(km.median.estimate)
    assert stats.fmt_time(km, 12000) == "> 12000 s, 6 of 10 censored"
    # one event in 12 runs: not even the interval falls to S = 0.5 by the last time
    # followed, so the median is only known to lie beyond it
    km = stats.km_median([5000] + [12000] * 11, [True] + [False] * 11)
    assert math.isinf(km.median.estimate) and math.isinf(km.median.lo)
    assert stats.fmt_time(km) == "> 12000 s, 11 of 12 censored"


def test_ratio_estimator_covers_a_pooled_poisson_rate():
    rng = np.random.default_rng(1)
    rate, hits = 0.02, 0
    for _ in range(400):
        seconds = rng.uniform(200, 1000, size=10)
        events = rng.poisson(rate * seconds)
        iv = stats.ratio(events, seconds)
        hits += iv.lo <= rate <= iv.hi
    assert 0.90 <= hits / 400 <= 0.99


def test_ratio_of_ratios_and_of_means_are_centred_on_the_ratio():
    rng = np.random.default_rng(2)
    s1, s2 = np.full(50, 1000.0), np.full(50, 1000.0)
    iv = stats.ratio_of_ratios(rng.poisson(20, 50), s1, rng.poisson(10, 50), s2)
    assert iv.lo < 2 < iv.hi and iv.lo > 1.5
    iv = stats.ratio_of_means(rng.normal(3, 0.3, 40), rng.normal(2, 0.2, 40))
    assert iv.lo < 1.5 < iv.hi


def test_slope_and_aft_slope_find_the_sign_of_a_trend():
    rng = np.random.default_rng(3)
    x = np.repeat([0.2, 0.3, 0.4], 30)
    assert stats.slope(x, 2 * x + rng.normal(0, 0.05, len(x))).lo > 0
    # times falling with log10 P_s, some censored at 4000 s
    p_s = np.repeat([0.0003, 0.0006, 0.001, 0.002], 30)
    t = 1000 * (p_s / 0.001) ** -0.8 * rng.weibull(3, len(p_s))
    done = t < 4000
    iv = stats.aft_slope(np.minimum(t, 4000), done, np.log10(p_s))
    assert iv.hi < 0 and iv.lo < -0.8 < iv.hi
    assert not stats.aft_slope(t, np.zeros(len(t), bool), np.log10(p_s)).defined
