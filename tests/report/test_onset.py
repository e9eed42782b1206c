"""Onset ages of the milestone ladder, on synthetic models with known answers."""

import numpy as np
import pandas as pd
import pytest

from infantroll.report.onset import (
    mean_curves,
    onset_age,
    onset_interval,
    onsets,
    order_pairs,
    success_shares,
    window_verdict,
)

AGES = (1.0, 3.0, 6.0, 9.0, 12.0)


def _models(key, successes_per_age, n=4):
    """``n`` models per age of which the given number is successful."""
    return pd.DataFrame([{"milestone": key, "age": a, "seed": s, "successful": s < k}
                         for a, k in zip(AGES, successes_per_age, strict=True)
                         for s in range(n)])


def test_onset_is_the_youngest_age_with_most_models_successful():
    assert onset_age(AGES, [0, 0, 1, 1, 1]) == 6.0
    assert onset_age(AGES, [0, 0.5, 0.75, 0.25, 1]) == 6.0  # half is not most
    assert onset_age(AGES, [0, 0, 0, 0, 0]) is None


def test_shares_get_wilson_intervals():
    shares = success_shares(_models("sit", [0, 1, 2, 3, 4]))
    assert shares["share"].tolist() == [0, 0.25, 0.5, 0.75, 1.0]
    row = shares.iloc[0]
    assert (row["n_models"], row["n_successful"], row["low"]) == (4, 0, 0.0)
    assert row["high"] == pytest.approx(0.4899, abs=1e-3)  # Wilson 0/4


def test_a_sharp_onset_has_an_exact_interval_and_none_is_not_reached():
    sharp, never = onsets(pd.concat([_models("roll", [0, 0, 4, 4, 4]),
                                     _models("sit", [0, 0, 0, 0, 0])]), ["roll", "sit"],
                          n_resamples=200)
    assert (sharp.age, sharp.low, sharp.high, sharp.n_models) == (6.0, 6.0, 6.0, 20)
    assert never.age is None and (never.low, never.high) == (np.inf, np.inf)


def test_the_interval_widens_with_the_seeds_spread_and_reaches_not_reached():
    # 3 of 4 at 6 months, 3 of 4 at 9, 4 of 4 at 12: resamples move the onset 6 -> 12.
    low, high = onset_interval({1.0: [False] * 4, 6.0: [True, True, True, False],
                                9.0: [True, True, True, False], 12.0: [True] * 4},
                               n_resamples=2000)
    assert (low, high) == (6.0, 12.0)
    low, high = onset_interval({6.0: [True, False, False, False]}, n_resamples=2000)
    assert low == 6.0 and high == np.inf


def test_window_verdicts():
    assert window_verdict(6.0, (3.8, 9.2)) == "inside"
    assert window_verdict(3.0, (3.8, 9.2)) == "earlier"
    assert window_verdict(12.0, (3.8, 9.2)) == "later"
    assert window_verdict(None, (3.8, 9.2)) == "not reached"
    assert window_verdict(6.0, None) == "window not stated"


def test_order_pairs_compare_only_milestones_of_known_order():
    ranks = {"head_lift": 1, "roll_prone": 2, "roll_supine": 2, "sit": 3}
    pairs = order_pairs({"head_lift": 3.0, "roll_prone": 1.0, "roll_supine": 6.0,
                         "sit": None}, ranks)
    got = {(p.first, p.second): p.verdict for p in pairs}
    assert got == {("head_lift", "roll_prone"): "reversed",
                   ("head_lift", "roll_supine"): "as infants",
                   ("head_lift", "sit"): "as infants",
                   ("roll_prone", "sit"): "as infants",
                   ("roll_supine", "sit"): "as infants"}
    tie = order_pairs({"head_lift": 3.0, "sit": 3.0}, {"head_lift": 1, "sit": 3})
    assert [p.verdict for p in tie] == ["tie"]
    assert order_pairs({"head_lift": None, "sit": None},
                       {"head_lift": 1, "sit": 3})[0].verdict == "undecided"


def test_mean_curves_average_the_runs_of_each_milestone_and_age():
    curves = pd.DataFrame({"run": ["a", "a", "b", "b", "c"],
                           "timesteps": [10, 20, 10, 20, 10],
                           "recent_success": [0.0, 0.5, 0.2, 1.0, 0.9]})
    out = mean_curves(curves, {"a": ("sit", 6.0), "b": ("sit", 6.0)})
    assert out["success"].tolist() == pytest.approx([0.1, 0.75])
    assert out["n_runs"].tolist() == [2, 2] and set(out["milestone"]) == {"sit"}
    assert mean_curves(curves, {}).empty
