"""Input validation shared by the analysis modules (private)."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

# Relative tolerance on sample spacing: recorded times are sums of float steps.
_UNIFORM_RTOL = 1e-6


def as_float_array(value: Any, name: str, *, ndim: int) -> np.ndarray:
    """Return ``value`` as a finite float64 array with ``ndim`` dimensions.

    Raises
    ------
    ValueError
        If the array has another number of dimensions or holds NaN/inf.
    """
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim != ndim:
        raise ValueError(f"{name} must be {ndim}-D, got shape {arr.shape}")
    return check_finite(arr, name)


def check_finite(arr: np.ndarray, name: str) -> np.ndarray:
    """Return ``arr`` unchanged if every element is finite, else raise ValueError."""
    if not np.all(np.isfinite(arr)):
        bad = int(np.count_nonzero(~np.isfinite(arr)))
        raise ValueError(f"{name} holds {bad} NaN/inf values; only finite values are allowed")
    return arr


def sample_rate(t: np.ndarray) -> float:
    """Sampling rate (Hz) of a strictly increasing, uniformly sampled time vector.

    Raises
    ------
    ValueError
        If ``t`` has fewer than 2 samples, is not increasing or not uniform.
    """
    if t.size < 2:
        raise ValueError(f"t needs at least 2 samples, got {t.size}")
    steps = np.diff(t)
    dt = float(np.mean(steps))
    if dt <= 0 or np.any(steps <= 0):
        raise ValueError("t must be strictly increasing")
    if np.max(np.abs(steps - dt)) > _UNIFORM_RTOL * max(dt, 1.0) + 1e-9:
        raise ValueError(
            f"t must be uniformly sampled; steps range {steps.min():.6g}..{steps.max():.6g} s"
        )
    return 1.0 / dt


def positive(value: float, name: str) -> float:
    """Return ``value`` as float if it is finite and > 0, else raise ValueError."""
    v = float(value)
    if not np.isfinite(v) or v <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return v


def one_of(value: Any, name: str, allowed: Iterable[Any]) -> Any:
    """Return ``value`` if it is in ``allowed``, else raise ValueError listing the choices."""
    options = tuple(allowed)
    if value not in options:
        raise ValueError(f"{name} must be one of {options}, got {value!r}")
    return value
