import numpy as np
import pandas as pd
import pytest

from infantroll.analysis.reference import paper_numbers
from infantroll.report import readings

STAT, LEAD, SYNC, FOLL, UND = "stationary", "leading", "synchronous", "following", "undetermined"


def _roll(run, age, actions, timing, paper, code, sources=None, reasons=None):
    """One included roll: timings (IA, IL, CA, CL) in the paper's wording."""
    row = {"run": run, "train_body_age": age, "actions": actions,
           "movement_paper_timing": paper, "movement_code_timing": code}
    for limb, label in zip(("IA", "IL", "CA", "CL"), timing, strict=True):
        row[f"timing_{limb}"] = label
        row[f"timing_source_{limb}"] = (sources or {}).get(
            limb, STAT if label == STAT else (UND if label == UND else "fit"))
        row[f"fit_reason_{limb}"] = (reasons or {}).get(limb)
    return row


def _episodes():
    # Model m1: A under both conventions (all synchronous/stationary), and a CL-leading
    # roll: other in the paper's wording, B in the code's.
    a = ((STAT, STAT, SYNC, SYNC), "A", "A")
    b_code = ((STAT, STAT, SYNC, LEAD), "other", "B")
    # Model m2: one undetermined CA (fit midpoint beyond the crop's end), one IA leading
    # (other under both: IA has no leading/following in any row).
    und = ((STAT, STAT, UND, SYNC), UND, UND)
    ia = ((LEAD, STAT, SYNC, SYNC), "other", "other")
    reason = {"CA": "midpoint on the search bound (+1.500 windows from the start, box "
                    "-0.5..1.5); amplitude 9.0 x the observed range (max 5)"}
    rows = [_roll("m1", 9.0, "deterministic", *a), _roll("m1", 9.0, "deterministic", *b_code),
            _roll("m2", 9.0, "deterministic", *und, reasons=reason),
            _roll("m2", 9.0, "deterministic", *ia),
            _roll("m3", 6.0, "sampled", *a)]
    return pd.DataFrame(rows)


def test_label_shares_count_each_convention():
    ep = _episodes()
    nine = ep[ep["train_body_age"] == 9.0]
    paper = readings.label_shares(nine, "paper")
    assert (paper.n, paper.n_af, paper.n_other, paper.n_undetermined) == (4, 1, 2, 1)
    code = readings.label_shares(nine, "code")
    assert (code.n_af, code.n_other, code.n_undetermined) == (2, 1, 1)
    assert code.af_share == 0.5 and paper.n_models == 2
    # m1 has no undetermined roll, m2 half.
    assert (paper.undetermined_min, paper.undetermined_max) == (0.0, 0.5)
    # Bootstrap over two models: m1 alone gives 1/2 (paper) and m2 alone 0.
    assert 0.0 <= paper.low <= paper.af_share <= paper.high <= 0.5


def test_identical_models_give_a_collapsed_interval():
    ep = _episodes()
    twin = ep[ep["run"] == "m1"].assign(run="m1b")
    s = readings.label_shares(pd.concat([ep[ep["run"] == "m1"], twin]), "code")
    assert s.af_share == s.low == s.high == 1.0


def test_reading_table_and_the_closest_reading():
    table = readings.reading_table(_episodes())
    assert [(r.age, r.actions, r.convention) for r in table] == [
        (6.0, "sampled", "paper"), (6.0, "sampled", "code"),
        (9.0, "deterministic", "paper"), (9.0, "deterministic", "code")]
    closest = readings.closest_reading(table, {9.0: 0.62, 6.0: 0.32, 3.0: 0.1})
    assert closest[9.0].convention == "code" and closest[9.0].af_share == 0.5
    assert 3.0 not in closest


def test_limb_timing_shares_sum_to_one():
    shares = readings.limb_timing_shares(_episodes())
    np.testing.assert_allclose(shares.sum(axis=1), 1.0)
    assert shares.loc["CL", LEAD] == pytest.approx(1 / 5)
    assert shares.loc["CA", UND] == pytest.approx(1 / 5)


def test_breaking_timings_name_the_limb_outside_every_row():
    nine = _episodes().query("train_body_age == 9.0")
    paper = readings.breaking_timings(nine, "paper")
    # Two other rolls: one with CL leading, one with IA leading.
    assert paper["CL leading"] == 0.5 and paper["IA leading"] == 0.5
    assert paper["combination only"] == 0.0
    code = readings.breaking_timings(nine, "code")
    # In the code's wording the IA-leading roll's IA is "following".
    assert code.to_dict() == {"IA following": 1.0, "combination only": 0.0}
    # A roll whose timings each appear in some row but not together (IA and IL sync,
    # CL following: no row) is "combination only".
    combo = pd.DataFrame([_roll("m", 9.0, "deterministic", (SYNC, SYNC, SYNC, FOLL),
                                "other", "other")])
    assert readings.breaking_timings(combo, "paper").to_dict() == {"combination only": 1.0}


def test_reasons_and_unrecorded_midpoints():
    ep = _episodes()
    reasons = readings.undetermined_reasons(ep, "CA")
    assert reasons["midpoint after the crop"] == 1.0 and reasons["amplitude too large"] == 1.0
    assert reasons["R2 below the limit"] == 0.0
    assert readings.reason_kinds("midpoint on the search bound (-0.500 windows from the "
                                 "start, box -0.5..1.5); R2 0.3 below 0.6") == [
        "midpoint before the crop", "R2 below the limit"]
    # The undetermined CA is the only moving limb without a determined fit.
    assert readings.unrecorded_midpoints(ep) == (1, 1)


def test_the_authors_shares_are_the_papers():
    assert paper_numbers().authors_af_share == {6.0: 0.32, 9.0: 0.62}
    assert paper_numbers().authors_tries_per_model == 10
