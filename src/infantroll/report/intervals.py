"""Intervals, tests and power of the reproduction document's rows.

Wilson score intervals for shares of models (``scipy.stats.binomtest``), percentile
bootstrap intervals over models (``scipy.stats.bootstrap``, resampling whole models so
that an interval says how much the answer would move with other seeds), a bootstrap of
an age trend that resamples models within each age, Fisher's exact test and the
Cochran-Armitage trend test for shares of successful models, and the smallest
difference each of those tests detects with 80 % power at the study's numbers of
models (exact: every outcome of the binomial counts is enumerated, no normal
approximation of the power). :mod:`infantroll.report.verdicts` turns them into verdicts.
"""

from __future__ import annotations

import itertools
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats

from infantroll.report.verdicts import ALPHA

CONFIDENCE = 0.95
N_RESAMPLES = 2000
#: Power at which :func:`fisher_detectable_rise` and :func:`trend_detectable_difference`
#: state the smallest detectable difference.
POWER = 0.8


def wilson(k: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Wilson score interval of a share ``k / n`` (NaN, NaN for ``n`` = 0)."""
    if n <= 0:
        return (np.nan, np.nan)
    ci = stats.binomtest(int(k), int(n)).proportion_ci(confidence_level=confidence,
                                                       method="wilson")
    return (float(ci.low), float(ci.high))


def models_to_exceed(share: float, confidence: float = CONFIDENCE) -> int:
    """Fewest models that, all successful, put the Wilson interval wholly above ``share``.

    The study's size below which a "more than ``share``" claim about successful models
    can never be consistent (e.g. 35 for 90 %: 34/34 still reaches down to 89.9 %).
    """
    if not 0 <= share < 1:
        raise ValueError(f"share must be in [0, 1), got {share!r}")
    n = 1
    while wilson(n, n, confidence)[0] <= share:
        n += 1
    return n


def bootstrap_models(n_models: int, statistic: Callable[[np.ndarray], float], *,
                     confidence: float = CONFIDENCE, n_resamples: int = N_RESAMPLES,
                     seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap interval of ``statistic(model indices)``, resampling models.

    ``statistic`` gets an integer array of model indices (with repeats) and pools those
    models' data. Fewer than two models, or a statistic that does not vary: the
    interval is that value (or NaN). A resample whose models have no data at all (the
    statistic is NaN, e.g. a pattern that only some models ever show) is left out:
    the interval is then conditional on a resample having data, and NaN when fewer
    than half of the resamples have any.
    """
    if n_models < 2:
        value = statistic(np.arange(n_models)) if n_models else np.nan
        return (value, value)

    def stat(idx: np.ndarray) -> float:
        return float(statistic(np.asarray(idx, dtype=int)))

    with warnings.catch_warnings():  # a constant or partly-NaN distribution is handled below
        warnings.simplefilter("ignore")
        res = stats.bootstrap((np.arange(n_models),), stat, vectorized=False, paired=False,
                              n_resamples=n_resamples, confidence_level=confidence,
                              method="percentile", rng=np.random.default_rng(seed))
    return _percentile_interval(res.bootstrap_distribution, confidence)


def _percentile_interval(distribution: Any, confidence: float) -> tuple[float, float]:
    """The percentile interval of a bootstrap distribution; NaNs left out.

    Under half of the resamples with a value gives (NaN, NaN): an interval from the few
    resamples that have one would say more than the models do.
    """
    values = np.asarray(distribution, dtype=float)
    finite = values[np.isfinite(values)]
    if finite.size < values.size / 2:
        return (np.nan, np.nan)
    tail = 50.0 * (1.0 - confidence)
    low, high = np.percentile(finite, [tail, 100.0 - tail])
    return (float(low), float(high))


def bootstrap_difference(n_a: int, n_b: int,
                         statistic: Callable[[np.ndarray, np.ndarray], float], *,
                         confidence: float = CONFIDENCE, n_resamples: int = N_RESAMPLES,
                         seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap interval of ``statistic(indices of a, indices of b)``.

    Models are resampled within each of the two groups (``scipy.stats.bootstrap`` with
    two unpaired samples), so the interval of a difference between conditions says how
    much it would move with other seeds in either. Under two models in a group there is
    no interval (NaN, NaN); resamples whose statistic is NaN are left out as in
    :func:`bootstrap_models`, and under half of them with a value gives NaN.
    """
    if n_a < 2 or n_b < 2:
        return (np.nan, np.nan)

    def stat(ia: np.ndarray, ib: np.ndarray) -> float:
        return float(statistic(np.asarray(ia, dtype=int), np.asarray(ib, dtype=int)))

    with warnings.catch_warnings():  # constant or partly-NaN distributions: handled below
        warnings.simplefilter("ignore")
        res = stats.bootstrap((np.arange(n_a), np.arange(n_b)), stat, vectorized=False,
                              paired=False, n_resamples=n_resamples,
                              confidence_level=confidence, method="percentile",
                              rng=np.random.default_rng(seed))
    return _percentile_interval(res.bootstrap_distribution, confidence)


def pooled_statistic(values: Sequence[np.ndarray],
                     reduce: Callable[[np.ndarray], Any]) -> Callable[[np.ndarray], float]:
    """A :func:`bootstrap_models` statistic: ``reduce`` of the chosen models' values.

    ``values`` holds one array per model; models without values are skipped, and NaN
    comes back when every chosen model has none.
    """
    def statistic(idx: np.ndarray) -> float:
        chosen = [values[i] for i in idx if len(values[i])]
        return float(reduce(np.concatenate(chosen))) if chosen else float("nan")
    return statistic


def pooled_interval(values: Sequence[np.ndarray], reduce: Callable[[np.ndarray], Any]
                    ) -> tuple[float, float] | None:
    """:func:`bootstrap_models` of :func:`pooled_statistic`; None if under two models have values.

    Resampling models says nothing when one model holds every value: each resample with
    data is that model again, and the "interval" would be its own value.
    """
    if sum(1 for v in values if len(v)) < 2:
        return None
    return bootstrap_models(len(values), pooled_statistic(values, reduce))


def fisher_p(k1: int, n1: int, k2: int, n2: int) -> float:
    """Two-sided Fisher exact test of ``k1/n1`` against ``k2/n2``."""
    return float(stats.fisher_exact([[k1, n1 - k1], [k2, n2 - k2]]).pvalue)


def cochran_armitage(ks: Sequence[int], ns: Sequence[int], scores: Sequence[float]
                     ) -> tuple[float, float]:
    """Cochran-Armitage test for a linear trend of shares ``ks/ns`` over ``scores``.

    Returns
    -------
    tuple of float
        ``(z, p)``: the standardised statistic (> 0 for a rising share) and its
        two-sided normal p-value; (NaN, NaN) when every group has the same outcome.
    """
    z = _ca_z(np.asarray([ks], dtype=float), np.asarray(ns, dtype=float),
              np.asarray(scores, dtype=float))[0]
    return (float(z), float(2 * stats.norm.sf(abs(z))) if np.isfinite(z) else np.nan)


def _ca_z(ks: np.ndarray, ns: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Cochran-Armitage z for each row of counts ``ks`` (rows: outcomes, columns: groups)."""
    total = ns.sum()
    p = ks.sum(axis=1) / total
    t = (ks * s).sum(axis=1) - p * (ns * s).sum()
    var = p * (1 - p) * ((ns * s * s).sum() - (ns * s).sum() ** 2 / total)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(var > 0, t / np.sqrt(var), np.nan)


def _binom_pmfs(ns: Sequence[int], ps: Sequence[float] | np.ndarray) -> list[np.ndarray]:
    return [stats.binom.pmf(np.arange(n + 1), n, p) for n, p in zip(ns, ps, strict=True)]


def _fisher_rejects(n1: int, n2: int, alpha: float) -> np.ndarray:
    """Which outcomes (k1, k2) Fisher's test rejects at ``alpha``."""
    return np.array([[fisher_p(a, n1, b, n2) < alpha for b in range(n2 + 1)]
                     for a in range(n1 + 1)])


def fisher_power(p1: float, n1: int, p2: float, n2: int, alpha: float = ALPHA) -> float:
    """Exact power of the two-sided Fisher test at true shares ``p1``, ``p2``."""
    f1, f2 = _binom_pmfs((n1, n2), (p1, p2))
    return float(f1 @ _fisher_rejects(n1, n2, alpha) @ f2)


def fisher_detectable_rise(p1: float, n1: int, n2: int, *, power: float = POWER,
                           alpha: float = ALPHA, step: float = 0.01) -> float | None:
    """Smallest rise ``d`` from share ``p1`` that Fisher's test finds with ``power``.

    The second group's true share is ``p1 + d``; ``d`` is searched on a grid of
    ``step``. None if no share up to 100 % gives that power (the groups are too small).
    """
    reject = _fisher_rejects(n1, n2, alpha)
    f1 = stats.binom.pmf(np.arange(n1 + 1), n1, p1)
    for d in np.arange(step, 1 - p1 + step / 2, step):
        f2 = stats.binom.pmf(np.arange(n2 + 1), n2, min(1.0, p1 + d))
        if f1 @ reject @ f2 >= power:
            return float(round(d, 6))
    return None


def trend_power(ps: Sequence[float] | np.ndarray, ns: Sequence[int],
                scores: Sequence[float] | np.ndarray,
                alpha: float = ALPHA) -> float:
    """Exact power of the two-sided Cochran-Armitage test at true shares ``ps``."""
    ks = np.array(list(itertools.product(*(range(n + 1) for n in ns))), dtype=float)
    z = _ca_z(ks, np.asarray(ns, dtype=float), np.asarray(scores, dtype=float))
    prob = np.ones(len(ks))
    for j, pmf in enumerate(_binom_pmfs(ns, ps)):
        prob *= pmf[ks[:, j].astype(int)]
    reject = np.isfinite(z) & (2 * stats.norm.sf(np.abs(np.nan_to_num(z))) < alpha)
    return float(prob[reject].sum())


def trend_detectable_difference(centre: float, ns: Sequence[int], scores: Sequence[float],
                                *, power: float = POWER, alpha: float = ALPHA,
                                step: float = 0.01) -> float | None:
    """Smallest oldest-minus-youngest difference the trend test finds with ``power``.

    The true shares are linear in the score around ``centre`` (the pooled share),
    ``centre + d * (score - mean score) / (score range)``, clipped to [0, 1]. None if no
    difference up to 1 gives that power.
    """
    s = np.asarray(scores, dtype=float)
    rel = (s - s.mean()) / (s.max() - s.min())
    for d in np.arange(step, 1 + step / 2, step):
        if trend_power(np.clip(centre + d * rel, 0, 1), ns, s, alpha) >= power:
            return float(round(d, 6))
    return None


@dataclass(frozen=True)
class Trend:
    """An age trend of one per-model value, with models as the units."""

    slope: float  #: OLS slope of the per-model values on age (unit per month)
    low: float
    high: float  #: 95 % bootstrap interval of the slope (models resampled within age)
    rho: float  #: Spearman correlation of age and per-model value
    p_value: float  #: its two-sided p-value
    n_models: int
    ages: tuple[float, ...]


def age_trend(values: Sequence[tuple[float, float]], *, n_resamples: int = N_RESAMPLES,
              confidence: float = CONFIDENCE, seed: int = 0) -> Trend | None:
    """Trend of ``(age, per-model value)`` pairs over age; None under two ages.

    The interval resamples models within each age (so every resample keeps every
    age): an age with a single model contributes that model's value to every resample,
    and the interval then ignores that age's spread between models, which the row says.
    """
    pairs = [(a, v) for a, v in values if np.isfinite(v)]
    ages = np.array([a for a, _ in pairs], dtype=float)
    vals = np.array([v for _, v in pairs], dtype=float)
    levels = tuple(sorted(set(ages.tolist())))
    if len(levels) < 2:
        return None
    rng = np.random.default_rng(seed)
    groups = [np.flatnonzero(ages == a) for a in levels]
    slopes = np.empty(n_resamples)
    for i in range(n_resamples):
        idx = np.concatenate([rng.choice(g, size=len(g)) for g in groups])
        slopes[i] = np.polyfit(ages[idx], vals[idx], 1)[0]
    tail = 50.0 * (1.0 - confidence)
    low, high = np.percentile(slopes, [tail, 100.0 - tail])
    with warnings.catch_warnings():  # constant values: rho is NaN, said as such
        warnings.simplefilter("ignore")
        rho, p = stats.spearmanr(ages, vals)
    return Trend(float(np.polyfit(ages, vals, 1)[0]), float(low), float(high), float(rho),
                 float(p), len(vals), levels)


