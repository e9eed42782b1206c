"""Property-based tests of the analysis' pure functions (hypothesis, derandomized).

Sigmoid fits recover known parameters and never return NaN as if it were a result;
pattern labels stay in their allowed sets and a mirrored roll gets the same labels
(docs/analysis.md: a right roll is relabelled and negated); the JSD lies in [0, ln 2],
is symmetric, 0 exactly for equal distributions, and equals SciPy's squared distance.
"""

import math

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.spatial.distance import jensenshannon

from infantroll.analysis.classify import classify_roll
from infantroll.analysis.divergence import jensen_shannon
from infantroll.analysis.patterns import (
    MOVEMENT_PATTERNS,
    OTHER_MOVEMENT,
    SUPPORT_PATTERNS,
    TIMING_LABELS,
    TIMINGS,
    UNDETERMINED,
    movement_pattern,
    support_pattern,
    timing_label,
)
from infantroll.analysis.sigmoid import fit_sigmoid, logistic
from infantroll.analysis.synthetic import LIMB_KINDS, synthetic_roll

PROPERTY = settings(max_examples=40, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow])
SLOW = settings(PROPERTY, max_examples=15)
T = np.arange(60) / 100.0  # 0.6 s at 100 Hz, the analysis window


# -- sigmoid fits ----------------------------------------------------------------------
@PROPERTY
@given(t_mid=st.floats(0.2, 0.4), tau=st.floats(0.02, 0.08),
       amplitude=st.floats(20, 300) | st.floats(-300, -20), offset=st.floats(-100, 100),
       noise=st.floats(0, 0.01), seed=st.integers(0, 2**16))
def test_a_noisy_sigmoid_is_recovered(t_mid, tau, amplitude, offset, noise, seed):
    clean = logistic(T, t_mid=t_mid, tau=tau, amplitude=amplitude, offset=offset)
    y = clean + np.random.default_rng(seed).normal(0, noise * abs(amplitude), T.size)
    fit = fit_sigmoid(T, y)
    assert fit.determined, fit.reason
    assert abs(fit.t_mid - t_mid) < 0.005
    assert abs(fit.tau - tau) < 0.15 * tau + 0.002
    assert abs(fit.amplitude - amplitude) < 0.05 * abs(amplitude)
    assert fit.r2 > 0.99


@PROPERTY
@given(st.lists(st.floats(-1e4, 1e4), min_size=6, max_size=60))
def test_any_series_gets_finite_parameters_or_is_flagged_undetermined(values):
    y = np.asarray(values)
    fit = fit_sigmoid(np.arange(y.size) / 100.0, y)
    params = (fit.offset, fit.amplitude, fit.t_mid, fit.tau, fit.r2)
    if fit.determined:
        assert all(math.isfinite(p) for p in params), fit
        assert fit.tau > 0
    if not all(math.isfinite(p) for p in params):
        assert not fit.determined and fit.reason


# -- pattern labels --------------------------------------------------------------------
@PROPERTY
@given(st.floats(-10, 10), st.floats(-10, 10), st.floats(0, 1))
def test_a_timing_label_is_one_of_the_timings(t_limb, t_torso, half_width):
    label = timing_label(t_limb, t_torso, half_width)
    assert label in TIMINGS and label != "stationary"
    # The window as the function states it (|t_limb - t_torso| rounds at its edges).
    inside = t_torso - half_width <= t_limb <= t_torso + half_width
    assert (label == "synchronous") == inside
    assert (label == "leading") == (t_limb < t_torso - half_width)


@PROPERTY
@given(st.fixed_dictionaries({limb: st.sampled_from(TIMING_LABELS)
                              for limb in ("IA", "IL", "CA", "CL")}),
       st.sampled_from(["strict", "loose"]))
def test_a_movement_pattern_is_one_of_the_allowed(timing, f_rule):
    label = movement_pattern(timing, f_rule=f_rule)
    assert label in (*MOVEMENT_PATTERNS, OTHER_MOVEMENT, UNDETERMINED)


@PROPERTY
@given(st.booleans(), st.booleans(), st.booleans(), st.booleans())
def test_a_support_pattern_is_one_of_the_allowed(ia, il, ia_forward, il_forward):
    assert support_pattern(ia, il, ia_forward=ia_forward, il_forward=il_forward) \
        in SUPPORT_PATTERNS


def _mirrored(lateral):
    """The same roll seen in a mirror: left and right sites swapped, lateral negated."""
    swap = {"left": "right", "right": "left"}
    out = {}
    for site, x in lateral.items():
        side, _, part = site.partition("_")
        out[f"{swap[side]}_{part}" if part else site] = -x
    return out


@SLOW
@given(st.lists(st.sampled_from(LIMB_KINDS), min_size=4, max_size=4),
       st.sampled_from(["left", "right"]), st.floats(0, 3), st.integers(0, 2**16))
def test_a_mirrored_roll_gets_the_same_labels(kinds, direction, noise, seed):
    t, lateral = synthetic_roll(kinds, direction=direction, noise_mm=noise, seed=seed)
    assume(lateral["torso"][-1] != 0)  # a tie counts as left (the authors' rule)
    a, b = classify_roll(t, lateral), classify_roll(t, _mirrored(lateral))
    assert {a.direction, b.direction} == {"left", "right"}
    assert a.support in SUPPORT_PATTERNS
    assert a.movement in (*MOVEMENT_PATTERNS, OTHER_MOVEMENT, UNDETERMINED)
    for field in ("support", "movement", "movement_by_convention", "excluded", "timing",
                  "timing_source", "model_free_timing", "forward"):
        assert getattr(a, field) == getattr(b, field), field


# -- Jensen-Shannon divergence ---------------------------------------------------------
WEIGHTS = st.lists(st.floats(0, 100), min_size=2, max_size=8).filter(lambda w: sum(w) > 1e-3)


@st.composite
def distribution_pairs(draw):
    p = draw(WEIGHTS)
    q = draw(st.lists(st.floats(0, 100), min_size=len(p), max_size=len(p))
             .filter(lambda w: sum(w) > 1e-3))
    return np.asarray(p), np.asarray(q)


@PROPERTY
@given(distribution_pairs())
def test_the_jsd_is_bounded_symmetric_and_scipys_squared_distance(pair):
    p, q = pair
    jsd = jensen_shannon(p, q, base=math.e)
    assert 0.0 <= jsd <= math.log(2)
    assert jsd == jensen_shannon(q, p, base=math.e)
    assert math.isclose(jsd, jensenshannon(p, q) ** 2, rel_tol=1e-9, abs_tol=1e-12)
    assert math.isclose(jensen_shannon(p, q), jsd / math.log(2), rel_tol=1e-12,
                        abs_tol=1e-15)


@PROPERTY
@given(distribution_pairs(), st.floats(1e-3, 1e3))
def test_the_jsd_is_zero_exactly_for_equal_distributions(pair, scale):
    p, q = pair
    assert jensen_shannon(p, p, base=math.e) == 0.0
    # a scaled copy normalises to the same distribution up to the last bit
    assert jensen_shannon(p, p * scale, base=math.e) <= 1e-15
    pp, qq = p / p.sum(), q / q.sum()
    if np.max(np.abs(pp - qq)) > 1e-4:
        assert jensen_shannon(p, q, base=math.e) > 0.0
