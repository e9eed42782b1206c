import math

import pytest

from infantroll.report.verdicts import (
    AWAY,
    CONSISTENT,
    NOT_REPRODUCED,
    TOWARD,
    UNDECIDED,
    agree,
    all_of,
    at_thresholds,
    verdict_from_interval,
    verdict_from_test,
    verdict_of_change,
    verdict_within_tolerance,
)


@pytest.mark.parametrize(("low", "high", "kwargs", "want"), [
    # A paper value: inside or outside the interval.
    (0.72, 0.99, {"value": 0.94}, CONSISTENT),
    (0.72, 0.99, {"value": 0.70}, NOT_REPRODUCED),
    (0.72, 0.99, {"value": 0.72}, CONSISTENT),  # the bound belongs to the interval
    # "ours < 0.3": the whole interval below, above, or across.
    (0.10, 0.29, {"below": 0.3}, CONSISTENT),
    (0.30, 0.50, {"below": 0.3}, NOT_REPRODUCED),
    (0.19, 0.55, {"below": 0.2}, UNDECIDED),
    # "ours > 0.9": the alpha claim with 15/16 (Wilson 72-99 %) is undecided.
    (0.72, 0.99, {"above": 0.9}, UNDECIDED),
    (0.91, 0.99, {"above": 0.9}, CONSISTENT),
    (0.50, 0.90, {"above": 0.9}, NOT_REPRODUCED),
    # No interval decides nothing.
    (math.nan, math.nan, {"value": 1.0}, UNDECIDED),
    (math.nan, 0.2, {"below": 0.3}, UNDECIDED),
])
def test_verdict_from_interval_has_the_documented_answers(low, high, kwargs, want):
    assert verdict_from_interval(low, high, **kwargs) == want


def test_verdict_from_interval_needs_exactly_one_statement():
    with pytest.raises(ValueError):
        verdict_from_interval(0.0, 1.0)
    with pytest.raises(ValueError):
        verdict_from_interval(0.0, 1.0, value=0.5, below=0.6)


def test_a_test_decides_only_when_significant():
    assert verdict_from_test(1e-5, paper_direction=True) == CONSISTENT
    assert verdict_from_test(1e-5, paper_direction=False) == NOT_REPRODUCED
    assert verdict_from_test(0.12, paper_direction=True) == UNDECIDED
    assert verdict_from_test(0.05, paper_direction=True) == UNDECIDED  # alpha excluded
    assert verdict_from_test(math.nan, paper_direction=True) == UNDECIDED


def test_tolerance_is_relative_to_the_paper():
    assert verdict_within_tolerance(470, 680, 0.2) == NOT_REPRODUCED  # -31 %
    assert verdict_within_tolerance(490, 550, 0.2) == CONSISTENT  # -11 %
    assert verdict_within_tolerance(544, 680, 0.2) == CONSISTENT  # exactly -20 %
    assert verdict_within_tolerance(math.nan, 680, 0.2) == UNDECIDED


def test_readings_must_agree_and_every_part_must_hold():
    assert agree([CONSISTENT, CONSISTENT]) == CONSISTENT
    assert agree([CONSISTENT, NOT_REPRODUCED]) == UNDECIDED
    assert agree([]) == UNDECIDED
    assert all_of([CONSISTENT, UNDECIDED, NOT_REPRODUCED]) == NOT_REPRODUCED
    assert all_of([CONSISTENT, UNDECIDED]) == UNDECIDED
    assert all_of([CONSISTENT, CONSISTENT]) == CONSISTENT
    assert all_of([]) == UNDECIDED


def test_thresholds_restate_the_verdict():
    text = at_thresholds(lambda t: verdict_from_interval(0.09, 0.38, below=t), (0.05, 0.2, 0.4),
                         lambda t: f"{100 * t:.0f}")
    assert text == "5: not reproduced, 20: undecided, 40: consistent"


def test_counts_of_one_model_all_reach_the_paper_or_not():
    from infantroll.report.verdicts import verdict_from_counts

    assert verdict_from_counts([3, 2], 2) == CONSISTENT
    assert verdict_from_counts([4, 1], 2) == NOT_REPRODUCED
    assert verdict_from_counts([], 2) == UNDECIDED


def test_a_change_is_toward_or_away_only_when_its_whole_interval_is_on_one_side():
    assert verdict_of_change(-0.8, -0.1, 8) == TOWARD  # the distance to the infants fell
    assert verdict_of_change(0.1, 0.8, 8) == AWAY
    assert verdict_of_change(-0.3, 0.2, 8) == "no detectable change at 8 seeds"
    assert verdict_of_change(0.0, 0.0, 8) == "no detectable change at 8 seeds"  # touches 0
    assert verdict_of_change(-0.2, 0.0, 8) == "no detectable change at 8 seeds"
    assert verdict_of_change(math.nan, math.nan, 1) == "no detectable change at 1 seed"
    assert verdict_of_change(0.1, 0.3, 8, labels=("lower", "higher")) == "higher"
