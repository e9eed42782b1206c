"""The body against WHO medians and the strength-milestone procedure."""

import pytest
from typer.testing import CliRunner

from infantroll.body import validate as V


def test_who_medians_match_the_published_tables():
    # WHO 2006 weight-for-age and length-for-age medians at birth and 12 months (boys).
    assert V.who_median("wfa", 0.0, "boys") == pytest.approx(3.3464, abs=1e-4)
    assert V.who_median("lhfa", 0.0, "boys") == pytest.approx(49.8842, abs=1e-4)
    assert V.who_median("wfa", 12.0, "girls") == pytest.approx(8.95, abs=0.01)
    assert V.who_median("lhfa", 12.0, "boys") == pytest.approx(75.7, abs=0.1)


def test_growth_rows_are_the_built_body():
    (row,) = V.growth_rows((9.0,))
    assert row.mass_kg == pytest.approx(8.958, abs=1e-3)  # future-work.md
    assert row.length_m == pytest.approx(0.710, abs=1e-3)
    assert row.who_mass_girls < row.who_mass_boys


def test_milestones_physical_outcome():
    first, clearances = V.first_lift_ages((0.5, 9.0))
    # Full hip flexion lifts both feet clear of the floor even at 2 weeks ...
    assert clearances[0.5]["leg lift"] > 0.05 and first["leg lift"] == 0.5
    # ... while the neck cannot lift the head from prone (it props up the upper trunk).
    assert clearances[9.0]["head lift"] < V.LIFT_CLEARANCE_M and first["head lift"] is None
    assert V.milestone_line("leg lift", 0.5) == "leg lift: first at 0.5 months"


def test_cli_ends_with_the_two_milestone_lines(monkeypatch, tmp_path):
    from infantroll.cli import app

    monkeypatch.setattr(V, "MILESTONE_AGES", (1.0, 2.0))
    monkeypatch.setattr(V, "TABLE_AGES", (1.0, 6.0))
    png = tmp_path / "chart.png"
    result = CliRunner().invoke(app, ["body", "--validate", "--png", str(png)])
    assert result.exit_code == 0, result.output
    lines = result.output.strip().splitlines()
    assert lines[-2].startswith("head lift: first at ") and lines[-2].count("months")
    assert lines[-1] == "leg lift: first at 1 months"
    assert png.is_file()


def test_cli_with_results_adds_the_learned_head_lift_per_age(monkeypatch, tmp_path):
    from infantroll.cli import app
    from infantroll.experiments.synthetic import write_synthetic_ladder

    monkeypatch.setattr(V, "MILESTONE_AGES", (1.0, 2.0))
    monkeypatch.setattr(V, "TABLE_AGES", (1.0,))
    monkeypatch.setattr(V, "lifts", lambda age: {"head lift": 0.0, "leg lift": 0.05})
    plain = CliRunner().invoke(app, ["body", "--validate"])
    folder = write_synthetic_ladder(tmp_path / "milestones", {("head_lift", 1.0): 1,
                                                               ("head_lift", 12.0): 4})
    result = CliRunner().invoke(app, ["body", "--validate", "--results", str(folder)])
    assert result.exit_code == 0, result.output
    # Without --results the output is unchanged; with it, lines follow.
    assert result.output.startswith(plain.output)
    extra = result.output[len(plain.output):].strip().splitlines()
    assert extra[0].startswith("learned head lift (")
    assert extra[1] == "  1 mo: static no lift (0 mm); learned 1 of 4 models (25 %)"
    assert extra[-1] == "  12 mo: static no lift (0 mm); learned 4 of 4 models (100 %)"
    assert len(extra) == 6
