import numpy as np
import pandas as pd
import pytest

from infantroll.analysis.exploration import exploration_summary, steps_to_success
from infantroll.figures.exploration import exploration_comparison

from .helpers import assert_image


def _runs_and_curves():
    runs, curves = [], []
    # method -> (success rate, side-lying s, unique patterns, timestep reaching 70 %)
    truth = {"white": (0.5, 0.4, 1, None), "pink": (1.0, 0.6, 2, 4000),
             "infant": (0.9, 0.5, 3, 6000)}
    for method, (rate, t_side, unique, reach) in truth.items():
        for seed in (0, 1):
            run = f"{method}_seed{seed}"
            runs.append({"run": run, "exploration": method, "train_body_age": 9.0,
                         "status": "done", "success_rate": rate,
                         "successful_model": rate >= 0.75, "duration_s_median": t_side,
                         "n_unique_movement": unique, "n_unique_patterns": unique})
            steps = np.arange(1000, 10001, 1000)
            success = np.where(steps >= reach, 0.8, 0.1) if reach else np.full(10, 0.2)
            curves.append(pd.DataFrame({"run": run, "exploration": method,
                                        "train_body_age": 9.0, "timesteps": steps,
                                        "recent_success": success}))
    runs.append({**runs[0], "run": "white_seed9", "status": "failed", "success_rate": np.nan})
    return pd.DataFrame(runs), pd.concat(curves, ignore_index=True)


def test_summary_has_the_known_answer():
    runs, curves = _runs_and_curves()
    steps = steps_to_success(curves)
    assert steps["pink_seed0"] == 4000 and steps["infant_seed1"] == 6000
    assert np.isnan(steps["white_seed0"])
    table = exploration_summary(runs, curves).set_index("exploration")
    assert list(table.index) == ["white", "pink", "infant"]  # display order
    assert table.loc["white", "n_models"] == 2  # the failed run is left out
    assert table.loc["pink", "mean_success_rate"] == 1.0
    assert table.loc["pink", "share_successful_models"] == 1.0
    assert table.loc["white", "share_successful_models"] == 0.0
    assert table.loc["infant", "median_side_lying_s"] == pytest.approx(0.5)
    assert table.loc["infant", "mean_unique_patterns"] == 3
    assert table.loc["white", "n_reached"] == 0
    assert np.isnan(table.loc["white", "median_steps_to_success"])
    assert table.loc["pink", "median_steps_to_success"] == 4000


def test_comparison_figure_draws_every_method(tmp_path):
    runs, curves = _runs_and_curves()
    fig = exploration_comparison(runs, curves)
    labels = {line.get_label() for line in fig.axes[0].get_lines()}
    assert {"white", "pink", "infant"} <= labels
    assert_image(fig, tmp_path / "exploration")
