"""The support and movement patterns of one roll (:func:`classify_roll`).

The patterns, timings and limbs are those of :mod:`infantroll.analysis.patterns`; the
limb signals come from :mod:`infantroll.analysis.limbs`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from infantroll.analysis._checks import as_float_array, one_of, positive, sample_rate
from infantroll.analysis.filtering import min_filter_length
from infantroll.analysis.limbs import (
    main_excursion,
    oriented_limbs,
    velocity_peak,
    window_mean_speed,
)
from infantroll.analysis.patterns import (
    F_RULES,
    LIMBS,
    STATIONARY,
    SUPPORT_LIMBS,
    TIMED_LIMBS,
    TIMING_CONVENTIONS,
    UNDETERMINED,
    UNDETERMINED_FIT,
    UNDETERMINED_TIMINGS,
    movement_pattern,
    support_pattern,
    swap_leading_following,
    timing_label,
)
from infantroll.analysis.sigmoid import (
    FIT_METHODS,
    MIN_FIT_SAMPLES,
    SigmoidFit,
    fit_logit_sigmoid,
    fit_sigmoid,
)
from infantroll.constants import ANALYSIS_SITE_KEYS


@dataclass(frozen=True)
class ClassifyOptions:
    """Settings of :func:`classify_roll`; the defaults are the paper's rescaled values.

    :class:`~infantroll.analysis.pipeline.AnalysisOptions` extends it, so an analysis's
    options can be passed as they are.

    Attributes
    ----------
    window_s : float, default 0.083
        Half-width (s) of the window around T_TR used for the stationary test and for
        synchronous timing.
    threshold_mm_s : float, default 300.0
        A limb is stationary if its mean speed in the window is below this (mm/s).
    r2_min : float, default 0.6
        Rolls whose torso fit has a lower R² are marked excluded.
    cutoff_hz : float or None, default 6.0
        Zero-phase 2nd-order Butterworth low-pass applied to every displacement before
        fitting and differentiating (K16's marker smoothing); None disables it.
    timing_convention : {"paper", "code"}, default "paper"
        ``"paper"``: peaking before the window is leading, after it following (the
        paper's text). ``"code"``: the reverse, which is how the authors' code labelled
        the rolls behind the paper's figures; use it only to reproduce those.
    fit_method : {"least_squares", "logit"}, default "least_squares"
        Our bounded sigmoid fit (:func:`~infantroll.analysis.sigmoid.fit_sigmoid`) or
        the authors' logit regression
        (:func:`~infantroll.analysis.sigmoid.fit_logit_sigmoid`), for sensitivity runs.
    f_rule : {"strict", "loose"}, default "strict"
        F needs four synchronous limbs (paper), or is every no-stationary roll (the
        authors' newest code).
    undetermined_timing : {"velocity_peak", "fit_midpoint"}, default "velocity_peak"
        How a moving limb whose fit is not determined is timed: by its model-free
        velocity peak, else ``"undetermined"``; or, as the authors' code labels every
        roll, by the fit's midpoint all the same (timing source ``"undetermined_fit"``),
        for the readings of the method (:mod:`infantroll.analysis.readings`).
    """

    window_s: float = 0.083
    threshold_mm_s: float = 300.0
    r2_min: float = 0.6
    cutoff_hz: float | None = 6.0
    timing_convention: str = "paper"
    fit_method: str = "least_squares"
    f_rule: str = "strict"
    undetermined_timing: str = "velocity_peak"

    def __post_init__(self) -> None:
        """Reject settings that cannot work (one line naming the field)."""
        one_of(self.timing_convention, "timing_convention", TIMING_CONVENTIONS)
        one_of(self.fit_method, "fit_method", FIT_METHODS)
        one_of(self.f_rule, "f_rule", F_RULES)
        one_of(self.undetermined_timing, "undetermined_timing", UNDETERMINED_TIMINGS)
        positive(self.window_s, "window_s")
        positive(self.threshold_mm_s, "threshold_mm_s")
        if not float(self.r2_min) <= 1.0:
            raise ValueError(f"r2_min must be a number <= 1, got {self.r2_min!r}")


@dataclass(frozen=True)
class RollPatterns:
    """Classification of one roll; see :func:`classify_roll`.

    Attributes
    ----------
    direction : str
        ``"left"`` or ``"right"``: the side rolled onto.
    support : str
        One of :data:`SUPPORT_PATTERNS`.
    movement : str
        One of :data:`MOVEMENT_PATTERNS`, ``"other"`` or ``"undetermined"`` (some limb
        has no trustworthy timing), under the chosen timing convention.
    movement_by_convention : dict of str to str
        The movement pattern under each of :data:`TIMING_CONVENTIONS`, so that the
        effect of the authors' reversed labels can be read off without re-running.
    excluded : bool
        True if the torso fit is too poor (R² below ``r2_min``), as in K16, or if the
        window around its midpoint does not overlap the recording. Excluded rolls are
        dropped from pattern and velocity statistics; their labels are still filled in
        (for a peak outside the recording, with the window moved to the nearest end) but
        should not be counted.
    exclusion_reason : str or None
        Why the roll is excluded; None if it is not.
    r2 : float
        R² of the torso sigmoid fit, against the unfiltered torso displacement.
    t_torso : float
        T_TR in s (same clock as ``t``): midpoint of the torso fit, i.e. the time of
        its peak displacement velocity in the rolling direction.
    normalized_velocity : dict of str to float
        Per limb in :data:`LIMBS`, 1/s: slope at the midpoint of the amplitude-normalised
        sigmoid fitted to that limb's displacement, signed (> 0 = towards the rolling
        side). NaN for a stationary IA or IL and for a limb that does not move at all.
    timing : dict of str to str
        Per limb in :data:`TIMED_LIMBS`, one of :data:`TIMING_LABELS`, under the chosen
        timing convention.
    timing_source : dict of str to str
        Per limb in :data:`TIMED_LIMBS`, one of :data:`TIMING_SOURCES` (or
        :data:`UNDETERMINED_FIT` with ``undetermined_timing="fit_midpoint"``): where its
        timing came from.
    model_free_timing : dict of str to str
        Per limb in :data:`TIMED_LIMBS`, the timing from the velocity peak alone (one of
        :data:`TIMING_LABELS`, chosen convention): the independent cross-check of the
        fit-based timing.
    peak_time : dict of str to float
        Per limb in :data:`LIMBS`, the time in s the timing used: the fitted midpoint
        (torso, and limbs timed by ``fit``) or the velocity peak (NaN where neither).
    velocity_peak_time : dict of str to float
        Per limb in :data:`LIMBS`, the model-free peak (:func:`velocity_peak`) in s,
        NaN where there is none inside the crop.
    mean_speed : dict of str to float
        For IA and IL, mean lateral speed in mm/s over the window around T_TR.
    forward : dict of str to bool
        Per limb in :data:`LIMBS`, True if the limb moves towards the rolling side
        (decides IAb/ILb): the sign of a determined fit's amplitude, else of the limb's
        main excursion over the crop (model-free, :func:`main_excursion`).
    fits : dict of str to SigmoidFit
        The sigmoid fit of each limb (on the oriented, filtered displacement in mm); its
        ``r2`` is scored against the unfiltered displacement, its ``determined`` says
        whether its midpoint may be used.
    """

    direction: str
    support: str
    movement: str
    movement_by_convention: dict[str, str]
    excluded: bool
    exclusion_reason: str | None
    r2: float
    t_torso: float
    normalized_velocity: dict[str, float]
    timing: dict[str, str]
    peak_time: dict[str, float]
    mean_speed: dict[str, float]
    forward: dict[str, bool]
    fits: dict[str, SigmoidFit]
    timing_source: dict[str, str]
    model_free_timing: dict[str, str]
    velocity_peak_time: dict[str, float]

    def to_record(self) -> dict[str, Any]:
        """Flat dict of scalars for one table row (``v_TR``, ``timing_IA``, ...)."""
        row: dict[str, Any] = {
            "direction": self.direction,
            "support": self.support,
            "movement": self.movement,
            **{f"movement_{k}_timing": v for k, v in self.movement_by_convention.items()},
            "excluded": self.excluded,
            "exclusion_reason": self.exclusion_reason,
            "r2": self.r2,
            "t_torso": self.t_torso,
        }
        row.update({f"v_{k}": v for k, v in self.normalized_velocity.items()})
        row.update({f"timing_{k}": v for k, v in self.timing.items()})
        row.update({f"timing_source_{k}": v for k, v in self.timing_source.items()})
        row.update({f"timing_mf_{k}": v for k, v in self.model_free_timing.items()})
        row.update({f"t_peak_{k}": v for k, v in self.peak_time.items()})
        row.update({f"t_vpeak_{k}": v for k, v in self.velocity_peak_time.items()})
        row.update({f"speed_{k}": v for k, v in self.mean_speed.items()})
        row.update({f"r2_{k}": f.r2 for k, f in self.fits.items()})
        row.update({f"fit_determined_{k}": f.determined for k, f in self.fits.items()})
        row.update({f"fit_reason_{k}": f.reason for k, f in self.fits.items()})
        return row


def _validated(t: np.ndarray, lateral_mm: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    missing = [k for k in ANALYSIS_SITE_KEYS if k not in lateral_mm]
    if missing:
        raise ValueError(f"lateral_mm lacks keys {missing}; required: {list(ANALYSIS_SITE_KEYS)}")
    series = {}
    for key in ANALYSIS_SITE_KEYS:
        arr = as_float_array(lateral_mm[key], f"lateral_mm[{key!r}]", ndim=1)
        if arr.shape != t.shape:
            raise ValueError(f"lateral_mm[{key!r}] has shape {arr.shape}, t has {t.shape}")
        series[key] = arr
    return series


def _exclusion_reasons(torso: SigmoidFit, t: np.ndarray, window_s: float,
                       r2_min: float) -> list[str]:
    reasons = []
    if not torso.r2 >= r2_min:
        reasons.append(f"torso fit R2 below r2_min: {torso.r2:.3f} < {r2_min:g}")
    if not torso.determined:
        reasons.append(f"torso fit not determined: {torso.reason}")
    if not t[0] - window_s < torso.t_mid < t[-1] + window_s:
        reasons.append(f"torso peak outside the recording: at {torso.t_mid:.3f} s, samples "
                       f"{t[0]:.3f}..{t[-1]:.3f} s")
    return reasons


def _timings(fits: Mapping[str, SigmoidFit], vpeak: Mapping[str, float],
             stationary: Mapping[str, bool], t_torso: float, window_s: float,
             undetermined_timing: str = "velocity_peak",
             ) -> tuple[dict[str, str], dict[str, str], dict[str, str], dict[str, float]]:
    """Timing, its source, the model-free timing and the time used, per timed limb."""
    timing, source, model_free, used = {}, {}, {}, {}
    nan = float("nan")
    for limb in TIMED_LIMBS:
        fit, peak = fits[limb], vpeak[limb]
        # A limb without any movement has no peak: it counts as stationary.
        if stationary[limb] or not np.isfinite(fit.t_mid):
            timing[limb] = model_free[limb] = source[limb] = STATIONARY
            used[limb] = nan
            continue
        model_free[limb] = (timing_label(peak, t_torso, window_s) if np.isfinite(peak)
                            else UNDETERMINED)
        if fit.determined:
            timing[limb], source[limb], used[limb] = (
                timing_label(fit.t_mid, t_torso, window_s), "fit", fit.t_mid)
        elif undetermined_timing == "fit_midpoint":
            timing[limb], source[limb], used[limb] = (
                timing_label(fit.t_mid, t_torso, window_s), UNDETERMINED_FIT, fit.t_mid)
        elif np.isfinite(peak):
            timing[limb], source[limb], used[limb] = model_free[limb], "velocity_peak", peak
        else:
            timing[limb] = source[limb] = UNDETERMINED
            used[limb] = nan
    return timing, source, model_free, used


def _forward(fit: SigmoidFit, x: np.ndarray) -> bool:
    """Direction of a limb: a determined fit's, else its main excursion (model-free)."""
    if fit.determined:
        return bool(fit.amplitude > 0)
    return main_excursion(x) > 0


def classify_roll(
    t: np.ndarray,
    lateral_mm: Mapping[str, np.ndarray],
    options: ClassifyOptions | None = None,
    *,
    direction: str | None = None,
) -> RollPatterns:
    """Classify one roll into support and movement patterns.

    Parameters
    ----------
    t : numpy.ndarray
        Sample times in s, shape (n,), uniform (100 Hz in our rollouts).
    lateral_mm : mapping of str to numpy.ndarray
        Keys ``torso``, ``left_wrist``, ``right_wrist``, ``left_ankle``, ``right_ankle``:
        world-lateral displacement of each analysis site from its position at episode
        start, in mm, positive towards the infant's left; each shape (n,).
    options : ClassifyOptions or None
        The settings (window, threshold, R² limit, low-pass, timing convention, fit
        method, F rule); an :class:`~infantroll.analysis.pipeline.AnalysisOptions`
        works as is. None: the defaults.
    direction : {"left", "right"} or None, default None
        Side rolled onto if known from elsewhere; None derives it with
        :func:`roll_direction` from the (filtered) torso displacement.

    Returns
    -------
    RollPatterns
        Direction, patterns, exclusion flag, fits and the per-limb quantities.

    Raises
    ------
    ValueError
        On bad shapes, missing keys, NaN/inf, non-uniform ``t``, too few samples, or a
        torso that does not move at all.

    Notes
    -----
    Procedure (paper, Methods and Appendix; K16):

    1. Low-pass every series (``cutoff_hz``). Decide the roll direction, relabel the
       sites as TR/IA/CA/IL/CL and negate everything for a right roll, so positive means
       "towards the rolling side".
    2. Fit a logistic to each limb (:func:`~infantroll.analysis.sigmoid.fit_sigmoid`).
       ``T_TR`` is the torso midpoint; normalised velocity is ``sign(b) / (4 tau)`` (1/s).
       The roll is excluded if the torso fit has ``R² < r2_min`` (K16) or if ``T_TR``
       lies more than ``window_s`` outside the recording (no window to test in). R² is
       scored against the *unfiltered* displacement: low-passed noise over a few hundred
       ms is smooth enough for a four-parameter sigmoid to reach R² > 0.6 by chance, so
       scoring the filtered series (as the authors' code does) would let noise through.
    3. IA and IL are stationary if their mean lateral speed over
       ``T_TR ± window_s`` is below ``threshold_mm_s``. CA and CL are never tested
       (only the ipsilateral limbs define support patterns).
    4. Each moving limb's peak time is compared with ``T_TR``: within ``window_s`` it
       is synchronous, earlier leading, later following (paper wording; ``"code"``
       swaps the last two). The peak time is the midpoint of the limb's fit if that fit
       is determined (``SigmoidFit.determined``), otherwise the model-free velocity
       peak (:func:`velocity_peak`); if neither exists the limb's timing is
       ``"undetermined"`` (``timing_source`` records which; ``undetermined_timing=
       "fit_midpoint"`` uses the fit's midpoint instead, as the authors do). A CA/CL that does not
       move at all has no peak and is labelled stationary. An undetermined torso fit
       excludes the roll. The stationary test (step 3) uses no limb fit, so it needs
       no fallback.
    5. Support pattern from the stationary flags and the direction of the other
       ipsilateral limb (a determined fit's, else its net displacement); movement
       pattern from the (IL, IA, CA, CL) timing tuple; F needs all four limbs
       synchronous; a tuple with an undetermined limb is ``"undetermined"``, any other
       tuple ``"other"``.

    The defaults are the paper's rescaled values (K16 used 250 ms and 100 mm/s for
    real infants, who roll about 6 times slower). Differences from the authors' code:
    timing labels follow the paper (the code swaps leading/following); the stationary
    test averages the speed ``|v|`` (the code takes ``|mean v|``; equal when the limb
    moves one way within the window) with a strict "below"; the fit is a bounded
    nonlinear least-squares fit at the native rate instead of a logit regression after
    resampling to 60 Hz; F requires four synchronous limbs (the newest code puts every
    no-stationary roll in F).
    """
    opts = options or ClassifyOptions()
    t, series = _checked(t, lateral_mm, opts.cutoff_hz)
    direction, limbs, recorded = oriented_limbs(t, series, cutoff_hz=opts.cutoff_hz,
                                                direction=direction)
    fits = _fit_limbs(t, limbs, recorded, opts.fit_method)
    vpeak = {limb: velocity_peak(t, x, main_excursion(x) or 1) for limb, x in limbs.items()}
    t_torso = fits["TR"].t_mid
    if not np.isfinite(t_torso):
        raise ValueError("the torso marker does not move; no roll to classify")
    window_s = float(opts.window_s)
    reasons = _exclusion_reasons(fits["TR"], t, window_s, opts.r2_min)
    t_ref = _window_centre(t, t_torso, window_s)
    speed = {k: window_mean_speed(t, limbs[k], t_ref, window_s) for k in SUPPORT_LIMBS}
    stationary = {k: speed.get(k, np.inf) < float(opts.threshold_mm_s) for k in LIMBS}
    paper_timing, source, paper_mf, used = _timings(fits, vpeak, stationary, t_ref, window_s,
                                                    opts.undetermined_timing)
    by_convention = {"paper": paper_timing, "code": swap_leading_following(paper_timing)}
    paper = opts.timing_convention == "paper"
    timing = by_convention[opts.timing_convention]
    forward = {limb: _forward(f, limbs[limb]) for limb, f in fits.items()}
    return RollPatterns(
        direction=direction,
        support=support_pattern(stationary["IA"], stationary["IL"],
                                ia_forward=forward["IA"], il_forward=forward["IL"]),
        movement=movement_pattern(timing, f_rule=opts.f_rule),
        movement_by_convention={k: movement_pattern(v, f_rule=opts.f_rule)
                                for k, v in by_convention.items()},
        excluded=bool(reasons),
        exclusion_reason="; ".join(reasons) or None,
        r2=fits["TR"].r2,
        t_torso=t_torso,
        normalized_velocity=_normalized_velocities(fits, stationary),
        timing=timing,
        peak_time={"TR": t_torso, **used},
        mean_speed=speed,
        forward=forward,
        fits=fits,
        timing_source=source,
        model_free_timing=paper_mf if paper else swap_leading_following(paper_mf),
        velocity_peak_time=vpeak,
    )


def _checked(t: np.ndarray, lateral_mm: Mapping[str, np.ndarray], cutoff_hz: float | None
             ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """``t`` and the recorded series, checked: keys, shapes, finite, length, uniform ``t``."""
    t = as_float_array(t, "t", ndim=1)
    series = _validated(t, lateral_mm)
    needed = MIN_FIT_SAMPLES if cutoff_hz is None else max(MIN_FIT_SAMPLES, min_filter_length())
    if t.size < needed:
        raise ValueError(f"a roll needs at least {needed} samples, got {t.size}")
    sample_rate(t)  # rejects a non-uniform t before anything is filtered
    return t, series


def _fit_limbs(t: np.ndarray, limbs: Mapping[str, np.ndarray],
               recorded: Mapping[str, np.ndarray], fit_method: str) -> dict[str, SigmoidFit]:
    """A sigmoid per limb on the filtered series, R² against the recorded one (step 2)."""
    fit = fit_sigmoid if fit_method == "least_squares" else fit_logit_sigmoid
    # The torso's R² is judged by r2_min (K16's exclusion), not twice.
    return {limb: fit(t, x, r2_against=recorded[limb],
                      **({"min_r2": -np.inf} if limb == "TR" else {}))
            for limb, x in limbs.items()}


def _window_centre(t: np.ndarray, t_torso: float, window_s: float) -> float:
    """Centre of the window the stationary test and the timings use.

    An excluded roll still gets labels (never counted); a peak outside the recording
    is tested at the nearest end so that every field stays defined.
    """
    if t[0] - window_s < t_torso < t[-1] + window_s:
        return t_torso
    return float(np.clip(t_torso, t[0], t[-1]))


def _normalized_velocities(fits: Mapping[str, SigmoidFit],
                           stationary: Mapping[str, bool]) -> dict[str, float]:
    """Each limb's normalised velocity; NaN where stationary or the fit is undetermined."""
    nan = float("nan")
    # The normalised velocity of an undetermined fit is as untrustworthy as its midpoint.
    return {k: nan if stationary[k] or not f.determined else f.normalized_velocity
            for k, f in fits.items()}

