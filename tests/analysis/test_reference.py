import csv
import re
import tomllib
from importlib.resources import files

import numpy as np
import pytest

from infantroll.analysis.divergence import jensen_shannon
from infantroll.analysis.patterns import MOVEMENT_PATTERNS, SUPPORT_PATTERNS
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


DATA = files("infantroll") / "data" / "real_infants"


def _csv_rows():
    """patterns.csv read with the standard library, apart from the module's pandas reader."""
    lines = DATA.joinpath("patterns.csv").read_text(encoding="utf-8").splitlines()
    return list(csv.DictReader(line for line in lines if not line.startswith("#")))


def _studies_toml():
    return tomllib.loads(DATA.joinpath("studies.toml").read_text(encoding="utf-8"))


def _from_csv(study, group, kind, assignment):
    order = SUPPORT_PATTERNS if kind == "support" else MOVEMENT_PATTERNS
    rows = {r["pattern"]: float(r["percent"]) for r in _csv_rows()
            if (r["study"], r["infant_group"], r["kind"]) == (study, group, kind)
            and r["assignment"] in ("both", assignment)}
    return [rows[p] for p in order]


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


@pytest.mark.parametrize("assignment", ASSIGNMENTS)
def test_distributions_are_the_shipped_rows(assignment):
    triples = {(r["study"], r["infant_group"], r["kind"]) for r in _csv_rows()}
    assert set(reference_sets(assignment)) == triples
    for study, group, kind in triples:
        assert dist(study, group, kind, assignment).tolist() == _from_csv(study, group, kind,
                                                                          assignment)


def _fits(percent, n_rolls):
    """Whether ``percent`` is k of ``n_rolls`` rolls for some k, rounded to one decimal."""
    return abs(100 * round(percent * n_rolls / 100) / n_rolls - percent) <= 0.05 + 1e-9


def test_percentages_are_counts_of_the_stated_rolls():
    rows = _csv_rows()
    for r in rows:
        if r["assignment"] != "paper":
            assert _fits(float(r["percent"]), int(r["n_rolls"])), r
    # The code's K16 movement labels are the ones that do not fit their group's roll count
    # (studies.toml, reason 1): some row under each label misses.
    for group in ("younger", "older"):
        paper = [r for r in rows if (r["assignment"], r["infant_group"]) == ("paper", group)]
        assert not all(_fits(float(r["percent"]), int(r["n_rolls"])) for r in paper)


def _described_rows(assignment):
    """The K16 movement rows that studies.toml's description of ``assignment`` states."""
    text = " ".join(_studies_toml()["assignments"][assignment]["description"].split())
    out = {}
    for group in ("younger", "older"):
        row = re.search(group + r" = ((?:[A-F] [0-9]+\.[0-9]+(?:, )?)+)", text).group(1)
        out[group] = [float(v) for v in re.findall(r"[A-F] ([0-9]+\.[0-9]+)", row)]
    return out


@pytest.mark.parametrize("assignment", ASSIGNMENTS)
def test_k16_movement_rows_are_the_ones_their_description_states(assignment):
    for group, row in _described_rows(assignment).items():
        assert dist("K16", group, "movement", assignment).tolist() == row


def test_corrected_swaps_the_papers_k16_movement_rows_between_the_age_groups():
    paper = {g: dist("K16", g, "movement", "paper") for g in ("younger", "older")}
    corrected = {g: dist("K16", g, "movement", "corrected") for g in ("younger", "older")}
    assert corrected["older"].tolist() == paper["younger"].tolist()
    # ... with A and B exchanged in the 86-roll (younger) group
    swapped = paper["older"].rename({"A": "B", "B": "A"}).reindex(list(MOVEMENT_PATTERNS))
    assert corrected["younger"].tolist() == swapped.tolist()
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
    text = " ".join(_studies_toml()["assignments"]["corrected"]["description"].split())
    stated = re.search(r"JSD\(K16 older, K21\) drops from ([0-9.]+) to ([0-9.]+)", text)
    assert paper == pytest.approx(float(stated.group(1)), abs=5e-4)
    assert corrected == pytest.approx(float(stated.group(2)), abs=5e-4)
    support = jensen_shannon(dist("K16", "older", "support"), dist("K21", "older", "support"),
                             base=np.e)
    assert support == pytest.approx(0.026, abs=5e-4)


def test_durations_are_the_shipped_ones():
    rows = real_infant_durations()
    assert rows.to_dict("records") == _studies_toml()["durations"]
    s24 = rows[rows.study == "S24"].iloc[0]
    assert s24.quantity == "supine_to_lateral" and s24.source
    # the group is the one the study analysed (studies.toml: "24 analysed")
    assert f"{s24.n_infants} analysed" in study_info()["S24"]["groups"]


def test_assignment_note_and_default():
    assert DEFAULT_ASSIGNMENT == _studies_toml()["default_assignment"]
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


def test_infant_milestones_hold_the_published_windows_in_the_infants_order():
    from infantroll.analysis.reference import infant_milestones

    ref = infant_milestones()
    assert [m.key for m in ref.milestones] == ["head_lift", "roll_prone", "roll_supine", "sit"]
    assert [m.rank for m in ref.milestones] == [1, 2, 2, 3]
    assert ref.milestone("sit").window == (3.8, 9.2)  # WHO MGRS, 1st-99th percentile
    low, high = ref.milestone("roll_supine").window  # Togari 2000: 4.4 +- 2 x 1.2
    assert (low, high) == pytest.approx((4.4 - 2 * 1.2, 4.4 + 2 * 1.2))
    assert "Acta Paediatrica Suppl 450:86-95" in ref.milestone("sit").citation
    assert ref.rolling_ages == (2.0, 7.0)
    with pytest.raises(ValueError, match="no infant milestone"):
        ref.milestone("crawl")


def test_the_aims_milestones_have_no_invented_window():
    from infantroll.analysis.reference import infant_milestones

    for key in ("head_lift", "roll_prone"):
        m = infant_milestones().milestone(key)
        assert m.window is None and m.source == "AIMS"
        assert m.note == "item age ranges from the AIMS manual, not transcribed"
