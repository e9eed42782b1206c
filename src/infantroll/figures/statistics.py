"""Fig. 2: success rates, roll durations and normalised velocities by training age."""

from __future__ import annotations

from collections.abc import Sequence
from typing import cast

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.ticker import LogLocator, NullFormatter, ScalarFormatter

from infantroll.analysis.conditions import main_conditions, paper_task, require
from infantroll.figures.style import age_color, age_label, new_figure, no_data


def success_rates(conditions: pd.DataFrame) -> Figure:
    """Fig. 2a: share of successful models (>= 75 % of episodes rolled) per age.

    Parameters
    ----------
    conditions : pandas.DataFrame
        The ``conditions`` table (``share_successful_models``, ``n_models``,
        ``n_successful_models`` per condition).

    Returns
    -------
    matplotlib.figure.Figure
    """
    require(conditions, ["share_successful_models", "n_models", "n_successful_models"],
            "conditions")
    rows = main_conditions(conditions)
    fig = new_figure(3.2, 2.8)
    ax = fig.add_subplot()
    if rows.empty:
        no_data(ax, "no main conditions")
        return fig
    ages = rows["train_body_age"].to_numpy(float)
    shares = 100 * rows["share_successful_models"].fillna(0).to_numpy(float)
    x = np.arange(len(ages))
    ax.bar(x, shares, color=[age_color(a) for a in ages], edgecolor="0.2", linewidth=0.5)
    for xi, share, k, n in zip(x, shares, rows["n_successful_models"], rows["n_models"],
                               strict=True):
        ax.text(float(xi), share + 2, f"{_int(k)}/{_int(n)}", ha="center", fontsize=8)
    ax.set_xticks(x, [age_label(a) for a in ages])
    ax.set_ylim(0, 110)
    ax.set_ylabel("successful models (%)")
    ax.set_xlabel("age")
    ax.set_title("Success rates", fontsize=10)
    return fig


def _int(value: float) -> str:
    return "-" if pd.isna(value) else f"{int(value)}"


def roll_durations(episodes: pd.DataFrame, reference: pd.DataFrame | None = None) -> Figure:
    """Fig. 2b: time from episode start to side-lying, per age, log scale.

    Parameters
    ----------
    episodes : pandas.DataFrame
        The ``episodes`` table; successful episodes of the trained embodiment among
        the success episodes are used (``matched``, ``success_set``).
    reference : pandas.DataFrame or None
        ``reference_durations`` (S24 3.6 +- 2.8 s), drawn as a line with a +-1 SD band.

    Returns
    -------
    matplotlib.figure.Figure
    """
    require(episodes, ["train_body_age", "success", "t_side_lying"], "episodes")
    rows = episodes[episodes["success"].astype(bool)]
    for flag in ("matched", "success_set"):
        if flag in rows:
            rows = rows[rows[flag].astype(bool)]
    rows = paper_task(rows)
    fig = new_figure(3.2, 2.8)
    ax = fig.add_subplot()
    groups = [(age, g["t_side_lying"].dropna().to_numpy(float))
              for age, g in rows.groupby("train_body_age")]
    groups = [(a, v) for a, v in groups if v.size]
    if not groups:
        no_data(ax, "no successful episodes")
        return fig
    x = np.arange(len(groups))
    parts = ax.violinplot([v for _, v in groups], positions=x, showmedians=True, widths=0.8)
    # matplotlib's stub types every entry as one Collection; "bodies" is a list of them
    bodies = cast(list[PolyCollection], parts["bodies"])
    for body, (age, _) in zip(bodies, groups, strict=True):
        body.set_facecolor(age_color(age))
        body.set_alpha(0.8)
    for key in ("cbars", "cmins", "cmaxes", "cmedians"):
        parts[key].set_color("0.2")
        parts[key].set_linewidth(0.8)
    for xi, (_, values) in zip(x, groups, strict=True):
        ax.text(float(xi), float(np.median(values)) * 1.08, f"{1000 * np.median(values):.0f} ms",
                ha="center", fontsize=6.5)
    _reference_band(ax, reference)
    ax.set_yscale("log")
    ax.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
    ax.yaxis.set_major_formatter(ScalarFormatter())
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.set_xticks(x, [age_label(a) for a, _ in groups])
    ax.set_xlim(-0.6, len(groups) - 0.4)
    ax.set_ylabel("time to side-lying (s)")
    ax.set_xlabel("age")
    ax.set_title("Durations", fontsize=10)
    return fig


def _reference_band(ax: Axes, reference: pd.DataFrame | None) -> None:
    if reference is None or reference.empty:
        return
    ref = reference.iloc[0]
    mean, sd = float(ref["mean_s"]), float(ref["sd_s"])
    ax.axhspan(max(mean - sd, 1e-3), mean + sd, color="0.85", zorder=0)
    ax.axhline(mean, color="0.3", linestyle="--", linewidth=1,
               label=f"real infants ({ref['study']}): {mean:g} ± {sd:g} s")
    ax.legend(fontsize=7, loc="upper right")


def normalised_velocities(conditions: pd.DataFrame,
                          parts: Sequence[str] = ("TR", "CA", "CL")) -> Figure:
    """Fig. 2c: normalised velocity (1/s) per body part and age, mean +- SD.

    Parameters
    ----------
    conditions : pandas.DataFrame
        The ``conditions`` table (``v_<part>_mean``, ``v_<part>_sd`` pooled over the
        classified episodes of each condition).
    parts : sequence of str
        Body parts; the authors' figure data shows TR, CA and CL (IA and IL are not
        fitted when they are stationary).

    Returns
    -------
    matplotlib.figure.Figure
    """
    require(conditions, [f"v_{p}_{s}" for p in parts for s in ("mean", "sd")], "conditions")
    rows = main_conditions(conditions)
    fig = new_figure(6.4, 2.8)
    ax = fig.add_subplot()
    if rows.empty or rows[[f"v_{p}_mean" for p in parts]].isna().all().all():
        no_data(ax, "no classified rolls")
        return fig
    width = 0.8 / len(rows)
    x = np.arange(len(parts))
    for k, (_, row) in enumerate(rows.iterrows()):
        means = [row[f"v_{p}_mean"] for p in parts]
        sds = [row[f"v_{p}_sd"] for p in parts]
        ax.bar(x - 0.4 + width * (k + 0.5), means, width, yerr=np.nan_to_num(sds),
               color=age_color(row["train_body_age"]), edgecolor="0.2", linewidth=0.5,
               capsize=2, label=age_label(row["train_body_age"]))
    tops = [row[f"v_{p}_mean"] + np.nan_to_num(row[f"v_{p}_sd"]) for _, row in rows.iterrows()
            for p in parts]
    ax.set_ylim(0, 1.3 * np.nanmax(tops))
    ax.set_xticks(x, list(parts))
    ax.set_ylabel("normalised velocity (1/s)")
    ax.legend(fontsize=8, ncols=len(rows), loc="upper left")
    ax.set_title("Normalised velocities", fontsize=10)
    return fig
