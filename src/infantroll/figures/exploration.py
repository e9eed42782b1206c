"""Exploration methods compared: learning curves, final success, roll time, patterns.

The ``exploration`` study trains each age with several exploration methods
(the ``exploration`` column of the tables, :attr:`infantroll.train.PPOConfig.exploration`).
:func:`infantroll.analysis.exploration.exploration_summary` is the per-(method, age)
table behind the figure and the report's table.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from infantroll.analysis.exploration import LEARNED_SUCCESS, exploration_summary, methods
from infantroll.figures.style import age_color, age_label, new_figure, no_data

_METHOD_COLORS = {"white": "0.45", "beta0.5": "#9ecae1", "pink": "#e377c2",
                  "infant": "#f28e2b", "gsde": "#2ca02c", "rnd": "#9467bd"}


def exploration_comparison(runs: pd.DataFrame, curves: pd.DataFrame) -> Figure:
    """Learning curves per age (top); success, roll time, patterns (bottom), per method."""
    summary = exploration_summary(runs, curves)
    ages = sorted(summary["train_body_age"].unique()) or [np.nan]
    fig = new_figure(max(7.0, 3.2 * len(ages)), 5.6)
    top, bottom = fig.subfigures(2, 1, squeeze=False, height_ratios=[1.1, 1.0])[:, 0]
    for ax, age in zip(np.atleast_1d(top.subplots(1, len(ages))), ages, strict=True):
        _curves(ax, curves, age)
    panels = (("mean_success_rate", "deterministic success (%)", 100.0),
              ("median_side_lying_s", "median time to side-lying (s)", 1.0),
              ("mean_unique_patterns", "unique patterns per model", 1.0))
    for ax, (column, label, scale) in zip(bottom.subplots(1, 3), panels, strict=True):
        _bars(ax, summary, column, label, scale)
    return fig


def _curves(ax: Axes, curves: pd.DataFrame, age: float) -> None:
    if curves.empty or "exploration" not in curves or np.isnan(age):
        no_data(ax, "no learning curves")
        return
    sub = curves[curves["train_body_age"] == age]
    for method in methods(sub):
        mean = sub[sub["exploration"] == method].groupby("timesteps")["recent_success"].mean()
        ax.plot(mean.index, 100 * mean.to_numpy(float), label=method, linewidth=1.4,
                color=_METHOD_COLORS.get(method))
    ax.axhline(100 * LEARNED_SUCCESS, color="0.6", linestyle=":", linewidth=0.8)
    ax.set_ylim(0, 100)
    ax.set_xlabel("timesteps")
    ax.set_ylabel("training success (%)")
    ax.set_title(age_label(age), fontsize=10)
    ax.legend(fontsize=7)


def _bars(ax: Axes, summary: pd.DataFrame, column: str, label: str, scale: float) -> None:
    if summary.empty or summary[column].isna().all():
        no_data(ax, f"{label}: no data")
        return
    order = methods(summary)
    ages = sorted(summary["train_body_age"].unique())
    width = 0.8 / len(ages)
    x = np.arange(len(order))
    for k, age in enumerate(ages):
        by = summary[summary["train_body_age"] == age].set_index("exploration")[column]
        values = [scale * by.get(m, np.nan) for m in order]
        ax.bar(x + (k - (len(ages) - 1) / 2) * width, values, width, color=age_color(age),
               edgecolor="0.2", linewidth=0.5, label=age_label(age))
    ax.set_xticks(x, order, rotation=30, fontsize=8)
    ax.set_ylabel(label)
    ax.legend(fontsize=7)
