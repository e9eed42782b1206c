"""Figures of the task switches: the start-posture panel."""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from infantroll.analysis.conditions import start_conditions
from infantroll.figures.style import new_figure, no_data

#: Line style per start posture.
_START_STYLE = {"supine": ("tab:blue", "o"), "prone": ("tab:red", "s")}


def start_panel(conditions: pd.DataFrame) -> Figure:
    """Success and time to side-lying by age, one line per start posture.

    (a) Share of successful models (>= 75 % of episodes rolled); (b) median time to
    side-lying of the rolled episodes (s), pooled per condition.
    """
    rows = start_conditions(conditions)
    fig = new_figure(6.4, 2.8)
    ax_s, ax_d = fig.subplots(1, 2)
    if rows.empty:
        for ax in (ax_s, ax_d):
            no_data(ax, "no supine/prone conditions")
        return fig
    for start, group in rows.groupby("start"):
        color, marker = _START_STYLE.get(str(start), ("0.3", "^"))
        ages = group["train_body_age"].to_numpy(float)
        ax_s.plot(ages, 100 * group["share_successful_models"].to_numpy(float), color=color,
                  marker=marker, label=f"{start} start")
        ax_d.plot(ages, group["duration_s_median"].to_numpy(float), color=color,
                  marker=marker, label=f"{start} start")
    ax_s.set(xlabel="age (months)", ylabel="successful models (%)", ylim=(-5, 105),
             title="(a) success")
    ax_d.set(xlabel="age (months)", ylabel="median time to side-lying (s)",
             title="(b) duration")
    if np.all(rows["duration_s_median"].isna()):
        no_data(ax_d, "no rolled episodes yet")
    ax_s.legend(frameon=False, fontsize=8)
    return fig
