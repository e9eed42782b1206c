from infantroll.figures import (
    infant_groups,
    pattern_comparison,
    single_model_patterns,
    unique_patterns,
)

from .helpers import assert_image


def test_infant_groups_pick_six_and_nine_months(tables):
    assert infant_groups(tables["conditions"]) == {"younger": "age6", "older": "age9"}


def test_pattern_comparison_shows_references_and_jsds(tables, tmp_path):
    fig = pattern_comparison(tables["patterns"], tables["reference_patterns"], tables["jsd"])
    labels = [t.get_text() for ax in fig.axes for t in ax.get_legend().get_texts()]
    assert any(label.startswith("K21 (JSD") for label in labels)
    assert any(label.startswith("S24 (JSD") for label in labels)
    assert "MIMo age9" in labels
    assert_image(fig, tmp_path / "fig4")


def test_unique_patterns(tables, tmp_path):
    assert_image(unique_patterns(tables["runs"], ["age6", "age9"]), tmp_path / "fig5")


def test_single_model_patterns(tables, tmp_path):
    assert_image(single_model_patterns(tables["patterns"]), tmp_path / "fig6a")
