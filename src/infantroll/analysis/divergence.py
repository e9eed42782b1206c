"""Jensen-Shannon divergence between pattern distributions."""

from __future__ import annotations

import numpy as np
from scipy.special import rel_entr

#: Log base of every divergence this package reports: 2, so values lie in [0, 1].
JSD_BASE = 2.0
#: Bootstrap of JSD intervals: resamples, confidence level and a fixed seed, so that
#: the same rolls always give the same interval.
BOOTSTRAP_RESAMPLES = 1000
CONFIDENCE = 0.95
BOOTSTRAP_SEED = 0


def as_distribution(p: np.ndarray, name: str = "p") -> np.ndarray:
    """Validate non-negative weights and normalise them to sum to 1.

    Parameters
    ----------
    p : array_like
        1-D weights (counts, percentages or probabilities).
    name : str
        Name used in error messages.

    Returns
    -------
    numpy.ndarray
        ``p / p.sum()``.

    Raises
    ------
    ValueError
        If ``p`` is not 1-D, is empty, holds NaN/inf or negative values, or sums to 0.
    """
    arr = np.asarray(p, dtype=np.float64)
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D array, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    if np.any(arr < 0):
        raise ValueError(f"{name} must be non-negative, got {arr.tolist()}")
    total = float(arr.sum())
    if total <= 0:
        raise ValueError(f"{name} sums to 0; a distribution needs positive total weight")
    return arr / total


def jensen_shannon(p: np.ndarray, q: np.ndarray, base: float = JSD_BASE) -> float:
    """Jensen-Shannon divergence between two discrete distributions.

    Parameters
    ----------
    p, q : array_like
        Non-negative weights over the same categories, same length; each is normalised
        to sum to 1 (so percentages or counts can be passed directly).
    base : float, default 2
        Logarithm base. With base 2 the divergence lies in [0, 1].

    Returns
    -------
    float
        ``JSD(p, q) = (KL(p || m) + KL(q || m)) / 2`` with ``m = (p + q) / 2``.

    Raises
    ------
    ValueError
        If either input is not a valid distribution (see :func:`as_distribution`), the
        lengths differ, or ``base`` is not a positive number other than 1.

    Notes
    -----
    This is the *divergence*, the square of what ``scipy.spatial.distance.jensenshannon``
    returns (the Jensen-Shannon distance). It is 0 for identical distributions and
    ``1`` bit (``ln 2`` nats) for distributions with disjoint support; terms with
    ``p_i = 0`` contribute 0. The paper states "a JSD of 1 indicates no overlap", which
    holds for base 2; the authors' code used the natural log (maximum ``ln 2 ~ 0.693``),
    so their printed values are ``ln 2`` times the base-2 values here.
    """
    base = float(base)
    if not np.isfinite(base) or base <= 0 or base == 1:
        raise ValueError(f"base must be a positive number other than 1, got {base!r}")
    pp = as_distribution(p, "p")
    qq = as_distribution(q, "q")
    if pp.shape != qq.shape:
        raise ValueError(f"p and q must have the same length, got {pp.size} and {qq.size}")
    m = 0.5 * (pp + qq)
    nats = 0.5 * (float(np.sum(rel_entr(pp, m))) + float(np.sum(rel_entr(qq, m))))
    # Rounding can push identical inputs a hair below 0 or disjoint ones above the maximum.
    return float(min(max(nats / np.log(base), 0.0), np.log(2.0) / np.log(base)))


def _jsd_rows(p: np.ndarray, q: np.ndarray, base: float) -> np.ndarray:
    """Row-wise JSD of count matrices (rows normalised; each row sums to > 0)."""
    pp = p / p.sum(axis=1, keepdims=True)
    qq = q / q.sum(axis=1, keepdims=True)
    m = 0.5 * (pp + qq)
    nats = 0.5 * (rel_entr(pp, m).sum(axis=1) + rel_entr(qq, m).sum(axis=1))
    return np.clip(nats / np.log(base), 0.0, np.log(2.0) / np.log(base))


def bootstrap_jsd(
    model_counts: np.ndarray,
    reference_counts: np.ndarray,
    compared: int,
    *,
    base: float = JSD_BASE,
    resamples: int = BOOTSTRAP_RESAMPLES,
    confidence: float = CONFIDENCE,
    seed: int = BOOTSTRAP_SEED,
) -> tuple[float, float]:
    """Percentile bootstrap interval of the JSD between two sets of rolls.

    Parameters
    ----------
    model_counts, reference_counts : array_like
        Roll counts per category. The first ``compared`` categories enter the JSD; any
        further ones (e.g. ``other`` / ``undetermined`` movement rolls, or real-infant
        rolls outside A-F) are resampled too, then dropped, so the number of compared
        rolls varies between resamples as it would between studies.
    compared : int
        How many leading categories the JSD compares.
    base, resamples, confidence, seed
        Log base; number of resamples; interval level; seed of the resampling.

    Returns
    -------
    tuple of float
        ``(low, high)``: the ``(1 - confidence) / 2`` and ``(1 + confidence) / 2``
        quantiles of the resampled JSDs; NaN if either side has no rolls in the
        compared categories.

    Notes
    -----
    Each side is resampled as a multinomial with its own total and observed shares,
    i.e. drawing its rolls with replacement. The real-infant side uses the roll counts
    implied by the published percentages and N. A JSD of resampled data is biased
    upwards (two samples of one distribution differ), so with few rolls the interval
    can lie above the point estimate; it says how much the value could move with
    another sample of the same size.
    """
    model = np.asarray(model_counts, dtype=np.int64)
    ref = np.asarray(reference_counts, dtype=np.int64)
    if not 0 < compared <= min(model.size, ref.size):
        raise ValueError(f"compared must be in 1..{min(model.size, ref.size)}, got {compared}")
    nan = (float("nan"), float("nan"))
    if model[:compared].sum() == 0 or ref[:compared].sum() == 0:
        return nan
    rng = np.random.default_rng(seed)
    m = rng.multinomial(int(model.sum()), model / model.sum(), size=resamples)[:, :compared]
    r = rng.multinomial(int(ref.sum()), ref / ref.sum(), size=resamples)[:, :compared]
    valid = (m.sum(axis=1) > 0) & (r.sum(axis=1) > 0)
    if not valid.any():
        return nan
    values = _jsd_rows(m[valid].astype(float), r[valid].astype(float), float(base))
    tail = 100.0 * (1.0 - confidence) / 2.0
    low, high = np.percentile(values, [tail, 100.0 - tail])
    return float(low), float(high)
