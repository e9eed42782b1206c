"""Zero-phase Butterworth low-pass filter used for markers and actuation."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from infantroll.analysis._checks import check_finite, positive

#: Filter order before the forward-backward pass (K16 and the authors' code use 2).
DEFAULT_ORDER = 2


def min_filter_length(order: int = DEFAULT_ORDER) -> int:
    """Fewest samples :func:`lowpass` accepts for a filter of ``order``.

    Notes
    -----
    ``sosfiltfilt`` pads each end with ``3 * (2 * n_sections + 1)`` reflected samples
    (fewer when sections have zero coefficients) and needs the series to be longer than
    that padding.
    """
    n_sections = (order + 1) // 2
    return 3 * (2 * n_sections + 1) + 1


def lowpass(
    x: np.ndarray,
    *,
    fs: float,
    cutoff_hz: float = 6.0,
    order: int = DEFAULT_ORDER,
    axis: int = 0,
) -> np.ndarray:
    """Zero-phase Butterworth low-pass filter along ``axis``.

    Parameters
    ----------
    x : numpy.ndarray
        Signal with at least one dimension; filtered along ``axis``. Must be finite.
    fs : float
        Sampling rate in Hz.
    cutoff_hz : float, default 6.0
        -3 dB frequency of the single-pass filter in Hz; must lie in (0, fs/2).
    order : int, default 2
        Butterworth order of the single pass.
    axis : int, default 0
        Time axis.

    Returns
    -------
    numpy.ndarray
        Filtered copy of ``x`` (float64), same shape.

    Raises
    ------
    ValueError
        If ``x`` is a scalar, holds NaN/inf, is shorter than :func:`min_filter_length`
        along ``axis``, or ``fs``, ``cutoff_hz``, ``order`` or ``axis`` are out of range.

    Notes
    -----
    The filter is designed as second-order sections with
    ``scipy.signal.butter(order, cutoff_hz, fs=fs, output="sos")`` and run forward and
    backward with ``scipy.signal.sosfiltfilt`` (the paper's "recursive Butterworth"):
    no phase lag, so peak times are preserved, and the magnitude response is the square
    of the single pass, i.e. -6 dB at ``cutoff_hz``. With the defaults at 100 Hz a
    20 Hz component is attenuated to below 1 % of its amplitude. Ends are padded by odd
    reflection, so a constant or a straight line passes unchanged.
    """
    fs = positive(fs, "fs")
    cutoff_hz = positive(cutoff_hz, "cutoff_hz")
    if cutoff_hz >= fs / 2:
        raise ValueError(
            f"cutoff_hz must be below the Nyquist frequency {fs / 2:g} Hz, got {cutoff_hz:g}"
        )
    if int(order) != order or order < 1:
        raise ValueError(f"order must be a positive integer, got {order!r}")
    arr = check_finite(np.asarray(x, dtype=np.float64), "x")
    if arr.ndim == 0:
        raise ValueError("x must have at least one dimension, got a scalar")
    if not -arr.ndim <= axis < arr.ndim:
        raise ValueError(f"axis must be in [{-arr.ndim}, {arr.ndim - 1}] for x of shape "
                         f"{arr.shape}, got {axis}")
    n = arr.shape[axis]
    if n < min_filter_length(int(order)):
        raise ValueError(
            f"x has {n} samples along axis {axis}; the order-{order} filter needs at least "
            f"{min_filter_length(int(order))}"
        )
    # Imported here: scipy.signal takes about a second to import, and commands that only
    # read tables (inspect, report) need no filter.
    from scipy.signal import sosfiltfilt

    # A copy: the cached design must stay unchanged, and scipy wants a writable array.
    return sosfiltfilt(_design(int(order), cutoff_hz, fs).copy(), arr, axis=axis)


@lru_cache(maxsize=32)
def _design(order: int, cutoff_hz: float, fs: float) -> np.ndarray:
    # Designing the same filter for every marker of every episode costs more than using it.
    from scipy.signal import butter

    return butter(order, cutoff_hz, btype="low", fs=fs, output="sos")
