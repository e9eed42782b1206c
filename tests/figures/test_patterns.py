from infantroll.analysis.conditions import infant_groups
from infantroll.figures import (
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


def test_jsd_labels_carry_intervals_and_the_interval_figure(tables, tmp_path):
    from infantroll.figures.patterns import jsd_intervals

    fig = pattern_comparison(tables["patterns"], tables["reference_patterns"], tables["jsd"])
    labels = [t.get_text() for ax in fig.axes for t in ax.get_legend().get_texts()]
    assert any("[" in label and "-" in label for label in labels if "JSD" in label)
    assert_image(jsd_intervals(tables["jsd"], groups=infant_groups(tables["conditions"])),
                 tmp_path / "jsd")


def test_sensitivity_figure_from_a_sensitivity_table(tmp_path):
    import pandas as pd

    from infantroll.figures.sensitivity import sensitivity_figure

    rows = [{"variant": v, "embodiment": "body9_act9", "kind": k, "jsd_K16_older": j,
             "jsd_K16_older_low": j - 0.05, "jsd_K16_older_high": j + 0.05}
            for v, j in (("default", 0.4), ("window_s=0.05", 0.5)) for k in ("support",
                                                                              "movement")]
    fig = sensitivity_figure(pd.DataFrame(rows))
    assert [t.get_text() for t in fig.axes[0].get_yticklabels()] == ["default",
                                                                     "window_s=0.05"]
    assert_image(fig, tmp_path / "sensitivity")
