"""Which conditions and models of an experiment's tables a comparison uses.

Selections and summaries over the tables of :mod:`infantroll.experiments.tables` that
both the figures (:mod:`infantroll.figures`) and the report's claims
(:mod:`infantroll.report.claims`) rest on: the paper's task, its main conditions, the
conditions compared with each real-infant group, and the share of successful models per
embodiment.
"""

from __future__ import annotations

from collections.abc import Iterable

import pandas as pd


def require(frame: pd.DataFrame, columns: Iterable[str], what: str) -> None:
    """Raise ValueError naming the missing columns of ``frame``."""
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise ValueError(f"{what} needs columns {missing}; it has {list(frame.columns)}")


def paper_task(rows: pd.DataFrame) -> pd.DataFrame:
    """Rows of main conditions of the paper's task: no sweep, no task switch.

    Conditions with a switch (prone start, delays, touch, incline, growth; column
    ``switches``, "" for none) answer other questions and get their own report panel.
    """
    if "role" in rows:
        rows = rows[rows["role"] == "main"]
    if "switches" in rows:
        rows = rows[rows["switches"].fillna("") == ""]
    return rows


def main_conditions(conditions: pd.DataFrame) -> pd.DataFrame:
    """Main conditions of the paper's task trained with matching ages, youngest first.

    Conditions with a task switch (prone start, delays, touch, incline, growth; column
    ``switches``) are left out: the paper's figures are about its own task.
    """
    require(conditions, ["condition", "train_body_age", "train_actuation_age"], "conditions")
    rows = paper_task(conditions[conditions["train_body_age"]
                                 == conditions["train_actuation_age"]])
    return rows.sort_values("train_body_age").drop_duplicates("train_body_age")


def infant_groups(conditions: pd.DataFrame) -> dict[str, str]:
    """Condition compared with each real-infant group: 6 mo -> younger, 9 mo -> older.

    Takes the main matched condition whose age is closest to 6 (within 5-7 months)
    and to 9 (within 8-10 months), the paper's group ranges.
    """
    rows = main_conditions(conditions)
    out = {}
    for group, (target, lo, hi) in {"younger": (6.0, 5.0, 7.0),
                                    "older": (9.0, 8.0, 10.0)}.items():
        inside = rows[(rows["train_body_age"] >= lo) & (rows["train_body_age"] <= hi)]
        if not inside.empty:
            best = (inside["train_body_age"] - target).abs().idxmin()
            out[group] = str(inside.loc[best, "condition"])
    return out


def grid_shares(grid: pd.DataFrame) -> pd.DataFrame:
    """Share of successful models per (training condition, body age, actuation age).

    Parameters
    ----------
    grid : pandas.DataFrame
        The ``grid`` table (one row per run and evaluated embodiment).

    Returns
    -------
    pandas.DataFrame
        ``condition``, ``train_body_age``, ``body_age``, ``actuation_age``, ``n_models``,
        ``n_successful_models``, ``share_successful_models``, ``mean_success_rate``; only
        main conditions trained with matching ages.
    """
    require(grid, ["condition", "train_body_age", "train_actuation_age", "body_age",
                   "actuation_age", "successful_model", "success_rate"], "grid")
    rows = paper_task(grid[grid["train_body_age"] == grid["train_actuation_age"]])
    keys = ["condition", "train_body_age", "body_age", "actuation_age"]
    if rows.empty:
        return pd.DataFrame(columns=[*keys, "n_models", "n_successful_models",
                                     "share_successful_models", "mean_success_rate"])
    successful = rows["successful_model"].astype(bool)
    out = rows.assign(successful=successful).groupby(keys, as_index=False).agg(
        n_models=("successful", "size"), n_successful_models=("successful", "sum"),
        share_successful_models=("successful", "mean"),
        mean_success_rate=("success_rate", "mean"))
    return out


def start_conditions(conditions: pd.DataFrame) -> pd.DataFrame:
    """Main matched conditions whose only possible switch is the start posture."""
    require(conditions, ["condition", "train_body_age", "train_actuation_age", "start",
                         "switches"], "conditions")
    rows = conditions[conditions["train_body_age"] == conditions["train_actuation_age"]]
    if "role" in rows:
        rows = rows[rows["role"] == "main"]
    only_start = rows["switches"].fillna("").isin(["", "prone start", "supine start"])
    return rows[only_start].sort_values(["start", "train_body_age"])
