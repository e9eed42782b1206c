"""Jensen-Shannon divergence between pattern distributions."""

from __future__ import annotations

import numpy as np
from scipy.special import rel_entr

#: Log base of every divergence this package reports: 2, so values lie in [0, 1].
JSD_BASE = 2.0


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
