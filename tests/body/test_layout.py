import math

import pytest

from infantroll.body import layout as L


def _radius(cm):
    return cm / (200 * math.pi)


def _half(cm):
    return cm / 200


# Base MIMo value over the rule at the base measurements: what each factor calibrates.
CALIBRATIONS = {
    "UPPER_ARM_LENGTH_FACTOR": 0.0536 / (_half(15.4) - _radius(14.7)),
    "FOREARM_LENGTH_FACTOR": 0.037 / (_half(20.7) - _half(9.3) - _radius(14.5)),
    "HAND_POSITION_FACTOR": 0.087 / (0.023 + 2 * 0.037),
    "THIGH_LENGTH_FACTOR": 0.0625 / (_half(21.3) - _radius(24.4)),
    "THIGH_CENTRE_FACTOR": 0.0645 / 0.0625,
}


@pytest.mark.parametrize("name", sorted(CALIBRATIONS))
def test_each_calibration_factor_is_the_base_model_over_its_rule(name):
    assert getattr(L, name) == pytest.approx(CALIBRATIONS[name], rel=5e-8)  # 8 digits


def test_ratio_rules_are_near_the_tabulated_markers():
    for age, (out, height) in L._TABULATED_WRIST.items():
        grown = L.grow(age + 1e-9)  # just off the table: the ratio rule
        wrist = grown.site_pos["KOBAYASHI_LWrist"]
        assert abs(-wrist[1] - out) < 5e-4 and abs(wrist[2] - height) < 5e-4
    for age, depth in L._TABULATED_ANKLE_Z.items():
        assert abs(L.grow(age + 1e-9).site_pos["KOBAYASHI_LAnkle"][2] - depth) < 5e-4
