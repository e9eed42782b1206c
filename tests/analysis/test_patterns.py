"""The rules from timings to patterns: timing labels, support and movement patterns."""

from infantroll.analysis.patterns import (
    MOVEMENT_BY_TIMING,
    MOVEMENT_PATTERNS,
    movement_pattern,
    support_pattern,
    swap_leading_following,
    timing_label,
)


def test_timing_support_and_movement_rules():
    assert timing_label(0.30, 0.30, 0.083) == "synchronous"
    assert timing_label(0.383, 0.30, 0.083) == "synchronous"
    assert timing_label(0.20, 0.30, 0.083) == "leading"
    assert timing_label(0.40, 0.30, 0.083) == "following"
    assert support_pattern(True, False, ia_forward=True, il_forward=False) == "IAb"
    assert support_pattern(False, True, ia_forward=False, il_forward=True) == "ILb"
    assert movement_pattern({"IL": "synchronous", "IA": "stationary", "CA": "synchronous",
                             "CL": "following"}) == "D"


def test_every_movement_pattern_has_its_timing_and_the_conventions_swap():
    assert sorted(MOVEMENT_BY_TIMING.values()) == list(MOVEMENT_PATTERNS)
    for (il, ia, ca, cl), pattern in MOVEMENT_BY_TIMING.items():
        assert movement_pattern({"IL": il, "IA": ia, "CA": ca, "CL": cl}) == pattern
    timing = {"IA": "leading", "IL": "following", "CA": "synchronous", "CL": "undetermined"}
    assert swap_leading_following(timing) == {**timing, "IA": "following", "IL": "leading"}
    assert movement_pattern({**timing, "CL": "synchronous"}) == "other"
    assert movement_pattern(timing) == "undetermined"
