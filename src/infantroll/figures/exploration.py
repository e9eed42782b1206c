"""Exploration methods compared: learning curves, final success, roll time, patterns.

The ``exploration`` study (issue 12) trains each age with several exploration methods
(the ``exploration`` column of the tables, :attr:`infantroll.train.PPOConfig.exploration`).
:func:`exploration_summary` is the per-(method, age) table behind the figure and the
report's table.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from infantroll.analysis.conditions import require
from infantroll.figures.style import age_color, age_label, new_figure, no_data

#: Display order of the study's methods; others follow alphabetically.
METHOD_ORDER: tuple[str, ...] = ("white", "beta0.5", "pink", "infant", "gsde", "rnd")
#: Training success (mean over the last 100 episodes) that counts as "learned".
LEARNED_SUCCESS = 0.7
_METHOD_COLORS = {"white": "0.45", "beta0.5": "#9ecae1", "pink": "#e377c2",
                  "infant": "#f28e2b", "gsde": "#2ca02c", "rnd": "#9467bd"}


def methods(frame: pd.DataFrame) -> list[str]:
    """Exploration methods in ``frame``, in display order."""
    present = set(frame["exploration"].dropna()) if "exploration" in frame else set()
    return [m for m in METHOD_ORDER if m in present] + sorted(present - set(METHOD_ORDER))


def steps_to_success(curves: pd.DataFrame, threshold: float = LEARNED_SUCCESS) -> pd.Series:
    """Per run: the first logged timestep whose training success is >= ``threshold``.

    NaN where never reached. Training success is ``recent_success``, the mean over the
    last 100 episodes at each rollout end, so the value depends on that window.
    """
    require(curves, ["run", "timesteps", "recent_success"], "learning_curves")
    out = {}
    for run, sub in curves.groupby("run"):
        hit = sub.loc[sub["recent_success"] >= threshold, "timesteps"]
        out[run] = float(hit.min()) if len(hit) else np.nan
    return pd.Series(out, name="steps_to_success", dtype=float)


def exploration_summary(runs: pd.DataFrame, curves: pd.DataFrame,
                        threshold: float = LEARNED_SUCCESS) -> pd.DataFrame:
    """One row per (exploration method, training age) over the finished runs.

    Columns: ``n_models``; ``mean_success_rate`` (deterministic evaluation, first
    ``episodes`` of the trained embodiment) and ``share_successful_models`` (>= 75 %);
    ``median_side_lying_s`` (median over models of each model's median time to
    side-lying, successful episodes); ``mean_unique_movement`` and
    ``mean_unique_patterns`` per model (Fig. 5's quantity); ``n_reached`` and
    ``median_steps_to_success`` (runs whose training success reached ``threshold``,
    and the median timestep they did).
    """
    require(runs, ["run", "exploration", "train_body_age", "status", "success_rate",
                   "successful_model", "duration_s_median", "n_unique_movement",
                   "n_unique_patterns"], "runs")
    done = runs[runs["status"] == "done"].copy()
    steps = steps_to_success(curves, threshold) if not curves.empty else pd.Series(
        dtype=float)
    done["steps_to_success"] = done["run"].map(steps)
    rows = []
    for method in methods(done):
        for age, sub in done[done["exploration"] == method].groupby("train_body_age"):
            reached = sub["steps_to_success"].dropna()
            rows.append({
                "exploration": method, "train_body_age": float(age), "n_models": len(sub),
                "mean_success_rate": sub["success_rate"].mean(),
                "share_successful_models": sub["successful_model"].astype(float).mean(),
                "median_side_lying_s": sub["duration_s_median"].median(),
                "mean_unique_movement": sub["n_unique_movement"].mean(),
                "mean_unique_patterns": sub["n_unique_patterns"].mean(),
                "n_reached": len(reached),
                "median_steps_to_success": reached.median() if len(reached) else np.nan,
            })
    return pd.DataFrame(rows, columns=[
        "exploration", "train_body_age", "n_models", "mean_success_rate",
        "share_successful_models", "median_side_lying_s", "mean_unique_movement",
        "mean_unique_patterns", "n_reached", "median_steps_to_success"])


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
