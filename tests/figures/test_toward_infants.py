import numpy as np
import pandas as pd

from infantroll.figures.toward_infants import ingredients_figure, learning_figure

from .helpers import assert_image


def _points():
    return pd.DataFrame([
        {"label": "age9", "age": 9.0, "baseline": True, "x": 0.42, "x_low": 0.41,
         "x_high": 0.45, "y": 0.21, "y_low": 0.16, "y_high": 0.28},
        {"label": "age9_motor10ms", "age": 9.0, "baseline": False, "x": 1.1, "x_low": 0.8,
         "x_high": 1.5, "y": 0.12, "y_low": 0.08, "y_high": 0.2},
        # No interval (one model) and no JSD (no rolls): drawn without bars, left out.
        {"label": "age6_motor10ms", "age": 6.0, "baseline": False, "x": 0.5,
         "x_low": np.nan, "x_high": np.nan, "y": 0.3, "y_low": np.nan, "y_high": np.nan},
        {"label": "age9_touch", "age": 9.0, "baseline": False, "x": np.nan,
         "x_low": np.nan, "x_high": np.nan, "y": np.nan, "y_low": np.nan, "y_high": np.nan},
    ])


def test_ingredients_figure_marks_each_group_the_baseline_and_the_infants(tmp_path):
    fig = ingredients_figure(_points(), (3.6, 0.8, 6.4))
    ax = fig.axes[0]
    assert ax.get_xscale() == "log"
    # The infants and the three groups with both values, each one errorbar container.
    assert len(ax.containers) == 4
    labels = [t.get_text() for t in ax.texts]
    assert labels == ["age9", "age9_motor10ms", "age6_motor10ms"]
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend == ["infants (S24 time; JSD 0)", "baseline 9 mo"]
    assert_image(fig, tmp_path / "ingredients")


def test_ingredients_figure_without_points_says_so(tmp_path):
    fig = ingredients_figure(_points().iloc[3:], (3.6, 0.8, 6.4))
    assert "no condition with both values yet" in [t.get_text() for t in fig.axes[0].texts]


def test_learning_figure_has_a_panel_per_age_and_a_band_per_group(tmp_path):
    steps = np.linspace(0, 1e6, 5)
    rows = [{"label": label, "age": age, "baseline": base, "timesteps": t, "mean": 0.5,
             "low": 0.4, "high": 0.6}
            for label, age, base in (("age9", 9.0, True), ("age9_pink", 9.0, False),
                                     ("age6_motor10ms", 6.0, False)) for t in steps]
    fig = learning_figure(pd.DataFrame(rows))
    assert [ax.get_title() for ax in fig.axes] == ["9 mo", "6 mo"]
    assert [len(ax.lines) for ax in fig.axes] == [2, 1]
    assert [len(ax.collections) for ax in fig.axes] == [2, 1]  # the bands
    assert_image(fig, tmp_path / "learning")
