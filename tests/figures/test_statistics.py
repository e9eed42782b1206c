import pandas as pd
import pytest

from infantroll.analysis.conditions import main_conditions
from infantroll.figures import normalised_velocities, roll_durations, success_rates

from .helpers import assert_image


def test_success_rates(tables, tmp_path):
    assert_image(success_rates(tables["conditions"]), tmp_path / "fig2a")


def test_roll_durations_with_the_real_infant_band(tables, tmp_path):
    fig = roll_durations(tables["episodes"], tables["reference_durations"])
    assert fig.axes[0].get_yscale() == "log"
    assert any("S24" in t.get_text() for t in fig.axes[0].get_legend().get_texts())
    assert_image(fig, tmp_path / "fig2b")


def test_normalised_velocities(tables, tmp_path):
    assert_image(normalised_velocities(tables["conditions"]), tmp_path / "fig2c")


def test_main_conditions_leave_the_sweep_out(tables):
    rows = main_conditions(tables["conditions"])
    assert list(rows["condition"]) == ["age1", "age3", "age6", "age9"]


def test_empty_tables_draw_a_note_instead_of_failing(tables, tmp_path):
    no_rolls = tables["episodes"].assign(success=False)
    assert_image(roll_durations(no_rolls), tmp_path / "empty")


def test_missing_columns_are_named(tables):
    with pytest.raises(ValueError, match="share_successful_models"):
        success_rates(pd.DataFrame({"condition": []}))
