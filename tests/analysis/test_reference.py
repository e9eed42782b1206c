import numpy as np
import pytest

from infantroll.analysis.divergence import jensen_shannon
from infantroll.analysis.reference import (
    ASSIGNMENTS,
    DEFAULT_ASSIGNMENT,
    age_group,
    assignment_note,
    real_infant_distribution,
    real_infant_durations,
    real_infant_patterns,
    reference_sets,
    study_info,
)


def dist(study, group, kind, assignment=DEFAULT_ASSIGNMENT):
    return real_infant_distribution(study, group, kind, assignment=assignment)


@pytest.mark.parametrize("assignment", ASSIGNMENTS)
def test_every_number_has_a_source(assignment):
    rows = real_infant_patterns(assignment)
    assert len(rows) == 7 * 6
    assert (rows["source"].str.len() > 10).all()
    assert rows["certainty"].isin({"code", "derived", "uncertain", "paper", "abstract"}).all()
    assert (rows["assignment"] == assignment).all()


def test_distributions_available():
    assert set(reference_sets()) == {
        ("K16", "younger", "support"), ("K16", "older", "support"), ("K21", "older", "support"),
        ("K16", "younger", "movement"), ("K16", "older", "movement"),
        ("K21", "older", "movement"), ("S24", "younger", "movement"),
    }
    with pytest.raises(ValueError, match="no support distribution for S24"):
        dist("S24", "younger", "support")


def test_support_rows_sum_to_about_100():
    for study, group in (("K16", "younger"), ("K16", "older"), ("K21", "older")):
        assert dist(study, group, "support").sum() == pytest.approx(100.0, abs=0.15)


def test_published_values():
    assert dist("K16", "younger", "support").to_dict() == {
        "TS": 62.8, "IA": 32.6, "IAb": 0.0, "IL": 1.2, "ILb": 0.0, "NS": 3.5}
    assert dist("K21", "older", "movement").tolist() == [8.5, 15.5, 14.0, 13.2, 6.2, 6.2]
    assert dist("S24", "younger", "movement").tolist() == [6.9, 9.7, 26.4, 20.8, 9.7, 26.4]


def test_k16_movement_rows_by_assignment():
    assert dist("K16", "older", "movement", "paper").tolist() == [23.3, 17.4, 11.6, 5.8, 1.2, 1.2]
    assert dist("K16", "younger", "movement", "paper").tolist() == [14.2, 15.0, 23.6, 7.9, 5.5, 3.9]
    assert dist("K16", "younger", "movement", "corrected").tolist() == [
        17.4, 23.3, 11.6, 5.8, 1.2, 1.2]
    assert dist("K16", "older", "movement", "corrected").tolist() == [
        14.2, 15.0, 23.6, 7.9, 5.5, 3.9]
    for study, group, kind in (("K21", "older", "movement"), ("K16", "older", "support")):
        assert dist(study, group, kind, "paper").equals(dist(study, group, kind, "corrected"))


def _nesting_holds(support, movement):
    # A and B need IA and IL stationary; C, D need IA only; E needs IL only; F none.
    return (movement["A"] + movement["B"] <= support["TS"] + 1e-9
            and movement["C"] + movement["D"] <= support["IA"] + support["IAb"] + 1e-9
            and movement["E"] <= support["IL"] + support["ILb"] + 1e-9
            and movement["F"] <= support["NS"] + 1e-9)


def test_corrected_assignment_is_consistent_with_the_support_rows():
    for group in ("younger", "older"):
        support = dist("K16", group, "support")
        assert _nesting_holds(support, dist("K16", group, "movement", "corrected"))
    assert not _nesting_holds(dist("K16", "older", "support"),
                              dist("K16", "older", "movement", "paper"))
    assert not _nesting_holds(dist("K16", "younger", "support"),
                              dist("K16", "younger", "movement", "paper"))


def test_k16_older_against_k21_in_nats_as_derived_in_the_reference():
    k21 = dist("K21", "older", "movement")
    paper = jensen_shannon(dist("K16", "older", "movement", "paper"), k21, base=np.e)
    corrected = jensen_shannon(dist("K16", "older", "movement", "corrected"), k21, base=np.e)
    assert paper == pytest.approx(0.072, abs=5e-4)
    assert corrected == pytest.approx(0.021, abs=5e-4)
    support = jensen_shannon(dist("K16", "older", "support"), dist("K21", "older", "support"),
                             base=np.e)
    assert support == pytest.approx(0.026, abs=5e-4)


def test_s24_duration():
    rows = real_infant_durations()
    s24 = rows[rows.study == "S24"].iloc[0]
    assert (s24.mean_s, s24.sd_s, s24.n_infants) == (3.6, 2.8, 24)
    assert s24.quantity == "supine_to_lateral"
    assert s24.source


def test_assignment_note_and_default():
    assert DEFAULT_ASSIGNMENT == "corrected"
    note = assignment_note("paper")
    assert note["used"] == "paper" and note["default"] == "corrected"
    assert not note["is_default"] and note["alternative"] == "corrected"
    assert "86" in assignment_note()["description"]
    with pytest.raises(ValueError, match="assignment"):
        real_infant_patterns("swapped")


def test_study_info_and_age_groups():
    assert set(study_info()) == {"K16", "K21", "S24"}
    assert age_group(6) == "younger" and age_group(9) == "older"
    assert age_group(1) is None and age_group(float("nan")) is None


def test_loaded_tables_are_copies():
    rows = real_infant_patterns()
    rows.loc[:, "percent"] = -1.0
    assert (real_infant_patterns()["percent"] >= 0).all()
