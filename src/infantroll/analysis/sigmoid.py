"""Logistic (sigmoid) fits of marker displacements, as in Kobayashi et al. (2016)."""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass

import numpy as np
from scipy.special import expit

from infantroll.analysis._checks import as_float_array, sample_rate

#: Fewest samples a fit accepts (four parameters plus some residual freedom).
MIN_FIT_SAMPLES = 6

# Search box in normalised time u = (t - t[0]) / span. The midpoint may lie up to half a
# window outside the data, so a limb that peaks just after the crop still gets a late
# midpoint instead of being pinned to the last sample.
_MID_LO, _MID_HI = -0.5, 1.5
# Longest time constant: one window length; slower curves are indistinguishable from a
# straight line over the window anyway.
_TAU_HI = 1.0
# Amplitude limit in units of the data range: a sigmoid seen over only part of its
# rise needs more than the observed range, but not unboundedly more.
_AMP_HI = 20.0
_GRID_MID = 31

# -- when a fit is *determined* (its midpoint can be trusted) ---------------------------
# The search box above stays as it is; instead every fit says whether its optimum is
# a property of the data or of the box. These are the only knobs of that judgement.
#: A parameter closer to a bound than this fraction of its box width sits *on* the
#: bound: the optimiser wanted to go further, so the value reflects the box.
BOUND_RTOL = 1e-3
#: Largest fitted amplitude, in units of the observed range, that counts as seen. The
#: data must cover at least a fifth of the fitted transition (a midpoint at most about
#: 1.4 time constants beyond the samples): a limb peaking just after the crop (ratio
#: 2-3) keeps its extrapolated midpoint, a curve bent into a bump or a convex rise
#: (ratios of 10 and more on the shipped policy) does not.
MAX_AMPLITUDE_RATIO = 5.0
#: Lowest R² of a fit against the limb's own data for its midpoint to count; the value
#: K16 use to exclude torso fits, applied to every limb.
DETERMINED_R2_MIN = 0.6
#: Clip of the normalised series before the logit (the authors' value).
_LOGIT_CLIP = 1e-5
#: Sigmoid fits by name: ours (:func:`fit_sigmoid`) and the authors' logit regression
#: (:func:`fit_logit_sigmoid`), for the sensitivity analysis.
FIT_METHODS: tuple[str, ...] = ("least_squares", "logit")
_GRID_TAU = 18
# Below this range (relative to the data scale) a series counts as constant.
_FLAT_RTOL = 1e-12
#: Why a fit is not determined, by kind (:func:`fit_reason_kinds`); a reason may name
#: several.
FIT_REASON_KINDS: tuple[str, ...] = ("midpoint after the crop", "midpoint before the crop",
                                     "time constant on the bound", "amplitude too large",
                                     "R2 below the limit")
_MIDPOINT_REASON = re.compile(r"midpoint on the search bound \(([+-][0-9.]+) windows")


@dataclass(frozen=True)
class SigmoidFit:
    """Least-squares fit of ``y(t) = offset + amplitude / (1 + exp(-(t - t_mid) / tau))``.

    Attributes
    ----------
    offset : float
        Level before the transition, in the units of ``y`` (mm for displacements).
    amplitude : float
        Signed size of the transition (same units); > 0 means ``y`` increases.
    t_mid : float
        Midpoint in s: the time of the steepest slope (peak velocity). NaN if ``y`` is
        constant.
    tau : float
        Time constant in s (> 0). NaN if ``y`` is constant.
    r2 : float
        Coefficient of determination of the fit on ``y``; NaN if ``y`` is constant.
    determined : bool
        True if the midpoint is a property of the data: the optimum lies on no search
        bound, the amplitude is at most :data:`MAX_AMPLITUDE_RATIO` times the observed
        range and R² reaches :data:`DETERMINED_R2_MIN` (or the caller's minimum). An
        undetermined fit still holds its parameters, but its ``t_mid`` and direction
        must not be used as a timing.
    reason : str or None
        Why the fit is not determined ("; "-joined); None when it is.
    """

    offset: float
    amplitude: float
    t_mid: float
    tau: float
    r2: float
    determined: bool = True
    reason: str | None = None

    @property
    def normalized_velocity(self) -> float:
        """Slope at the midpoint of the amplitude-normalised sigmoid, in 1/s.

        ``sign(amplitude) / (4 * tau)``: positive for a transition towards larger ``y``.
        NaN when there is no transition.
        """
        if self.amplitude == 0 or not np.isfinite(self.tau):
            return float("nan")
        return float(np.sign(self.amplitude) / (4.0 * self.tau))

    @property
    def peak_velocity(self) -> float:
        """Slope at the midpoint, ``amplitude / (4 * tau)``, in units of ``y`` per s."""
        if not np.isfinite(self.tau):
            return float("nan")
        return float(self.amplitude / (4.0 * self.tau))

    def __call__(self, t: np.ndarray) -> np.ndarray:
        """Evaluate the fitted curve at times ``t`` (s)."""
        t = np.asarray(t, dtype=np.float64)
        if not np.isfinite(self.tau):
            return np.full_like(t, self.offset)
        return self.offset + self.amplitude * expit((t - self.t_mid) / self.tau)


def logistic(
    t: np.ndarray, *, t_mid: float, tau: float, amplitude: float = 1.0, offset: float = 0.0
) -> np.ndarray:
    """Logistic curve ``offset + amplitude / (1 + exp(-(t - t_mid) / tau))``.

    Parameters
    ----------
    t : numpy.ndarray
        Times in s.
    t_mid : float
        Midpoint (s).
    tau : float
        Time constant (s), > 0.
    amplitude, offset : float
        Size and start level of the transition.

    Returns
    -------
    numpy.ndarray
        Curve values, same shape as ``t``.
    """
    if not tau > 0:
        raise ValueError(f"tau must be > 0, got {tau!r}")
    return offset + amplitude * expit((np.asarray(t, dtype=np.float64) - t_mid) / tau)


def fit_sigmoid(t: np.ndarray, y: np.ndarray, *, r2_against: np.ndarray | None = None,
                min_r2: float = DETERMINED_R2_MIN) -> SigmoidFit:
    """Fit a four-parameter logistic to a uniformly sampled series.

    Parameters
    ----------
    t : numpy.ndarray
        Times in s, shape (n,), strictly increasing and uniform, n >= 6.
    y : numpy.ndarray
        Values (e.g. lateral displacement in mm), shape (n,), finite.
    r2_against : numpy.ndarray or None
        Score R² against this series instead of ``y`` (e.g. the unfiltered recording
        when ``y`` is low-passed); same shape as ``y``.
    min_r2 : float, default :data:`DETERMINED_R2_MIN`
        A fit with a lower R² is not determined.

    Returns
    -------
    SigmoidFit
        Fitted parameters and R².

    Raises
    ------
    ValueError
        If the shapes differ, the series is too short, non-finite or not uniform.

    Notes
    -----
    Model: ``y(t) = a + b * s((t - m) / tau)`` with the logistic ``s(x) = 1 / (1 + e^-x)``.
    Its amplitude-normalised form ``s((t - m) / tau)`` has slope ``1 / (4 tau)`` at the
    midpoint ``m``, which is the normalised velocity of Kobayashi et al. (2016) (1/s),
    and ``m`` is the time of peak velocity.

    The fit is a bounded nonlinear least-squares fit (``scipy.optimize.least_squares``,
    trust-region reflective, analytic Jacobian) on time and values scaled to order one:

    * initial guess: a grid over ``m`` and ``log tau``; for each grid point ``a`` and
      ``b`` follow in closed form (the model is linear in them), and the grid point with
      the smallest residual starts the local fit;
    * bounds: ``m`` within half a window before the first and after the last sample,
      ``tau`` between a quarter sample and the window length, ``|b|`` up to 20 times the
      data range.

    R² is ``1 - SS_res / SS_tot`` on ``y`` (or ``r2_against``). A constant ``y`` has no
    transition: the result has ``amplitude = 0``, NaN for ``t_mid``, ``tau`` and ``r2``
    and is not determined.

    ``determined`` (see :class:`SigmoidFit`) is False when a parameter lies within
    :data:`BOUND_RTOL` of its box width from a bound, when ``|amplitude|`` exceeds
    :data:`MAX_AMPLITUDE_RATIO` times the observed range of ``y``, or when R² is below
    ``min_r2``. The box is not moved: a limb whose path inside the window is not
    sigmoid-shaped (a bump, a dip, a convex rise) drives the optimum to a bound or to
    a huge amplitude, and the midpoint it reports is then an artefact of the box. The authors' code
    instead regresses the logit of the min-max normalised series on time; that
    linearisation weights samples near 0 and 1 heavily and is undefined at the clip
    limits, so it is not used here.
    """
    t = as_float_array(t, "t", ndim=1)
    y = as_float_array(y, "y", ndim=1)
    if t.shape != y.shape:
        raise ValueError(f"t and y must have the same shape, got {t.shape} and {y.shape}")
    scored = y if r2_against is None else as_float_array(r2_against, "r2_against", ndim=1)
    if scored.shape != y.shape:
        raise ValueError(f"r2_against must have the shape of y {y.shape}, got {scored.shape}")
    if t.size < MIN_FIT_SAMPLES:
        raise ValueError(f"a sigmoid fit needs at least {MIN_FIT_SAMPLES} samples, got {t.size}")
    fs = sample_rate(t)
    y_mean = float(np.mean(y))
    y_range = float(np.ptp(y))
    if y_range <= _FLAT_RTOL * max(1.0, float(np.max(np.abs(y)))):
        nan = float("nan")
        return SigmoidFit(offset=y_mean, amplitude=0.0, t_mid=nan, tau=nan, r2=nan,
                          determined=False, reason="no transition: the series is constant")
    span = float(t[-1] - t[0])
    u = (t - t[0]) / span
    z = (y - y_mean) / y_range
    tau_lo = 0.25 / (fs * span)
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        params = _fit_normalised(u, z, tau_lo)
    a, b, m, s = params
    fit = SigmoidFit(
        offset=float(y_mean + a * y_range),
        amplitude=float(b * y_range),
        t_mid=float(t[0] + m * span),
        tau=float(s * span),
        r2=float("nan"),
    )
    r2 = r_squared(scored, fit(t))
    reasons = _bound_reasons(params, tau_lo)
    ratio = abs(b)
    if ratio > MAX_AMPLITUDE_RATIO:
        reasons.append(f"amplitude {ratio:.1f} x the observed range (max "
                       f"{MAX_AMPLITUDE_RATIO:g})")
    reasons += _r2_reasons(r2, min_r2)
    return SigmoidFit(fit.offset, fit.amplitude, fit.t_mid, fit.tau, r2,
                      determined=not reasons, reason="; ".join(reasons) or None)


def fit_reason_kinds(reason: str) -> list[str]:
    """The :data:`FIT_REASON_KINDS` a fit's reason (``SigmoidFit.reason``) names."""
    kinds = []
    match = _MIDPOINT_REASON.search(reason)
    if match:
        # The midpoint is in crop lengths from the first sample: >= 1 lies after the crop.
        kinds.append(FIT_REASON_KINDS[0] if float(match.group(1)) >= 1.0
                     else FIT_REASON_KINDS[1])
    for needle, kind in (("time constant on", FIT_REASON_KINDS[2]),
                         ("amplitude", FIT_REASON_KINDS[3]), ("R2 ", FIT_REASON_KINDS[4])):
        if needle in reason:
            kinds.append(kind)
    return kinds


def r_squared(y: np.ndarray, model: np.ndarray) -> float:
    """``1 - SS_res / SS_tot`` of ``model`` against ``y``; NaN for a constant ``y``."""
    ss_tot = float(np.sum((y - np.mean(y)) ** 2))
    if ss_tot == 0:
        return float("nan")
    return 1.0 - float(np.sum((y - model) ** 2)) / ss_tot


def _r2_reasons(r2: float, min_r2: float) -> list[str]:
    if not r2 >= min_r2:
        return [f"R2 {r2:.3f} below {min_r2:g}"]
    return []


def _bound_reasons(params: np.ndarray, tau_lo: float) -> list[str]:
    """Which fitted parameters sit on the search box (normalised units)."""
    _, b, m, s = params
    reasons = []
    mid_tol = BOUND_RTOL * (_MID_HI - _MID_LO)
    if m <= _MID_LO + mid_tol or m >= _MID_HI - mid_tol:
        reasons.append(f"midpoint on the search bound ({m:+.3f} windows from the start, "
                       f"box {_MID_LO:g}..{_MID_HI:g})")
    # tau spans orders of magnitude: judge it on a log scale.
    log_tol = BOUND_RTOL * np.log(_TAU_HI / tau_lo)
    if np.log(s) <= np.log(tau_lo) + log_tol or np.log(s) >= np.log(_TAU_HI) - log_tol:
        reasons.append(f"time constant on the search bound ({s:.4f} windows, box "
                       f"{tau_lo:.4f}..{_TAU_HI:g})")
    if abs(b) >= _AMP_HI * (1.0 - BOUND_RTOL):
        reasons.append(f"amplitude at or beyond the search bound ({abs(b):.1f} x range)")
    return reasons


def fit_logit_sigmoid(t: np.ndarray, y: np.ndarray, *,
                      r2_against: np.ndarray | None = None,
                      min_r2: float = DETERMINED_R2_MIN) -> SigmoidFit:
    """The authors' sigmoid fit: a straight line through the logit of the normalised data.

    Written from its description (reference notes, section 3.3), for the sensitivity
    analysis: min-max normalise ``y`` to [0, 1], clip to [1e-5, 1 - 1e-5], take the
    logit and fit ``logit ~ beta0 + beta1 t`` by ordinary least squares; the midpoint
    is ``-beta0 / beta1`` and the time constant ``1 / |beta1|``. Amplitude and offset
    are the observed range and end level, so the curve is scaled back to ``y`` for R².

    Parameters and result as :func:`fit_sigmoid`. The fit is determined if R² reaches
    ``min_r2`` and the midpoint lies within the box :func:`fit_sigmoid` searches (half
    a window before the first to half a window after the last sample); the amplitude
    rule does not apply (the amplitude is the observed range by construction).
    """
    t = as_float_array(t, "t", ndim=1)
    y = as_float_array(y, "y", ndim=1)
    if t.shape != y.shape or t.size < MIN_FIT_SAMPLES:
        raise ValueError(f"t and y must have the same shape with at least {MIN_FIT_SAMPLES} "
                         f"samples, got {t.shape} and {y.shape}")
    scored = y if r2_against is None else as_float_array(r2_against, "r2_against", ndim=1)
    lo, span_y = float(np.min(y)), float(np.ptp(y))
    if span_y <= _FLAT_RTOL * max(1.0, float(np.max(np.abs(y)))):
        nan = float("nan")
        return SigmoidFit(offset=float(np.mean(y)), amplitude=0.0, t_mid=nan, tau=nan,
                          r2=nan, determined=False,
                          reason="no transition: the series is constant")
    z = np.clip((y - lo) / span_y, _LOGIT_CLIP, 1.0 - _LOGIT_CLIP)
    slope, intercept = np.polyfit(t, np.log(z / (1.0 - z)), 1)
    nan = float("nan")
    if slope == 0 or not np.isfinite(slope):
        return SigmoidFit(offset=lo, amplitude=0.0, t_mid=nan, tau=nan, r2=nan,
                          determined=False, reason="logit regression has no slope")
    t_mid, tau = float(-intercept / slope), float(1.0 / abs(slope))
    # A falling series is the mirror image: start at the top and go down by the range.
    offset, amp = (lo, span_y) if slope > 0 else (lo + span_y, -span_y)
    fit = SigmoidFit(offset=offset, amplitude=amp, t_mid=t_mid, tau=tau, r2=nan)
    r2 = r_squared(scored, fit(t))
    span = float(t[-1] - t[0])
    reasons = _r2_reasons(r2, min_r2)
    if not t[0] + _MID_LO * span <= t_mid <= t[0] + _MID_HI * span:
        reasons.append(f"midpoint {t_mid:.3f} s outside the box "
                       f"{t[0] + _MID_LO * span:.3f}..{t[0] + _MID_HI * span:.3f} s")
    return SigmoidFit(offset, amp, t_mid, tau, r2, determined=not reasons,
                      reason="; ".join(reasons) or None)



def _grid_guess(u: np.ndarray, z: np.ndarray, tau_lo: float) -> np.ndarray:
    """Best (a, b, m, s) on a midpoint x time-constant grid, a and b in closed form."""
    mids = np.linspace(_MID_LO, _MID_HI, _GRID_MID)
    taus = np.geomspace(tau_lo, _TAU_HI, _GRID_TAU)
    basis = expit((u[None, None, :] - mids[:, None, None]) / taus[None, :, None])
    centred = basis - basis.mean(axis=-1, keepdims=True)
    var = np.sum(centred**2, axis=-1)
    cov = centred @ (z - z.mean())
    explained = np.where(var > 1e-12, cov**2 / np.where(var > 1e-12, var, 1.0), -np.inf)
    i, j = np.unravel_index(int(np.argmax(explained)), explained.shape)
    b = cov[i, j] / var[i, j] if var[i, j] > 1e-12 else 0.0
    a = z.mean() - b * basis[i, j].mean()
    return np.array([a, b, mids[i], taus[j]])


def _sse(params: np.ndarray, u: np.ndarray, z: np.ndarray) -> float:
    a, b, m, s = params
    return float(np.sum((a + b * expit((u - m) / s) - z) ** 2))


def _fit_normalised(u: np.ndarray, z: np.ndarray, tau_lo: float) -> np.ndarray:
    """Local least-squares refinement of the grid guess inside the bounds."""
    from scipy.optimize import least_squares  # here: slow to import, needed only to fit

    lower = np.array([-1.0 - _AMP_HI, -_AMP_HI, _MID_LO, tau_lo])
    upper = np.array([1.0 + _AMP_HI, _AMP_HI, _MID_HI, _TAU_HI])
    guess = _grid_guess(u, z, tau_lo)
    # least_squares needs a start strictly inside the box.
    margin = 1e-9 * (upper - lower)
    x0 = np.clip(guess, lower + margin, upper - margin)

    def residual(p: np.ndarray) -> np.ndarray:
        a, b, m, s = p
        return a + b * expit((u - m) / s) - z

    def jacobian(p: np.ndarray) -> np.ndarray:
        _, b, m, s = p
        x = (u - m) / s
        sig = expit(x)
        slope = b * sig * (1.0 - sig)
        return np.column_stack([np.ones_like(u), sig, -slope / s, -slope * x / s])

    try:
        result = least_squares(residual, x0, jac=jacobian, bounds=(lower, upper),
                               method="trf", x_scale="jac", max_nfev=200)
    except (ValueError, np.linalg.LinAlgError):
        return guess
    if not np.all(np.isfinite(result.x)) or _sse(result.x, u, z) > _sse(guess, u, z):
        return guess
    return result.x
