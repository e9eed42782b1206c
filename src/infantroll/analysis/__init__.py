"""Measure recorded rolls the way infant-motor studies measure real babies.

Pure functions, numpy in, numpy/pandas out:

* :func:`classify_roll` - support and movement patterns of one roll (K16 method), each
  limb's timing from a *determined* sigmoid fit or else its model-free velocity peak
  (``timing_source``), ``"undetermined"`` where neither exists;
* :func:`laterality_index`, :func:`jensen_shannon` (divergence, base 2 by default);
* :func:`actuation_profiles` - mean absolute control per body part, 6 Hz low-pass;
* :func:`model_summary`, :func:`condition_summary`, :func:`pattern_distribution`,
  :func:`jsd_table` - tidy tables;
* :func:`real_infant_patterns`, :func:`real_infant_durations` - K16, K21, S24 data;
* :func:`analyze_run` and :func:`lateral_displacements` - from evaluation folders to
  ``<run>/analysis/`` (JSDs with bootstrap intervals, timing tuples and shares, the
  fit vs model-free cross-check); :func:`write_sensitivity` - ``sensitivity.csv``;
* :mod:`infantroll.analysis.synthetic` - rolls with known patterns for tests and smoke runs.

Paper vs the authors' code
--------------------------
Where the ICDL paper and the authors' analysis code (GitHub Eagle-rgb/MIMo) disagree:

* leading/following: the paper's wording (peak before the window = leading); the code
  swaps the two labels. ``timing_convention="code"`` reproduces the code, and every
  result records the movement pattern under both conventions.
* pattern F needs all four limbs synchronous (paper, older code); the newest code puts
  every no-stationary roll in F.
* JSD in bits (base 2, so 1 = no overlap as the paper states); the code used nats.
* K16 movement rows: the corrected age assignment by default, the code's (the paper's
  figure) on request (:mod:`infantroll.analysis.reference`).

Where we follow the code because the paper is silent: crop at side-lying from the
episode start, skip rolls with 26 or fewer samples, 2nd-order 6 Hz zero-phase
Butterworth on markers, only IA/IL tested for stationarity, window as a half-width,
direction from the torso's final lateral displacement, movement JSDs over A-F only,
actuation as the mean of absolute commands per chain.

Where we differ from both, and why: sigmoids by bounded nonlinear least squares (the
code's logit regression is unstable near the clip limits), and a fit's midpoint is used
only when the fit is determined (off its search bounds, amplitude at most 5x the
observed range, R² >= 0.6), else the model-free velocity peak; native 100 Hz instead of
resampling to 60 Hz (no camera to imitate); the stationary test averages speed
``|v|`` with a strict "below" (the code: ``|mean v| <=``); R² is scored against the
unfiltered torso displacement (smoothed noise can fit a sigmoid by chance).
"""

from infantroll.analysis.actuation import (
    BODY_PARTS,
    actuation_profiles,
    chain_actuators,
    ipsi_contra_profiles,
)
from infantroll.analysis.classify import ClassifyOptions, RollPatterns, classify_roll
from infantroll.analysis.divergence import JSD_BASE, bootstrap_jsd, jensen_shannon
from infantroll.analysis.filtering import lowpass
from infantroll.analysis.limbs import roll_direction, velocity_peak
from infantroll.analysis.patterns import (
    LIMBS,
    MOVEMENT_PATTERNS,
    OTHER_MOVEMENT,
    SUPPORT_PATTERNS,
    TIMING_CONVENTIONS,
    TIMING_LABELS,
    TIMING_SOURCES,
    TIMINGS,
    UNDETERMINED,
)
from infantroll.analysis.pipeline import (
    AnalysisOptions,
    analyze_run,
    episode_table,
    lateral_displacements,
)
from infantroll.analysis.reference import (
    ASSIGNMENTS,
    DEFAULT_ASSIGNMENT,
    assignment_note,
    real_infant_distribution,
    real_infant_durations,
    real_infant_patterns,
)
from infantroll.analysis.sensitivity import sensitivity_table, write_sensitivity
from infantroll.analysis.sigmoid import SigmoidFit, fit_logit_sigmoid, fit_sigmoid, logistic
from infantroll.analysis.summaries import (
    SUCCESS_LINE,
    condition_summary,
    jsd_table,
    laterality_index,
    model_summary,
    pattern_distribution,
    timing_cross_check,
    timing_shares,
    timing_tuples,
)

__all__ = [
    "ASSIGNMENTS",
    "BODY_PARTS",
    "DEFAULT_ASSIGNMENT",
    "JSD_BASE",
    "LIMBS",
    "MOVEMENT_PATTERNS",
    "OTHER_MOVEMENT",
    "SUCCESS_LINE",
    "SUPPORT_PATTERNS",
    "TIMING_CONVENTIONS",
    "TIMINGS",
    "TIMING_LABELS",
    "TIMING_SOURCES",
    "UNDETERMINED",
    "AnalysisOptions",
    "RollPatterns",
    "SigmoidFit",
    "actuation_profiles",
    "analyze_run",
    "assignment_note",
    "bootstrap_jsd",
    "chain_actuators",
    "ClassifyOptions",
    "classify_roll",
    "condition_summary",
    "episode_table",
    "fit_logit_sigmoid",
    "fit_sigmoid",
    "ipsi_contra_profiles",
    "jensen_shannon",
    "jsd_table",
    "lateral_displacements",
    "laterality_index",
    "logistic",
    "lowpass",
    "model_summary",
    "pattern_distribution",
    "real_infant_distribution",
    "real_infant_durations",
    "real_infant_patterns",
    "roll_direction",
    "sensitivity_table",
    "timing_cross_check",
    "timing_shares",
    "timing_tuples",
    "velocity_peak",
    "write_sensitivity",
]
