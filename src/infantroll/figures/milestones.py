"""The milestone ladder (docs/milestones.md): infants' windows against the model's onsets.

:func:`milestone_ladder` puts the milestones on the y axis in the infants' order (the
first at the bottom) and age on the x axis: per milestone the infants' window as a bar
(or "window not stated"), the model's share of successful models at each age as a dot
sized and shaded by the share, and the model's onset with its interval.
:func:`milestone_curves` draws the mean training success per task and age.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.colors import LinearSegmentedColormap
from matplotlib.figure import Figure

from infantroll.analysis.conditions import require
from infantroll.analysis.reference import InfantMilestone
from infantroll.figures.style import AGE_GREY, AGE_ORANGE, age_color, age_label, new_figure, no_data

#: Share of successful models: white (none) to the paper's orange (all).
SHARE_CMAP = LinearSegmentedColormap.from_list("share", ["#ffffff", AGE_ORANGE])
WINDOW_COLOR = "#d9d9d9"


def _ladder_row(ax: Axes, y: float, shares: pd.DataFrame, onset: pd.Series | None) -> None:
    if not shares.empty:
        share = shares["share"].to_numpy(float)
        ax.scatter(shares["age"].to_numpy(float), np.full(len(shares), y),
                   s=30 + 170 * share, c=share, cmap=SHARE_CMAP, vmin=0, vmax=1,
                   edgecolors="0.3", linewidths=0.6, zorder=3)
        for age, k, n in zip(shares["age"], shares["n_successful"], shares["n_models"],
                             strict=True):
            ax.text(float(age), y - 0.3, f"{int(k)}/{int(n)}", ha="center", va="top",
                    fontsize=6, color="0.3")
    if onset is None:
        return
    if pd.isna(onset["onset"]):
        ax.text(1.0, y + 0.22, "model: not reached", fontsize=7, color=AGE_ORANGE,
                transform=ax.get_yaxis_transform(), ha="right")
        return
    high = onset["high"] if np.isfinite(onset["high"]) else ax.get_xlim()[1]
    ax.plot([onset["low"], high], [y + 0.22] * 2, color=AGE_ORANGE, linewidth=1.5,
            linestyle="-" if np.isfinite(onset["high"]) else "--")
    ax.plot([onset["onset"]], [y + 0.22], marker="v", color=AGE_ORANGE, markersize=7,
            markeredgecolor="0.2", markeredgewidth=0.5, zorder=4)


def milestone_ladder(milestones: Sequence[InfantMilestone], shares: pd.DataFrame,
                     onsets: pd.DataFrame, ages: Sequence[float],
                     paper: Mapping[str, tuple[float, float]] | None = None) -> Figure:
    """The ladder: infants' windows (bars) and the model's success shares and onsets.

    Parameters
    ----------
    milestones : sequence of InfantMilestone
        In the infants' order (:func:`infantroll.analysis.reference.infant_milestones`).
    shares : pandas.DataFrame
        ``milestone``, ``age``, ``share``, ``n_successful``, ``n_models`` (one row per
        milestone and age).
    onsets : pandas.DataFrame
        ``milestone``, ``onset`` (NaN: not reached), ``low``, ``high`` (inf: not reached).
    ages : sequence of float
        The study's ages (x ticks).
    paper : mapping of str to (float, float), optional
        Age spans the paper states for some milestones (its "between 2 and 7 months"
        for rolling), drawn as a dotted line under their rows.

    Returns
    -------
    matplotlib.figure.Figure
        The model's onset as an orange triangle over its interval (dashed to the edge
        where the interval ends in "not reached").
    """
    require(shares, ["milestone", "age", "share", "n_successful", "n_models"], "shares")
    require(onsets, ["milestone", "onset", "low", "high"], "onsets")
    fig = new_figure(7.0, 1.0 + 0.9 * max(1, len(milestones)))
    ax = fig.subplots()
    if not milestones:
        no_data(ax, "no milestones")
        return fig
    ax.set_xlim(0, max(ages) + 1.5 if len(ages) else 13)
    by_key = onsets.set_index("milestone")
    for y, m in enumerate(milestones):
        if m.window is not None:
            ax.barh(y, m.window[1] - m.window[0], left=m.window[0], height=0.5,
                    color=WINDOW_COLOR, edgecolor="0.5", linewidth=0.5, zorder=1)
        else:
            ax.text(0.02, y + 0.28, "infants: window not stated", fontsize=7, color="0.35",
                    transform=ax.get_yaxis_transform())
        if paper and m.key in paper:
            low, high = paper[m.key]
            ax.plot([low, high], [y - 0.5] * 2, color="0.45", linestyle=":", linewidth=1.2)
            ax.text(high + 0.1, y - 0.5, f"paper: {low:g}-{high:g} mo", fontsize=6,
                    color="0.35", va="center")
        _ladder_row(ax, y, shares[shares["milestone"] == m.key].sort_values("age"),
                    by_key.loc[m.key] if m.key in by_key.index else None)
    ax.set_yticks(range(len(milestones)), [m.label for m in milestones])
    ax.set_ylim(-0.8, len(milestones) - 0.3)
    ax.set_xticks(list(ages), [age_label(a) for a in ages])
    ax.set_xlabel("age (months): body and actuation of the model; infants' age")
    ax.grid(axis="x", color="0.9", linewidth=0.6)
    ax.set_axisbelow(True)
    ax.set_title("infants' window (grey bar) and the model's successful models (dots); "
                 "onset (triangle)", fontsize=8)
    return fig


def milestone_curves(curves: pd.DataFrame, milestones: Sequence[InfantMilestone]) -> Figure:
    """Mean training success over timesteps, one panel per milestone, one line per age.

    ``curves`` has ``milestone``, ``age``, ``timesteps``, ``success`` and ``n_runs``
    (:func:`infantroll.report.onset.mean_curves`).
    """
    require(curves, ["milestone", "age", "timesteps", "success", "n_runs"], "curves")
    n = max(1, len(milestones))
    cols = 2 if n > 1 else 1
    rows = int(np.ceil(n / cols))
    fig = new_figure(7.0, 2.4 * rows)
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    ages = sorted(curves["age"].unique()) if not curves.empty else []
    lo, hi = (min(ages), max(ages)) if ages else (1.0, 12.0)
    for ax, m in zip(axes, milestones, strict=False):
        sub = curves[curves["milestone"] == m.key]
        if sub.empty:
            no_data(ax, f"{m.label}: no learning curves")
            continue
        for age, line in sub.groupby("age"):
            ax.plot(line["timesteps"], 100 * line["success"].to_numpy(float),
                    color=age_color(float(age), lo, hi), linewidth=1.3,
                    label=f"{age_label(float(age))} (n={int(line['n_runs'].max())})")
        ax.set_ylim(0, 100)
        ax.set_title(m.label, fontsize=9)
        ax.set_xlabel("timesteps")
        ax.set_ylabel("training success (%)")
        ax.legend(fontsize=6, frameon=False)
    for ax in axes[len(milestones):]:
        ax.set_axis_off()
    if not milestones:
        no_data(axes[0], "no milestones")
    fig.suptitle("training success (last 100 episodes), mean over seeds",
                            fontsize=9, color=AGE_GREY)
    return fig
