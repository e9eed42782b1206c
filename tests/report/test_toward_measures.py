"""The toward_infants measures: each the reproduction's, of one condition at a time."""

import numpy as np
import pytest

from infantroll.report.measures import jsd_pairs, main_runs, unique_patterns
from infantroll.report.toward_measures import (
    GroupData,
    Measure,
    af_target,
    all_data,
    change_of,
    condition_view,
    infant_time_to_side_lying,
)
from infantroll.report.verdicts import AWAY, TOWARD


def _constant(values):
    values = np.asarray(values, dtype=float)
    return GroupData(len(values), lambda idx: float(np.median(values[idx])), len(values),
                     n_resamples=200)


def test_a_condition_view_is_that_condition_alone_as_a_main_condition(tables):
    runs = tables["runs"].copy()
    runs.loc[runs["condition"] == "age9", "switches"] = "motor delay 10 ms"
    view = condition_view({**tables, "runs": runs}, "age9")
    assert set(main_runs(view)["condition"]) == {"age9"}
    assert set(view["episodes"]["run"]) <= set(view["runs"]["run"])
    assert list(view["conditions"]["condition"]) == ["age9"]


def test_the_measures_are_the_reproduction_documents(tables):
    view = condition_view(tables, "age9")
    data = dict((m.key, d) for m, d in all_data(view, 9.0, 20_480, "deterministic",
                                                 n_resamples=200))
    jsd = next(j for j in jsd_pairs(tables) if (j.age, j.kind, j.study, j.actions)
               == (9.0, "support", "K16", "deterministic"))
    assert data["jsd_support_K16"].value() == pytest.approx(jsd.value)
    u = unique_patterns(view, "movement", "deterministic")
    assert data["unique_movement"].value() == pytest.approx(u.named.mean())
    k = int(main_runs(view)["successful_model"].sum())
    assert data["success"].counts == (k, len(main_runs(view)))


def test_the_infants_values_are_the_stored_ones():
    assert infant_time_to_side_lying() == (3.6, 2.8)
    # K16's A-F percentages (corrected assignment) summed: older 70.1 %, younger 60.5 %.
    assert af_target(9.0) == pytest.approx(0.701)
    assert af_target(6.0) == pytest.approx(0.605)
    assert af_target(3.0) is None


def test_a_change_is_judged_by_the_distance_to_the_infants():
    duration = Measure("t_side_lying", "median time to side-lying", "s", 3.6)
    slow = _constant([2.0, 2.1, 1.9, 2.0, 2.2, 1.8])
    fast = _constant([0.5, 0.52, 0.48, 0.5, 0.51, 0.49])
    toward = change_of("c", 9.0, duration, slow, fast, n_resamples=200)
    assert toward.change == pytest.approx(1.5)
    assert toward.distance == pytest.approx(-1.5)  # |2.0 - 3.6| - |0.5 - 3.6|
    assert toward.verdict == TOWARD
    # Past the infants by as much as the baseline is short of them: no nearer.
    overshoot = _constant([6.7, 6.8, 6.6, 6.7, 6.75, 6.65])
    assert change_of("c", 9.0, duration, overshoot, fast,
                     n_resamples=200).verdict == "no detectable change at 6 seeds"
    far = _constant([9.0, 9.2, 8.8, 9.0, 9.1, 8.9])
    assert change_of("c", 9.0, duration, far, fast, n_resamples=200).verdict == AWAY


def test_without_an_infant_value_the_verdict_is_the_direction():
    velocity = Measure("v_TR", "normalised TR velocity", "1/s")
    low = _constant([4.0, 4.1, 3.9, 4.0])
    high = _constant([6.0, 6.1, 5.9, 6.0])
    ch = change_of("c", 9.0, velocity, low, high, n_resamples=200)
    assert (ch.verdict, np.isnan(ch.distance)) == ("lower", True)
    withheld = change_of("c", 9.0, velocity, low, high, comparable=False, n_resamples=20)
    assert withheld.verdict.startswith("not compared")


def test_one_model_decides_nothing():
    duration = Measure("t_side_lying", "median time to side-lying", "s", 3.6)
    ch = change_of("c", 9.0, duration, _constant([2.0]), _constant([0.5, 0.5, 0.6]))
    assert np.isnan(ch.change_low) and np.isnan(ch.low)
    assert ch.verdict == "no detectable change at 1 seed"
