"""classify_roll: support and movement patterns of synthetic rolls, options, bad inputs."""

import warnings

import numpy as np
import pytest

from infantroll.analysis.classify import ClassifyOptions, classify_roll
from infantroll.analysis.patterns import MOVEMENT_PATTERNS, SUPPORT_PATTERNS
from infantroll.analysis.sigmoid import logistic
from infantroll.analysis.synthetic import PATTERN_LIMBS, RollShape, synthetic_roll

DIRECTIONS = ("left", "right")


@pytest.mark.parametrize("direction", DIRECTIONS)
@pytest.mark.parametrize("pattern", MOVEMENT_PATTERNS)
def test_each_movement_pattern(pattern, direction):
    t, lateral = synthetic_roll(pattern, direction=direction)
    result = classify_roll(t, lateral)
    assert result.movement == pattern
    assert result.direction == direction
    assert not result.excluded and result.exclusion_reason is None
    assert result.t_torso == pytest.approx(0.30, abs=0.005)


@pytest.mark.parametrize("direction", DIRECTIONS)
@pytest.mark.parametrize("pattern", SUPPORT_PATTERNS)
def test_each_support_pattern(pattern, direction):
    t, lateral = synthetic_roll(pattern, direction=direction)
    result = classify_roll(t, lateral)
    assert result.support == pattern
    assert result.direction == direction


@pytest.mark.parametrize("direction", DIRECTIONS)
def test_noisy_markers_still_classify(direction):
    t, lateral = synthetic_roll("D", direction=direction, noise_mm=2.0, seed=3)
    result = classify_roll(t, lateral)
    assert (result.support, result.movement) == ("IA", "D")


@pytest.mark.parametrize("seed", range(4))
def test_noise_torso_is_excluded(seed):
    t, lateral = synthetic_roll("A", torso_noise_only=True, noise_mm=20.0, seed=seed)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = classify_roll(t, lateral)
    assert result.excluded
    assert "torso" in result.exclusion_reason
    assert result.support in SUPPORT_PATTERNS
    assert result.movement in (*MOVEMENT_PATTERNS, "other", "undetermined")


@pytest.mark.parametrize("tau", [0.05, 0.1])
def test_normalised_velocity_is_one_over_four_tau(tau):
    shape = RollShape(tau=tau, limb_mm=400.0)  # fast enough not to count as stationary
    t, lateral = synthetic_roll("F", duration_s=1.0, shape=shape)
    exact = classify_roll(t, lateral, ClassifyOptions(cutoff_hz=None))
    for limb in ("TR", "IA", "CA", "IL", "CL"):
        assert exact.normalized_velocity[limb] == pytest.approx(1 / (4 * tau), rel=1e-5)
    # The 6 Hz marker smoothing flattens fast transitions a little, slow ones hardly.
    smoothed = classify_roll(t, lateral)
    assert smoothed.normalized_velocity["TR"] == pytest.approx(1 / (4 * tau), rel=0.05)


def test_stationary_limbs_have_no_velocity_and_backward_limbs_negative():
    t, lateral = synthetic_roll("IAb")
    result = classify_roll(t, lateral)
    assert np.isnan(result.normalized_velocity["IA"])
    assert result.normalized_velocity["IL"] < 0
    assert not result.forward["IL"]
    assert result.timing["IA"] == "stationary"


def test_earlier_peak_is_leading_and_later_following():
    # The authors' code swaps these two labels; we follow the paper's wording.
    t, lateral = synthetic_roll(("stationary", "stationary", "leading", "following"))
    result = classify_roll(t, lateral)
    assert result.timing["CA"] == "leading"
    assert result.timing["CL"] == "following"
    assert result.movement == "other"


def test_code_convention_swaps_leading_and_following():
    # B has CL following; under the authors' code labels that CL is "leading".
    t, lateral = synthetic_roll("B")
    paper = classify_roll(t, lateral)
    code = classify_roll(t, lateral, ClassifyOptions(timing_convention="code"))
    assert paper.timing["CL"] == "following" and code.timing["CL"] == "leading"
    assert (paper.movement, code.movement) == ("B", "other")
    assert paper.movement_by_convention == code.movement_by_convention == {
        "paper": "B", "code": "other"}
    # A contralateral leg that pushes off early is B only under the code's labels.
    t, lateral = synthetic_roll(("stationary", "stationary", "synchronous", "leading"))
    assert classify_roll(t, lateral).movement_by_convention == {"paper": "other", "code": "B"}
    with pytest.raises(ValueError, match="timing_convention"):
        classify_roll(t, lateral, ClassifyOptions(timing_convention="both"))


def test_f_needs_all_four_synchronous():
    t, lateral = synthetic_roll(("synchronous", "synchronous", "synchronous", "following"))
    result = classify_roll(t, lateral)
    assert result.support == "NS"
    assert result.movement == "other"


def test_window_half_width_sets_synchrony():
    lagged = RollShape(lag_s=0.12)
    t, lateral = synthetic_roll(("stationary", "stationary", "synchronous", "following"),
                                shape=lagged)
    assert classify_roll(t, lateral).timing["CL"] == "following"
    assert classify_roll(t, lateral, ClassifyOptions(window_s=0.25)).timing["CL"] == "synchronous"


def test_threshold_decides_stationary():
    t, lateral = synthetic_roll("F")
    ramp = 200.0 * t  # 200 mm/s, slower than the 300 mm/s threshold
    lateral = {**lateral, "left_wrist": ramp}
    assert classify_roll(t, lateral).timing["IA"] == "stationary"
    assert classify_roll(t, lateral).mean_speed["IA"] == pytest.approx(200.0, rel=0.01)
    loose = ClassifyOptions(threshold_mm_s=150.0)
    assert classify_roll(t, lateral, loose).timing["IA"] != "stationary"


def test_r2_min_controls_exclusion():
    t, lateral = synthetic_roll("A", noise_mm=8.0, seed=1)
    result = classify_roll(t, lateral)
    assert not result.excluded
    strict = ClassifyOptions(r2_min=min(1.0, result.r2 + 1e-3))
    assert classify_roll(t, lateral, strict).excluded


def test_direction_can_be_given():
    t, lateral = synthetic_roll("A", direction="left")
    assert classify_roll(t, lateral, direction="right").direction == "right"
    with pytest.raises(ValueError, match="direction"):
        classify_roll(t, lateral, direction="up")


def test_to_record_is_flat():
    t, lateral = synthetic_roll("C")
    row = classify_roll(t, lateral).to_record()
    assert row["movement"] == "C" and row["support"] == "IA"
    assert {"v_TR", "v_CL", "timing_IA", "timing_CL", "t_peak_CA", "speed_IL", "r2_TR"} <= set(row)
    assert all(np.isscalar(v) or v is None for v in row.values())


def _good():
    return synthetic_roll("A")


@pytest.mark.parametrize(
    ("mutate", "match"),
    [
        (lambda t, lat: (t, {k: v for k, v in lat.items() if k != "torso"}), "lacks keys"),
        (lambda t, lat: (t, {**lat, "left_wrist": lat["left_wrist"][:-1]}), "shape"),
        (lambda t, lat: (t**2, lat), "uniform"),
        (lambda t, lat: (t[:5], {k: v[:5] for k, v in lat.items()}), "at least"),
        (lambda t, lat: (t, {**lat, "torso": np.zeros_like(t)}), "does not move"),
        (lambda t, lat: (t, {**lat, "right_ankle": np.full_like(t, np.nan)}), "NaN"),
    ],
)
def test_bad_inputs_raise(mutate, match):
    t, lateral = mutate(*_good())
    with pytest.raises(ValueError, match=match):
        classify_roll(t, lateral)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"window_s": 0.0}, "window_s"), ({"threshold_mm_s": -1.0}, "threshold_mm_s"),
     ({"r2_min": 1.5}, "r2_min")],
)
def test_bad_settings_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        classify_roll(*_good(), ClassifyOptions(**kwargs))


def test_every_pattern_spec_is_known():
    assert set(MOVEMENT_PATTERNS) | set(SUPPORT_PATTERNS) == set(PATTERN_LIMBS)


def test_torso_peak_outside_the_recording_is_excluded():
    late = RollShape(t_torso=1.0, tau=0.2)
    t, lateral = synthetic_roll("A", shape=late)
    result = classify_roll(t, lateral)
    assert result.excluded
    assert "outside the recording" in result.exclusion_reason
    assert result.t_torso > t[-1]


# -- timing sources: never a timing from an undetermined fit ---------------------------


def _with_limb(limb: str, curve: np.ndarray, pattern: str = "A", direction: str = "left"):
    from infantroll.analysis.patterns import LIMB_SITES

    t, lateral = synthetic_roll(pattern, direction=direction)
    sign = 1.0 if direction == "left" else -1.0
    lateral = dict(lateral)
    lateral[LIMB_SITES[direction][limb]] = sign * curve(t)
    return t, lateral


@pytest.mark.parametrize("direction", DIRECTIONS)
def test_clean_rolls_take_every_timing_from_fits(direction):
    t, lateral = synthetic_roll("B", direction=direction)
    result = classify_roll(t, lateral)
    assert result.timing_source == {"IA": "stationary", "IL": "stationary", "CA": "fit",
                                    "CL": "fit"}
    assert all(f.determined for k, f in result.fits.items() if k in ("TR", "CA", "CL"))
    # The model-free cross-check agrees on a clean roll.
    assert result.model_free_timing == result.timing


@pytest.mark.parametrize("direction", DIRECTIONS)
def test_non_sigmoid_limb_with_synchronous_velocity_peak(direction):
    # CA rises with the torso (peak velocity at 0.30 s) and falls back: a bump.
    def bump(t):
        return (logistic(t, t_mid=0.30, tau=0.03, amplitude=60.0)
                - logistic(t, t_mid=0.42, tau=0.04, amplitude=55.0))

    t, lateral = _with_limb("CA", bump, direction=direction)
    result = classify_roll(t, lateral)
    assert not result.fits["CA"].determined
    assert result.timing_source["CA"] == "velocity_peak"
    assert result.timing["CA"] == "synchronous"
    assert result.velocity_peak_time["CA"] == pytest.approx(0.30, abs=0.015)
    assert result.peak_time["CA"] == result.velocity_peak_time["CA"]
    assert result.movement == "A"


@pytest.mark.parametrize("direction", DIRECTIONS)
def test_limb_still_rising_at_the_crop_end_is_undetermined(direction):
    # A convex rise: no velocity peak inside the crop, the fit needs a huge amplitude.
    def convex(t):
        return 60.0 * np.exp((t - t[-1]) / 0.1)

    t, lateral = _with_limb("CL", convex, direction=direction)
    result = classify_roll(t, lateral)
    assert np.isnan(result.velocity_peak_time["CL"])
    assert not result.fits["CL"].determined
    assert result.timing_source["CL"] == "undetermined"
    assert result.timing["CL"] == "undetermined"
    assert result.movement == "undetermined"
    assert result.movement_by_convention == {"paper": "undetermined", "code": "undetermined"}
    assert not result.excluded  # counted as undetermined, not dropped


def test_clean_late_cl_just_after_the_crop_follows_via_fit():
    # Pattern B cropped 20 ms before the CL midpoint (0.45 s; last sample 0.43 s): the
    # fit extrapolates past the crop, as the old analysis did.
    t, lateral = synthetic_roll("B")
    n = 44
    result = classify_roll(t[:n], {k: v[:n] for k, v in lateral.items()})
    assert result.fits["CL"].determined
    assert result.fits["CL"].t_mid > result.t_torso + 0.083  # true midpoint after t[n-1]
    assert result.timing_source["CL"] == "fit"
    assert result.timing["CL"] == "following"
    assert result.movement == "B"


def test_undetermined_torso_fit_excludes_the_roll():
    from dataclasses import replace

    from infantroll.analysis import classify

    t, lateral = synthetic_roll("A")
    real_fit = classify.fit_sigmoid

    def undetermined_torso(t, y, **kw):
        fit = real_fit(t, y, **kw)
        if kw.get("min_r2") == -np.inf:  # the torso is fitted without the R² rule
            return replace(fit, determined=False, reason="midpoint on the search bound")
        return fit

    classify.fit_sigmoid = undetermined_torso
    try:
        result = classify_roll(t, lateral)
    finally:
        classify.fit_sigmoid = real_fit
    assert result.excluded
    assert "torso fit not determined: midpoint on the search bound" in result.exclusion_reason


def test_loose_f_takes_every_no_stationary_roll():
    t, lateral = synthetic_roll(("synchronous", "synchronous", "synchronous", "following"))
    assert classify_roll(t, lateral).movement == "other"
    assert classify_roll(t, lateral, ClassifyOptions(f_rule="loose")).movement == "F"
    with pytest.raises(ValueError, match="f_rule"):
        classify_roll(t, lateral, ClassifyOptions(f_rule="lax"))


def test_logit_fit_classifies_clean_patterns():
    for pattern in MOVEMENT_PATTERNS:
        t, lateral = synthetic_roll(pattern)
        assert classify_roll(t, lateral, ClassifyOptions(fit_method="logit")).movement == pattern
