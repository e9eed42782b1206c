"""Limb signals of one roll: direction, orientation, window speed, velocity peaks.

Model-free measurements on the lateral displacements of the analysis sites, in the
vocabulary of :mod:`infantroll.analysis.patterns`; the classifier
(:func:`~infantroll.analysis.classify.classify_roll`) builds on them.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from infantroll.analysis._checks import as_float_array, one_of, sample_rate
from infantroll.analysis.filtering import lowpass
from infantroll.analysis.patterns import DIRECTIONS, LIMB_SITES

#: A model-free velocity peak must stand this fraction of its height above the
#: velocity at both crop ends: a velocity still on its plateau when the crop ends (or
#: already there when it starts) has not shown its peak.
PEAK_MIN_DROP = 0.05
#: Why a limb has no velocity peak (:func:`velocity_peak_failure`): its largest velocity
#: lies on the crop's first or last sample, stands too little above the velocity at
#: the crop's ends (:data:`PEAK_MIN_DROP`), or the limb never moves that way.
PEAK_FAILURES: tuple[str, ...] = ("velocity peak on the crop's edge",
                                  "velocity peak not clear of the crop's ends",
                                  "no velocity in its direction")


def roll_direction(torso_mm: np.ndarray) -> str:
    """Side rolled onto, from the torso marker's lateral displacement.

    Parameters
    ----------
    torso_mm : numpy.ndarray
        Lateral displacement (mm, positive = towards the infant's left), shape (n,).

    Returns
    -------
    str
        ``"left"`` if the last sample is >= 0, else ``"right"``.

    Notes
    -----
    The authors' rule: the torso marker ends up on the side the infant rolls onto. Ties
    (exactly 0) count as left, as in their code.
    """
    torso = as_float_array(torso_mm, "torso_mm", ndim=1)
    if torso.size == 0:
        raise ValueError("torso_mm is empty")
    return "left" if torso[-1] >= 0 else "right"


def ipsi_contra(lateral_mm: Mapping[str, np.ndarray], direction: str) -> dict[str, np.ndarray]:
    """Relabel site displacements as TR/IA/CA/IL/CL, oriented towards the rolling side.

    Parameters
    ----------
    lateral_mm : mapping of str to numpy.ndarray
        Displacements keyed by analysis site (``torso``, ``left_wrist``, ...), positive
        towards the infant's left.
    direction : {"left", "right"}
        Side rolled onto.

    Returns
    -------
    dict of str to numpy.ndarray
        Keyed by :data:`LIMBS`; for a right roll every series is negated so that
        positive always means "in the rolling direction".
    """
    one_of(direction, "direction", DIRECTIONS)
    sign = 1.0 if direction == "left" else -1.0
    return {limb: sign * np.asarray(lateral_mm[site], dtype=np.float64)
            for limb, site in LIMB_SITES[direction].items()}


def window_mean_speed(t: np.ndarray, x: np.ndarray, t_center: float, half_width: float) -> float:
    """Mean absolute velocity of ``x`` over ``[t_center - half_width, t_center + half_width]``.

    Parameters
    ----------
    t : numpy.ndarray
        Times in s, shape (n,), uniform.
    x : numpy.ndarray
        Displacement in mm, shape (n,).
    t_center, half_width : float
        Window centre and half-width in s.

    Returns
    -------
    float
        Mean speed in mm/s.

    Raises
    ------
    ValueError
        If the window does not overlap the recording.

    Notes
    -----
    Velocity is ``numpy.gradient(x, t)`` (central differences, one-sided at the ends).
    The window is clipped to the recording; the speed ``|v|`` is interpolated linearly
    at the window edges and integrated with the trapezoid rule, then divided by the
    (clipped) window length.
    """
    lo = max(t_center - half_width, float(t[0]))
    hi = min(t_center + half_width, float(t[-1]))
    if not hi > lo:
        raise ValueError(
            f"window {t_center - half_width:.3f}..{t_center + half_width:.3f} s does not "
            f"overlap the recording {t[0]:.3f}..{t[-1]:.3f} s"
        )
    from scipy.integrate import trapezoid  # here: slow to import, needed only to classify

    speed = np.abs(np.gradient(x, t))
    inner = t[(t > lo) & (t < hi)]
    grid = np.concatenate(([lo], inner, [hi]))
    return float(trapezoid(np.interp(grid, t, speed), grid) / (hi - lo))


def main_excursion(x: np.ndarray) -> int:
    """Model-free direction of a limb: the sign of its largest excursion.

    +1 if the largest displacement from the first sample is towards the rolling side,
    -1 if away from it, 0 if the limb never moves.
    """
    d = np.asarray(x, dtype=np.float64) - float(x[0])
    return int(np.sign(d[int(np.argmax(np.abs(d)))]))


def velocity_peak(t: np.ndarray, x: np.ndarray, direction: int = 1) -> float:
    """Model-free time of a limb's peak velocity towards the rolling side.

    Parameters
    ----------
    t : numpy.ndarray
        Times in s, shape (n,), uniform.
    x : numpy.ndarray
        Oriented (positive = rolling side), low-pass-filtered displacement in mm.
    direction : {1, -1}, default 1
        1 looks for the peak towards the rolling side; -1 for the peak away from it
        (a limb moving backward, see :func:`main_excursion`).

    Returns
    -------
    float
        The time of the largest ``direction * numpy.gradient(x, t)``, or NaN if that
        maximum lies on the first or last sample (the velocity may still be rising
        outside the crop: no peak was seen), is not at least :data:`PEAK_MIN_DROP` of
        its height above the velocity at both ends, or is not positive (the limb never
        moves that way).
    """
    peak, _ = _velocity_peak(t, x, direction)
    return peak


def velocity_peak_failure(t: np.ndarray, x: np.ndarray, direction: int = 1) -> str | None:
    """Why :func:`velocity_peak` finds no peak: one of :data:`PEAK_FAILURES`, else None."""
    return _velocity_peak(t, x, direction)[1]


def _velocity_peak(t: np.ndarray, x: np.ndarray, direction: int) -> tuple[float, str | None]:
    v = (1.0 if direction >= 0 else -1.0) * np.gradient(np.asarray(x, dtype=np.float64), t)
    i = int(np.argmax(v))
    if not v[i] > 0:
        return float("nan"), PEAK_FAILURES[2]
    if i in (0, v.size - 1):
        return float("nan"), PEAK_FAILURES[0]
    if v[i] - max(v[0], v[-1]) < PEAK_MIN_DROP * v[i]:
        return float("nan"), PEAK_FAILURES[1]
    return float(t[i]), None



def oriented_limbs(t: np.ndarray, lateral_mm: Mapping[str, np.ndarray], *,
                   cutoff_hz: float | None = 6.0, direction: str | None = None,
                   ) -> tuple[str, dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Step 1 of :func:`classify_roll`: filter, decide the direction, relabel and orient.

    Returns
    -------
    tuple
        ``(direction, filtered, recorded)``: the side rolled onto, and per limb in
        :data:`LIMBS` the low-passed (``cutoff_hz``; unfiltered for None) and the
        unfiltered displacement in mm, positive towards the rolling side. The fits,
        velocity peaks and stationary test of :func:`classify_roll` use ``filtered``;
        R² is scored against ``recorded``.
    """
    series = {k: np.asarray(v, dtype=np.float64) for k, v in lateral_mm.items()}
    smooth = series
    if cutoff_hz is not None:
        stacked = lowpass(np.stack(list(series.values()), axis=1), fs=sample_rate(t),
                          cutoff_hz=cutoff_hz)
        smooth = {k: stacked[:, i] for i, k in enumerate(series)}
    if direction is None:
        direction = roll_direction(smooth["torso"])
    one_of(direction, "direction", DIRECTIONS)
    return direction, ipsi_contra(smooth, direction), ipsi_contra(series, direction)
