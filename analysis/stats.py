"""Intervals and tests that respect the sample size, for the claims, the report and the summary.

Every function returns an :class:`Interval` (estimate, lower and upper bound, sample size)
at a confidence ``level``. The methods:

- a share: exact Clopper-Pearson interval (beta quantiles; fractional counts allowed, as
  the class weights of docs/model.md §7.5 are halves under ties);
- a difference of two independent shares: Newcombe's hybrid score interval (method 10,
  from the two Wilson intervals);
- a mean: Student t; a difference of two means: Welch;
- a ratio of sums over the same units (a pooled rate: events / exposure, or events of
  one kind over another in the same runs): the ratio estimator with its linearised
  variance, on the log scale, Student t on the units;
- a median: the exact distribution-free order-statistic interval;
- a median of times censored at t_max (runs that stop without converging): Kaplan-Meier
  (lifelines), with the log-log pointwise interval read at 0.5;
- a slope: least squares (mean response) with its t interval; a slope of censored times:
  a Weibull accelerated-failure-time model (lifelines), on the log-time scale.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

LEVEL = 0.95
NAN = float("nan")


@dataclass(frozen=True)
class Interval:
    """An estimate with its interval, and how many units (runs, blocks) it rests on."""

    estimate: float
    lo: float
    hi: float
    n: float

    @property
    def defined(self) -> bool:
        return not (math.isnan(self.lo) or math.isnan(self.hi))


UNDEFINED = Interval(NAN, NAN, NAN, 0)


def _z(level: float) -> float:
    return float(stats.norm.ppf(0.5 + level / 2))


# ---------------------------------------------------------------------------------------
# shares
# ---------------------------------------------------------------------------------------
def share(x: float, n: float, level: float = LEVEL) -> Interval:
    """Clopper-Pearson interval of the share ``x / n`` (``x`` may be fractional)."""
    if n <= 0:
        return Interval(NAN, NAN, NAN, 0)
    x = min(max(float(x), 0.0), float(n))
    a = 1.0 - level
    lo = 0.0 if x <= 0 else float(stats.beta.ppf(a / 2, x, n - x + 1))
    hi = 1.0 if x >= n else float(stats.beta.ppf(1 - a / 2, x + 1, n - x))
    return Interval(x / n, lo, hi, n)


def wilson(x: float, n: float, level: float = LEVEL) -> Interval:
    """Wilson score interval of the share ``x / n``."""
    if n <= 0:
        return Interval(NAN, NAN, NAN, 0)
    z = _z(level)
    p = x / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    # (rounding must not put the bounds on the wrong side of the estimate at 0 and 1)
    return Interval(p, min(p, max(0.0, centre - half)), max(p, min(1.0, centre + half)), n)


def share_difference(x1: float, n1: float, x2: float, n2: float,
                     level: float = LEVEL) -> Interval:
    """Newcombe's hybrid score interval of ``x1 / n1 - x2 / n2`` (independent samples)."""
    if n1 <= 0 or n2 <= 0:
        return Interval(NAN, NAN, NAN, 0)
    a, b = wilson(x1, n1, level), wilson(x2, n2, level)
    d = a.estimate - b.estimate
    lo = d - math.sqrt((a.estimate - a.lo) ** 2 + (b.hi - b.estimate) ** 2)
    hi = d + math.sqrt((a.hi - a.estimate) ** 2 + (b.estimate - b.lo) ** 2)
    return Interval(d, lo, hi, n1 + n2)


def share_comparison(x_i: float, x_j: float, n: float, level: float = LEVEL) -> Interval:
    """Two shares of one multinomial sample of ``n`` (e.g. OO against XX): ``p_i - p_j``.

    Exact and conditional: among the units in class i or j, the share of i has a
    Clopper-Pearson interval ``[q_lo, q_hi]``; ``p_i > p_j`` exactly when that share
    exceeds 1/2. The interval returned is ``(2 q - 1) (x_i + x_j) / n``.
    """
    m = x_i + x_j
    if n <= 0 or m <= 0:
        return Interval((x_i - x_j) / n if n > 0 else NAN, NAN, NAN, n)
    q = share(x_i, m, level)
    return Interval((x_i - x_j) / n, (2 * q.lo - 1) * m / n, (2 * q.hi - 1) * m / n, n)


# ---------------------------------------------------------------------------------------
# means, ratios, medians
# ---------------------------------------------------------------------------------------
def _clean(values) -> np.ndarray:
    a = np.asarray(values, dtype=float)
    return a[np.isfinite(a)]


def mean(values, level: float = LEVEL) -> Interval:
    """Student-t interval of the mean."""
    a = _clean(values)
    n = len(a)
    if n == 0:
        return UNDEFINED
    m = float(a.mean())
    if n < 2:
        return Interval(m, NAN, NAN, n)
    half = float(stats.t.ppf(0.5 + level / 2, n - 1)) * float(a.std(ddof=1)) / math.sqrt(n)
    return Interval(m, m - half, m + half, n)


def mean_difference(x, y, level: float = LEVEL) -> Interval:
    """Welch interval of ``mean(x) - mean(y)`` (independent samples)."""
    a, b = _clean(x), _clean(y)
    if len(a) < 2 or len(b) < 2:
        d = float(a.mean() - b.mean()) if len(a) and len(b) else NAN
        return Interval(d, NAN, NAN, len(a) + len(b))
    va, vb = a.var(ddof=1) / len(a), b.var(ddof=1) / len(b)
    d = float(a.mean() - b.mean())
    se = math.sqrt(va + vb)
    if se == 0:
        return Interval(d, d, d, len(a) + len(b))
    df = (va + vb) ** 2 / (va ** 2 / (len(a) - 1) + vb ** 2 / (len(b) - 1))
    half = float(stats.t.ppf(0.5 + level / 2, df)) * se
    return Interval(d, d - half, d + half, len(a) + len(b))


def _ratio_log_se(num: np.ndarray, den: np.ndarray) -> tuple[float, float]:
    """The ratio estimator sum(num) / sum(den) and the standard error of its log."""
    q = num.sum() / den.sum()
    n = len(num)
    resid = num - q * den
    se_q = math.sqrt((resid ** 2).sum() / (n * (n - 1))) / den.mean()
    return float(q), se_q / q


def ratio(num, den, level: float = LEVEL) -> Interval:
    """Interval of ``sum(num) / sum(den)`` over units (runs): a pooled rate when ``den`` is
    exposure time, or the ratio of two kinds of events in the same runs. Log scale,
    Student t with n - 1 degrees of freedom; no event at all gives [0, Poisson upper]."""
    num, den = np.asarray(num, dtype=float), np.asarray(den, dtype=float)
    keep = np.isfinite(num) & np.isfinite(den)
    num, den = num[keep], den[keep]
    n = len(num)
    if n == 0 or den.sum() <= 0:
        return UNDEFINED
    if num.sum() <= 0:
        return Interval(0.0, 0.0, float(stats.chi2.ppf(level, 2)) / 2 / den.sum(), n)
    if n < 2:
        return Interval(float(num.sum() / den.sum()), NAN, NAN, n)
    q, se = _ratio_log_se(num, den)
    k = float(stats.t.ppf(0.5 + level / 2, n - 1))
    return Interval(q, q * math.exp(-k * se), q * math.exp(k * se), n)


def ratio_of_ratios(num1, den1, num2, den2, level: float = LEVEL) -> Interval:
    """``(sum(num1) / sum(den1)) / (sum(num2) / sum(den2))`` for two independent groups of
    units (e.g. a rate at two values of P_s); log scale, t with min(n1, n2) - 1 df."""
    a = [np.asarray(v, dtype=float) for v in (num1, den1, num2, den2)]
    n1, n2 = len(a[0]), len(a[2])
    if n1 < 2 or n2 < 2 or a[1].sum() <= 0 or a[3].sum() <= 0:
        return Interval(NAN, NAN, NAN, n1 + n2)
    if a[0].sum() <= 0 or a[2].sum() <= 0:
        return Interval(NAN, NAN, NAN, n1 + n2)
    q1, s1 = _ratio_log_se(a[0], a[1])
    q2, s2 = _ratio_log_se(a[2], a[3])
    r = q1 / q2
    k = float(stats.t.ppf(0.5 + level / 2, min(n1, n2) - 1)) * math.sqrt(s1 ** 2 + s2 ** 2)
    return Interval(r, r * math.exp(-k), r * math.exp(k), n1 + n2)


def ratio_of_means(x, y, level: float = LEVEL) -> Interval:
    """``mean(x) / mean(y)`` for independent samples of positive values (log scale, delta
    method, Welch degrees of freedom)."""
    a, b = _clean(x), _clean(y)
    if len(a) < 2 or len(b) < 2 or a.mean() <= 0 or b.mean() <= 0:
        r = float(a.mean() / b.mean()) if len(a) and len(b) and b.mean() > 0 else NAN
        return Interval(r, NAN, NAN, len(a) + len(b))
    va = a.var(ddof=1) / (len(a) * a.mean() ** 2)
    vb = b.var(ddof=1) / (len(b) * b.mean() ** 2)
    r = float(a.mean() / b.mean())
    if va + vb == 0:
        return Interval(r, r, r, len(a) + len(b))
    df = (va + vb) ** 2 / (va ** 2 / (len(a) - 1) + vb ** 2 / (len(b) - 1))
    k = float(stats.t.ppf(0.5 + level / 2, df)) * math.sqrt(va + vb)
    return Interval(r, r * math.exp(-k), r * math.exp(k), len(a) + len(b))


def median(values, level: float = LEVEL) -> Interval:
    """Exact distribution-free interval of the median from order statistics: ranks
    ``l`` and ``n - l + 1`` with ``P(l <= Bin(n, 1/2) < n - l + 1) >= level``."""
    a = np.sort(_clean(values))
    n = len(a)
    if n == 0:
        return UNDEFINED
    m = float(np.median(a))
    rank = int(stats.binom.ppf((1 - level) / 2, n, 0.5))  # smallest l: P(B <= l) >= a/2
    if rank < 1:
        return Interval(m, NAN, NAN, n)
    return Interval(m, float(a[rank - 1]), float(a[n - rank]), n)


@dataclass(frozen=True)
class Survival:
    """A Kaplan-Meier median of times censored at the end of the runs."""

    median: Interval   # inf when half the runs or more never had the event
    events: int
    censored: int
    last: float = math.nan  # the last time followed (the largest duration)

    @property
    def n(self) -> int:
        return self.events + self.censored


def km_median(durations, observed, level: float = LEVEL) -> Survival:
    """Kaplan-Meier median of ``durations`` (event time, or the censoring time where
    ``observed`` is false), with lifelines' log-log interval read at S = 0.5. The
    bounds are inf where the interval's curve never falls to 0.5."""
    d = np.asarray(durations, dtype=float)
    e = np.asarray(observed, dtype=bool)
    keep = np.isfinite(d)
    d, e = d[keep], e[keep]
    n_events, n_cens = int(e.sum()), int((~e).sum())
    if len(d) == 0:
        return Survival(UNDEFINED, 0, 0)
    if n_events == 0:
        return Survival(Interval(math.inf, float(d.min()), math.inf, len(d)), 0, n_cens,
                        float(d.max()))
    from lifelines import KaplanMeierFitter
    from lifelines.utils import median_survival_times

    kmf = KaplanMeierFitter(alpha=1 - level)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        kmf.fit(d, e)
        ci = median_survival_times(kmf.confidence_interval_)
    lo, hi = (float(v) for v in ci.iloc[0])
    return Survival(Interval(float(kmf.median_survival_time_), lo, hi, len(d)), n_events,
                    n_cens, float(d.max()))


# ---------------------------------------------------------------------------------------
# slopes and tests
# ---------------------------------------------------------------------------------------
def slope(x, y, level: float = LEVEL) -> Interval:
    """Least-squares slope of ``y`` on ``x`` (the mean response) with its t interval."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    keep = np.isfinite(x) & np.isfinite(y)
    x, y = x[keep], y[keep]
    if len(x) < 3 or np.ptp(x) == 0:
        return Interval(NAN, NAN, NAN, len(x))
    fit = stats.linregress(x, y)
    half = float(stats.t.ppf(0.5 + level / 2, len(x) - 2)) * float(fit.stderr)
    return Interval(float(fit.slope), fit.slope - half, fit.slope + half, len(x))


MIN_EVENTS = 5


def aft_slope(durations, observed, x, level: float = LEVEL) -> Interval:
    """Slope of log10(time) on ``x`` in a Weibull accelerated-failure-time model of times
    censored at the end of the runs (lifelines); undefined with fewer than 5 events."""
    d = np.asarray(durations, dtype=float)
    e = np.asarray(observed, dtype=bool)
    x = np.asarray(x, dtype=float)
    if e.sum() < MIN_EVENTS or np.ptp(x) == 0:
        return Interval(NAN, NAN, NAN, len(d))
    from lifelines import WeibullAFTFitter

    frame = pd.DataFrame({"T": d, "E": e, "x": x})
    fitter = WeibullAFTFitter(alpha=1 - level)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            fitter.fit(frame, "T", "E")
        except Exception:  # lifelines: no convergence on degenerate data
            return Interval(NAN, NAN, NAN, len(d))
    coef = float(fitter.params_.loc[("lambda_", "x")])
    se = float(fitter.standard_errors_.loc[("lambda_", "x")])
    z = _z(level)
    k = 1 / math.log(10)  # natural log of time to log10
    return Interval(coef * k, (coef - z * se) * k, (coef + z * se) * k, len(d))


def chi2_uniform(counts) -> float:
    """p-value of the chi-square test of ``counts`` against equal shares."""
    c = np.asarray(counts, dtype=float)
    if c.sum() <= 0:
        return NAN
    return float(stats.chisquare(c).pvalue)


def chi2_homogeneity(table) -> float:
    """p-value of the chi-square test that the rows of ``table`` share one distribution."""
    t = np.asarray(table, dtype=float)
    t = t[:, t.sum(axis=0) > 0]
    if t.shape[1] < 2 or (t.sum(axis=1) <= 0).any():
        return NAN
    return float(stats.chi2_contingency(t, correction=False).pvalue)


def logrank(durations, observed, groups) -> float:
    """p-value of the log-rank test that the groups share one distribution of times."""
    from lifelines.statistics import multivariate_logrank_test

    d = np.asarray(durations, dtype=float)
    if len(set(groups)) < 2 or not np.asarray(observed, dtype=bool).any():
        return NAN
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return float(multivariate_logrank_test(d, np.asarray(groups), np.asarray(observed,
                                                                                  dtype=bool)
                                               ).p_value)


# ---------------------------------------------------------------------------------------
# formatting
# ---------------------------------------------------------------------------------------
def _num(v: float, digits: int) -> str:
    if math.isnan(v):
        return "?"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return f"{v:.{digits}f}"


def fmt_share(iv: Interval, digits: int = 0) -> str:
    """'42 % [33, 52]': a share in percent with its interval."""
    if math.isnan(iv.estimate):
        return ""
    return (f"{_num(100 * iv.estimate, digits)} % [{_num(100 * iv.lo, digits)}, "
            f"{_num(100 * iv.hi, digits)}]")


def fmt_value(iv: Interval, digits: int = 2) -> str:
    """'0.25 [0.21, 0.29]'."""
    if math.isnan(iv.estimate):
        return ""
    return f"{_num(iv.estimate, digits)} [{_num(iv.lo, digits)}, {_num(iv.hi, digits)}]"


def fmt_time(s: Survival, t_max: float | None = None) -> str:
    """'5500 s [5200, 5900], 2 of 100 censored': a Kaplan-Meier median with its censoring;
    '> 12000 s' when half the runs or more never had the event."""
    if s.n == 0:
        return ""
    cens = f"{s.censored} of {s.n} censored"
    m = s.median
    if math.isinf(m.estimate):  # (the interval's lower end, or, when even that never
        lo = m.lo if math.isfinite(m.lo) else s.last  # falls to S = 0.5, the last time)
        bound = f"{t_max:g}" if t_max is not None else _num(lo, 0)
        return f"> {bound} s, {cens}"
    return f"{_num(m.estimate, 0)} s [{_num(m.lo, 0)}, {_num(m.hi, 0)}], {cens}"
