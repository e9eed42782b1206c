import numpy as np
import pytest

from infantroll.body.growth import fit_growth_functions, growth_functions, measurements_at
from infantroll.body.layout import strength_ratio

# Values of the reference growth functions (docs/reference.md#anthropometry).
SPEC_VALUES = {
    "hip_breadth": (13.1330, 14.6148, 15.5844, 16.1577),
    "head_circumference": (38.5392, 41.5312, 43.6811, 44.9913),
    "rump_knee_length": (14.5949, 15.4420, 16.7119, 17.9810),
    "mid_thigh_circumference": (17.9508, 19.2423, 20.8257, 22.1214),
    "foot_breadth": (3.6945, 3.9022, 4.1899, 4.4535),
}


def test_sixteen_measurements_are_shipped():
    assert len(growth_functions()) == 16


@pytest.mark.parametrize("name", sorted(SPEC_VALUES))
def test_growth_functions_match_the_reference(name):
    for age, expected in zip((1, 3, 6, 9), SPEC_VALUES[name]):
        assert measurements_at(age)[name] == pytest.approx(expected, abs=6e-4)


def test_shipped_parameters_equal_a_fresh_fit():
    fresh = fit_growth_functions()
    for name, shipped in growth_functions().items():
        for age in np.linspace(0.5, 24, 12):
            assert shipped(age) == pytest.approx(fresh[name](age), rel=1e-6)


def test_strength_ratios_match_the_reference_table():
    nine = strength_ratio(9)
    assert nine["cb"] == pytest.approx(0.843627, rel=1e-5)
    assert nine["upper_leg"] == pytest.approx(0.687278, rel=1e-5)
    assert strength_ratio(1)["lower_leg1"] == pytest.approx(0.411905, rel=1e-5)
