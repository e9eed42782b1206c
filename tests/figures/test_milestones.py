"""The milestone ladder and its learning curves, on synthetic shares and curves."""

import numpy as np
import pandas as pd

from infantroll.analysis.reference import infant_milestones
from infantroll.figures.milestones import milestone_curves, milestone_ladder

from .helpers import assert_image

AGES = (1.0, 3.0, 6.0, 9.0, 12.0)


def _shares():
    rows = [{"milestone": m.key, "age": a, "n_models": 4, "n_successful": k,
             "share": k / 4} for m in infant_milestones().milestones
            for a, k in zip(AGES, (0, 1, 3, 4, 4), strict=True)]
    return pd.DataFrame(rows)


def test_the_ladder_draws_windows_shares_and_onsets(tmp_path):
    ref = infant_milestones().milestones
    onsets = pd.DataFrame({"milestone": [m.key for m in ref],
                           "onset": [6.0, 6.0, np.nan, 9.0],
                           "low": [3.0, 6.0, np.inf, 6.0], "high": [6.0, np.inf, np.inf, 12.0]})
    fig = milestone_ladder(ref, _shares(), onsets, AGES, paper={"roll_supine": (2.0, 7.0)})
    ax = fig.axes[0]
    assert "paper: 2-7 mo" in [t.get_text() for t in ax.texts]
    assert [t.get_text() for t in ax.get_yticklabels()] == [m.label for m in ref]
    assert len(ax.patches) == 2  # the two windows the sources state
    texts = [t.get_text() for t in ax.texts]
    assert texts.count("infants: window not stated") == 2 and "model: not reached" in texts
    assert_image(fig, tmp_path / "ladder")


def test_the_curves_have_one_panel_per_milestone_and_a_line_per_age(tmp_path):
    ref = infant_milestones().milestones
    curves = pd.DataFrame([{"milestone": m.key, "age": a, "timesteps": t,
                            "success": min(1.0, a * t / 1e5), "n_runs": 4}
                           for m in ref[:3] for a in AGES for t in (2048, 4096, 8192)])
    fig = milestone_curves(curves, ref)
    assert len(fig.axes) == 4 and all(len(ax.lines) == 5 for ax in fig.axes[:3])
    assert "no learning curves" in fig.axes[3].texts[0].get_text()
    assert_image(fig, tmp_path / "curves")
