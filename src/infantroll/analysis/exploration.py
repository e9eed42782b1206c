"""The exploration study's summaries: methods present, steps to success, per-method table.

The ``exploration`` study trains each age with several exploration methods
(the ``exploration`` column of the tables, :attr:`infantroll.train.PPOConfig.exploration`);
:func:`exploration_summary` is the per-(method, age) table that the figure
(:mod:`infantroll.figures.exploration`) and the report both show.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from infantroll.analysis.conditions import require

#: Display order of the study's methods; others follow alphabetically.
METHOD_ORDER: tuple[str, ...] = ("white", "beta0.5", "pink", "infant", "gsde", "rnd")
#: Training success (mean over the last 100 episodes) that counts as "learned".
LEARNED_SUCCESS = 0.7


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
