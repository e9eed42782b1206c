"""Limb signals: roll direction, relabelling, window speed, model-free velocity peaks."""

import numpy as np
import pytest

from infantroll.analysis.limbs import ipsi_contra, roll_direction, velocity_peak, window_mean_speed
from infantroll.analysis.sigmoid import logistic


def test_roll_direction_and_relabelling():
    assert roll_direction(np.array([0.0, 5.0])) == "left"
    assert roll_direction(np.array([0.0, -5.0])) == "right"
    assert roll_direction(np.array([3.0, 0.0])) == "left"
    lateral = {k: np.array([float(i)]) for i, k in enumerate(
        ("torso", "left_wrist", "right_wrist", "left_ankle", "right_ankle"))}
    right = ipsi_contra(lateral, "right")
    assert right["IA"][0] == -2.0 and right["CA"][0] == -1.0 and right["IL"][0] == -4.0


def test_window_mean_speed():
    t = np.arange(50) / 100.0
    assert window_mean_speed(t, 100.0 * t, 0.25, 0.083) == pytest.approx(100.0)
    with pytest.raises(ValueError, match="overlap"):
        window_mean_speed(t, t, 2.0, 0.083)


def test_velocity_peak_on_the_crop_edge_is_no_peak():
    t = np.arange(50) / 100.0
    assert np.isnan(velocity_peak(t, t**2))            # still accelerating at the end
    assert np.isnan(velocity_peak(t, -(t**2)))         # never towards the rolling side
    assert np.isnan(velocity_peak(t, np.sqrt(t + 0.01)))  # fastest at the start
    assert velocity_peak(t, logistic(t, t_mid=0.2, tau=0.03)) == pytest.approx(0.2)


def test_velocity_peak_failure_names_why_there_is_no_peak():
    from infantroll.analysis.limbs import PEAK_FAILURES, velocity_peak, velocity_peak_failure

    t = np.arange(50) / 100.0
    cases = {
        PEAK_FAILURES[0]: np.exp(t / 0.1),  # still accelerating at the crop's end
        # A plateau: the velocity peaks mid-crop, but 2 % above its ends (5 % needed).
        PEAK_FAILURES[1]: t - 0.02 * 0.49 / np.pi * np.cos(np.pi * t / 0.49),
        PEAK_FAILURES[2]: -t,  # never moves towards the rolling side
    }
    for failure, x in cases.items():
        assert np.isnan(velocity_peak(t, x)), failure
        assert velocity_peak_failure(t, x) == failure
    bump = np.tanh((t - 0.25) / 0.05)
    assert velocity_peak_failure(t, bump) is None
    assert velocity_peak(t, bump) == pytest.approx(0.25, abs=0.011)
