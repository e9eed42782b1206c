import warnings

import numpy as np
import pytest

from infantroll.analysis import sigmoid
from infantroll.analysis.sigmoid import SigmoidFit, fit_logit_sigmoid, fit_sigmoid, logistic

T = np.arange(60) / 100.0


@pytest.mark.parametrize("tau", [0.01, 0.04, 0.1])
def test_normalised_velocity_of_logistic_is_one_over_four_tau(tau):
    fit = fit_sigmoid(T, logistic(T, t_mid=0.3, tau=tau, amplitude=120.0, offset=-7.0))
    assert fit.normalized_velocity == pytest.approx(1 / (4 * tau), rel=1e-6)
    assert fit.t_mid == pytest.approx(0.3, abs=1e-6)
    assert fit.amplitude == pytest.approx(120.0, rel=1e-6)
    assert fit.offset == pytest.approx(-7.0, abs=1e-4)
    assert fit.r2 == pytest.approx(1.0)


def test_falling_sigmoid_has_negative_velocity_and_amplitude():
    fit = fit_sigmoid(T, logistic(T, t_mid=0.25, tau=0.05, amplitude=-50.0))
    assert fit.amplitude == pytest.approx(-50.0, rel=1e-6)
    assert fit.normalized_velocity == pytest.approx(-5.0, rel=1e-6)
    assert fit.peak_velocity == pytest.approx(-250.0, rel=1e-6)


def test_noisy_fit_recovers_midpoint():
    rng = np.random.default_rng(1)
    y = logistic(T, t_mid=0.32, tau=0.04, amplitude=100.0) + rng.normal(0, 3, T.size)
    fit = fit_sigmoid(T, y)
    assert fit.t_mid == pytest.approx(0.32, abs=0.01)
    assert fit.r2 > 0.98


def test_pure_noise_gives_low_r2_and_stays_in_bounds():
    y = np.random.default_rng(2).normal(0, 20, T.size)
    fit = fit_sigmoid(T, y)
    assert fit.r2 < 0.6
    assert T[0] - 0.5 * T[-1] <= fit.t_mid <= 1.5 * T[-1]
    assert 0 < fit.tau <= T[-1] - T[0]


def test_constant_series_has_no_transition():
    fit = fit_sigmoid(T, np.full(T.size, 4.0))
    assert fit.amplitude == 0.0
    assert np.isnan(fit.t_mid) and np.isnan(fit.tau) and np.isnan(fit.r2)
    assert np.isnan(fit.normalized_velocity)
    np.testing.assert_allclose(fit(T), 4.0)


def test_no_warnings_escape_on_hard_inputs():
    step = np.where(T > 0.3, 100.0, 0.0)
    huge = 1e9 * logistic(T, t_mid=0.0, tau=0.001)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for y in (step, huge, T**3):
            fit = fit_sigmoid(T, y)
            assert np.isfinite(fit.r2)


def test_fit_evaluates_like_logistic():
    fit = SigmoidFit(offset=1.0, amplitude=2.0, t_mid=0.2, tau=0.05, r2=1.0)
    np.testing.assert_allclose(fit(T), logistic(T, t_mid=0.2, tau=0.05, amplitude=2.0, offset=1.0))


@pytest.mark.parametrize(
    ("t", "y", "match"),
    [
        (T, T[:-1], "same shape"),
        (T[:4], T[:4], "at least"),
        (T, np.where(T > 0.2, np.nan, 0.0), "NaN"),
        (T**2, T, "uniform"),
        (T[::-1], T, "increasing"),
        (T.reshape(6, 10), T.reshape(6, 10), "1-D"),
    ],
)
def test_bad_inputs_raise(t, y, match):
    with pytest.raises(ValueError, match=match):
        fit_sigmoid(t, y)


def test_logistic_rejects_non_positive_tau():
    with pytest.raises(ValueError, match="tau"):
        logistic(T, t_mid=0.1, tau=0.0)


# -- determined / not determined -------------------------------------------------------


def test_clean_fit_is_determined():
    fit = fit_sigmoid(T, logistic(T, t_mid=0.3, tau=0.04, amplitude=120.0))
    assert fit.determined and fit.reason is None


def test_constant_series_is_not_determined():
    fit = fit_sigmoid(T, np.full(T.size, 4.0))
    assert not fit.determined
    assert "constant" in fit.reason


def test_midpoint_far_beyond_the_data_is_not_determined():
    # Only the first bit of a slow rise is seen: the optimum runs into the box.
    y = logistic(T, t_mid=1.5, tau=0.15, amplitude=100.0)
    fit = fit_sigmoid(T, y)
    assert not fit.determined
    assert "bound" in fit.reason or "amplitude" in fit.reason


def test_amplitude_many_times_the_observed_range_is_not_determined():
    # Convex rise: a sigmoid fits it well, but only with a huge unseen amplitude.
    y = 60.0 * np.exp((T - T[-1]) / 0.1)
    fit = fit_sigmoid(T, y)
    assert fit.r2 > 0.99
    assert not fit.determined
    assert "observed range" in fit.reason
    assert abs(fit.amplitude) > sigmoid.MAX_AMPLITUDE_RATIO * np.ptp(y)


def test_midpoint_just_after_the_data_stays_determined():
    # A limb peaking one time constant after the crop: the extrapolation is right.
    y = logistic(T, t_mid=T[-1] + 0.02, tau=0.04, amplitude=100.0)
    fit = fit_sigmoid(T, y)
    assert fit.determined, fit.reason
    assert fit.t_mid == pytest.approx(T[-1] + 0.02, abs=1e-3)


def test_low_r2_is_not_determined_and_min_r2_is_the_callers():
    rng = np.random.default_rng(1)
    y = logistic(T, t_mid=0.3, tau=0.04, amplitude=30.0) + rng.normal(0, 20, T.size)
    fit = fit_sigmoid(T, y)
    assert fit.r2 < sigmoid.DETERMINED_R2_MIN
    assert not fit.determined and "R2" in fit.reason
    assert fit_sigmoid(T, y, min_r2=-np.inf).determined


def test_r2_against_scores_another_series():
    clean = logistic(T, t_mid=0.3, tau=0.04, amplitude=100.0)
    noisy = clean + np.random.default_rng(0).normal(0, 5, T.size)
    fit = fit_sigmoid(T, clean, r2_against=noisy)
    assert fit.r2 == pytest.approx(sigmoid.r_squared(noisy, fit(T)))
    assert fit.r2 < 0.999


def test_logit_fit_recovers_a_clean_logistic():
    y = logistic(T, t_mid=0.3, tau=0.04, amplitude=-80.0, offset=5.0)
    fit = fit_logit_sigmoid(T, y)
    assert fit.t_mid == pytest.approx(0.3, abs=0.01)
    assert fit.amplitude < 0
    assert fit.determined
    assert fit.r2 > 0.95
