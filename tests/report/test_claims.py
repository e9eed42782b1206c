from infantroll.report.claims import NO_DATA, findings


def by_claim(tables):
    return {f.claim: f for f in findings(tables)}


def test_findings_cover_every_figure(tables):
    figures = {f.figure for f in findings(tables)}
    assert {"2a", "2b", "2c", "3", "4", "5", "6a", "7a", "7b"} <= figures


def test_synthetic_trends_are_read_correctly(tables):
    found = by_claim(tables)
    assert found["Increasingly older bodies reach higher success rates"].verdict == "consistent"
    assert found["Every model has an absolute laterality index of 1"].verdict == "consistent"
    assert found["Every model has an absolute laterality index of 1"].ours.endswith("models")
    weak = found["Actuation age 1 mo gives low success across all body sizes"]
    assert weak.verdict == "consistent" and "actuation 1 mo" in weak.ours


def test_missing_data_is_said_not_guessed(tables):
    empty = {k: v.iloc[0:0] for k, v in tables.items()}
    empty["reference_durations"] = tables["reference_durations"]
    assert {f.verdict for f in findings(empty)} == {NO_DATA}
