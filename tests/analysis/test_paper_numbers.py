"""The paper's numbers are written once (data/paper/paper.toml) and the docs agree."""

from pathlib import Path

from infantroll.analysis.reference import paper_numbers
from infantroll.report import claims, measures, reproduction

REFERENCE = Path(__file__).resolve().parents[2] / "docs" / "reference.md"


def test_the_report_reads_the_paper_numbers_from_the_data_file():
    paper = paper_numbers()
    assert reproduction.PAPER_MIN_MS == paper.min_duration_ms
    assert reproduction.PAPER_VELOCITY == paper.velocity
    assert reproduction.PAPER_JSD_NATS == paper.pooled_jsd_nats
    assert reproduction.PAPER_NINE_MONTH_SHARE == paper.nine_month_share == 0.94
    assert claims.PAPER_TR_VELOCITY == {a: v["TR"][0] for a, v in paper.velocity.items()}
    assert measures.PAPER_JSD_LIMIT_NATS == paper.jsd_limit_nats == 0.3
    assert measures.PAPER_ONE_PATTERN == paper.one_pattern_below == 0.2
    assert sorted(paper.min_duration_ms) == [1.0, 3.0, 6.0, 9.0]


def test_docs_reference_shows_the_data_files_velocities_and_minima():
    text = REFERENCE.read_text()
    paper = paper_numbers()
    for age, limbs in paper.velocity.items():
        row = " | ".join(f"{m:.2f} +- {sd:.2f}" for m, sd in limbs.values())
        assert f"| {age:g} mo | {row} |" in text, f"docs/reference.md: {age:g} mo velocities"
    flat = " ".join(text.split())  # prose is wrapped: compare with line breaks as spaces
    ages = sorted(paper.min_duration_ms, reverse=True)
    minima = ", ".join(f"{paper.min_duration_ms[a]:.0f}" for a in ages)
    assert f"({minima} ms at {', '.join(f'{a:g}' for a in ages)} months)" in flat
    for (age, kind, study), nats in paper.pooled_jsd_nats.items():
        if age == 9.0 and kind == "support":
            assert f"{nats:.3f}" in text, f"docs/reference.md: {study} support JSD"


def test_docs_reference_shows_the_authors_a_to_f_shares():
    flat = " ".join(REFERENCE.read_text().split())
    shares = paper_numbers().authors_af_share
    tries = paper_numbers().authors_tries_per_model
    assert (f"{100 * shares[9.0]:.0f} % of the 9-month and {100 * shares[6.0]:.0f} % of "
            "the 6-month episodes into A-F") in flat
    assert f"{tries} tries per model" in flat
