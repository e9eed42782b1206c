"""Which body segments carry the weight, over time, from the touch sensors.

The floor-contact view of a pressure mat (Kobayashi et al. 2021), computed from the
``touch`` block recorded with ``touch = "segments"``.

The result depends on the averaging window (``window_s``, default 0.1 s = 10 control
samples): shares are of the window's mean summed floor force.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from infantroll.analysis._checks import as_float_array

#: Default averaging window (s).
WINDOW_S = 0.1
WEIGHT_COLUMNS = ("episode", "t_s", "segment", "force_n", "share")


def weight_bearing(touch: np.ndarray, dt: float, segments: Sequence[str],
                   window_s: float = WINDOW_S) -> pd.DataFrame:
    """Mean normal force and share of the total per segment in consecutive windows.

    Parameters
    ----------
    touch : array (T, S)
        Floor-contact normal force (N) per sample and segment; NaN samples (padding
        after an episode's end) are dropped.
    dt : float
        Sample period (s).
    segments : sequence of str
        The S segment names.
    window_s : float
        Window length (s); a last, shorter window is kept.

    Returns
    -------
    pandas.DataFrame
        Columns ``t_s`` (window start, s), ``segment``, ``force_n`` (mean N) and
        ``share`` (of the window's summed force; NaN while nothing touches).
    """
    touch = np.asarray(touch, dtype=np.float64)
    if touch.ndim != 2 or touch.shape[1] != len(segments):
        raise ValueError(f"touch has shape {touch.shape}; expected (T, {len(segments)})")
    if not (dt > 0 and window_s >= dt):
        raise ValueError(f"window_s={window_s!r} and dt={dt!r}; expected window_s >= dt > 0")
    # NaN rows are the padding after an episode's end; anything else must be finite.
    touch = as_float_array(touch[~np.isnan(touch).any(axis=1)], "touch", ndim=2)
    per = max(1, round(window_s / dt))
    starts = np.arange(0, len(touch), per)
    if not len(starts):
        return pd.DataFrame({c: pd.Series(dtype=float) for c in WEIGHT_COLUMNS[1:]})
    means = np.add.reduceat(touch, starts, axis=0) / np.diff(np.append(starts, len(touch)))[:, None]
    totals = means.sum(axis=1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        shares = np.where(totals > 0, means / totals, np.nan)
    return pd.DataFrame({
        "t_s": np.repeat(starts * dt, len(segments)),
        "segment": np.tile(np.asarray(segments, dtype=object), len(starts)),
        "force_n": means.ravel(),
        "share": shares.ravel(),
    })


def weight_bearing_table(touch: np.ndarray, dt: float, segments: Sequence[str],
                         window_s: float = WINDOW_S) -> pd.DataFrame:
    """:func:`weight_bearing` of every episode of an (E, T, S) array, with ``episode``."""
    frames = []
    for i, episode in enumerate(np.asarray(touch)):
        frame = weight_bearing(episode, dt, segments, window_s)
        frame.insert(0, "episode", i)
        frames.append(frame)
    if not frames:
        return pd.DataFrame({c: pd.Series(dtype=float) for c in WEIGHT_COLUMNS})
    return pd.concat(frames, ignore_index=True)
